//! Per base of one object's grid: is every SeqIK target reachable on its own (cold IK with
//! random restarts, joint limits), and does SeqIK from the arm configurations get through?
//! Separates what the workspace forbids from what the decoder misses.
//! Run: cargo run --release --example reachability SCENE.obj OBJECT.json [SUBSTEPS [GRID_OFFSET]]

use mpao::candidates::{ArmConfigs, GridSpec};
use mpao::feasibility::{CheckOptions, Checker, FailureReason};
use mpao::io::robot::panda_robots;
use mpao::robot::ik::{IkOptions, IkWorkspace, solve_with_restarts};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (scene, _) = mpao::io::scene_mesh::load_scene(args[1].as_ref(), mpao::io::scene_mesh::Up::Z).unwrap();
    let obj = mpao::io::object::load_object(args[2].as_ref()).unwrap();
    let k: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    // Optional: the grid's first-row offset (m), to see what standing closer would reach.
    let grid = match args.get(4).and_then(|s| s.parse().ok()) {
        Some(offset) => GridSpec { offset, lid_offset: Some(offset), ..GridSpec::default() },
        None => GridSpec::default(),
    };
    let arms = ArmConfigs::embedded().configs;
    let robots = panda_robots(&grid.heights).unwrap();
    let opts = CheckOptions { substeps: k, ..CheckOptions::default() };
    let c = Checker::new(&obj, &scene, &robots, &arms, &grid, opts).unwrap();
    let cold = IkOptions { restarts: 30, max_iterations: 200, ..IkOptions::default() };
    let mut ws = IkWorkspace::new(7);
    let (mut grasp, mut all, mut through, mut through_where_all, mut placed) = (0, 0, 0, 0, 0);
    let mut w0_only = 0;
    let mut per_target = vec![0usize; 0];
    for (h, rh) in robots.iter().enumerate() {
        for row in 0..grid.rows {
            for col in 0..grid.cols {
                let base = grid.base_pose(&obj, row, col);
                if c.place_base(h, &base).is_err() {
                    continue;
                }
                placed += 1;
                let kin = &rh.robot.kin;
                let inv = base.inverse();
                let reach: Vec<bool> = c
                    .targets
                    .iter()
                    .map(|t| solve_with_restarts(kin, &(inv * t), &rh.robot.home, &cold).converged)
                    .collect();
                per_target.resize(reach.len(), 0);
                for (n, &r) in per_target.iter_mut().zip(&reach) {
                    *n += usize::from(r);
                }
                grasp += usize::from(reach[0]);
                let every = reach.iter().all(|&r| r);
                if every {
                    println!("all reachable: height {h} row {row} col {col}");
                }
                all += usize::from(every);
                let mut any = false;
                let mut first_ok = false;
                for arm in &arms {
                    match c.seq_ik(h, &base, arm, &mut ws) {
                        Ok(_) => any = true,
                        Err((f, _)) => {
                            if f.reason() == FailureReason::IkFailed
                                && !matches!(f, mpao::feasibility::Failure::IkFailed { waypoint: 0, .. })
                            {
                                first_ok = true;
                            }
                        }
                    }
                }
                through += usize::from(any);
                through_where_all += usize::from(any && every);
                w0_only += usize::from(every && !any && !first_ok);
            }
        }
    }
    println!(
        "bases placed {placed}, grasp reachable {grasp}, all targets reachable {all}, SeqIK through (any arm) {through} ({through_where_all} of them where all reachable)"
    );
    println!("all reachable but every arm fails at the grasp: {w0_only}");
    println!("bases reaching each target on its own: {per_target:?}");
}
