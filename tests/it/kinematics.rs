//! Kinematics and IK of the shipped Panda against an independent evaluation of Franka's
//! published modified-DH table, finite differences, and round trips.

use mpao::io::robot::{RobotSource, load_robot};
use mpao::math::{Pose, pose_distance};
use mpao::robot::Robot;
use mpao::robot::ik::{IkOptions, random_configuration, seq_ik, solve, solve_with_restarts};
use nalgebra::{Matrix4, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn panda(h: f64) -> Robot {
    load_robot(&RobotSource { base_height: Some(h), ..Default::default() }).unwrap().0
}

/// Craig's modified DH: T = Rx(alpha) Tx(a) Rz(theta) Tz(d), as plain 4x4 matrices. The table is
/// Franka's published one, written here again on purpose (not imported from the crate).
fn dh_fk(q: &[f64], column: f64) -> Matrix4<f64> {
    use std::f64::consts::FRAC_PI_2 as H;
    let table = [
        (0.0, 0.333, 0.0),
        (0.0, 0.0, -H),
        (0.0, 0.316, H),
        (0.0825, 0.0, H),
        (-0.0825, 0.384, -H),
        (0.0, 0.0, H),
        (0.088, 0.0, H),
        (0.0, 0.107, 0.0), // flange
    ];
    let mut t = Matrix4::identity();
    t[(2, 3)] = column;
    for (i, &(a, d, alpha)) in table.iter().enumerate() {
        let theta = if i < 7 { q[i] } else { 0.0 };
        let (ct, st, ca, sa) = (theta.cos(), theta.sin(), alpha.cos(), alpha.sin());
        #[rustfmt::skip]
        let m = Matrix4::new(
            ct,      -st,      0.0,  a,
            st * ca, ct * ca, -sa,  -d * sa,
            st * sa, ct * sa,  ca,   d * ca,
            0.0,     0.0,      0.0,  1.0,
        );
        t *= m;
    }
    // Hand: -pi/4 about z; TCP 0.1034 m along the hand's z.
    let (c, s) = ((-std::f64::consts::FRAC_PI_4).cos(), (-std::f64::consts::FRAC_PI_4).sin());
    #[rustfmt::skip]
    let hand = Matrix4::new(
        c, -s, 0.0, 0.0,
        s,  c, 0.0, 0.0,
        0.0, 0.0, 1.0, 0.1034,
        0.0, 0.0, 0.0, 1.0,
    );
    t * hand
}

fn random_qs(r: &Robot, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| random_configuration(&r.kin, &mut rng)).collect()
}

#[test]
fn fk_matches_independent_dh_table() {
    for h in [0.25, 0.5, 1.0, 1.5] {
        let r = panda(h);
        assert_eq!(r.kin.tip_name(), "panda_hand_tcp");
        for q in random_qs(&r, 500, 1) {
            let ours = r.kin.fk_tip(&q).to_homogeneous();
            let theirs = dh_fk(&q, h);
            let dp = (ours.fixed_view::<3, 1>(0, 3) - theirs.fixed_view::<3, 1>(0, 3)).norm();
            // Rotation entries differ by about the angle between the frames.
            let dr = (ours.fixed_view::<3, 3>(0, 0) - theirs.fixed_view::<3, 3>(0, 0)).abs().max();
            assert!(dp < 1e-9 && dr < 1e-9, "h={h} q={q:?}: {dp:e} m, {dr:e} rad");
            // The all-links FK agrees with the tip-only path.
            let all = r.kin.fk_all(&q);
            let tip = all[r.kin.frame_index("panda_hand_tcp").unwrap()];
            let (a, b) = pose_distance(&tip, &r.kin.fk_tip(&q));
            assert!(a < 1e-12 && b < 1e-9);
        }
    }
}

#[test]
fn ready_pose_matches_franka_home() {
    // Franka's documented ready pose puts the TCP about 0.307 m in front, 0.487 m above link0,
    // pointing straight down.
    let r = panda(0.5);
    let t = r.kin.fk_tip(&r.home);
    let p = t.translation.vector - Vector3::new(0.0, 0.0, 0.5);
    assert!((p.x - 0.3069).abs() < 5e-4 && p.y.abs() < 1e-9 && (p.z - 0.4869).abs() < 5e-4, "{p:?}");
    let down = t.rotation * Vector3::z();
    assert!((down + Vector3::z()).norm() < 1e-9);
}

#[test]
fn jacobian_matches_finite_differences() {
    let r = panda(0.5);
    let eps = 1e-6;
    for q in random_qs(&r, 100, 2) {
        let j = r.kin.jacobian(&q);
        let t0 = r.kin.fk_tip(&q);
        for c in 0..7 {
            let mut qp = q.clone();
            qp[c] += eps;
            let mut qm = q.clone();
            qm[c] -= eps;
            let (tp, tm) = (r.kin.fk_tip(&qp), r.kin.fk_tip(&qm));
            let dv = (tp.translation.vector - tm.translation.vector) / (2.0 * eps);
            let dw = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * eps);
            for k in 0..3 {
                assert!((j[(k, c)] - dv[k]).abs() < 1e-6, "linear {k},{c}: {} vs {}", j[(k, c)], dv[k]);
                assert!((j[(k + 3, c)] - dw[k]).abs() < 1e-6, "angular {k},{c}: {} vs {}", j[(k + 3, c)], dw[k]);
            }
        }
        let _ = t0;
    }
}

#[test]
fn cold_ik_reaches_995_percent_of_random_targets() {
    let r = panda(0.5);
    let opts = IkOptions::default();
    let qs = random_qs(&r, 1000, 3);
    let mut ok = 0;
    for (i, q) in qs.iter().enumerate() {
        let target = r.kin.fk_tip(q);
        let sol = solve_with_restarts(&r.kin, &target, &r.home, &IkOptions { seed: i as u64, ..opts.clone() });
        if sol.converged {
            let (dp, dr) = pose_distance(&r.kin.fk_tip(&sol.q), &target);
            assert!(dp <= opts.tol_position + 1e-12 && dr <= opts.tol_rotation + 1e-12);
            assert!(r.kin.within_limits(&sol.q));
            ok += 1;
        }
    }
    assert!(ok >= 995, "cold IK succeeded on {ok}/1000");
}

#[test]
fn ik_is_deterministic_for_a_seed() {
    let r = panda(0.5);
    let q = random_qs(&r, 1, 9).remove(0);
    let target = r.kin.fk_tip(&q);
    let opts = IkOptions { seed: 42, ..Default::default() };
    let a = solve_with_restarts(&r.kin, &target, &r.home, &opts);
    let b = solve_with_restarts(&r.kin, &target, &r.home, &opts);
    assert_eq!(a, b);
}

#[test]
fn warm_ik_converges_from_nearby_configurations() {
    let r = panda(0.5);
    let opts = IkOptions::default();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut tried = 0;
    for q in random_qs(&r, 3000, 5) {
        // A seed configuration whose tip is within 2 cm / 0.1 rad of the target.
        let mut seed = q.clone();
        for v in &mut seed {
            *v += rng.random_range(-0.03..0.03);
        }
        r.kin.clamp(&mut seed);
        let target = r.kin.fk_tip(&q);
        let (dp, dr) = pose_distance(&r.kin.fk_tip(&seed), &target);
        if dp > 0.02 || dr > 0.1 {
            continue;
        }
        tried += 1;
        let sol = solve(&r.kin, &target, &seed, &opts);
        assert!(sol.converged, "warm start {dp:.3} m / {dr:.3} rad away did not converge: {sol:?}");
        assert!(sol.iterations <= 20, "{} iterations", sol.iterations);
    }
    assert!(tried > 1000, "only {tried} seeds were close enough");
}

fn arc(r: &Robot) -> (Vec<f64>, Vec<Pose>) {
    // A handle-like arc: 10 poses on a quarter circle of radius 0.35 m about a vertical axis,
    // the gripper turning with it (a cabinet door opening).
    let start = r.home.clone();
    let t0 = r.kin.fk_tip(&start);
    let axis_point = t0.translation.vector + Vector3::new(0.0, 0.35, 0.0);
    let poses = (1..=10)
        .map(|k| {
            let a = (k as f64 / 10.0) * std::f64::consts::FRAC_PI_2 * 0.5;
            let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a);
            let p = axis_point + rot * (t0.translation.vector - axis_point);
            Pose::from_parts(Translation3::from(p), rot * t0.rotation)
        })
        .collect();
    (start, poses)
}

#[test]
fn seq_ik_follows_an_arc_deterministically() {
    let r = panda(0.5);
    let (start, poses) = arc(&r);
    let opts = IkOptions::default();
    let a = seq_ik(&r.kin, &start, &poses, &opts);
    assert!(a.succeeded(), "{:?}", a.first_failure);
    assert_eq!(a.solutions.len(), 10);
    for (q, target) in a.solutions.iter().zip(&poses) {
        let (dp, dr) = pose_distance(&r.kin.fk_tip(q), target);
        assert!(dp <= opts.tol_position && dr <= opts.tol_rotation);
    }
    // Warm starts keep consecutive solutions close (no branch jumps).
    for w in a.solutions.windows(2) {
        let jump = w[0].iter().zip(&w[1]).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(jump < 0.5, "joint jump {jump}");
    }
    let b = seq_ik(&r.kin, &start, &poses, &opts);
    assert_eq!(a, b);
}

#[test]
fn seq_ik_reports_the_first_unreachable_waypoint() {
    let r = panda(0.5);
    let (start, mut poses) = arc(&r);
    poses[4] = Pose::from_parts(Translation3::new(3.0, 0.0, 0.5), poses[4].rotation);
    let res = seq_ik(&r.kin, &start, &poses, &IkOptions::default());
    assert_eq!(res.first_failure, Some(4));
    assert_eq!(res.waypoints.len(), 5);
    assert!(!res.waypoints[4].converged && res.waypoints[4].position_error > 1.0);
}

#[test]
fn ready_pose_is_free_of_self_collision() {
    use mpao::collide::ParryModel;
    let r = panda(0.5);
    let pm = ParryModel::new(&r.collision);
    let hits = pm.self_collisions(&r.collision, &r.kin.fk_all(&r.home));
    let names: Vec<_> = r.kin.frame_names().collect();
    let named: Vec<_> = hits.iter().map(|&(a, b)| (names[a], names[b])).collect();
    assert!(named.is_empty(), "{named:?}");
}

/// The reach bound against Franka's DH table, written out here: the shoulder is where joints 1
/// and 2 meet (0.333 m above the mount), the wrist on joint 7's axis, and the chain between them
/// is the two arm links with their 0.0825 m offsets plus the 0.088 m wrist offset.
#[test]
fn reach_bound_matches_the_dh_table_and_holds_everywhere() {
    let h = 0.5;
    let r = panda(h);
    let reach = r.kin.reach().expect("the Panda is all revolute");
    let expected = (0.316f64.hypot(0.0825)) + (0.384f64.hypot(0.0825)) + 0.088;
    assert!((reach.length - expected).abs() < 1e-4, "length {} vs the DH table's {expected}", reach.length);
    let s = reach.shoulder;
    assert!(s.x.abs() < 1e-6 && s.y.abs() < 1e-6 && (s.z - (h + 0.333)).abs() < 1e-6, "shoulder {s:?}");
    // Any configuration, limits ignored (the bound does not use them), by the independent FK.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut longest = 0.0f64;
    for _ in 0..20000 {
        let q: Vec<f64> = (0..7).map(|_| rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)).collect();
        let tip = dh_fk(&q, h);
        let w = tip * reach.wrist.to_homogeneous();
        let d = (Vector3::new(w.x, w.y, w.z) - s.coords).norm();
        assert!(d <= reach.length + 1e-12, "wrist {d} m from the shoulder, bound {}", reach.length);
        longest = longest.max(d);
    }
    assert!(longest > reach.length - 0.01, "bound {} far above the longest sampled {longest}", reach.length);
    // Targets just beyond it: cold IK with 50 restarts never converges; their excess is positive.
    let opts = IkOptions::default();
    for (i, q) in random_qs(&r, 200, 5).iter().enumerate() {
        let tip = r.kin.fk_tip(q);
        let dir = (tip * reach.wrist - s).normalize();
        let d = (tip * reach.wrist - s).norm();
        let push = reach.length - d + 1e-3;
        let target = Pose::from_parts(Translation3::from(tip.translation.vector + dir * push), tip.rotation);
        assert!(reach.excess(&target, opts.tol_position, opts.tol_rotation) > 0.0);
        let sol = solve_with_restarts(&r.kin, &target, &r.home, &IkOptions { seed: i as u64, ..opts.clone() });
        assert!(!sol.converged, "converged on a target beyond the bound");
    }
    // Reachable targets are never beyond it.
    for q in random_qs(&r, 2000, 6) {
        assert!(reach.excess(&r.kin.fk_tip(&q), opts.tol_position, opts.tol_rotation) < 0.0);
    }
}
