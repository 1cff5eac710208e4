//! Robot-core speed: FK of all links, Jacobian, warm-started waypoint IK, cold IK with restarts.
//! Targets (2-core dev machine): FK <= 1 us; warm waypoint IK median <= 10 us; cold IK mean
//! <= 200 us at >= 99.5 % success. The success rate is printed beside the timing.

use criterion::{Criterion, criterion_group, criterion_main};
use mpao::io::robot::{RobotSource, load_robot};
use mpao::math::Pose;
use mpao::robot::ik::{IkOptions, IkWorkspace, random_configuration, solve_in, solve_with_restarts};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let (r, _) = load_robot(&RobotSource::default()).unwrap();
    let kin = &r.kin;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let qs: Vec<Vec<f64>> = (0..1000).map(|_| random_configuration(kin, &mut rng)).collect();

    let mut poses = Vec::with_capacity(32);
    let mut i = 0;
    c.bench_function("fk_all_links", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            kin.fk_all_into(black_box(&qs[i]), &mut poses);
            black_box(poses[poses.len() - 1]);
        })
    });
    c.bench_function("fk_tip", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(kin.fk_tip(black_box(&qs[i])))
        })
    });
    let mut jac = nalgebra::Matrix6xX::zeros(kin.dof());
    c.bench_function("fk_and_jacobian", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(kin.fk_jacobian(black_box(&qs[i]), &mut jac))
        })
    });

    // Warm start: the seed is the target configuration perturbed so the tip is ~1 cm away, like
    // consecutive waypoints of SeqIK.
    let opts = IkOptions::default();
    let warm: Vec<(Vec<f64>, Pose)> = qs
        .iter()
        .map(|q| {
            let mut s = q.clone();
            for v in &mut s {
                *v += rng.random_range(-0.015..0.015);
            }
            kin.clamp(&mut s);
            (s, kin.fk_tip(q))
        })
        .collect();
    let mut ws = IkWorkspace::new(kin.dof());
    c.bench_function("ik_warm_waypoint", |b| {
        b.iter(|| {
            i = (i + 1) % warm.len();
            black_box(solve_in(kin, &warm[i].1, &warm[i].0, &opts, &mut ws))
        })
    });

    let targets: Vec<Pose> = qs.iter().map(|q| kin.fk_tip(q)).collect();
    let mut ok = 0usize;
    let mut n = 0usize;
    c.bench_function("ik_cold_with_restarts", |b| {
        b.iter(|| {
            i = (i + 1) % targets.len();
            let s = solve_with_restarts(kin, &targets[i], &r.home, &IkOptions { seed: i as u64, ..opts.clone() });
            ok += s.converged as usize;
            n += 1;
            black_box(s)
        })
    });
    println!("ik_cold_with_restarts: {ok}/{n} converged ({:.2} %)", 100.0 * ok as f64 / n.max(1) as f64);
}

criterion_group!(kinematics, benches);
criterion_main!(kinematics);
