//! `mpao robot`: description, FK and IK of the embedded Panda or any URDF.

use mpao::io::robot::{RobotSource, load_robot};
use mpao::math::{Pose, matrix_row_major, pose_distance, quat_xyzw};
use mpao::robot::Robot;
use mpao::robot::ik::{IkOptions, solve_with_restarts};
use mpao::{Error, Result, panda};
use serde_json::json;

pub enum Config {
    Info {
        source: RobotSource,
        json: bool,
    },
    /// FK of each (label, configuration), at `frame` (default: the tip).
    Fk {
        source: RobotSource,
        configs: Vec<(String, Vec<f64>)>,
        frame: Option<String>,
        json: bool,
    },
    Ik {
        source: RobotSource,
        target: Pose,
        seed_q: Option<Vec<f64>>,
        opts: IkOptions,
        json: bool,
    },
    Urdf {
        base_height: f64,
    },
}

fn check_q(robot: &Robot, q: &[f64], what: &str) -> Result<()> {
    if q.len() != robot.kin.dof() {
        let names: Vec<_> = robot.kin.joints().iter().map(|j| j.name.as_str()).collect();
        return Err(Error::usage(format!(
            "{what}: {} values given, the chain has {} joints ({})",
            q.len(),
            robot.kin.dof(),
            names.join(", ")
        )));
    }
    Ok(())
}

fn load(source: &RobotSource) -> Result<Robot> {
    let (robot, warnings) = load_robot(source)?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    Ok(robot)
}

pub fn run(c: &Config) -> Result<i32> {
    match c {
        Config::Info { source, json } => {
            let r = load(source)?;
            if *json {
                println!("{}", serde_json::to_string_pretty(&robot_info(&r)).expect("json"));
            } else {
                print_info(&r);
            }
            Ok(0)
        }
        Config::Fk { source, configs, frame, json } => {
            let r = load(source)?;
            let frame_name = frame.clone().unwrap_or_else(|| r.kin.tip_name().to_string());
            let fi = r.kin.frame_index(&frame_name).ok_or_else(|| {
                Error::usage(format!("--frame '{frame_name}' is not a link below base '{}'", r.kin.base_name()))
            })?;
            for (what, q) in configs {
                check_q(&r, q, what)?;
                if !r.kin.within_limits(q) {
                    eprintln!("warning: {what}: configuration is outside the joint limits");
                }
                let t = r.kin.fk_all(q)[fi];
                let tr = t.translation.vector;
                if *json {
                    let o = json!({
                        "frame": frame_name,
                        "q": q,
                        "matrix": matrix_row_major(&t),
                        "translation": [tr.x, tr.y, tr.z],
                        "quaternion_xyzw": quat_xyzw(&t),
                    });
                    println!("{o}");
                } else {
                    let qq = quat_xyzw(&t);
                    println!(
                        "{frame_name}: xyz = [{:.6}, {:.6}, {:.6}]  quat xyzw = [{:.6}, {:.6}, {:.6}, {:.6}]",
                        tr.x, tr.y, tr.z, qq[0], qq[1], qq[2], qq[3]
                    );
                }
            }
            Ok(0)
        }
        Config::Ik { source, target, seed_q, opts, json } => {
            let r = load(source)?;
            let goal = *target;
            let start = match seed_q {
                Some(q) => {
                    check_q(&r, q, "--seed-q")?;
                    q.clone()
                }
                None => r.home.clone(),
            };
            let t0 = std::time::Instant::now();
            let sol = solve_with_restarts(&r.kin, &goal, &start, opts);
            let dt = t0.elapsed();
            let reached = r.kin.fk_tip(&sol.q);
            let (pe, re) = pose_distance(&reached, &goal);
            let seed = opts.seed;
            if *json {
                let o = json!({
                    "frame": r.kin.tip_name(),
                    "converged": sol.converged,
                    "q": sol.q,
                    "joints": r.kin.joints().iter().map(|j| j.name.clone()).collect::<Vec<_>>(),
                    "position_error": pe,
                    "rotation_error": re,
                    "iterations": sol.iterations,
                    "attempts": sol.attempts,
                    "seed": seed,
                    "time_us": dt.as_secs_f64() * 1e6,
                });
                println!("{o}");
            } else {
                let qs: Vec<String> = sol.q.iter().map(|v| format!("{v:.6}")).collect();
                if sol.converged {
                    println!("converged: q = {}", qs.join(","));
                } else {
                    println!("no solution within tolerance; best q = {}", qs.join(","));
                }
                println!(
                    "residual: {:.3e} m, {:.3e} rad; {} iterations over {} attempts (seed {seed}); {:.0} us",
                    pe,
                    re,
                    sol.iterations,
                    sol.attempts,
                    dt.as_secs_f64() * 1e6
                );
            }
            Ok(if sol.converged { 0 } else { 3 })
        }
        Config::Urdf { base_height } => {
            panda::check_mount_height(*base_height)?;
            print!("{}", panda::urdf(*base_height));
            Ok(0)
        }
    }
}

fn robot_info(r: &Robot) -> serde_json::Value {
    let kin = &r.kin;
    let frames: Vec<_> = kin.frame_names().collect();
    let shapes: Vec<_> = r
        .collision
        .frames
        .iter()
        .enumerate()
        .flat_map(|(i, shapes)| {
            let frame = frames[i];
            shapes.iter().map(move |s| {
                let t = s.origin.translation.vector;
                let mut o = json!({"frame": frame, "shape": s.shape.kind(), "origin_xyz": [t.x, t.y, t.z], "origin_quaternion_xyzw": quat_xyzw(&s.origin)});
                match &s.shape {
                    mpao::geometry::Shape::Sphere { radius } => o["radius"] = json!(radius),
                    mpao::geometry::Shape::Capsule { a, b, radius } => {
                        o["radius"] = json!(radius);
                        o["a"] = json!([a.x, a.y, a.z]);
                        o["b"] = json!([b.x, b.y, b.z]);
                    }
                    mpao::geometry::Shape::Cuboid { half_extents: h } => o["half_extents"] = json!([h.x, h.y, h.z]),
                    mpao::geometry::Shape::Cylinder { radius, half_length } => {
                        o["radius"] = json!(radius);
                        o["length"] = json!(2.0 * half_length);
                    }
                    mpao::geometry::Shape::Mesh { mesh, source } => {
                        o["file"] = json!(source);
                        o["triangles"] = json!(mesh.num_triangles());
                    }
                }
                o
            })
        })
        .collect();
    json!({
        "name": r.model.name,
        "base": kin.base_name(),
        "tip": kin.tip_name(),
        "dof": kin.dof(),
        "joints": kin.joints().iter().map(|j| json!({"name": j.name, "type": j.kind.name(), "lower": j.lower, "upper": j.upper})).collect::<Vec<_>>(),
        "home": r.home,
        "links": r.model.links.iter().map(|l| l.name.clone()).collect::<Vec<_>>(),
        "frames": frames,
        "collision_shapes": shapes,
        "self_collision_pairs": r.collision.self_pairs.len(),
        "excluded_pairs": r.collision.excluded.iter().map(|e| json!([frames[e.a], frames[e.b], e.reason])).collect::<Vec<_>>(),
    })
}

fn print_info(r: &Robot) {
    let kin = &r.kin;
    println!("robot '{}': chain {} -> {}, {} joints", r.model.name, kin.base_name(), kin.tip_name(), kin.dof());
    println!("{:<4} {:<24} {:<11} {:>10} {:>10}", "#", "joint", "type", "lower", "upper");
    for (i, j) in kin.joints().iter().enumerate() {
        println!("{:<4} {:<24} {:<11} {:>10.4} {:>10.4}", i, j.name, j.kind.name(), j.lower, j.upper);
    }
    let home: Vec<String> = r.home.iter().map(|v| format!("{v:.4}")).collect();
    println!("home: {}", home.join(","));
    println!("frames ({}): {}", kin.frame_names().count(), kin.frame_names().collect::<Vec<_>>().join(", "));
    let frames: Vec<_> = kin.frame_names().collect();
    println!("collision shapes: {}", r.collision.num_shapes());
    for (i, shapes) in r.collision.frames.iter().enumerate() {
        if !shapes.is_empty() {
            let kinds: Vec<_> = shapes.iter().map(|s| s.shape.kind()).collect();
            println!("  {:<22} {}", frames[i], kinds.join(", "));
        }
    }
    println!("self-collision: {} pairs checked, {} excluded", r.collision.self_pairs.len(), r.collision.excluded.len());
    for e in &r.collision.excluded {
        println!("  {:<22} {:<22} {}", frames[e.a], frames[e.b], e.reason);
    }
}
