//! The plan of an inspection: the robot drawn along the `step` timeline (visual meshes, and
//! the collision geometry as a second layer), contacts highlighted, the handle's path and the
//! deviations from it.

use super::inspection::*;
use crate::feasibility::Plan;
use crate::geometry::Shape;
use crate::math::Pose;
use crate::robot::Robot;
use rerun::RecordingStream;

/// How a robot is drawn: with its visual meshes, where its description has them (e.g.
/// franka_description's), and its collision geometry as a translucent second layer under
/// `world/robot_collision` (one click hides it); else its collision primitives alone under
/// `world/robot`, opaque in the description's colours (the embedded Panda).
struct RobotLayers {
    meshes: bool,
    collision: &'static str,
}

impl RobotLayers {
    fn of(robot: &Robot) -> Self {
        let meshes = robot.model.links.iter().any(|l| l.visuals.iter().any(|v| matches!(v.shape, Shape::Mesh { .. })));
        RobotLayers { meshes, collision: if meshes { "world/robot_collision" } else { "world/robot" } }
    }

    /// A collision shape's colour in this layer.
    fn color(&self, c: [u8; 4]) -> [u8; 4] {
        if self.meshes { [c[0], c[1], c[2], if c == RED { 200 } else { 70 }] } else { c }
    }
}

/// Light grey: visuals whose description gives no colour.
const VISUAL_GREY: [u8; 4] = [200, 200, 205, 255];

fn rgba8(c: Option<[f32; 4]>, default: [u8; 4]) -> [u8; 4] {
    c.map(|c| c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)).unwrap_or(default)
}

/// Drawn as one of a link's capsules (a sphere: a capsule of length 0); other shapes are
/// entities of their own.
fn is_capsule(s: &crate::geometry::PlacedShape) -> bool {
    matches!(s.shape, Shape::Capsule { .. } | Shape::Sphere { .. })
}

/// The capsules (spheres as capsules of length 0) among `shapes`, placed by `at`.
fn capsules_of(shapes: &[crate::geometry::PlacedShape], at: &Pose) -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<f32>) {
    let (mut a, mut b, mut r) = (Vec::new(), Vec::new(), Vec::new());
    for s in shapes {
        let (pa, pb, radius) = match &s.shape {
            Shape::Capsule { a, b, radius } => (*a, *b, *radius),
            Shape::Sphere { radius } => (nalgebra::Point3::origin(), nalgebra::Point3::origin(), *radius),
            _ => continue,
        };
        a.push(p3(&(at * s.origin * pa)));
        b.push(p3(&(at * s.origin * pb)));
        r.push(radius as f32);
    }
    (a, b, r)
}

/// One placed shape (a link's visual, or a collision shape other than a capsule) as its own
/// entity: its origin as a static transform, its geometry solid in `color`.
fn log_placed(rec: &RecordingStream, path: String, s: &crate::geometry::PlacedShape, color: [u8; 4]) -> RecResult<()> {
    rec.log_static(path.clone(), &transform(&s.origin))?;
    let solid = rerun::FillMode::Solid;
    match &s.shape {
        Shape::Mesh { mesh, .. } => {
            let mut m = rerun::Mesh3D::new(mesh.positions.iter().copied())
                .with_triangle_indices(mesh.triangles.iter().copied().map(rerun::TriangleIndices::from));
            if let Some(c) = &mesh.vertex_colors {
                m = m.with_vertex_colors(c.iter().map(|c| rerun::Color::from_rgb(c[0], c[1], c[2])));
            }
            rec.log_static(
                path,
                &m.with_albedo_factor(rerun::Rgba32::from_unmultiplied_rgba(color[0], color[1], color[2], color[3])),
            )
        }
        Shape::Cuboid { half_extents: h } => {
            rec.log_static(path, &rerun::Boxes3D::from_half_sizes([v3(h)]).with_colors([color]).with_fill_mode(solid))
        }
        Shape::Cylinder { radius, half_length } => rec.log_static(
            path,
            &rerun::Cylinders3D::from_lengths_and_radii([(2.0 * half_length) as f32], [*radius as f32])
                .with_colors([color])
                .with_fill_mode(solid),
        ),
        Shape::Sphere { radius } => rec.log_static(
            path,
            &rerun::Ellipsoids3D::from_radii([*radius as f32]).with_colors([color]).with_fill_mode(solid),
        ),
        Shape::Capsule { a, b, radius } => rec.log_static(
            path,
            &rerun::Capsules3D::from_endpoints_and_radii([p3(a)], [p3(b)], [*radius as f32])
                .with_colors([color])
                .with_fill_mode(solid),
        ),
    }
}

/// A step's colour of a shape logged by `log_placed` (red where its link collides).
fn recolor(rec: &RecordingStream, path: String, s: &crate::geometry::PlacedShape, c: [u8; 4]) -> RecResult<()> {
    match &s.shape {
        Shape::Mesh { .. } => rec.log(
            path,
            &rerun::Mesh3D::update_fields()
                .with_albedo_factor(rerun::Rgba32::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])),
        ),
        Shape::Cuboid { .. } => rec.log(path, &rerun::Boxes3D::update_fields().with_colors([c])),
        Shape::Cylinder { .. } => rec.log(path, &rerun::Cylinders3D::update_fields().with_colors([c])),
        Shape::Sphere { .. } => rec.log(path, &rerun::Ellipsoids3D::update_fields().with_colors([c])),
        Shape::Capsule { .. } => rec.log(path, &rerun::Capsules3D::update_fields().with_colors([c])),
    }
}

pub(super) fn log_plan(
    rec: &RecordingStream,
    prefix: &str,
    ins: &Inspection,
    plan: &Plan,
    robot: &Robot,
    part_closed: Pose,
) -> RecResult<()> {
    let e = |s: &str| format!("{prefix}{s}");
    let g = ins.grid;
    let kin = &robot.kin;
    let names: Vec<String> = kin.frame_names().map(str::to_string).collect();

    // The base grid for the chosen (default: the plan's) height and arm configuration, and the
    // best over arm configurations at that height.
    let (th, ta) = ins.tiles.unwrap_or((plan.candidate.height, plan.candidate.arm));
    // Tiles show the labels; without them (a search), the scorer's normalised scores.
    let scores = ins.search.as_ref().and_then(|s| s.scores).map(unit_scores);
    let have_labels = ins.labels.len() == g.count(ins.arms);
    let value = |i: usize| match (&scores, have_labels) {
        (_, true) => score(&ins.labels[i]),
        (Some(n), false) => n[i],
        (None, false) => 0.5,
    };
    let mut centers = Vec::new();
    let mut best_centers = Vec::new();
    let mut col_sel = Vec::new();
    let mut col_best = Vec::new();
    for r in 0..g.rows {
        for cc in 0..g.cols {
            let b = g.base_pose(ins.obj, r, cc).translation.vector;
            let sel = value(g.index(ins.arms, th, ta, r, cc));
            let best = (0..ins.arms).map(|a| value(g.index(ins.arms, th, a, r, cc))).fold(0.0f32, f32::max);
            centers.push([b.x as f32, b.y as f32, 0.004]);
            best_centers.push([b.x as f32, b.y as f32, 0.012]);
            col_sel.push(color_of(sel));
            col_best.push(color_of(best));
        }
    }
    let half = [(g.spacing * 0.45) as f32, (g.spacing * 0.45) as f32, 0.003];
    rec.log_static(
        e("world/base_grid/selected"),
        &rerun::Boxes3D::from_centers_and_half_sizes(centers, std::iter::repeat_n(half, g.rows * g.cols))
            .with_colors(col_sel)
            .with_fill_mode(rerun::FillMode::Solid),
    )?;
    rec.log_static(
        e("world/base_grid/best_over_arms"),
        &rerun::Boxes3D::from_centers_and_half_sizes(
            best_centers,
            std::iter::repeat_n([half[0] * 0.5, half[1] * 0.5, 0.003], g.rows * g.cols),
        )
        .with_colors(col_best)
        .with_fill_mode(rerun::FillMode::Solid),
    )?;
    rec.log_static(e("world/robot/base"), &transform(&plan.base))?;
    rec.log_static(e("world/robot/base"), &rerun::TransformAxes3D::new(0.25))?;

    // Link geometry, static, in each link's frame.
    let layers = RobotLayers::of(robot);
    // Per frame: its link's visuals, and the description's own colour for its collision shapes
    // (the embedded Panda: Franka's white, the column's grey).
    let visuals: Vec<&[crate::geometry::PlacedShape]> = names
        .iter()
        .map(|n| robot.model.link_index(n).map(|i| robot.model.links[i].visuals.as_slice()).unwrap_or_default())
        .collect();
    let tints: Vec<[u8; 4]> =
        visuals.iter().map(|v| v.iter().find_map(|v| v.rgba).map_or(WHITE, |c| rgba8(Some(c), WHITE))).collect();
    for (fi, shapes) in robot.collision.frames.iter().enumerate() {
        if layers.meshes {
            for (k, v) in visuals[fi].iter().enumerate() {
                log_placed(rec, e(&format!("world/robot/{}/visual{k}", names[fi])), v, rgba8(v.rgba, VISUAL_GREY))?;
            }
        }
        let path = e(&format!("{}/{}", layers.collision, names[fi]));
        let (a, b, r) = capsules_of(shapes, &nalgebra::Isometry3::identity());
        for (k, s) in shapes.iter().enumerate().filter(|(_, s)| !is_capsule(s)) {
            log_placed(rec, format!("{path}/shape{k}"), s, layers.color(tints[fi]))?;
        }
        if !a.is_empty() {
            rec.log_static(
                path.clone(),
                &rerun::Capsules3D::from_endpoints_and_radii(a, b, r).with_fill_mode(rerun::FillMode::Solid),
            )?;
        }
    }

    // The trajectory: per step, link transforms, highlight colours, contacts, the part, plots.
    let mut poses = Vec::new();
    let mut ee = Vec::with_capacity(plan.steps.len());
    let tcp = kin.frame_index(kin.tip_name()).unwrap_or(0);
    for (k, st) in plan.steps.iter().enumerate() {
        rec.set_time_sequence("step", k as i64);
        kin.fk_all_into(&st.q, &mut poses);
        let colliding: Vec<&str> =
            st.collisions.iter().flat_map(|c| std::iter::once(c.link.as_str()).chain(c.other.as_deref())).collect();
        for (fi, shapes) in robot.collision.frames.iter().enumerate() {
            let name = &names[fi];
            let world = transform(&(plan.base * poses[fi]));
            let hit = colliding.contains(&name.as_str());
            rec.log(e(&format!("world/robot/{name}")), &world)?;
            let path = e(&format!("{}/{name}", layers.collision));
            if layers.meshes {
                rec.log(path.clone(), &world)?;
                for (k, v) in visuals[fi].iter().enumerate() {
                    let col = if hit { RED } else { rgba8(v.rgba, VISUAL_GREY) };
                    recolor(rec, e(&format!("world/robot/{name}/visual{k}")), v, col)?;
                }
            }
            let col = layers.color(if hit { RED } else { tints[fi] });
            let n_caps = shapes.iter().filter(|s| is_capsule(s)).count();
            if n_caps > 0 {
                rec.log(
                    path.clone(),
                    &rerun::Capsules3D::update_fields().with_colors(std::iter::repeat_n(col, n_caps)),
                )?;
            }
            for (k, s) in shapes.iter().enumerate().filter(|(_, s)| !is_capsule(s)) {
                recolor(rec, format!("{path}/shape{k}"), s, col)?;
            }
        }
        ee.push(v3(&(plan.base * poses[tcp]).translation.vector));
        let pts: Vec<[f32; 3]> =
            st.collisions.iter().map(|c| [c.point[0] as f32, c.point[1] as f32, c.point[2] as f32]).collect();
        let labels: Vec<String> = st
            .collisions
            .iter()
            .map(|c| {
                format!(
                    "{}: {}{}",
                    c.kind.name(),
                    c.link,
                    c.other.as_ref().map(|o| format!(" / {o}")).unwrap_or_default()
                )
            })
            .collect();
        rec.log(
            e("world/contacts"),
            &rerun::Points3D::new(pts).with_radii([0.02]).with_colors([[255, 0, 0]]).with_labels(labels),
        )?;
        rec.log(e("world/object/part"), &transform(&(ins.art.motion(st.opening) * part_closed)))?;
        rec.log(e("plots/deviation/translation"), &rerun::Scalars::new([st.translation]))?;
        rec.log(e("plots/deviation/rotation"), &rerun::Scalars::new([st.rotation]))?;
        rec.log(e("plots/deviation/limit_m"), &rerun::Scalars::new([ins.path_tolerance.0]))?;
        rec.log(e("plots/deviation/limit_rad"), &rerun::Scalars::new([ins.path_tolerance.1]))?;
    }
    rec.log_static(
        e("world/ee_path"),
        &rerun::LineStrips3D::new([ee]).with_colors([[255, 80, 200]]).with_radii([0.004]),
    )?;

    // A snapshot of the colliding links at the first colliding step, shown whatever step the
    // viewer is at, so a failure is visible at a glance.
    if let Some((k, st)) = plan.steps.iter().enumerate().find(|(_, st)| !st.collisions.is_empty()) {
        kin.fk_all_into(&st.q, &mut poses);
        let colliding: Vec<&str> =
            st.collisions.iter().flat_map(|c| std::iter::once(c.link.as_str()).chain(c.other.as_deref())).collect();
        let (mut a, mut b, mut r) = (Vec::new(), Vec::new(), Vec::new());
        for (fi, shapes) in robot.collision.frames.iter().enumerate() {
            if !colliding.contains(&names[fi].as_str()) {
                continue;
            }
            let w = plan.base * poses[fi];
            for sh in shapes {
                if let Shape::Capsule { a: pa, b: pb, radius } = &sh.shape {
                    a.push(p3(&(w * sh.origin * pa)));
                    b.push(p3(&(w * sh.origin * pb)));
                    r.push(*radius as f32);
                }
            }
        }
        if !a.is_empty() {
            let n = a.len();
            let label = format!("first collision, step {k}: {}", colliding.join(", "));
            rec.log_static(
                e("world/collision_snapshot"),
                &rerun::Capsules3D::from_endpoints_and_radii(a, b, r)
                    .with_colors(std::iter::repeat_n([230u8, 30, 30, 110], n))
                    .with_labels(std::iter::once(label).chain(std::iter::repeat_n(String::new(), n - 1))),
            )?;
        }
    }
    Ok(())
}
