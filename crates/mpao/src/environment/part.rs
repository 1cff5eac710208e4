//! One movable part made an `ArticulatedObject`: its principal axes, category, face, handle
//! (or a synthesized interaction point) and hinge.

use super::*;

/// Principal axes of points: (centre of their bounds along the axes, axes longest first,
/// extents along them).
pub(super) fn principal(points: &[Point3<f64>]) -> (Point3<f64>, [Vector3<f64>; 3], [f64; 3]) {
    let n = points.len().max(1) as f64;
    let mean = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut cov = nalgebra::Matrix3::zeros();
    for p in points {
        let d = p.coords - mean;
        cov += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov / n);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let axes = order.map(|k| eig.eigenvectors.column(k).into_owned());
    let mut centre = Vector3::zeros();
    let mut ext = [0.0; 3];
    for k in 0..3 {
        let (lo, hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let x = p.coords.dot(&axes[k]);
            (lo.min(x), hi.max(x))
        });
        ext[k] = (hi - lo).max(0.0);
        centre += axes[k] * (lo + hi) / 2.0;
    }
    (Point3::from(centre), axes, ext)
}

/// The direction perpendicular to `axis` along which `points` are thinnest (to 0.1°): a door's
/// or lid's plane normal, up to sign.
pub(super) fn thinnest_across(points: &[Point3<f64>], axis: &Unit<Vector3<f64>>) -> Vector3<f64> {
    let a = axis.into_inner();
    let e1 = (if a.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() }).cross(&a).normalize();
    let e2 = a.cross(&e1);
    let plane: Vec<(f64, f64)> = points.iter().map(|p| (p.coords.dot(&e1), p.coords.dot(&e2))).collect();
    let width = |t: f64| {
        let (c, s) = (t.cos(), t.sin());
        let (lo, hi) = plane.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(x, y)| {
            let d = x * c + y * s;
            (lo.min(d), hi.max(d))
        });
        hi - lo
    };
    // A coarse scan over half a turn, then a fine one around its best.
    let best = |from: f64, step: f64, n: usize| {
        (0..n).map(|k| from + step * k as f64).min_by(|&x, &y| width(x).total_cmp(&width(y))).unwrap_or(0.0)
    };
    let coarse = best(0.0, std::f64::consts::PI / 180.0, 180);
    let t = best(coarse - 1f64.to_radians(), 0.1f64.to_radians(), 21);
    e1 * t.cos() + e2 * t.sin()
}

pub(super) fn points(m: &TriMesh) -> Vec<Point3<f64>> {
    m.positions.iter().map(|p| Point3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect()
}

/// Category from the names of the joint and its links (`drawer`, `door`, `oven`, …).
pub fn guess_category(names: &[&str], articulation: ArticulationType) -> Category {
    let text = names.join(" ").to_lowercase();
    let has = |w: &str| text.contains(w);
    if has("toilet") || has("lid") {
        Category::ToiletLid
    } else if has("dishwasher") {
        Category::Dishwasher
    } else if has("oven") {
        Category::Oven
    } else if has("microwave") {
        Category::Microwave
    } else if has("freezer") {
        Category::Freezer
    } else if has("fridge") || has("refrigerator") {
        Category::Fridge
    } else if has("drawer") {
        Category::Drawer
    } else if has("vanity") {
        Category::VanityDoor
    } else if has("wall") && has("cabinet") {
        Category::WallCabinet
    } else if has("door") || has("cabinet") || has("wardrobe") || has("cupboard") {
        Category::CabinetDoor
    } else if articulation == ArticulationType::Prismatic {
        Category::Drawer
    } else {
        Category::Other
    }
}

/// What `object_of` reads of the environment.
pub(super) struct PartContext<'a> {
    pub(super) model: &'a RobotModel,
    pub(super) ji: usize,
    pub(super) below: &'a [(usize, Option<usize>)],
    pub(super) geometry: &'a [LinkGeometry],
    pub(super) poses: &'a [Pose],
    pub(super) placement: &'a Placement,
    pub(super) scale: f64,
}

/// How far a synthesized interaction point lies inside the face from its free edge (m), at
/// most a quarter of the face's size across that edge.
pub const SYNTHESIZED_INSET: f64 = 0.02;

/// Where a robot takes a door, drawer or lid that has no handle: on its front face, at the
/// middle of the edge farthest from the hinge axis (a drawer's, or a part without an axis: its
/// top edge; a lid's: its front edge), `SYNTHESIZED_INSET` inside the face. `face` is
/// counter-clockwise seen from the front (u right, v up); returns the point and the edge's
/// inward direction in the face plane.
pub fn synthesized_handle(face: &[Point3<f64>; 4], axis: Option<&Axis>) -> (Point3<f64>, Vector3<f64>) {
    let centre = Point3::from(face.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / 4.0);
    let edges = [(face[0], face[1]), (face[1], face[2]), (face[2], face[3]), (face[3], face[0])];
    let mid = |(a, b): (Point3<f64>, Point3<f64>)| Point3::from((a.coords + b.coords) / 2.0);
    let distance = |p: Point3<f64>| match axis {
        Some(ax) => {
            let d = p - ax.origin;
            (d - ax.direction.into_inner() * ax.direction.dot(&d)).norm()
        }
        // No axis (a drawer): the top edge.
        None => p.z,
    };
    let far = edges.iter().copied().max_by(|a, b| distance(mid(*a)).total_cmp(&distance(mid(*b)))).unwrap_or(edges[2]);
    let m = mid(far);
    let inward = centre - m;
    let across = inward.norm();
    if across < 1e-12 {
        return (m, Vector3::zeros());
    }
    let dir = inward / across;
    (m + dir * SYNTHESIZED_INSET.min(across / 2.0), dir)
}

/// The object of movable joint `ctx.ji` with its rigidly attached handle candidates `groups`
/// (none: a synthesized interaction point).
pub(super) fn object_of(
    ctx: &PartContext,
    groups: &[HandleGroup],
    opts: &ImportOptions,
    names: &[String],
    k: usize,
) -> Result<ImportedObject, (SkipReason, String)> {
    let (model, placement) = (ctx.model, ctx.placement);
    let j = &model.joints[ctx.ji];
    let joint_pose = ctx.poses[j.parent] * j.origin;
    let axis = Unit::new_normalize(placement.vector(joint_pose.rotation * j.axis.into_inner()));
    let origin = placement.point(Point3::from(joint_pose.translation.vector));
    // The direction the limits allow from zero, and how far (a slide scales with the model).
    let (lo, hi) = j.limits;
    let unit = if j.kind == JointKind::Prismatic { ctx.scale } else { 1.0 };
    let (sign, limit) = match j.kind {
        JointKind::Continuous => (1.0, None),
        _ if hi > 1e-9 => (1.0, Some(hi * unit)),
        _ if lo < -1e-9 => (-1.0, Some(-lo * unit)),
        _ => return Err((SkipReason::NoMotion, format!("limits [{lo}, {hi}] allow no motion from zero"))),
    };
    // The part: the links it moves, without the handles (those are the handle).
    let mut body = TriMesh::default();
    let mut grip = TriMesh::default();
    for &(l, _) in ctx.below {
        body.append(&ctx.geometry[l].body);
        for (_, h) in &ctx.geometry[l].handles {
            grip.append(h);
        }
    }
    if body.triangles.is_empty() {
        return Err((SkipReason::KnobSized, "the part has no geometry but its handle".into()));
    }
    let bp = points(&body);
    let (body_centre, _, _) = principal(&bp);
    let point_of = |g: &HandleGroup| {
        if g.mesh.positions.is_empty() {
            vec![placement.point(Point3::from(ctx.poses[g.link].translation.vector))]
        } else {
            points(g.mesh)
        }
    };
    // Of several handles on one part: a hinged part's farthest from its axis, else the
    // largest (a drawer's bar rather than a decorative knob), the first of equals.
    let off_axis = |p: &Point3<f64>| {
        let d = p - origin;
        (d - axis.into_inner() * axis.dot(&d)).norm()
    };
    let chosen = groups
        .iter()
        .map(|g| {
            let pts = point_of(g);
            let (c, ax, ext) = principal(&pts);
            (g, c, ax, ext)
        })
        .fold(None::<(&HandleGroup, Point3<f64>, [Vector3<f64>; 3], [f64; 3])>, |best, cand| {
            let key = |c: &(&HandleGroup, Point3<f64>, [Vector3<f64>; 3], [f64; 3])| {
                if j.kind == JointKind::Prismatic { c.3[0] } else { off_axis(&c.1) }
            };
            match best {
                Some(b) if key(&b) >= key(&cand) - 1e-9 => Some(b),
                _ => Some(cand),
            }
        });
    // Where the part is pulled from: the handle, or (none) the part's middle until the face
    // is known.
    let hc = chosen.as_ref().map_or(body_centre, |c| c.1);
    // The axis point nearest the handle: which side of it the handle is.
    let foot = origin + axis.into_inner() * axis.dot(&(hc - origin));
    // The face normal: where the handle starts to go; for a hinged part, its own plane's
    // normal (its thinnest direction across the axis) turned that way, so that the face is
    // the part's front and not tilted by how far the handle stands off the axis.
    let n = match j.kind {
        JointKind::Prismatic => axis.into_inner() * sign,
        _ => {
            let v = (axis.into_inner() * sign).cross(&(hc - origin));
            if v.norm() < 1e-6 {
                return Err((SkipReason::HandleBehind, "the handle lies on the hinge axis".into()));
            }
            let motion = v.normalize();
            let thin = thinnest_across(&bp, &axis);
            let t = if thin.dot(&motion) < 0.0 { -thin } else { thin };
            // A part that is not a plate across its motion (a thick block) keeps the motion.
            if t.dot(&motion) > std::f64::consts::FRAC_1_SQRT_2 { t } else { motion }
        }
    };
    let articulation = match j.kind {
        JointKind::Prismatic => ArticulationType::Prismatic,
        _ => {
            let tilt = axis.dot(&Vector3::z()).abs().clamp(0.0, 1.0).acos().to_degrees();
            if tilt <= AXIS_TOLERANCE_DEG {
                // Left hinge: the axis on the left of the handle, seen from the front.
                let u = Vector3::z().cross(&n);
                if (foot - hc).dot(&u) < 0.0 {
                    ArticulationType::VerticalHingeLeft
                } else {
                    ArticulationType::VerticalHingeRight
                }
            } else if tilt >= 90.0 - AXIS_TOLERANCE_DEG {
                if foot.z < hc.z { ArticulationType::DownHinge } else { ArticulationType::UpHinge }
            } else {
                return Err((SkipReason::Axis, format!("axis {tilt:.0}° from vertical")));
            }
        }
    };
    // Face frame: n out, v up (a lid: towards its hinge), u = v × n to the right.
    let v = match articulation {
        ArticulationType::UpHinge => {
            let d = foot - hc;
            d - n * n.dot(&d)
        }
        _ => {
            let up = Vector3::z() - n * n.z;
            if up.norm() > 0.1 { up } else { Vector3::x() - n * n.x }
        }
    }
    .normalize();
    let u = v.cross(&n);
    let range = |d: &Vector3<f64>| {
        bp.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let x = p.coords.dot(d);
            (lo.min(x), hi.max(x))
        })
    };
    let ((a0, a1), (b0, b1), (c0, c1)) = (range(&u), range(&v), range(&n));
    if a1 - a0 < MIN_PART && b1 - b0 < MIN_PART {
        return Err((
            SkipReason::KnobSized,
            format!("part {:.3} m × {:.3} m across its face (at least {MIN_PART} m one way)", a1 - a0, b1 - b0),
        ));
    }
    if chosen.is_some() && hc.coords.dot(&n) < (c0 + c1) / 2.0 {
        return Err((SkipReason::HandleBehind, "the handle is behind the part's middle along its opening".into()));
    }
    let corner = |a: f64, b: f64| Point3::from(u * a + v * b + n * c1);
    let face = [corner(a0, b0), corner(a1, b0), corner(a1, b1), corner(a0, b1)];
    let hinge = articulation.is_hinge().then_some(Axis { origin, direction: axis });
    let handle = match &chosen {
        Some((_, hc, haxes, hext)) => {
            let kind =
                if hext[0] >= MIN_BAR && hext[0] >= BAR_RATIO * hext[1] { HandleKind::Bar } else { HandleKind::Knob };
            Handle {
                point: *hc,
                kind,
                direction: (kind == HandleKind::Bar).then(|| Unit::new_normalize(haxes[0])),
                length: if kind == HandleKind::Bar { hext[0] } else { hext[0].max(0.01) },
                synthesized: false,
            }
        }
        None => {
            let (point, _) = synthesized_handle(&face, hinge.as_ref());
            Handle { point, kind: HandleKind::Knob, direction: None, length: 0.01, synthesized: true }
        }
    };
    let max_range = if articulation.is_hinge() { std::f64::consts::PI } else { 3.0 };
    let range_val = limit.unwrap_or(articulation.default_range()).min(max_range);
    let handle_link = chosen.as_ref().map_or(j.child, |c| c.0.link);
    let mut all: Vec<&str> = names.iter().map(String::as_str).collect();
    all.push(model.links[handle_link].name.as_str());
    let object = ArticulatedObject {
        // A joint's name is input (`a/../../x`): the id names files, so it is made file-safe.
        id: format!("{}_{k:02}_{}", file_safe(&opts.scene), file_safe(&j.name)),
        scene: opts.scene.clone(),
        category: guess_category(&all, articulation),
        articulation,
        face,
        handle,
        axis: hinge,
        range: range_val,
        thickness: (c1 - c0).clamp(0.01, 2.9),
        part: Some(Arc::new(PartGeometry { body, handle: grip })),
    };
    Ok(ImportedObject {
        object,
        joint: j.name.clone(),
        handle_link: model.links[handle_link].name.clone(),
        handle_visual: chosen.as_ref().map(|c| c.0.visual).filter(|v| !v.is_empty()).map(str::to_string),
        sign,
        label: None,
    })
}
