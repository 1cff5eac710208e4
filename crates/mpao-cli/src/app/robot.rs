//! `mpao robot`: description, FK and IK of the embedded Panda or any URDF.

use clap::Subcommand;
use mpao::Exit;
use mpao::args::{Floats, RobotFileArgs, parse_floats, positive};
use mpao::io::robot::{CollisionGeometry, RobotSource, load_robot};
use mpao::math::{Pose, matrix_row_major, pose_distance, pose_from_xyz_quat, quat_xyzw};
use mpao::robot::Robot;
use mpao::robot::ik::{IkOptions, solve_with_restarts};
use mpao::robot::panda;
use mpao::{Error, Result};
use serde_json::json;
use std::path::PathBuf;

/// The robot of a `robot` command: its files and the column height.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct RobotArgs {
    #[command(flatten)]
    pub files: RobotFileArgs,
    /// Column height of the embedded Panda in metres (default 0.5); a URDF robot's root is
    /// raised this high (default: as its file says).
    #[arg(long, allow_hyphen_values = true, value_parser = mpao::args::finite)]
    pub base_height: Option<f64>,
}

impl RobotArgs {
    /// The robot's source; a column height out of the robot's range is a command-line mistake.
    fn source(&self, tip: Option<&str>) -> Result<RobotSource> {
        if let Some(h) = self.base_height {
            let ok = match self.files.urdf {
                None => panda::check_mount_height(h),
                Some(_) => mpao::io::robot::check_urdf_mount_height(h),
            };
            ok.map_err(|e| Error::flag(e.to_string()))?;
        }
        Ok(RobotSource {
            base_height: self.base_height,
            tip: tip.map(str::to_string),
            visual_meshes: false,
            collision: CollisionGeometry::Capsules,
            ..self.files.source()
        })
    }
}

#[derive(Subcommand, Debug)]
pub enum RobotCommand {
    /// Joints in chain order with limits, links, frames and collision primitives.
    Info {
        #[command(flatten)]
        robot: RobotArgs,
        /// Tip frame of the chain (default: the robot's tool frame).
        #[arg(long)]
        tip: Option<String>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Forward kinematics of one or many configurations.
    Fk {
        #[command(flatten)]
        robot: RobotArgs,
        /// Joint values in chain order (see `robot info`), comma-separated, radians / metres.
        #[arg(long, allow_hyphen_values = true, conflicts_with = "q_file", required_unless_present = "q_file")]
        q: Option<Floats>,
        /// File with one comma-separated configuration per line (# comments allowed).
        #[arg(long)]
        q_file: Option<PathBuf>,
        /// Frame to report (default: the tip).
        #[arg(long)]
        frame: Option<String>,
        /// Tip frame of the chain (default: the robot's tool frame).
        #[arg(long)]
        tip: Option<String>,
        /// One JSON object per configuration, one per line.
        #[arg(long)]
        json: bool,
    },
    /// Inverse kinematics for a 6-D target pose.
    Ik {
        #[command(flatten)]
        robot: RobotArgs,
        /// Target pose x,y,z,qx,qy,qz,qw in the base frame (m; unit quaternion).
        #[arg(long, allow_hyphen_values = true)]
        target: Floats,
        /// Frame to place at the target (default: the tip).
        #[arg(long)]
        frame: Option<String>,
        /// Initial configuration (default: the robot's home / ready pose).
        #[arg(long, allow_hyphen_values = true)]
        seed_q: Option<Floats>,
        /// Random restarts after the seed fails.
        #[arg(long, default_value_t = IkOptions::default().restarts)]
        restarts: usize,
        /// Seed of the random restarts.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Position tolerance (m).
        #[arg(long, default_value_t = IkOptions::default().tol_position, value_parser = positive)]
        tol_pos: f64,
        /// Orientation tolerance (rad).
        #[arg(long, default_value_t = IkOptions::default().tol_rotation, value_parser = positive)]
        tol_rot: f64,
        /// Iteration cap per attempt.
        #[arg(long, default_value_t = IkOptions::default().max_iterations)]
        max_iters: usize,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Print the embedded Panda's URDF for a column height.
    Urdf {
        /// Column height (m).
        #[arg(long, default_value_t = panda::DEFAULT_MOUNT_HEIGHT, value_parser = mpao::args::finite)]
        base_height: f64,
    },
}

impl RobotCommand {
    pub fn config(self) -> Result<Config> {
        Ok(match self {
            RobotCommand::Info { robot, tip, json } => Config::Info { source: robot.source(tip.as_deref())?, json },
            RobotCommand::Fk { robot, q, q_file, frame, tip, json } => {
                let configs = match (q, q_file) {
                    (Some(q), _) => vec![("--q".to_string(), q.0)],
                    (None, Some(f)) => read_q_file(&f)?,
                    (None, None) => return Err(Error::flag("give --q or --q-file")),
                };
                Config::Fk { source: robot.source(tip.as_deref())?, configs, frame, json }
            }
            RobotCommand::Ik { robot, target, frame, seed_q, restarts, seed, tol_pos, tol_rot, max_iters, json } => {
                let v = target.0;
                if v.len() != 7 {
                    return Err(Error::flag(format!(
                        "--target: expected x,y,z,qx,qy,qz,qw (7 values), got {}",
                        v.len()
                    )));
                }
                let target = pose_from_xyz_quat([v[0], v[1], v[2]], [v[3], v[4], v[5], v[6]])
                    .ok_or_else(|| Error::flag("--target: the quaternion must be non-zero"))?;
                let opts = IkOptions {
                    tol_position: tol_pos,
                    tol_rotation: tol_rot,
                    max_iterations: max_iters,
                    restarts,
                    seed,
                    ..Default::default()
                };
                let source = robot.source(frame.as_deref())?;
                Config::Ik { source, target, seed_q: seed_q.map(|s| s.0), opts, json }
            }
            RobotCommand::Urdf { base_height } => Config::Urdf { base_height },
        })
    }
}

/// One configuration per line, `#` comments; each named by its file and line.
fn read_q_file(f: &std::path::Path) -> Result<Vec<(String, Vec<f64>)>> {
    let text = std::fs::read_to_string(f).map_err(|e| Error::io(f, e))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let q = parse_floats(line).map_err(|e| Error::invalid(f, format!("line {}", i + 1), e))?;
        out.push((format!("{}: line {}", f.display(), i + 1), q));
    }
    Ok(out)
}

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
        return Err(Error::mismatch(format!(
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

pub fn run(c: &Config) -> Result<Exit> {
    match c {
        Config::Info { source, json } => {
            let r = load(source)?;
            if *json {
                println!("{}", serde_json::to_string_pretty(&robot_info(&r)).expect("json"));
            } else {
                print_info(&r);
            }
            Ok(Exit::Ok)
        }
        Config::Fk { source, configs, frame, json } => {
            let r = load(source)?;
            let frame_name = frame.clone().unwrap_or_else(|| r.kin.tip_name().to_string());
            let fi = r.kin.frame_index(&frame_name).ok_or_else(|| {
                Error::mismatch(format!("--frame '{frame_name}' is not a link below base '{}'", r.kin.base_name()))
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
            Ok(Exit::Ok)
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
            Ok(if sol.converged { Exit::Ok } else { Exit::NoSolution })
        }
        Config::Urdf { base_height } => {
            panda::check_mount_height(*base_height)?;
            print!("{}", panda::urdf(*base_height));
            Ok(Exit::Ok)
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
