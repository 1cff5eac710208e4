//! One inspection in a recording: scene, object, articulation, quality checks, heat maps of the
//! labels and a decoded plan. Geometry is logged static; what changes along a plan
//! (transforms, highlight colours, contacts, deviations) is logged on the `step` timeline.

use crate::candidates::GridSpec;
use crate::feasibility::{Outcome, SUCCESS};
use crate::geometry::Shape;
use crate::object::articulation::{NUM_WAYPOINTS, PartShape};
use crate::quality::Verdict;
use rerun::RecordingStream;

use super::common::*;
use super::heatmaps::log_heatmaps;
use super::plan::log_plan;

/// Where the 3D view's eye starts: behind the base grid, raised and to one side, looking past
/// the robot's place at the object's handle, so robot, handle and part are in view without
/// touching the mouse.
pub fn eye_of(ins: &Inspection) -> EyeControls3D {
    let (h, right) = GridSpec::directions(ins.obj);
    let c0 = ins.obj.handle.point.coords;
    let far = ins.grid.offset + ins.grid.spacing * (ins.grid.rows as f64 - 1.0);
    let eye = c0 + h * (far + 1.4) + right * 1.3;
    let target = c0 + h * 0.45;
    EyeControls3D::new()
        .with_kind(rerun::blueprint::components::Eye3DKind::Orbital)
        .with_position([eye.x as f32, eye.y as f32, 1.9])
        .with_look_target([target.x as f32, target.y as f32, (c0.z as f32 * 0.6).max(0.4)])
        .with_eye_up([0.0, 0.0, 1.0])
}

/// Logs one inspection under `prefix` ("" or e.g. "prismatic/").
pub fn log_inspection(rec: &RecordingStream, prefix: &str, ins: &Inspection) -> RecResult<()> {
    let e = |s: &str| format!("{prefix}{s}");
    rec.log_static(e("world"), &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;

    // Scene, cut away around the object so the default camera sees in: only triangles within
    // 1 m of the base grid sideways, up to 0.3 m past its far end, and below 2.4 m.
    let m = ins.scene;
    let (h, right) = GridSpec::directions(ins.obj);
    let c0 = ins.obj.handle.point;
    let reach = ins.grid.offset + ins.grid.spacing * (ins.grid.rows as f64 - 1.0) + 0.3;
    let side = ins.grid.spacing * (ins.grid.cols as f64 - 1.0) / 2.0 + 1.0;
    let keep = |t: &[u32; 3]| {
        let c = [0, 1, 2].map(|k| t.iter().map(|&i| m.positions[i as usize][k] as f64).sum::<f64>() / 3.0);
        let d = nalgebra::Vector3::new(c[0] - c0.x, c[1] - c0.y, 0.0);
        d.dot(&h) <= reach && d.dot(&right).abs() <= side && c[2] <= 2.4
    };
    let tris: Vec<[u32; 3]> = m.triangles.iter().filter(|t| keep(t)).copied().collect();
    let mut mesh = rerun::Mesh3D::new(m.positions.iter().copied())
        .with_triangle_indices(tris.into_iter().map(rerun::TriangleIndices::from));
    if let Some(c) = &m.vertex_colors {
        mesh = mesh.with_vertex_colors(c.iter().map(|c| rerun::Color::from_rgb(c[0], c[1], c[2])));
    }
    rec.log_static(e("world/scene"), &mesh)?;

    // Object: face, axis, handle, part, waypoints, desired path.
    let obj = ins.obj;
    let f = &obj.face;
    rec.log_static(
        e("world/object/face"),
        &rerun::LineStrips3D::new([[p3(&f[0]), p3(&f[1]), p3(&f[2]), p3(&f[3]), p3(&f[0])]])
            .with_colors([[255, 220, 0]])
            .with_radii([0.006]),
    )?;
    let (origin, dir) = match ins.art.axis {
        Some(a) => (a.origin, a.direction.into_inner() * obj.height().max(obj.width()).min(0.8)),
        None => (obj.center(), ins.art.normal.into_inner() * obj.range),
    };
    rec.log_static(
        e("world/object/axis"),
        &rerun::Arrows3D::from_vectors([v3(&dir)])
            .with_origins([p3(&origin)])
            .with_colors([[255, 0, 255]])
            .with_radii([0.008]),
    )?;
    // The type's name 20 cm above the face, over its upper corner farther from the handle:
    // clear of the handle's label from any side the eye looks from (beside the face, a corner
    // and the handle can line up in the picture), and above the arm that reaches for the
    // handle. On the arrow it sat on one or the other.
    let mut corners: Vec<&nalgebra::Point3<f64>> = obj.face.iter().collect();
    corners.sort_by(|a, b| b.z.total_cmp(&a.z));
    let d = |p: &nalgebra::Point3<f64>| (*p - obj.handle.point).norm();
    let far = corners[..2].iter().max_by(|a, b| d(a).total_cmp(&d(b))).map_or(obj.center().coords, |p| p.coords);
    let top = corners[0].z;
    let at = nalgebra::Vector3::new(far.x, far.y, top + 0.2);
    rec.log_static(
        e("world/object/axis/label"),
        &rerun::Points3D::new([[at.x as f32, at.y as f32, at.z as f32]])
            .with_radii([0.004])
            .with_colors([[255, 0, 255]])
            .with_labels([obj.articulation.name()]),
    )?;
    // A synthesized interaction point (the part has no handle) is orange, and says so.
    let (handle_color, handle_label) = if obj.handle.synthesized {
        ([255, 120, 0], "synthesized grasp (no handle)")
    } else {
        ([0, 200, 255], "handle")
    };
    rec.log_static(
        e("world/object/handle"),
        &rerun::Points3D::new([p3(&obj.handle.point)])
            .with_radii([0.02])
            .with_colors([handle_color])
            .with_labels([handle_label]),
    )?;
    let (half, closed) = match &ins.art.shape {
        PartShape::Slab { pose, half_extents } => (Some(*half_extents), *pose),
        PartShape::Plate { .. } => {
            let frame = crate::object::articulation::face_frame(obj);
            (
                Some(nalgebra::Vector3::new(obj.width() / 2.0, obj.height() / 2.0, obj.thickness / 2.0)),
                frame * nalgebra::Translation3::new(0.0, 0.0, -obj.thickness / 2.0),
            )
        }
        // Its own meshes, in world coordinates when closed.
        PartShape::Mesh { pose, .. } => (None, *pose),
    };
    match (half, &obj.part) {
        (Some(half), _) => rec.log_static(
            e("world/object/part"),
            &rerun::Boxes3D::from_half_sizes([v3(&half)])
                .with_colors([[255, 200, 60, 160]])
                .with_fill_mode(rerun::FillMode::Solid),
        )?,
        (None, Some(part)) => {
            let mut m = part.body.clone();
            m.append(&part.handle);
            rec.log_static(
                e("world/object/part"),
                &rerun::Mesh3D::new(m.positions.iter().copied())
                    .with_triangle_indices(m.triangles.iter().copied().map(rerun::TriangleIndices::from))
                    .with_albedo_factor(rerun::Rgba32::from_unmultiplied_rgba(255, 200, 60, 200)),
            )?
        }
        (None, None) => {}
    }
    let wps = ins.art.waypoints(NUM_WAYPOINTS);
    let mut origins = Vec::new();
    let mut vectors = Vec::new();
    let mut colors = Vec::new();
    for w in &wps {
        for (k, c) in [[255u8, 0, 0], [0, 255, 0], [0, 0, 255]].into_iter().enumerate() {
            let mut axis = nalgebra::Vector3::zeros();
            axis[k] = 0.06;
            origins.push(v3(&w.translation.vector));
            vectors.push(v3(&(w.rotation * axis)));
            colors.push(c);
        }
    }
    rec.log_static(
        e("world/waypoints"),
        &rerun::Arrows3D::from_vectors(vectors).with_origins(origins).with_colors(colors).with_radii([0.003]),
    )?;
    let desired: Vec<[f32; 3]> = (0..=60).map(|k| v3(&ins.art.path(k as f64 / 60.0).translation.vector)).collect();
    rec.log_static(
        e("world/desired_path"),
        &rerun::LineStrips3D::new([desired]).with_colors([[0, 200, 255]]).with_radii([0.004]),
    )?;

    // Failed quality checks, in 3D where they have a place.
    for c in ins.checks.iter().filter(|c| c.verdict != Verdict::Pass) {
        if let Some(p) = c.location {
            let col = if c.verdict == Verdict::Fail { [255, 0, 0] } else { [255, 160, 0] };
            rec.log_static(
                e(&format!("world/quality/{}", c.name)),
                &rerun::Points3D::new([[p[0] as f32, p[1] as f32, p[2] as f32]])
                    .with_radii([0.03])
                    .with_colors([col])
                    .with_labels([format!("{}: {:.3} {}", c.name, c.value, c.unit)]),
            )?;
        }
    }

    if let Some(v) = ins.view {
        log_view(rec, prefix, v)?;
        if let Some(a) = &ins.annotation {
            log_annotation(rec, prefix, a)?;
        }
    }
    // What the depth images show, as the checker sees it: one point per voxel holding seen
    // points (orange), and the surface of the unseen space taken as occupied (grey, its own
    // entity so that a viewer can hide it).
    if let Some(d) = ins.obstacles {
        let points = |c: &[nalgebra::Point3<f64>]| {
            rerun::Points3D::new(c.iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]))
                .with_radii([d.voxel as f32 / 2.0])
        };
        rec.log_static(
            e("world/depth_obstacles"),
            &points(&d.seen).with_colors([rerun::Color::from_rgb(255, 150, 40)]),
        )?;
        if !d.unseen.is_empty() {
            rec.log_static(
                e("world/depth_unseen"),
                &points(&d.unseen).with_colors([rerun::Color::from_unmultiplied_rgba(150, 150, 160, 90)]),
            )?;
        }
    }
    log_heatmaps(rec, prefix, ins)?;
    if let Some(sr) = &ins.search {
        log_search(rec, prefix, ins, sr)?;
    }
    if let Some((plan, robot)) = ins.plan {
        log_plan(rec, prefix, ins, plan, robot, closed)?;
    }
    if let Some(d) = ins.environment {
        let mut env = super::urdf_tree::EnvironmentTree::new(prefix, d, ins.plan.map(|(_, r)| r));
        env.log_model(rec)?;
        for (k, st) in ins.plan.iter().flat_map(|(p, _)| p.steps.iter()).enumerate() {
            env.log_step(k as i64, st.opening, ins.obj.range);
        }
        env.finish(rec)?;
    }
    rec.log_static(e("report"), &rerun::TextDocument::from_markdown(report(ins)))?;
    Ok(())
}

/// The annotation under the camera (its 2D space is the image): clicks yellow, the object's
/// projection cyan; the face polygon closed, the handle a segment.
fn log_annotation(rec: &RecordingStream, prefix: &str, a: &AnnotationOverlay) -> RecResult<()> {
    let strips = |(q, l): &(crate::lift::Quad, crate::lift::Line)| {
        let q = crate::lift::order_quad(q);
        let mut face: Vec<[f32; 2]> = q.iter().map(|p| [p[0] as f32, p[1] as f32]).collect();
        face.push(face[0]);
        vec![face, l.iter().map(|p| [p[0] as f32, p[1] as f32]).collect()]
    };
    rec.log_static(
        format!("{prefix}world/camera/annotation/clicked"),
        &rerun::LineStrips2D::new(strips(&a.clicked))
            .with_colors([rerun::Color::from_rgb(255, 220, 0)])
            .with_radii([rerun::Radius::new_ui_points(1.5)])
            .with_labels(["face (clicked)", "handle (clicked)"]),
    )?;
    if let Some(r) = &a.reprojected {
        rec.log_static(
            format!("{prefix}world/camera/annotation/reprojected"),
            &rerun::LineStrips2D::new(strips(r))
                .with_colors([rerun::Color::from_rgb(0, 230, 255)])
                .with_radii([rerun::Radius::new_ui_points(1.0)])
                .with_labels(["face (object)", "handle (object)"]),
        )?;
    }
    Ok(())
}

/// The view as a camera in the scene: its pose, a pinhole (x right, y down, z forward) and the
/// RGB image with the marker; the depth image (metres) beside it under `view/depth`.
fn log_view(rec: &RecordingStream, prefix: &str, v: &crate::render::View) -> RecResult<()> {
    let e = |s: &str| format!("{prefix}{s}");
    let c = &v.camera;
    rec.log_static(e("world/camera"), &transform(&c.pose))?;
    rec.log_static(
        e("world/camera"),
        &rerun::Pinhole::from_focal_length_and_resolution(
            [c.fx as f32, c.fy as f32],
            [c.width as f32, c.height as f32],
        )
        .with_principal_point([c.cx as f32, c.cy as f32])
        .with_camera_xyz(rerun::components::ViewCoordinates::RDF)
        .with_image_plane_distance(0.3),
    )?;
    rec.log_static(e("world/camera/rgb"), &rerun::Image::from_rgb24(v.rgb.clone(), [c.width, c.height]))?;
    // Named where it stands, so the frustum reads as the view an image scorer is given.
    rec.log_static(
        e("world/camera_label"),
        &rerun::Points3D::new([[
            c.pose.translation.x as f32,
            c.pose.translation.y as f32,
            c.pose.translation.z as f32,
        ]])
        .with_radii([0.01])
        .with_colors([[230, 230, 230]])
        .with_labels(["camera: the image a scorer sees"]),
    )?;
    let bytes: Vec<u8> = v.depth.iter().flat_map(|d| d.to_le_bytes()).collect();
    // The depth image stays out of the 3D view (under the pinhole it would be drawn as a
    // point cloud over the scene it was rendered from).
    rec.log_static(
        e("view/depth"),
        &rerun::DepthImage::from_data_type_and_bytes(bytes, [c.width, c.height], rerun::ChannelDatatype::F32)
            .with_meter(1.0),
    )?;
    Ok(())
}

/// The search on the `try` timeline: per try, its base tile coloured by outcome, the arm at θ₀
/// at that base, and a log line with the candidate, its score and its result.
fn log_search(rec: &RecordingStream, prefix: &str, ins: &Inspection, sr: &SearchTrace) -> RecResult<()> {
    let e = |s: &str| format!("{prefix}{s}");
    let g = ins.grid;
    let half = [(g.spacing * 0.5) as f32, (g.spacing * 0.5) as f32, 0.01];
    let mut poses = Vec::new();
    for (k, t) in sr.tries.iter().enumerate() {
        rec.set_time_sequence("try", k as i64 + 1);
        let class = reason_class(&t.outcome);
        let [r, gr, b] = REASON_CLASSES[class as usize - 1].1;
        let b0 = t.base.translation.vector;
        rec.log(
            e("world/try/tile"),
            &rerun::Boxes3D::from_centers_and_half_sizes([[b0.x as f32, b0.y as f32, 0.02]], [half])
                .with_colors([[r, gr, b, 255]])
                .with_fill_mode(rerun::FillMode::Solid),
        )?;
        let robot = sr.robots[t.height];
        robot.kin.fk_all_into(&t.theta0, &mut poses);
        let (mut a, mut bb, mut rad) = (Vec::new(), Vec::new(), Vec::new());
        for (fi, shapes) in robot.collision.frames.iter().enumerate() {
            let w = t.base * poses[fi];
            for sh in shapes {
                match &sh.shape {
                    Shape::Capsule { a: pa, b: pb, radius } => {
                        a.push(p3(&(w * sh.origin * pa)));
                        bb.push(p3(&(w * sh.origin * pb)));
                        rad.push(*radius as f32);
                    }
                    Shape::Sphere { radius } => {
                        let c = w * sh.origin * nalgebra::Point3::origin();
                        a.push(p3(&c));
                        bb.push(p3(&c));
                        rad.push(*radius as f32);
                    }
                    _ => {}
                }
            }
        }
        let n = a.len();
        rec.log(
            e("world/try/arm"),
            &rerun::Capsules3D::from_endpoints_and_radii(a, bb, rad)
                .with_colors(std::iter::repeat_n([r, gr, b, 200], n)),
        )?;
        let what = match (t.index, t.arm) {
            (Some(i), Some(arm)) => {
                let c = g.unpack(ins.arms, i);
                let grasp = grasp_note(c.grasp, ins.label_grasps().unwrap_or(c.grasp + 1));
                format!("candidate {i} (height {}, arm {arm}, row {}, col {}{grasp})", c.height, c.row, c.col)
            }
            _ => format!("off-grid candidate (height {}, base {:.3}, {:.3})", t.height, b0.x, b0.y),
        };
        let level = if t.outcome.success { rerun::TextLogLevel::INFO } else { rerun::TextLogLevel::WARN };
        rec.log(
            e("search/log"),
            &rerun::TextLog::new(format!("try {}: {what}, score {:.4}: {}", k + 1, t.score, t.outcome.reason_name()))
                .with_level(level),
        )?;
        rec.log(e("plots/search/score"), &rerun::Scalars::new([t.score]))?;
        rec.log(e("plots/search/progress"), &rerun::Scalars::new([t.outcome.progress]))?;
    }
    Ok(())
}

fn report(ins: &Inspection) -> String {
    let obj = ins.obj;
    let mut s = format!(
        "# {}\n\n`{}` — {} ({})\n\n## Annotation quality\n\n| check | value | verdict | thresholds | detail |\n|---|---|---|---|---|\n",
        ins.title,
        obj.id,
        obj.category.name(),
        obj.articulation.name()
    );
    for c in ins.checks {
        let v = match c.verdict {
            Verdict::Pass => "pass",
            Verdict::Warn => "**warn**",
            Verdict::Fail => "**FAIL**",
        };
        s.push_str(&format!("| {} | {:.4} {} | {} | {} | {} |\n", c.name, c.value, c.unit, v, c.threshold, c.detail));
    }
    if !ins.labels.is_empty() {
        let counts = crate::labels::counts(ins.labels);
        s.push_str(&format!("\n## Candidates ({} total)\n\n| result | count |\n|---|---|\n", ins.labels.len()));
        for (k, v) in &counts {
            s.push_str(&format!("| {k} | {v} |\n"));
        }
    }
    if let Some(sr) = &ins.search {
        let failed: Vec<Outcome> = sr.tries.iter().filter(|t| !t.outcome.success).map(|t| t.outcome.clone()).collect();
        s.push_str(&format!(
            "\n## Search\n\nscorer `{}`: {} after {} tries ({:.2} s); step through them on the `try` timeline.\n\n| failed tries | count |\n|---|---|\n",
            sr.scorer,
            if sr.found.is_some() { "plan found" } else { "no plan" },
            sr.tries.len(),
            sr.seconds
        ));
        for (k, v) in crate::labels::counts(&failed).iter().filter(|(k, v)| **v > 0 && k.as_str() != SUCCESS) {
            s.push_str(&format!("| {k} | {v} |\n"));
        }
    }
    if let Some((plan, _)) = ins.plan {
        let c = plan.candidate;
        s.push_str(&format!(
            "\n## Plan shown\n\ncandidate {} (column height {} m, arm configuration {}, row {}, col {}{}): **{}**\n\n{} interpolated states, max deviation {:.4} m / {:.4} rad, joint path {:.2} rad\n",
            c.index,
            ins.grid.heights[c.height],
            c.arm,
            c.row,
            c.col,
            grasp_note(c.grasp, ins.label_grasps().unwrap_or(c.grasp + 1)),
            plan.outcome.failure.as_ref().map(|f| format!("{f:?}")).unwrap_or_else(|| "success".into()),
            plan.steps.len(),
            plan.outcome.max_translation,
            plan.outcome.max_rotation,
            plan.outcome.joint_path_length
        ));
    }
    let hs: Vec<String> = ins.grid.heights.iter().map(|h| format!("{h}")).collect();
    s.push_str(&format!(
        "\nHeat maps: rows = column heights ({} m) top to bottom, columns = arm configurations; each tile {} rows (distance from the face, near at top) × {} columns (left to right). Score: 1 success, else 0.05 + 0.85 × progress.\n",
        hs.join(", "),
        ins.grid.rows,
        ins.grid.cols
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::unit_scores;

    #[test]
    fn rates_stay_and_logits_become_probabilities() {
        assert_eq!(unit_scores(&[0.0, 0.25, 1.0, f64::NAN]), vec![0.0, 0.25, 1.0, 0.0]);
        let p = unit_scores(&[0.0, 2.0, -2.0, f64::INFINITY]);
        assert_eq!(p[0], 0.5);
        assert!((p[1] - 0.880797).abs() < 1e-6 && (p[2] - 0.119203).abs() < 1e-6 && p[3] == 1.0, "{p:?}");
    }
}
