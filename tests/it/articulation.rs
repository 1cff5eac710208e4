//! Kinematic simulation of articulated parts, checked against geometry worked out by hand.

use mpao::math::{Pose, rotation_vector};
use mpao::object::articulation::{Articulation, NUM_WAYPOINTS};
use mpao::object::{ArticulatedObject, ArticulationType, Axis, Category, Handle, HandleKind};
use nalgebra::{Point3, Translation3, Unit, UnitQuaternion, Vector3};

/// A 0.5 m wide, 0.7 m high front in the plane y = 1 facing -y (towards the robot at y < 1).
fn front(kind: ArticulationType) -> ArticulatedObject {
    let face = [
        Point3::new(0.0, 1.0, 0.2),
        Point3::new(0.5, 1.0, 0.2),
        Point3::new(0.5, 1.0, 0.9),
        Point3::new(0.0, 1.0, 0.9),
    ];
    let (point, dir) = match kind {
        ArticulationType::VerticalHingeLeft => (Point3::new(0.45, 0.96, 0.6), Vector3::z()),
        ArticulationType::VerticalHingeRight => (Point3::new(0.05, 0.96, 0.6), Vector3::z()),
        _ => (Point3::new(0.25, 0.96, 0.8), Vector3::x()),
    };
    ArticulatedObject {
        id: "t".into(),
        scene: "s".into(),
        category: Category::CabinetDoor,
        articulation: kind,
        face,
        handle: Handle {
            point,
            kind: HandleKind::Bar,
            direction: Some(Unit::new_normalize(dir)),
            length: 0.15,
            synthesized: false,
        },
        axis: None,
        range: if kind == ArticulationType::Prismatic { 0.3 } else { std::f64::consts::FRAC_PI_2 },
        thickness: 0.02,
        part: None,
    }
}

#[test]
fn grasp_points_into_the_face_with_fingers_across_the_bar() {
    let a = Articulation::new(&front(ArticulationType::VerticalHingeLeft));
    let r = a.grasp.rotation;
    assert!((r * Vector3::z() - Vector3::y()).norm() < 1e-12, "approach into the face (+y here)");
    assert!((r * Vector3::x() - Vector3::z()).norm() < 1e-12, "x along the vertical bar, pointing up");
    assert!((r * Vector3::y()).dot(&Vector3::z()).abs() < 1e-12, "fingers close across the bar");
    let d = Articulation::new(&front(ArticulationType::Prismatic));
    assert!((d.grasp.rotation * Vector3::x() - Vector3::x()).norm() < 1e-12, "horizontal bar: x along it");
    assert_eq!(d.grasp.translation.vector, Vector3::new(0.25, 0.96, 0.8));
}

#[test]
fn vertical_hinges_move_the_handle_on_a_circle_and_swing_outwards() {
    for (kind, axis_x) in [(ArticulationType::VerticalHingeLeft, 0.0), (ArticulationType::VerticalHingeRight, 0.5)] {
        let obj = front(kind);
        let a = Articulation::new(&obj);
        let h0 = a.grasp.translation.vector;
        let radius = ((h0.x - axis_x).powi(2) + (h0.y - 1.0).powi(2)).sqrt();
        for k in 0..=20 {
            let s = k as f64 / 20.0;
            let w = a.path(s);
            let p = w.translation.vector;
            let r = ((p.x - axis_x).powi(2) + (p.y - 1.0).powi(2)).sqrt();
            assert!((r - radius).abs() < 1e-12, "{kind:?} s={s}: radius {r} vs {radius}");
            assert!((p.z - h0.z).abs() < 1e-12, "height is kept");
            // The gripper turns with the part by exactly s * range about z.
            let turn = w.rotation * a.grasp.rotation.inverse();
            let rv = rotation_vector(&turn);
            assert!((rv.norm() - s * obj.range).abs() < 1e-9 && rv.x.abs() < 1e-12 && rv.y.abs() < 1e-12);
            if s > 0.0 {
                assert!(p.y < h0.y, "{kind:?}: the handle swings towards the robot (-y)");
            }
        }
        // Fully open (90 degrees): the door stands perpendicular to the wall.
        let open = a.path(1.0).translation.vector;
        assert!((open.x - axis_x).abs() < 0.05, "{kind:?}: {open:?}");
        assert!((open.y - (1.0 - ((h0.x - axis_x).abs()))).abs() < 0.05);
    }
}

#[test]
fn down_hinge_turns_the_top_out_and_down() {
    let obj = front(ArticulationType::DownHinge);
    let a = Articulation::new(&obj);
    let h0 = a.grasp.translation.vector;
    let open = a.path(1.0).translation.vector;
    // Axis along the bottom edge (z = 0.2, y = 1): the handle, 0.6 m above it and 0.04 m in
    // front, ends 0.6 m in front and 0.04 m below it (the door lies flat, handle down).
    assert!((open.y - (1.0 - (h0.z - 0.2))).abs() < 1e-9, "{open:?}");
    assert!((open.z - (0.2 - (1.0 - h0.y))).abs() < 1e-9, "{open:?}");
    assert!((open.x - h0.x).abs() < 1e-12);
}

#[test]
fn prismatic_parts_move_straight_along_the_normal_by_the_travel() {
    let obj = front(ArticulationType::Prismatic);
    let a = Articulation::new(&obj);
    let h0 = a.grasp.translation.vector;
    for k in 0..=10 {
        let s = k as f64 / 10.0;
        let w = a.path(s);
        assert!((w.translation.vector - (h0 - Vector3::y() * (0.3 * s))).norm() < 1e-12);
        assert!(w.rotation.angle_to(&a.grasp.rotation) < 1e-12, "orientation is kept");
    }
}

#[test]
fn waypoints_span_closed_to_open() {
    let a = Articulation::new(&front(ArticulationType::VerticalHingeLeft));
    let w = a.waypoints(NUM_WAYPOINTS);
    assert_eq!(w.len(), 10);
    assert_eq!(w[0], a.grasp);
    assert!(mpao::math::pose_distance(&w[9], &a.path(1.0)).0 < 1e-15);
}

#[test]
fn path_distance_is_zero_on_the_path_and_grows_off_it() {
    for kind in [
        ArticulationType::Prismatic,
        ArticulationType::VerticalHingeLeft,
        ArticulationType::VerticalHingeRight,
        ArticulationType::DownHinge,
    ] {
        let a = Articulation::new(&front(kind));
        for k in 0..=12 {
            let s = k as f64 / 12.0;
            let w = a.path(s);
            let d = a.path_distance(&w);
            assert!(d.translation < 1e-9 && d.rotation < 1e-9, "{kind:?} s={s}: {d:?}");
            assert!((d.s - s).abs() < 1e-9, "{kind:?}: nearest s {} vs {s}", d.s);
            // Off the path along the axis direction / up (perpendicular to the motion).
            let up = if kind == ArticulationType::DownHinge { Vector3::x() } else { Vector3::z() };
            for delta in [0.003, 0.02] {
                let off = Translation3::from(up * delta) * w;
                let d = a.path_distance(&off);
                assert!((d.translation - delta).abs() < 1e-9 && d.rotation < 1e-9, "{kind:?}: {d:?}");
            }
            // Rotated in place.
            let rot =
                Pose::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.05));
            let turned = Pose::from_parts(w.translation, rot.rotation * w.rotation);
            let d = a.path_distance(&turned);
            assert!(d.translation < 1e-9 && (d.rotation - 0.05).abs() < 1e-9, "{kind:?}: {d:?}");
        }
        // Beyond the closed end: the distance to the start, not to some far point.
        let before = a.motion(0.0) * a.grasp;
        let pushed = match kind {
            ArticulationType::Prismatic => Translation3::new(0.0, 0.05, 0.0) * before,
            _ => a.motion(0.0) * before,
        };
        assert!(a.path_distance(&pushed).s < 1e-9);
    }
}

#[test]
fn lids_turn_up_about_their_annotated_axis() {
    // A lid in the plane z = 0.43, front edge at y = 0.5, hinge at the back (y = 0.95), normal up.
    let obj = ArticulatedObject {
        id: "lid".into(),
        scene: "s".into(),
        category: Category::ToiletLid,
        articulation: ArticulationType::UpHinge,
        face: [
            Point3::new(-0.2, 0.5, 0.43),
            Point3::new(0.2, 0.5, 0.43),
            Point3::new(0.2, 0.95, 0.43),
            Point3::new(-0.2, 0.95, 0.43),
        ],
        handle: Handle {
            point: Point3::new(0.0, 0.51, 0.42),
            kind: HandleKind::Knob,
            direction: None,
            length: 0.0,
            synthesized: false,
        },
        axis: Some(Axis { origin: Point3::new(-0.2, 0.95, 0.43), direction: Unit::new_normalize(-Vector3::x()) }),
        range: std::f64::consts::FRAC_PI_2,
        thickness: 0.02,
        part: None,
    };
    let a = Articulation::new(&obj);
    // The given axis direction is flipped if needed so the tip goes up.
    let mid = a.path(0.5).translation.vector;
    assert!(mid.z > 0.6, "{mid:?}");
    let open = a.path(1.0).translation.vector;
    assert!((open.y - 0.95).abs() < 0.02 && (open.z - (0.43 + 0.44)).abs() < 0.02, "standing up: {open:?}");
    // Approach: horizontally towards the hinge, fingers closing vertically.
    let r = a.grasp.rotation;
    assert!((r * Vector3::z() - Vector3::y()).norm() < 1e-12);
    assert!((r * Vector3::y()).dot(&Vector3::z()).abs() > 0.999);
}

/// The refinement's on-path test: `tracks_within_half` answers as the full tracking search
/// does, for poses on, near and off the path of every articulation type (the shortcut through
/// the nearest path point must never say yes where the search says no, nor the reverse).
#[test]
fn tracks_within_half_answers_as_the_search() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let (tol_t, tol_r) = (0.01, 0.01);
    let mut answers = [0usize; 2];
    for kind in [ArticulationType::Prismatic, ArticulationType::VerticalHingeLeft, ArticulationType::DownHinge] {
        let a = Articulation::new(&front(kind));
        for _ in 0..4000 {
            let s: f64 = rng.random_range(-0.1..1.1);
            let scale = 10f64.powf(rng.random_range(-3.5..-1.5));
            let dp = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * scale;
            let dr = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * scale;
            let pose = Pose::from_parts(Translation3::from(dp), UnitQuaternion::from_scaled_axis(dr)) * a.path(s);
            let d = a.tracking(&pose, tol_t, tol_r);
            let want = d.translation <= 0.5 * tol_t && d.rotation <= 0.5 * tol_r;
            assert_eq!(a.tracks_within_half(&pose, tol_t, tol_r), want, "{kind:?} at s = {s}, offset {scale}");
            answers[want as usize] += 1;
        }
    }
    assert!(answers.iter().all(|&n| n > 1000), "both answers occur: {answers:?}");
}

/// The search `Articulation::tracking` documents, as written down from its definition: a
/// golden-section search of max(translation / tol_t, rotation / tol_r) over path points
/// `distance_at` measures, within 2 tol_t of path travel around the translation-nearest
/// point, which it reports unless the search found a smaller maximum.
fn tracking_by_definition(a: &Articulation, pose: &Pose, tol_t: f64, tol_r: f64) -> (f64, f64, f64) {
    let near = a.path_distance(pose);
    let speed = match a.axis {
        None => a.range,
        Some(ax) => {
            let d = a.grasp.translation.vector - ax.origin.coords;
            (d - ax.direction.into_inner() * ax.direction.dot(&d)).norm() * a.range
        }
    }
    .max(1e-9);
    let half = (2.0 * tol_t / speed).min(0.5);
    let f = |s: f64| {
        let (t, r) = a.distance_at(pose, s);
        ((t / tol_t).max(r / tol_r), t, r, s)
    };
    let (mut lo, mut hi) = ((near.s - half).max(0.0), (near.s + half).min(1.0));
    let g = 0.618_033_988_749_895;
    let (mut p1, mut p2) = (f(hi - g * (hi - lo)), f(lo + g * (hi - lo)));
    for _ in 0..30 {
        if p1.0 <= p2.0 {
            hi = p2.3;
            p2 = p1;
            p1 = f(hi - g * (hi - lo));
        } else {
            lo = p1.3;
            p1 = p2;
            p2 = f(lo + g * (hi - lo));
        }
    }
    let best = if p1.0 <= p2.0 { p1 } else { p2 };
    if best.0 < (near.translation / tol_t).max(near.rotation / tol_r) {
        (best.3, best.1, best.2)
    } else {
        (near.s, near.translation, near.rotation)
    }
}

/// Tracking skips parts of that search where they cannot change its answer (a prismatic
/// path's rotation error is one value; its translation is measured without composing
/// `path(s)`): what it reports must be the definition's, to the bit, where the rotation
/// decides and where the translation does.
#[test]
fn tracking_answers_as_its_definition() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    let bits = |(s, t, r): (f64, f64, f64)| [s.to_bits(), t.to_bits(), r.to_bits()];
    for kind in [ArticulationType::Prismatic, ArticulationType::VerticalHingeLeft, ArticulationType::DownHinge] {
        let a = Articulation::new(&front(kind));
        let (mut searched, mut rotation_decides) = (0, 0);
        for _ in 0..4000 {
            let s: f64 = rng.random_range(-0.1..1.1);
            let dp = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * 10f64.powf(rng.random_range(-3.5..-1.5));
            let dr = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * 10f64.powf(rng.random_range(-3.5..-1.5));
            let pose = Pose::from_parts(Translation3::from(dp), UnitQuaternion::from_scaled_axis(dr)) * a.path(s);
            let d = a.tracking(&pose, 0.01, 0.01);
            assert_eq!(
                bits((d.s, d.translation, d.rotation)),
                bits(tracking_by_definition(&a, &pose, 0.01, 0.01)),
                "{kind:?} at s = {s}"
            );
            let near = a.path_distance(&pose);
            searched += (d != near) as usize;
            rotation_decides += (near.rotation >= near.translation) as usize;
        }
        assert!(
            rotation_decides > 500 && rotation_decides < 3500,
            "{kind:?}: rotation decides {rotation_decides} of 4000"
        );
        if kind != ArticulationType::Prismatic {
            assert!(searched > 500, "{kind:?}: the search moved off the nearest point {searched} times");
        }
    }
}

/// A part moved, turned and scaled (a real object placed in a generated room) opens along the
/// same path moved, turned and scaled: every waypoint the similarity of the original's, with
/// the gripper turned by its rotation; a slide's range scales, a hinge's angle does not.
#[test]
fn a_transformed_part_opens_along_the_transformed_path() {
    let t = nalgebra::Similarity3::from_parts(
        Translation3::new(1.5, -0.7, 0.2),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 2.1),
        0.8,
    );
    for kind in [ArticulationType::Prismatic, ArticulationType::VerticalHingeLeft, ArticulationType::DownHinge] {
        let obj = front(kind);
        let moved = obj.transformed(&t);
        let unit = if kind == ArticulationType::Prismatic { 0.8 } else { 1.0 };
        assert!((moved.range - obj.range * unit).abs() < 1e-12, "{kind:?}");
        assert_eq!(moved.articulation, kind);
        let (a, b) =
            (Articulation::new(&obj).waypoints(NUM_WAYPOINTS), Articulation::new(&moved).waypoints(NUM_WAYPOINTS));
        for (k, (wa, wb)) in a.iter().zip(&b).enumerate() {
            let p = t * Point3::from(wa.translation.vector);
            assert!((p - Point3::from(wb.translation.vector)).norm() < 1e-9, "{kind:?} waypoint {k}");
            let r = t.isometry.rotation * wa.rotation;
            assert!(r.angle_to(&wb.rotation) < 1e-9, "{kind:?} waypoint {k}: gripper turned otherwise");
        }
    }
}
