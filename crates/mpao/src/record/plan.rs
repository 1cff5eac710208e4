//! The plan of an inspection: the robot (record/urdf_tree.rs) moved along the `step` timeline,
//! contacts highlighted, the handle's path and the deviations from it.

use super::common::*;
use super::urdf_tree::RobotTree;
use crate::feasibility::Plan;
use crate::geometry::Shape;
use crate::math::Pose;
use crate::robot::Robot;
use rerun::RecordingStream;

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
    // With several grasps, the labels of the plan's grasp.
    let have_labels = ins.label_grasps().is_some_and(|k| plan.candidate.grasp < k);
    let offset = plan.candidate.grasp * g.count(ins.arms);
    let value = |i: usize| match (&scores, have_labels) {
        (_, true) => score(&ins.labels[offset + i]),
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
    // The robot as Rerun's URDF importer lays one out (record/urdf_tree.rs).
    let mut tree = RobotTree::new(prefix, robot);
    tree.log_model(rec, &plan.base)?;

    // The trajectory: per step, link transforms, highlight colours, contacts, the part, plots.
    let mut poses = Vec::new();
    let mut ee = Vec::with_capacity(plan.steps.len());
    let tcp = kin.frame_index(kin.tip_name()).unwrap_or(0);
    for (k, st) in plan.steps.iter().enumerate() {
        rec.set_time_sequence("step", k as i64);
        kin.fk_all_into(&st.q, &mut poses);
        let colliding: Vec<&str> =
            st.collisions.iter().flat_map(|c| std::iter::once(c.link.as_str()).chain(c.other.as_deref())).collect();
        tree.log_step(rec, k as i64, &st.q, &colliding)?;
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
    tree.finish(rec)?;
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
