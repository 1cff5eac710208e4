//! Annotation quality checks of one object in its scene. Each check has a value, the
//! thresholds it was judged by, and a verdict: `pass`, `warn` (usable but suspicious) or `fail`
//! (the annotation is wrong enough that plans for it mean little). Pure computation.

use crate::collide::{Obstacles, part_collider};
use crate::object::articulation::Articulation;
use crate::object::{ArticulatedObject, ArticulationType};
use crate::scene::Scene;
use nalgebra::{Point3, Vector3};
use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Pass,
    Warn,
    Fail,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    pub name: &'static str,
    pub value: f64,
    pub unit: &'static str,
    /// Human-readable thresholds, e.g. "warn > 3, fail > 15".
    pub threshold: String,
    pub verdict: Verdict,
    pub detail: String,
    /// Where to look in 3D (offending corner, contact point), when there is such a place.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub location: Option<[f64; 3]>,
}

fn judge(name: &'static str, value: f64, unit: &'static str, warn: f64, fail: f64, detail: String) -> Check {
    let verdict = if !value.is_finite() || value > fail {
        Verdict::Fail
    } else if value > warn {
        Verdict::Warn
    } else {
        Verdict::Pass
    };
    Check { name, value, unit, threshold: format!("warn > {warn}, fail > {fail}"), verdict, detail, location: None }
}

/// Shrink (m) of the part for the swept-volume check: gaps between fronts are a few mm.
pub const SWEEP_SHRINK: f64 = 0.004;
/// Openings sampled for the swept-volume check.
pub const SWEEP_STEPS: usize = 24;

/// All checks. `scene` is the full scene (with the closed part), `static_scene` the scene
/// without it (see `Scene::without_part`).
/// The static scene without the triangles the closed part (inset by `SWEEP_SHRINK`) touches.
fn without_touching(static_scene: &Scene, art: &Articulation) -> Option<Scene> {
    let (pose, shape) = part_collider(art, 0.0, SWEEP_SHRINK);
    let (lo, hi) = crate::collide::shape_bounds(&pose, shape.as_ref());
    let p = &static_scene.mesh.positions;
    let pt = |i: u32| {
        let v = p[i as usize];
        parry3d::math::Vector::new(v[0], v[1], v[2])
    };
    let near = |t: &[u32; 3]| {
        t.iter().any(|&i| {
            (0..3).all(|k| (p[i as usize][k] as f64) >= lo[k] - 0.05 && (p[i as usize][k] as f64) <= hi[k] + 0.05)
        })
    };
    let keep: Vec<[u32; 3]> = static_scene
        .mesh
        .triangles
        .iter()
        .filter(|t| {
            !near(t) || {
                let tri = parry3d::shape::Triangle::new(pt(t[0]), pt(t[1]), pt(t[2]));
                crate::collide::shape_contact(&pose, shape.as_ref(), &crate::math::Pose::identity(), &tri).is_none()
            }
        })
        .copied()
        .collect();
    let mesh = crate::geometry::TriMesh { triangles: keep, ..static_scene.mesh.clone() };
    Scene::new(mesh).ok()
}

pub fn check_object(obj: &ArticulatedObject, scene: &Scene, static_scene: &Scene) -> Vec<Check> {
    let mut out = Vec::new();
    let n = obj.normal().into_inner();
    let f = &obj.face;

    // Corners: right angles and planarity.
    let mut worst = (0.0f64, 0usize);
    for i in 0..4 {
        let a = f[(i + 3) % 4] - f[i];
        let b = f[(i + 1) % 4] - f[i];
        let dev = (a.angle(&b).to_degrees() - 90.0).abs();
        if dev > worst.0 {
            worst = (dev, i);
        }
    }
    let mut c =
        judge("corner_angles", worst.0, "deg", 3.0, 15.0, format!("largest deviation from 90° at corner {}", worst.1));
    if c.verdict != Verdict::Pass {
        c.location = Some(f[worst.1].coords.into());
    }
    out.push(c);
    let plane_n = (f[1] - f[0]).cross(&(f[3] - f[0])).normalize();
    let off = (f[2] - f[0]).dot(&plane_n).abs();
    let mut c =
        judge("corner_planarity", off, "m", 0.01, 0.05, "distance of corner 2 from the plane of 0, 1, 3".into());
    if c.verdict != Verdict::Pass {
        c.location = Some(f[2].coords.into());
    }
    out.push(c);

    // The scanned surface under the face: rays along -n from 2 cm in front (behind most
    // handles), on a 5 x 5 grid; the RMS of the best 80 % of hits, so a ray that hits a
    // handle post does not count as a bad fit.
    let mut offsets = Vec::new();
    let mut misses = 0;
    for i in 0..5 {
        for j in 0..5 {
            let (a, b) = (0.1 + 0.2 * i as f64, 0.1 + 0.2 * j as f64);
            let p = f[0] + (f[1] - f[0]) * a + (f[3] - f[0]) * b;
            match scene.ray(p + n * 0.02, -n, 0.12) {
                Some(t) => offsets.push((t - 0.02).abs()),
                None => misses += 1,
            }
        }
    }
    offsets.sort_by(f64::total_cmp);
    let kept = &offsets[..(offsets.len() * 4).div_ceil(5)];
    let rms = if kept.is_empty() {
        f64::INFINITY
    } else {
        (kept.iter().map(|d| d * d).sum::<f64>() / kept.len() as f64).sqrt()
    };
    let mut c = judge(
        "surface_fit",
        rms,
        "m",
        0.01,
        0.03,
        format!(
            "RMS distance from the face plane to the scene surface behind it (best 80 % of {} hits, 25 rays)",
            25 - misses
        ),
    );
    if misses > 12 {
        c.verdict = Verdict::Fail;
        c.detail.push_str("; no surface under most of the face");
    }
    out.push(c);

    // Handle: in front of the face (a lid's tip: at its front edge), inside its outline.
    let h = obj.handle.point;
    if obj.articulation == ArticulationType::UpHinge {
        let d = segment_distance(&h, &f[0], &f[1]);
        let mut c = judge(
            "handle_at_lid_tip",
            d,
            "m",
            0.03,
            0.08,
            "distance of the interaction point from the lid's front edge".into(),
        );
        if c.verdict != Verdict::Pass {
            c.location = Some(h.coords.into());
        }
        out.push(c);
    } else {
        let standoff = (h - f[0]).dot(&n);
        let verdict = if !(-0.01..=0.2).contains(&standoff) {
            Verdict::Fail
        } else if !(0.0..=0.12).contains(&standoff) {
            Verdict::Warn
        } else {
            Verdict::Pass
        };
        out.push(Check {
            name: "handle_offset",
            value: standoff,
            unit: "m",
            threshold: "pass 0..0.12, fail < -0.01 or > 0.2".into(),
            verdict,
            detail: "signed distance of the handle in front of the face".into(),
            location: (verdict != Verdict::Pass).then(|| h.coords.into()),
        });
    }
    let (u, v) = (f[1] - f[0], f[3] - f[0]);
    let (a, b) = ((h - f[0]).dot(&u) / u.norm_squared(), (h - f[0]).dot(&v) / v.norm_squared());
    let outside = [(-a) * u.norm(), (a - 1.0) * u.norm(), (-b) * v.norm(), (b - 1.0) * v.norm()]
        .into_iter()
        .fold(0.0f64, f64::max);
    let mut c =
        judge("handle_inside_face", outside, "m", 0.02, 0.1, "how far the handle lies outside the face outline".into());
    if c.verdict != Verdict::Pass {
        c.location = Some(h.coords.into());
    }
    out.push(c);

    // Axis direction and placement.
    let z = Vector3::z();
    let art = Articulation::new(obj);
    let (name, tilt) = match obj.articulation {
        ArticulationType::Prismatic => ("opening_direction", (90.0 - n.angle(&z).to_degrees()).abs()),
        ArticulationType::VerticalHingeLeft | ArticulationType::VerticalHingeRight => {
            let a = art.axis.expect("hinge").direction;
            ("axis_vertical", a.angle(&z).to_degrees().min(180.0 - a.angle(&z).to_degrees()))
        }
        ArticulationType::DownHinge | ArticulationType::UpHinge => {
            let a = art.axis.expect("hinge").direction;
            ("axis_horizontal", (90.0 - a.angle(&z).to_degrees()).abs())
        }
    };
    out.push(judge(
        name,
        tilt,
        "deg",
        5.0,
        20.0,
        "tilt from the expected direction (vertical hinge: vertical; horizontal hinge and drawer normal: horizontal)"
            .into(),
    ));
    if let Some(a) = art.axis {
        // Distance of the axis from the edge it should sit on.
        let edge = match obj.articulation {
            ArticulationType::VerticalHingeLeft => (f[0], f[3]),
            ArticulationType::VerticalHingeRight => (f[1], f[2]),
            ArticulationType::DownHinge => (f[0], f[1]),
            _ => (f[3], f[2]), // lid: the back edge
        };
        let mid = Point3::from((edge.0.coords + edge.1.coords) / 2.0);
        let d = mid - a.origin;
        let dist = (d - a.direction.into_inner() * a.direction.dot(&d)).norm();
        let mut c =
            judge("axis_on_edge", dist, "m", 0.03, 0.1, "distance of the axis from the middle of its edge".into());
        if c.verdict != Verdict::Pass {
            c.location = Some(mid.coords.into());
        }
        out.push(c);
    }

    // Size.
    let (lo, hi) = obj.category.size_range();
    let (w, hgt) = (obj.width(), obj.height());
    let bad = [w, hgt]
        .iter()
        .map(|&x| {
            if x < lo {
                lo - x
            } else if x > hi {
                x - hi
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max);
    out.push(Check {
        name: "size",
        value: bad,
        unit: "m",
        threshold: format!("{} faces {lo}..{hi} m wide and high", obj.category.name()),
        verdict: if bad > 0.0 { Verdict::Warn } else { Verdict::Pass },
        detail: format!("face {w:.3} m × {hgt:.3} m"),
        location: None,
    });

    // Swept volume against the static scene. A part with its own meshes (an imported
    // environment) is often fitted tight in its carcass, rails and guides touching it when
    // closed: what it touches closed is its guide, and only what it did not touch counts.
    let guided;
    let swept_against = match &obj.part {
        Some(_) => {
            guided = without_touching(static_scene, &art);
            guided.as_ref().unwrap_or(static_scene)
        }
        None => static_scene,
    };
    let mut hit = None;
    for k in 1..=SWEEP_STEPS {
        let s = k as f64 / SWEEP_STEPS as f64;
        let (pose, shape) = part_collider(&art, s, SWEEP_SHRINK);
        if let Some(p) = swept_against.contact(&pose, shape.as_ref()) {
            hit = Some((s, p));
            break;
        }
    }
    out.push(match hit {
        None => Check {
            name: "swept_volume",
            value: 1.0,
            unit: "opening",
            threshold: "fail on any contact".into(),
            verdict: Verdict::Pass,
            detail: format!("opens fully without touching the static scene ({SWEEP_STEPS} steps)"),
            location: None,
        },
        Some((s, p)) => Check {
            name: "swept_volume",
            value: s,
            unit: "opening",
            threshold: "fail on any contact".into(),
            verdict: Verdict::Fail,
            detail: format!("hits the static scene at opening {:.0} %", s * 100.0),
            location: Some(p.coords.into()),
        },
    });
    out
}

/// The worst verdict of a set of checks.
pub fn overall(checks: &[Check]) -> Verdict {
    checks.iter().map(|c| c.verdict).max().unwrap_or(Verdict::Pass)
}

fn segment_distance(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    (p - crate::geometry::segment_point_closest(a, b, p)).norm()
}

/// Checks of an object against a depth image of it (a lifted annotation, or any object with a
/// view): how far the depth points inside its projected face lie from its face plane (median
/// |distance| of those not hidden by something in front), what share lies on the plane and what
/// share behind it (the view sees through the face: the lift's refusal thresholds), how far the
/// depth surface is at its corners (3 px in from each towards the
/// face's centre), and, given the 2D annotation, the reprojection of its corners and handle
/// ends onto the clicks (RMS px).
pub fn check_lifted(
    obj: &ArticulatedObject,
    cam: &crate::render::Camera,
    depth: &[f32],
    annotation: Option<&crate::lift::Annotation2d>,
) -> Vec<Check> {
    let mut out = Vec::new();
    let (w, h) = (cam.width as usize, cam.height as usize);
    let n = obj.normal().into_inner();
    let plane_dist = |p: &Point3<f64>| (p - obj.face[0]).dot(&n);
    let at = |u: f64, v: f64| -> Option<Point3<f64>> {
        if u < 0.0 || v < 0.0 || u >= w as f64 || v >= h as f64 {
            return None;
        }
        let (iu, iv) = (u.floor() as usize, v.floor() as usize);
        let d = *depth.get(iv * w + iu)? as f64;
        (d > 0.0).then(|| cam.back_project(iu as f64 + 0.5, iv as f64 + 0.5, d))
    };
    let Some(quad) = obj.face.iter().map(|c| cam.project(c).map(|(u, v, _)| [u, v])).collect::<Option<Vec<_>>>() else {
        out.push(judge("view_sees_face", f64::INFINITY, "", 0.0, 0.0, "a corner is behind the camera".into()));
        return out;
    };
    let quad: crate::lift::Quad = [quad[0], quad[1], quad[2], quad[3]];
    // Face points: pixel centres inside the projected face, away from the handle.
    let (lo, hi) = crate::lift::quad_bounds(&quad);
    let mut dists = Vec::new();
    let (mut in_front, mut behind, mut on_plane) = (0usize, 0usize, 0usize);
    let ordered = crate::lift::order_quad(&quad);
    for v in (lo[1].max(0.0) as usize)..(hi[1].min(h as f64).max(0.0) as usize) {
        for u in (lo[0].max(0.0) as usize)..(hi[0].min(w as f64).max(0.0) as usize) {
            let (x, y) = (u as f64 + 0.5, v as f64 + 0.5);
            if !crate::lift::point_in_quad(&ordered, [x, y]) {
                continue;
            }
            if let Some(p) = at(x, y) {
                let near_handle = (p - obj.handle.point).norm() < obj.handle.length / 2.0 + 0.03;
                if !near_handle {
                    let d = plane_dist(&p);
                    on_plane += (d.abs() <= crate::lift::INLIER) as usize;
                    // Something in front of the face hides it there: not the face's depth.
                    if d > crate::lift::IN_FRONT {
                        in_front += 1;
                        continue;
                    }
                    behind += (d < -crate::lift::IN_FRONT) as usize;
                    dists.push(d.abs());
                }
            }
        }
    }
    let seen = dists.len() + in_front;
    dists.sort_by(f64::total_cmp);
    let med = dists.get(dists.len() / 2).copied().unwrap_or(f64::INFINITY);
    out.push(judge(
        "depth_fit",
        med,
        "m",
        0.005,
        0.02,
        format!(
            "median distance from its plane of {} depth points on the face ({in_front} more stand in front of it, hiding it)",
            dists.len()
        ),
    ));
    // The lift's own refusal thresholds (`lift::Refusal`), on the object as it is.
    let frac = |k: usize| if seen == 0 { 0.0 } else { k as f64 / seen as f64 };
    let visible = frac(on_plane);
    out.push(Check {
        name: "face_visible",
        value: visible,
        unit: "fraction",
        threshold: format!("fail < {}", crate::lift::MIN_VISIBLE),
        verdict: if visible < crate::lift::MIN_VISIBLE { Verdict::Fail } else { Verdict::Pass },
        detail: format!("of {seen} depth points inside the face, the share within 1 cm of its plane"),
        location: None,
    });
    out.push(judge(
        "depth_behind",
        frac(behind),
        "fraction",
        crate::lift::MAX_BEHIND / 2.0,
        crate::lift::MAX_BEHIND,
        format!(
            "of {seen} depth points inside the face, the share more than 2 cm behind it (the view sees through it)"
        ),
    ));
    // Corners on the depth surface; a corner hidden by something in front says nothing.
    let c = quad.iter().fold([0.0, 0.0], |a, p| [a[0] + p[0] / 4.0, a[1] + p[1] / 4.0]);
    let mut worst = (f64::NEG_INFINITY, 0usize);
    let mut hidden = 0;
    for (i, q) in quad.iter().enumerate() {
        let (dx, dy) = (c[0] - q[0], c[1] - q[1]);
        let l = (dx * dx + dy * dy).sqrt().max(1e-9);
        let d = at(q[0] + dx / l * 3.0, q[1] + dy / l * 3.0).map(|p| plane_dist(&p)).unwrap_or(f64::INFINITY);
        if d > crate::lift::IN_FRONT && d.is_finite() {
            hidden += 1;
            continue;
        }
        if d.abs() > worst.0 {
            worst = (d.abs(), i);
        }
    }
    let detail = if hidden == 4 {
        worst.0 = 0.0;
        "all 4 corners hidden by something in front of them".to_string()
    } else {
        format!(
            "worst corner c{}: depth surface 3 px inside it vs the face plane ({hidden} hidden by something in front)",
            worst.1
        )
    };
    let mut ch = judge("corners_on_depth", worst.0, "m", 0.01, 0.03, detail);
    ch.location = Some(obj.face[worst.1].coords.into());
    out.push(ch);
    if let Some(a) = annotation {
        let clicks = crate::lift::order_quad(&a.face);
        let sq: f64 = clicks
            .iter()
            .map(|k| quad.iter().map(|q| (q[0] - k[0]).powi(2) + (q[1] - k[1]).powi(2)).fold(f64::INFINITY, f64::min))
            .sum();
        out.push(judge(
            "reprojection",
            (sq / 4.0).sqrt(),
            "px",
            3.0,
            10.0,
            "RMS image distance of the face corners from the clicked ones".into(),
        ));
        let mid = [(a.handle[0][0] + a.handle[1][0]) / 2.0, (a.handle[0][1] + a.handle[1][1]) / 2.0];
        let hp = cam.project(&obj.handle.point).map(|(u, v, _)| ((u - mid[0]).powi(2) + (v - mid[1]).powi(2)).sqrt());
        out.push(judge(
            "handle_reprojection",
            hp.unwrap_or(f64::INFINITY),
            "px",
            5.0,
            15.0,
            "image distance of the handle point from the clicked line's midpoint".into(),
        ));
    }
    out
}
