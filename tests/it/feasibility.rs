//! Decoding and checking candidates on constructed scenes with known outcomes, an independent
//! re-check of successful plans, and determinism across thread counts.

use mpao::candidates::{ArmConfigs, GridSpec};
use mpao::feasibility::{CheckOptions, Checker, Failure, RobotAtHeight};
use mpao::generate::builder::MeshBuilder;
use mpao::io::robot::panda_robots;
use mpao::labels::label_all;
use mpao::object::articulation::Articulation;
use mpao::object::{ArticulatedObject, ArticulationType, Axis, Category, Handle, HandleKind};
use mpao::scene::Scene;
use nalgebra::{Point3, Unit, Vector3};
use std::sync::OnceLock;

use crate::common;
use common::drawer;

fn robots() -> &'static [RobotAtHeight] {
    static R: OnceLock<Vec<RobotAtHeight>> = OnceLock::new();
    R.get_or_init(|| panda_robots(&GridSpec::default().heights).unwrap())
}

fn arms() -> Vec<Vec<f64>> {
    ArmConfigs::embedded().configs
}

/// A door 0.45 m wide, 0.6 m high at y = 1.0, hinged on the left, handle near the right edge.
fn door() -> ArticulatedObject {
    ArticulatedObject {
        id: "door".into(),
        scene: "test".into(),
        category: Category::CabinetDoor,
        articulation: ArticulationType::VerticalHingeLeft,
        face: [
            Point3::new(-0.25, 1.0, 0.3),
            Point3::new(0.2, 1.0, 0.3),
            Point3::new(0.2, 1.0, 0.9),
            Point3::new(-0.25, 1.0, 0.9),
        ],
        handle: Handle {
            point: Point3::new(0.15, 0.96, 0.7),
            kind: HandleKind::Bar,
            direction: Some(Vector3::z_axis()),
            length: 0.15,
            synthesized: false,
        },
        axis: None,
        range: 1.2,
        thickness: 0.02,
        part: None,
    }
}

/// Floor, plus the cabinet body behind the front (starting behind the part's depth).
fn scene_for(obj: &ArticulatedObject, extra: &[([f64; 3], [f64; 3])]) -> Scene {
    let mut b = MeshBuilder::new();
    b.cuboid([-3.0, -3.0, -0.05], [3.0, 4.0, 0.0], [150, 120, 90]);
    let back = 1.0 + obj.thickness + 0.03;
    b.cuboid([-0.6, back, 0.0], [0.6, back + 0.3, 1.0], [200, 200, 200]);
    for (lo, hi) in extra {
        b.cuboid(*lo, *hi, [200, 0, 0]);
    }
    Scene::new(b.finish()).unwrap()
}

fn checker<'a>(obj: &'a ArticulatedObject, scene: &'a Scene, arms: &'a [Vec<f64>], grid: &'a GridSpec) -> Checker<'a> {
    Checker::new(obj, scene, robots(), arms, grid, CheckOptions::default()).unwrap()
}

#[test]
fn a_free_standing_drawer_with_reachable_bases_succeeds() {
    let obj = drawer();
    let scene = scene_for(&obj, &[]);
    let (arms, grid) = (arms(), GridSpec::default());
    let c = checker(&obj, &scene, &arms, &grid);
    let out = label_all(&c);
    let ok = out.iter().filter(|o| o.success).count();
    assert!(ok > 50, "only {ok} feasible candidates");
    for o in out.iter().filter(|o| o.success) {
        assert!(o.max_translation < 0.01 && o.max_rotation < 0.01 && o.states > 20 && o.progress == 1.0);
    }
}

#[test]
fn successful_plans_pass_an_independent_recheck() {
    recheck_successes(1, 0);
}

#[test]
fn successful_dense_plans_pass_an_independent_recheck() {
    recheck_successes(4, 0);
}

#[test]
fn successful_refined_plans_pass_an_independent_recheck() {
    recheck_successes(2, 3);
}

/// Every state of the joint-linear interpolation between consecutive solved targets, at most
/// 0.01 rad per joint step (written here, not the checker's).
fn interpolated(targets: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut states = Vec::new();
    for w in targets.windows(2) {
        let n =
            (w[0].iter().zip(&w[1]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / 0.01).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            states.push(w[0].iter().zip(&w[1]).map(|(a, b)| a + (b - a) * t).collect());
        }
    }
    states
}

fn recheck_successes(substeps: usize, refine: usize) {
    // Re-interpolate the returned joints of every solved target, recompute FK and the distance
    // to the drawer's straight path with code written here, and recheck collisions with parry
    // directly.
    let obj = drawer();
    let scene = scene_for(&obj, &[]);
    let (arms, grid) = (arms(), GridSpec::default());
    let opts = CheckOptions { substeps, refine, ..CheckOptions::default() };
    let c = Checker::new(&obj, &scene, robots(), &arms, &grid, opts).unwrap();
    let out = label_all(&c);
    let grasp = Articulation::new(&obj).grasp;
    let start = grasp.translation.vector;
    let dir = -Vector3::y();
    let mut checked = 0;
    for (i, o) in out.iter().enumerate().filter(|(_, o)| o.success).step_by(7) {
        let plan = c.decode_full(i);
        assert!(plan.outcome.success);
        let rh = &robots()[plan.candidate.height];
        let kin = &rh.robot.kin;
        let mut states = 0;
        assert_eq!(plan.waypoint_q.len(), 10);
        if refine == 0 {
            assert_eq!(plan.target_q.len(), 9 * substeps + 1);
        } else {
            assert!(plan.target_q.len() > 9 * substeps);
        }
        // The targets' fractions rise from closed to open; the waypoints are among them.
        assert_eq!(plan.target_s.len(), plan.target_q.len());
        assert!(plan.target_s.windows(2).all(|w| w[0] < w[1]) && plan.target_s[0] == 0.0);
        assert_eq!(*plan.target_s.last().unwrap(), 1.0);
        for q in interpolated(&plan.target_q) {
            let tip = plan.base * kin.fk_tip(&q);
            let d = tip.translation.vector - start;
            let along = d.dot(&dir).clamp(0.0, obj.range);
            let off = (d - dir * along).norm();
            let rot = tip.rotation.angle_to(&grasp.rotation);
            assert!(off < 0.01 && rot < 0.01 + 1e-6, "candidate {i}: {off} m, {rot} rad");
            // Collisions: every link shape against the scene, with parry directly.
            let poses = kin.fk_all(&q);
            for (fi, shapes) in rh.shapes.frames.iter().enumerate() {
                for (origin, shape) in shapes {
                    let p = plan.base * poses[fi] * origin;
                    let hit = touching(&mpao::math::Pose::identity(), scene.collision(), &p, shape.as_ref());
                    assert!(!hit, "candidate {i}: link {fi} touches the scene");
                }
            }
            states += 1;
        }
        assert!(states >= o.states);
        checked += 1;
    }
    assert!(checked >= 5);
}

#[test]
fn a_wall_across_the_arm_fails_with_a_scene_collision_on_an_arm_link() {
    let obj = drawer();
    let free = scene_for(&obj, &[]);
    let (arms, grid) = (arms(), GridSpec::default());
    let out = label_all(&checker(&obj, &free, &arms, &grid));
    let i = out.iter().position(|o| o.success).expect("a feasible candidate");
    let base = grid.base_pose(&obj, grid.unpack(arms.len(), i).row, grid.unpack(arms.len(), i).col);
    // A horizontal shelf 8 cm above the handle, between the base and the drawer: the gripper
    // and the handle stay clear, the arm reaching over it does not.
    let b = base.translation.vector;
    let y0 = b.y + 0.12;
    let shelf = ([-1.0, y0, 0.71], [1.0, 0.9, 0.73]);
    let blocked = scene_for(&obj, &[shelf]);
    let c = checker(&obj, &blocked, &arms, &grid);
    let mut ws = mpao::robot::ik::IkWorkspace::new(7);
    let o = c.decode(i, &mut ws);
    match o.failure {
        Some(Failure::SceneCollision { link, point, .. }) => {
            assert!(link.starts_with("panda_link") || link == "panda_hand", "{link}");
            assert!(point[2] > 0.70 && point[2] < 0.74 && point[1] >= y0 - 1e-3, "contact on the shelf: {point:?}");
        }
        other => panic!("expected a scene collision, got {other:?}"),
    }
}

#[test]
fn a_base_far_away_fails_ik_at_the_first_waypoint() {
    let obj = drawer();
    let scene = scene_for(&obj, &[]);
    let arms = arms();
    let grid = GridSpec { offset: 2.5, ..GridSpec::default() };
    let out = label_all(&checker(&obj, &scene, &arms, &grid));
    for o in &out {
        match &o.failure {
            Some(Failure::IkFailed { waypoint: 0, position_error, .. }) => assert!(*position_error > 0.5),
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn a_hinge_opened_the_wrong_way_fails_deviation() {
    let obj = door();
    let scene = scene_for(&obj, &[]);
    let (arms, grid) = (arms(), GridSpec::default());
    let mut c = checker(&obj, &scene, &arms, &grid);
    // Waypoints of the door turning inwards (the wrong way): SeqIK follows them, and the check
    // against the true path must catch it before anything else.
    let mut wrong = c.art.clone();
    let a = wrong.axis.unwrap();
    wrong.axis = Some(Axis { origin: a.origin, direction: Unit::new_unchecked(-a.direction.into_inner()) });
    c.waypoints = wrong.waypoints(10);
    c.targets = c.waypoints.clone();
    let out = label_all(&c);
    let beyond_ik: Vec<_> = out
        .iter()
        .filter(|o| !matches!(o.failure, Some(Failure::IkFailed { .. }) | Some(Failure::BaseInCollision { .. })))
        .collect();
    assert!(beyond_ik.len() > 20, "{} candidates got past IK", beyond_ik.len());
    for o in beyond_ik {
        assert!(matches!(o.failure, Some(Failure::Deviation { .. })), "{:?}", o.failure);
    }
}

#[test]
fn a_base_inside_a_counter_fails_placement() {
    let obj = drawer();
    let grid = GridSpec::default();
    // A counter block covering part of the grid, 0.6–1.0 m in front of the face, on the left.
    let counter = ([-1.0, 0.0, 0.0], [-0.2, 0.4, 0.9]);
    let scene = scene_for(&obj, &[counter]);
    let arms = arms();
    let out = label_all(&checker(&obj, &scene, &arms, &grid));
    let mut inside = 0;
    for (i, o) in out.iter().enumerate() {
        let ci = grid.unpack(arms.len(), i);
        let b = grid.base_pose(&obj, ci.row, ci.col).translation.vector;
        // Column radius 0.1: a base whose centre is 0.1 m inside the block surely collides.
        if b.x < -0.3 && b.x > -0.9 && b.y > 0.1 && b.y < 0.3 {
            inside += 1;
            assert!(
                matches!(&o.failure, Some(Failure::BaseInCollision { link, .. }) if link == "column"),
                "{i}: {:?}",
                o.failure
            );
        }
    }
    assert!(inside > 10);
}

#[test]
fn labels_do_not_depend_on_threads_or_runs() {
    let obj = door();
    let scene = scene_for(&obj, &[]);
    let (arms, grid) = (arms(), GridSpec::default());
    let c = checker(&obj, &scene, &arms, &grid);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| label_all(&c));
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap().install(|| label_all(&c));
    let again = label_all(&c);
    assert_eq!(one, two);
    assert_eq!(one, again);
    assert_eq!(one.len(), 7040);
}

/// Parry's own intersection test of two placed shapes, without the checker's culling.
fn touching(
    pa: &mpao::math::Pose,
    a: &dyn parry3d::shape::Shape,
    pb: &mpao::math::Pose,
    b: &dyn parry3d::shape::Shape,
) -> bool {
    use mpao::collide::parry_pose;
    parry3d::query::intersection_test(&parry_pose(pa), a, &parry_pose(pb), b).unwrap().intersecting
}

/// Distance between segments p0–p1 and q0–q1 (Ericson, Real-Time Collision Detection, 5.1.9),
/// written here independently of the checker's.
fn segment_distance(p0: Point3<f64>, p1: Point3<f64>, q0: Point3<f64>, q1: Point3<f64>) -> f64 {
    let (d1, d2, r) = (p1 - p0, q1 - q0, p0 - q0);
    let (a, e, f) = (d1.dot(&d1), d2.dot(&d2), d2.dot(&r));
    let (s, t) = if a <= 1e-15 && e <= 1e-15 {
        (0.0, 0.0)
    } else if a <= 1e-15 {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= 1e-15 {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let den = a * e - b * b;
            let mut s = if den > 1e-15 { ((b * f - c * e) / den).clamp(0.0, 1.0) } else { 0.0 };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p0 + d1 * s) - (q0 + d2 * t)).norm()
}

/// The capsules of a frame in the world (segment, radius); spheres are zero-length capsules.
fn world_capsules(
    shapes: &[mpao::geometry::PlacedShape],
    pose: &mpao::math::Pose,
) -> Vec<(Point3<f64>, Point3<f64>, f64)> {
    use mpao::geometry::Shape;
    shapes
        .iter()
        .map(|s| match &s.shape {
            Shape::Capsule { a, b, radius } => (pose * s.origin * a, pose * s.origin * b, *radius),
            Shape::Sphere { radius } => {
                let c = pose * s.origin * Point3::origin();
                (c, c, *radius)
            }
            other => panic!("the embedded Panda has capsules and spheres, not {other:?}"),
        })
        .collect()
}

#[test]
fn the_culled_state_check_equals_a_brute_force_parry_check() {
    // Random in-limit states at one base in front of a door (a shelf above the grid gives scene
    // contacts): the checker's per-state test (bounding-sphere culling, closed-form capsule
    // pairs, part samples) must report a contact exactly when testing every link pair (capsule
    // pairs by an exact segment distance written here), every link against the part and every
    // moving link against the scene with parry does, and of the first kind in check order
    // (self, part, scene).
    use mpao::feasibility::ContactKind;
    use rand::{Rng, SeedableRng};
    let obj = door();
    let shelf = ([-1.0, 0.35, 0.95], [1.0, 0.7, 1.0]);
    let scene = scene_for(&obj, &[shelf]);
    let (arms, grid) = (arms(), GridSpec::default());
    let c = checker(&obj, &scene, &arms, &grid);
    let art = Articulation::new(&obj);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut seen = std::collections::HashMap::new();
    for k in 0..3000 {
        let h = k % grid.heights.len();
        let rh = &robots()[h];
        let base = grid.base_pose(&obj, rng.random_range(0..3), rng.random_range(4..12));
        let q = mpao::robot::ik::random_configuration(&rh.robot.kin, &mut rng);
        let opening: f64 = rng.random_range(0.0..1.0);
        let fast = c.state_contact(h, &base, &q, opening).map(|ct| ct.kind);

        let poses: Vec<_> = rh.robot.kin.fk_all(&q).iter().map(|p| base * p).collect();
        let frames = &rh.shapes.frames;
        // Self pairs exactly (parry's capsule intersection test reports pairs up to ~3 mm apart
        // as touching, so it is no oracle for them); the column's cylinder with parry.
        let cm = &rh.robot.collision;
        let capsule_frame = |f: usize| {
            cm.frames[f].iter().all(|s| {
                matches!(s.shape, mpao::geometry::Shape::Capsule { .. } | mpao::geometry::Shape::Sphere { .. })
            })
        };
        let self_hit = cm.self_pairs.iter().any(|&(a, b)| {
            if capsule_frame(a) && capsule_frame(b) {
                let (ca, cb) = (world_capsules(&cm.frames[a], &poses[a]), world_capsules(&cm.frames[b], &poses[b]));
                ca.iter().any(|&(a0, a1, ra)| cb.iter().any(|&(b0, b1, rb)| segment_distance(a0, a1, b0, b1) < ra + rb))
            } else {
                frames[a].iter().any(|(oa, sa)| {
                    frames[b]
                        .iter()
                        .any(|(ob, sb)| touching(&(poses[a] * oa), sa.as_ref(), &(poses[b] * ob), sb.as_ref()))
                })
            }
        });
        // The checker tests the part at the nearest of its 64 precomputed openings.
        let (pp, ps) = mpao::collide::part_collider(&art, (opening * 64.0).round() / 64.0, 0.0);
        let part_hit = frames
            .iter()
            .enumerate()
            .any(|(fi, shapes)| shapes.iter().any(|(o, s)| touching(&pp, ps.as_ref(), &(poses[fi] * o), s.as_ref())));
        let scene_hit = frames.iter().enumerate().filter(|(fi, _)| !rh.robot.fixed[*fi]).any(|(fi, shapes)| {
            shapes
                .iter()
                .any(|(o, s)| touching(&mpao::math::Pose::identity(), scene.collision(), &(poses[fi] * o), s.as_ref()))
        });
        let expected = if self_hit {
            Some(ContactKind::SelfPair)
        } else if part_hit {
            Some(ContactKind::Part)
        } else if scene_hit {
            Some(ContactKind::Scene)
        } else {
            None
        };
        assert_eq!(fast, expected, "state {k}: height {h}, q {q:?}, opening {opening}");
        *seen.entry(expected).or_insert(0) += 1;
    }
    for kind in [None, Some(ContactKind::SelfPair), Some(ContactKind::Part), Some(ContactKind::Scene)] {
        assert!(seen.get(&kind).copied().unwrap_or(0) >= 20, "too few states of {kind:?}: {seen:?}");
    }
}

#[test]
fn carried_certificates_keep_every_states_first_contact() {
    // Joint-linear trajectories between random in-limit states, checked the way plans are
    // (`collisions`, which carries clearance certificates from state to state: the capsules'
    // against the scene, the exact shapes' of self pairs), must find at every state the first
    // contact (kind, links, point) of that state checked alone, from scratch. The states come
    // close to themselves and to a shelf, so certificates are made, used and outgrown.
    use mpao::feasibility::{Contact, Recorder, StepState, interpolate};
    use rand::{Rng, SeedableRng};
    struct All(Vec<(usize, Vec<Contact>)>);
    impl Recorder for All {
        const ALL: bool = true;
        fn state(&mut self, _: impl FnOnce() -> StepState) {}
        fn contacts(&mut self, step: usize, contacts: Vec<Contact>) {
            self.0.push((step, contacts));
        }
    }
    let obj = door();
    let shelf = ([-1.0, 0.35, 0.95], [1.0, 0.7, 1.0]);
    let scene = scene_for(&obj, &[shelf]);
    let (arms, grid) = (arms(), GridSpec::default());
    // Franka's meshes (the default decoder's model): exact shapes behind the capsules.
    use mpao::io::robot::{CollisionGeometry, RobotSource, robots_for_heights};
    let src = RobotSource { collision: CollisionGeometry::Meshes, ..RobotSource::default() };
    let robots = robots_for_heights(&src, &grid.heights).unwrap();
    assert!(robots[0].exact.is_some(), "the mesh model has exact shapes to certify");
    let c = Checker::new(&obj, &scene, &robots, &arms, &grid, CheckOptions::default()).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
    let (mut states_seen, mut self_contacts, mut free) = (0, 0, 0);
    for k in 0..60 {
        let h = k % grid.heights.len();
        let kin = &robots[h].robot.kin;
        let base = grid.base_pose(&obj, rng.random_range(0..3), rng.random_range(4..12));
        let ends = [
            mpao::robot::ik::random_configuration(kin, &mut rng),
            mpao::robot::ik::random_configuration(kin, &mut rng),
        ];
        let states = interpolate(&ends, 0.01);
        let openings = vec![0.0; states.len()];
        let mut rec = All(Vec::new());
        c.collisions(h, &base, &states, &openings, &mut rec);
        assert_eq!(rec.0.len(), states.len());
        for (step, contacts) in &rec.0 {
            let alone = c.state_contact(h, &base, &states[*step], 0.0);
            assert_eq!(contacts.first(), alone.as_ref(), "trajectory {k}, state {step}");
            states_seen += 1;
            match alone.map(|a| a.kind) {
                Some(mpao::feasibility::ContactKind::SelfPair) => self_contacts += 1,
                None => free += 1,
                _ => {}
            }
        }
    }
    assert!(self_contacts > 100 && free > 1000, "{states_seen} states: {self_contacts} self contacts, {free} free");
}

#[test]
fn certificates_keep_the_contacts_of_real_plans() {
    // The default decoder's plans for an embedded drawer whose arm folds down to its column
    // (candidates where a certificate from parry's distance, which can come out above the true
    // one for the column's cylinder, once skipped a contact), and a spread of others: every
    // recorded state's first contact, found with certificates carried from state to state,
    // is that of the state checked alone.
    use mpao::io::robot::{CollisionGeometry, RobotSource, robots_for_heights};
    let root = crate::common::root().join("assets/dataset/kitchen_000");
    let obj = mpao::io::object::load_object(&root.join("objects/kitchen_000_07_drawer.json")).unwrap();
    let (scene, _) = mpao::io::scene_mesh::load_scene(&root.join("scene.obj"), mpao::io::scene_mesh::Up::Z).unwrap();
    let stat = scene.without_part(&obj).unwrap();
    let (arms, grid) = (arms(), GridSpec::default());
    let src = RobotSource { collision: CollisionGeometry::Meshes, ..RobotSource::default() };
    let robots = robots_for_heights(&src, &grid.heights).unwrap();
    let c = Checker::new(&obj, &stat, &robots, &arms, &grid, CheckOptions::dense()).unwrap();
    let (mut states, mut column) = (0, 0);
    for i in [247, 407, 935, 951, 1303, 1479].into_iter().chain((0..c.count()).step_by(53)) {
        let plan = c.decode_full(i);
        // A plan whose IK failed shows the states it reached, unchecked.
        if matches!(plan.outcome.failure, Some(Failure::IkFailed { .. })) {
            continue;
        }
        for (k, st) in plan.steps.iter().enumerate() {
            let alone = c.state_contact(plan.candidate.height, &plan.base, &st.q, st.opening);
            assert_eq!(st.collisions.first(), alone.as_ref(), "candidate {i}, state {k}");
            states += 1;
            column += alone.is_some_and(|a| a.link == "column" || a.other.as_deref() == Some("column")) as usize;
        }
    }
    assert!(states > 2000 && column > 50, "{states} states, {column} touching the column");
}

#[test]
fn a_goal_tolerance_tighter_than_the_ik_fails_goal_error() {
    // SeqIK stops once within 1e-4 m / 1e-4 rad; with a goal tolerance of 1e-7 the goal stage
    // must fail exactly the candidates whose last waypoint is further than that from the goal
    // (measured here from the plan's joints), with those distances.
    let obj = drawer();
    let scene = scene_for(&obj, &[]);
    let (arms, grid) = (arms(), GridSpec::default());
    let opts = CheckOptions { goal_translation: 1e-7, goal_rotation: 1e-7, ..CheckOptions::default() };
    let c = Checker::new(&obj, &scene, robots(), &arms, &grid, opts).unwrap();
    let out = label_all(&c);
    let goal = *c.waypoints.last().unwrap();
    let mut goal_errors = 0;
    for (i, o) in out.iter().enumerate().step_by(3) {
        if matches!(o.failure, Some(Failure::IkFailed { .. }) | Some(Failure::BaseInCollision { .. })) {
            continue;
        }
        let plan = c.decode_full(i);
        let kin = &robots()[plan.candidate.height].robot.kin;
        let reached = plan.base * kin.fk_tip(plan.waypoint_q.last().unwrap());
        let (dt, dr) = mpao::math::pose_distance(&reached, &goal);
        assert!(dt <= 1e-4 + 1e-9 && dr <= 1e-4 + 1e-9, "IK converged: {dt} m, {dr} rad");
        match &o.failure {
            Some(Failure::GoalError { translation, rotation }) => {
                assert!(dt > 1e-7 || dr > 1e-7, "candidate {i} is within the goal tolerance");
                assert!((translation - dt).abs() < 1e-12 && (rotation - dr).abs() < 1e-12);
                assert_eq!(o.progress, 0.5);
                goal_errors += 1;
            }
            _ => assert!(dt <= 1e-7 && dr <= 1e-7, "candidate {i}: {dt} m, {dr} rad but {:?}", o.failure),
        }
    }
    assert!(goal_errors > 20, "{goal_errors} goal errors");
}

/// A drawer like `drawer()` with its front from `z0` to `z0 + 0.2`, `depth` deep, pulled `range`.
fn low_drawer(z0: f64, depth: f64, range: f64) -> ArticulatedObject {
    let mut d = drawer();
    for p in d.face.iter_mut() {
        p.z += z0 - 0.5;
    }
    d.handle.point.z += z0 - 0.5;
    d.thickness = depth;
    d.range = range;
    d
}

/// Re-checks with parry alone that a collision failure is real: at the reported state the
/// named links touch each other, the part (at that state's opening) or the scene.
fn recheck_collision(c: &Checker, scene: &Scene, i: usize) -> Failure {
    let plan = c.decode_full(i);
    let f = plan.outcome.failure.clone().expect("a failure");
    let rh = &robots()[plan.candidate.height];
    let frame = |name: &str| rh.robot.kin.frame_index(name).unwrap();
    let (step, links): (usize, Vec<&str>) = match &f {
        Failure::SelfCollision { step, link_a, link_b } => (*step, vec![link_a, link_b]),
        Failure::PartCollision { step, link, .. } | Failure::SceneCollision { step, link, .. } => (*step, vec![link]),
        other => panic!("not a collision: {other:?}"),
    };
    let st = &plan.steps[step];
    let poses: Vec<_> = rh.robot.kin.fk_all(&st.q).iter().map(|p| plan.base * p).collect();
    let shapes = |n: &str| &rh.shapes.frames[frame(n)];
    let touch_any = |n: &str, pose: &mpao::math::Pose, other: &dyn parry3d::shape::Shape| {
        shapes(n).iter().any(|(o, s)| touching(&(poses[frame(n)] * o), s.as_ref(), pose, other))
    };
    let hit = match &f {
        Failure::SelfCollision { .. } => {
            assert!(rh.robot.collision.self_pairs.iter().any(|&(a, b)| {
                (a, b) == (frame(links[0]), frame(links[1])) || (b, a) == (frame(links[0]), frame(links[1]))
            }));
            shapes(links[1]).iter().any(|(o, s)| touch_any(links[0], &(poses[frame(links[1])] * o), s.as_ref()))
        }
        Failure::PartCollision { .. } => {
            let (pp, ps) = mpao::collide::part_collider(&c.art, (st.opening * 64.0).round() / 64.0, 0.0);
            touch_any(links[0], &pp, ps.as_ref())
        }
        _ => touch_any(links[0], &mpao::math::Pose::identity(), scene.collision()),
    };
    assert!(hit, "candidate {i}: {f:?} is not confirmed by parry");
    f
}

#[test]
fn a_low_drawer_makes_the_wrist_fold_into_a_self_collision() {
    // A bottom drawer (handle 0.13 m above the floor): reaching down, the hand folds against
    // link5 — the most common self-collision of the embedded drawers.
    let obj = low_drawer(0.05, 0.4, 0.25);
    let scene = scene_for(&obj, &[]);
    let (arms, grid) = (arms(), GridSpec::default());
    let c = checker(&obj, &scene, &arms, &grid);
    let out = label_all(&c);
    let selfs: Vec<usize> =
        (0..out.len()).filter(|&i| matches!(out[i].failure, Some(Failure::SelfCollision { .. }))).collect();
    assert!(selfs.len() >= 10, "{} self-collisions", selfs.len());
    for &i in selfs.iter().step_by(selfs.len() / 8 + 1) {
        recheck_collision(&c, &scene, i);
    }
}

#[test]
fn a_deep_drawer_pulled_far_hits_the_robot_with_the_part() {
    // A 0.6 m deep drawer pulled 0.6 m out at 0.6–0.8 m: its body sweeps over the first grid
    // rows, where the column and the lower links stand.
    let obj = low_drawer(0.6, 0.6, 0.6);
    let scene = scene_for(&obj, &[]);
    let (arms, grid) = (arms(), GridSpec::default());
    let c = checker(&obj, &scene, &arms, &grid);
    let out = label_all(&c);
    let parts: Vec<usize> =
        (0..out.len()).filter(|&i| matches!(out[i].failure, Some(Failure::PartCollision { .. }))).collect();
    assert!(parts.len() >= 10, "{} part collisions", parts.len());
    for &i in parts.iter().step_by(parts.len() / 8 + 1) {
        match recheck_collision(&c, &scene, i) {
            Failure::PartCollision { point, .. } => {
                // The contact lies on the pulled-out body, in front of the closed face.
                assert!(point[1] < 1.0 && point[2] > 0.59 && point[2] < 0.81, "{point:?}");
            }
            f => panic!("{f:?}"),
        }
    }
}

#[test]
fn dense_tracking_keeps_hinged_plans_on_the_arc() {
    // Between waypoints 7.6° apart the paper's decoder interpolates joints far apart and leaves
    // the door's arc; with 4 substeps the interpolation runs between close solutions. Without
    // substeps the labels are those of the paper's decoder.
    let obj = door();
    let scene = scene_for(&obj, &[]);
    let (arms, grid) = (arms(), GridSpec::default());
    let label = |substeps| {
        let c =
            Checker::new(&obj, &scene, robots(), &arms, &grid, CheckOptions { substeps, ..CheckOptions::default() });
        label_all(&c.unwrap())
    };
    let count = |o: &[mpao::feasibility::Outcome], f: &dyn Fn(&mpao::feasibility::Outcome) -> bool| {
        o.iter().filter(|x| f(x)).count()
    };
    let (paper, dense) = (label(1), label(4));
    assert!(paper == label_all(&checker(&obj, &scene, &arms, &grid)), "substeps 1 is the default decoder");
    let dev = |o: &mpao::feasibility::Outcome| matches!(o.failure, Some(Failure::Deviation { .. }));
    let ok = |o: &mpao::feasibility::Outcome| o.success;
    let (d1, d4, s1, s4) = (count(&paper, &dev), count(&dense, &dev), count(&paper, &ok), count(&dense, &ok));
    println!("door: deviation {d1} -> {d4}, success {s1} -> {s4}");
    assert!(d4 * 2 < d1, "deviation failures {d1} -> {d4}");
    // More plans get past the tracking check.
    let past = |o: &[mpao::feasibility::Outcome]| {
        count(o, &|x| {
            !matches!(
                x.failure,
                Some(Failure::IkFailed { .. } | Failure::BaseInCollision { .. } | Failure::Deviation { .. })
            )
        })
    };
    assert!(past(&dense) > 2 * past(&paper), "past tracking: {} -> {}", past(&paper), past(&dense));
    assert!(s4 >= s1, "successes {s1} -> {s4}");
    for o in dense.iter().filter(|o| o.success) {
        assert!(o.max_translation < 0.01 && o.max_rotation < 0.01);
    }
}

#[test]
fn adaptive_refinement_keeps_plans_on_the_arc_where_the_joints_move_fast() {
    // With the paper's 10 waypoints only, refinement halves the segments whose joint-linear
    // motion leaves the door's arc: most deviation failures go, and no candidate that got past
    // tracking without it fails tracking with it.
    let obj = door();
    let scene = scene_for(&obj, &[]);
    let (arms, grid) = (arms(), GridSpec::default());
    let label = |refine| {
        let opts = CheckOptions { refine, ..CheckOptions::default() };
        label_all(&Checker::new(&obj, &scene, robots(), &arms, &grid, opts).unwrap())
    };
    let (plain, refined) = (label(0), label(4));
    let dev = |o: &mpao::feasibility::Outcome| matches!(o.failure, Some(Failure::Deviation { .. }));
    let (d0, d4) = (plain.iter().filter(|o| dev(o)).count(), refined.iter().filter(|o| dev(o)).count());
    let (s0, s4) = (plain.iter().filter(|o| o.success).count(), refined.iter().filter(|o| o.success).count());
    println!("door, refine 0 -> 4: deviation {d0} -> {d4}, success {s0} -> {s4}");
    assert!(d0 > 20 && d4 * 4 < d0, "deviation failures {d0} -> {d4}");
    let past_tracking = |o: &mpao::feasibility::Outcome| {
        o.success
            || matches!(
                o.failure,
                Some(Failure::SelfCollision { .. } | Failure::SceneCollision { .. } | Failure::PartCollision { .. })
            )
    };
    let (p0, p4) =
        (plain.iter().filter(|o| past_tracking(o)).count(), refined.iter().filter(|o| past_tracking(o)).count());
    println!("past tracking {p0} -> {p4}");
    assert!(s4 >= s0 && p4 > p0 + 20, "successes {s0} -> {s4}, past tracking {p0} -> {p4}");
    for (a, b) in plain.iter().zip(&refined) {
        if past_tracking(a) {
            assert!(!dev(b), "refinement made a plan leave the path: {a:?} -> {b:?}");
        }
    }
}

#[test]
fn successful_door_plans_pass_an_independent_recheck() {
    recheck_hinged("kitchen_000/objects/kitchen_000_03_cabinet_door.json");
}

#[test]
fn successful_oven_plans_pass_an_independent_recheck() {
    recheck_hinged("kitchen_000/objects/kitchen_000_05_oven.json");
}

#[test]
fn successful_lid_plans_pass_an_independent_recheck() {
    recheck_hinged("bathroom_002/objects/bathroom_002_00_toilet_lid.json");
}

/// The default decoder (dense, Franka's meshes) on an embedded hinged object: the feasible
/// candidates' plans, re-interpolated here, stay on the handle's arc (rotation about the hinge
/// — the annotated axis, else the face's edge as the format defines it — derived here with
/// nalgebra) and clear of the scene and of the part's plate at its opening (parry directly; a
/// lid's gripper pinches it and is exempt).
fn recheck_hinged(object: &str) {
    use mpao::io::robot::{CollisionGeometry, RobotSource, robots_for_heights};
    use nalgebra::UnitQuaternion;
    let root = crate::common::root().join("assets/dataset");
    let obj = mpao::io::object::load_object(&root.join(object)).unwrap();
    let mesh = root.join(object.split('/').next().unwrap()).join("scene.obj");
    let (scene, _) = mpao::io::scene_mesh::load_scene(&mesh, mpao::io::scene_mesh::Up::Z).unwrap();
    let stat = scene.without_part(&obj).unwrap();
    let (arms, grid) = (arms(), GridSpec::default());
    let robots =
        robots_for_heights(&RobotSource { collision: CollisionGeometry::Meshes, ..Default::default() }, &grid.heights)
            .unwrap();
    let c = Checker::new(&obj, &stat, &robots, &arms, &grid, CheckOptions::dense()).unwrap();
    let out = label_all(&c);
    let f = &obj.face;
    let (origin, mut a) = match (obj.axis, obj.articulation) {
        (Some(axis), _) => (axis.origin, axis.direction.into_inner()),
        (None, ArticulationType::VerticalHingeLeft) => (f[0], (f[3] - f[0]).normalize()),
        (None, ArticulationType::VerticalHingeRight) => (f[1], (f[2] - f[1]).normalize()),
        (None, ArticulationType::DownHinge) => (f[0], (f[1] - f[0]).normalize()),
        _ => panic!("{object} is not hinged"),
    };
    let grasp = Articulation::new(&obj).grasp;
    // Opening moves the handle out of the face (along its normal): pick that axis sign.
    let n = obj.normal().into_inner();
    let out_of_face =
        |a: &Vector3<f64>| (UnitQuaternion::from_scaled_axis(a * 0.1) * (obj.handle.point - origin)).dot(&n);
    if out_of_face(&-a) > out_of_face(&a) {
        a = -a;
    }
    let unit_a = Unit::new_normalize(a);
    let lid = obj.articulation == ArticulationType::UpHinge;
    // The closed part's plate (face and thickness behind it), moved by each state's opening.
    let plate: Vec<_> = obj
        .face
        .iter()
        .flat_map(|p| [*p, p - n * obj.thickness])
        .map(|p| parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    let plate = parry3d::shape::ConvexPolyhedron::from_convex_hull(&plate).unwrap();
    let perp = |v: Vector3<f64>| v - a * a.dot(&v);
    let successes: Vec<usize> = out.iter().enumerate().filter(|(_, o)| o.success).map(|(i, _)| i).collect();
    let mut checked = 0;
    // At most about 20 plans, spread over the feasible candidates.
    for &i in successes.iter().step_by(successes.len().div_ceil(20).max(1)) {
        let plan = c.decode_full(i);
        assert!(plan.outcome.success);
        let rh = &robots[plan.candidate.height];
        let (kin, exact) = (&rh.robot.kin, rh.exact.as_ref().expect("the mesh model's exact shapes"));
        for q in interpolated(&plan.target_q) {
            let tip = plan.base * kin.fk_tip(&q);
            // The part's angle whose handle position is nearest: the angle about the axis.
            let (g, r) = (perp(grasp.translation.vector - origin.coords), perp(tip.translation.vector - origin.coords));
            let phi = g.cross(&r).dot(&a).atan2(g.dot(&r)).clamp(0.0, obj.range);
            let turn = UnitQuaternion::from_axis_angle(&unit_a, phi);
            let expected = origin + turn * (grasp.translation.vector - origin.coords);
            let off = (tip.translation.vector - expected.coords).norm();
            let rot = tip.rotation.angle_to(&(turn * grasp.rotation));
            assert!(off < 0.01 && rot < 0.01 + 1e-6, "candidate {i}: {off} m, {rot} rad at {phi} rad");
            let opened = mpao::math::Pose::from_parts((origin.coords - turn * origin.coords).into(), turn);
            let poses = kin.fk_all(&q);
            for (fi, shapes) in exact.frames.iter().enumerate() {
                for (o, shape) in shapes {
                    let p = plan.base * poses[fi] * o;
                    let id = mpao::math::Pose::identity();
                    assert!(
                        !touching(&id, stat.collision(), &p, shape.as_ref()),
                        "candidate {i}: frame {fi} touches the scene"
                    );
                    if !(lid && rh.robot.gripper[fi]) {
                        let hit = touching(&opened, &plate, &p, shape.as_ref());
                        assert!(!hit, "candidate {i}: frame {fi} touches the part at {phi} rad");
                    }
                }
            }
        }
        checked += 1;
    }
    assert!(checked >= 3, "{checked} feasible candidates checked for {}", obj.id);
}

/// The labels' tracking (`tracking_as_needed`) skips the path search where its answer cannot
/// matter; it must measure what `tracking` measures, to the bit: the maxima, the first state
/// off the path, and each state's part sample (what the collision check uses of its opening),
/// stopping at the first deviation and measuring on past it. Plans of a door decoded by the
/// paper's decoder (many leave the arc) and of a drawer, and the same joint paths with a
/// wobble added.
#[test]
fn tracking_as_needed_measures_what_tracking_does() {
    use mpao::feasibility::{FirstFailure, Steps, interpolate};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
    let sample = |s: f64| (s.clamp(0.0, 1.0) * 64.0).round() as usize;
    let (mut compared, mut deviations, mut stood_in) = (0, 0, 0);
    for obj in [door(), drawer()] {
        let scene = scene_for(&obj, &[]);
        let (arms, grid) = (arms(), GridSpec::default());
        let c = checker(&obj, &scene, &arms, &grid);
        let out = label_all(&c);
        let reached = |o: &&mpao::feasibility::Outcome| {
            !matches!(o.failure, Some(Failure::IkFailed { .. } | Failure::BaseInCollision { .. }))
        };
        for (i, _) in out.iter().enumerate().filter(|(_, o)| reached(o)).step_by(3).take(150) {
            let plan = c.decode_full(i);
            let h = plan.candidate.height;
            for wobble in [0.0, 0.003, 0.02] {
                let qs: Vec<Vec<f64>> = plan
                    .target_q
                    .iter()
                    .map(|q| q.iter().map(|v| v + wobble * rng.random_range(-1.0..1.0)).collect())
                    .collect();
                let states = interpolate(&qs, 0.01);
                let (want, got) = (
                    c.tracking(h, &plan.base, &states, &mut FirstFailure),
                    c.tracking_as_needed(h, &plan.base, &states, true),
                );
                let (all, got_all) = (
                    c.tracking(h, &plan.base, &states, &mut Steps::default()),
                    c.tracking_as_needed(h, &plan.base, &states, false),
                );
                for (w, g) in [(&want, &got), (&all, &got_all)] {
                    assert_eq!(g.max_translation.to_bits(), w.max_translation.to_bits(), "candidate {i}");
                    assert_eq!(g.max_rotation.to_bits(), w.max_rotation.to_bits(), "candidate {i}");
                    assert_eq!(g.deviation, w.deviation, "candidate {i}");
                    assert_eq!(g.openings.len(), w.openings.len());
                    for (a, b) in g.openings.iter().zip(&w.openings) {
                        assert_eq!(sample(*a), sample(*b), "candidate {i}: opening {a} for {b}");
                        stood_in += (a != b) as usize;
                    }
                }
                deviations += want.deviation.is_some() as usize;
                compared += 1;
            }
        }
    }
    println!("{compared} paths, {deviations} off the path, {stood_in} openings stood in for by their sample");
    assert!(compared > 300 && deviations > 50 && deviations * 2 < compared && stood_in > 10_000);
}

#[test]
fn the_holding_constraint_jacobian_is_its_derivative() {
    // Central differences of F against the analytic columns, on the door (rotation varies with
    // s) at random joints and openings, the ends of [0, 1] included.
    use rand::{Rng, SeedableRng};
    let obj = door();
    let art = Articulation::new(&obj);
    let kin = &robots()[0].robot.kin;
    let base = mpao::math::pose_from_xyz_rpy([0.1, 0.3, 0.0], [0.0, 0.0, 1.5]);
    let (lo, hi) = (kin.lower(), kin.upper());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let f = |q: &[f64], s: f64| mpao::planners::holding_constraint(kin, &base, &art, q, s).0;
    let mut checked = 0;
    for s in [0.0, 0.13, 0.5, 0.87, 1.0] {
        for _ in 0..20 {
            let q: Vec<f64> = lo.iter().zip(&hi).map(|(l, h)| rng.random_range(*l..*h)).collect();
            let (f0, j) = mpao::planners::holding_constraint(kin, &base, &art, &q, s);
            // log is not smooth at a half turn.
            if f0.fixed_rows::<3>(3).norm() > 2.8 {
                continue;
            }
            let h = 1e-6;
            for k in 0..kin.dof() {
                let (mut a, mut b) = (q.clone(), q.clone());
                a[k] -= h;
                b[k] += h;
                let fd = (f(&b, s) - f(&a, s)) / (2.0 * h);
                let err = (fd - j.column(k)).norm();
                assert!(err < 1e-6 * (1.0 + fd.norm()), "s {s}, joint {k}: {fd:?} vs {:?}", j.column(k));
            }
            let (a, b) = ((s - 1e-4f64).max(0.0), (s + 1e-4f64).min(1.0));
            let fd = (f(&q, b) - f(&q, a)) / (b - a);
            let n = kin.dof();
            let err = (fd - j.column(n)).norm();
            assert!(err < 1e-4 * (1.0 + fd.norm()), "s {s}, opening column: {fd:?} vs {:?}", j.column(n));
            checked += 1;
        }
    }
    assert!(checked >= 60, "only {checked} states away from a half turn");
}
