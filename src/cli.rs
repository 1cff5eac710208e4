//! Command-line interface: flags → config structs → library calls → human or JSON output.
//! Owns exit codes: 0 ok, 1 bad input or files, 2 usage (clap), 3 no solution (IK).

use clap::{Args, Parser, Subcommand};
use mpao::io::robot::{RobotSource, load_robot};
use mpao::math::{matrix_row_major, pose_distance, pose_from_xyz_quat, quat_xyzw};
use mpao::robot::Robot;
use mpao::robot::ik::{IkOptions, solve_with_restarts};
use mpao::{Error, Result, panda};
use serde_json::json;
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "mpao",
    version,
    about = "Motion plans for articulating everyday objects: Franka Panda SeqIK, feasibility labels and Rerun recordings"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Robot description, kinematics and IK debugging commands.
    Robot {
        #[command(subcommand)]
        command: RobotCommand,
    },
    /// The demo: one object of each articulation type from the embedded dataset, labeled and
    /// inspected, in one recording (recordings/demo.rrd).
    Demo {
        #[arg(short, long, default_value = "recordings/demo.rrd")]
        out: PathBuf,
    },
    /// A Rerun recording of one object: scene, object, quality report, heat maps of all
    /// candidates and an animated plan (the chosen candidate, or the best).
    Inspect {
        #[arg(long)]
        scene: PathBuf,
        #[arg(long)]
        object: PathBuf,
        /// Candidate to animate (default: the first feasible, else the failure nearest to success).
        #[arg(long, conflicts_with = "best")]
        candidate: Option<usize>,
        /// Animate the best candidate (the default).
        #[arg(long)]
        best: bool,
        /// Colour the base-grid tiles for this column-height index and arm configuration,
        /// e.g. 1,4 (default: the plan's).
        #[arg(long, value_name = "HEIGHT,ARM")]
        tiles: Option<String>,
        #[arg(short, long)]
        out: PathBuf,
        #[command(flatten)]
        decode: DecodeArgs,
    },
    /// Recordings of failure cases of a dataset split for review, with an index.
    Failures {
        #[arg(long)]
        dataset: PathBuf,
        #[arg(long, default_value = "all")]
        split: String,
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        decode: DecodeArgs,
    },
    /// Annotation quality checks of one object in its scene.
    Check {
        /// Scene mesh (OBJ, STL, GLB/glTF).
        #[arg(long)]
        scene: PathBuf,
        /// Object JSON (mpao.object v1).
        #[arg(long)]
        object: PathBuf,
        /// Up axis of the scene file (y for HM3D / Habitat / glTF sources).
        #[arg(long, default_value = "z")]
        up: mpao::io::scene_mesh::Up,
        #[arg(long)]
        json: bool,
    },
    /// Ground-truth labels of all 7040 candidates of one object, or of a dataset split.
    Label {
        #[arg(long, required_unless_present = "dataset")]
        scene: Option<PathBuf>,
        #[arg(long, required_unless_present = "dataset")]
        object: Option<PathBuf>,
        /// Dataset folder (or its dataset.json): label every object of --split into --out DIR.
        #[arg(long, conflicts_with_all = ["scene", "object"])]
        dataset: Option<PathBuf>,
        #[arg(long, default_value = "all")]
        split: String,
        /// Work on part i of n (1-based), for cluster job arrays.
        #[arg(long)]
        shard: Option<String>,
        /// Labels file (one object) or folder (dataset).
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        threads: Option<usize>,
        #[command(flatten)]
        decode: DecodeArgs,
    },
    /// One candidate decoded in full: base pose, waypoint and interpolated joints, deviations,
    /// collisions.
    Plan {
        #[arg(long)]
        scene: PathBuf,
        #[arg(long)]
        object: PathBuf,
        #[arg(long)]
        candidate: usize,
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        decode: DecodeArgs,
    },
    /// Success rates over Θ per articulation type and failure reason, from a labels folder.
    Stats {
        dir: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// Check that every object of a dataset split has labels in DIR (after sharded runs) and
    /// write DIR/index.json.
    Merge {
        dir: PathBuf,
        #[arg(long)]
        dataset: PathBuf,
        #[arg(long, default_value = "all")]
        split: String,
    },
    /// Choose the arm configurations as in the paper: sample 20 random joint vectors, keep the
    /// 10 with the most SeqIK successes over the split.
    ArmConfigs {
        #[arg(long)]
        dataset: PathBuf,
        #[arg(long, default_value = "train")]
        split: String,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long, default_value_t = 20)]
        samples: usize,
        #[arg(long, default_value_t = 10)]
        keep: usize,
        #[arg(long)]
        out: PathBuf,
    },
    /// Generate a procedural dataset of kitchens and bathrooms.
    Generate {
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 4)]
        scenes: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
}

#[derive(Args, Debug, Clone, Default)]
pub struct RobotArgs {
    /// URDF file (default: the embedded Franka Panda on its column).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// SRDF whose <disable_collisions> pairs are excluded from self-collision.
    #[arg(long)]
    pub srdf: Option<PathBuf>,
    /// Directory searched for package://NAME/... (repeatable; ROS_PACKAGE_PATH is searched after).
    #[arg(long = "package-path", value_name = "DIR")]
    pub package_path: Vec<PathBuf>,
    /// Base link of the chain (default: the URDF's root link).
    #[arg(long)]
    pub base_link: Option<String>,
    /// Column height of the embedded Panda in metres (default 0.5).
    #[arg(long)]
    pub base_height: Option<f64>,
}

impl RobotArgs {
    fn source(&self, tip: Option<&str>) -> RobotSource {
        RobotSource {
            urdf: self.urdf.clone(),
            srdf: self.srdf.clone(),
            package_paths: self.package_path.clone(),
            base_height: self.base_height,
            base_link: self.base_link.clone(),
            tip: tip.map(str::to_string),
            visual_meshes: false,
        }
    }
}

/// How candidates are decoded: scene up axis, arm configurations, tolerances.
#[derive(Args, Debug, Clone)]
pub struct DecodeArgs {
    /// Up axis of the scene file (y for HM3D / Habitat / glTF sources).
    #[arg(long, default_value = "z")]
    pub up: mpao::io::scene_mesh::Up,
    /// Arm configurations file (default: the shipped assets/arm_configs.json).
    #[arg(long)]
    pub arm_configs: Option<PathBuf>,
    #[command(flatten)]
    pub tol: TolArgs,
    /// Base grid: rows (away from the face).
    #[arg(long, default_value_t = 11)]
    pub grid_rows: usize,
    /// Base grid: columns (sideways, centred on the handle).
    #[arg(long, default_value_t = 16)]
    pub grid_cols: usize,
    /// Base grid spacing (m).
    #[arg(long, default_value_t = 0.1)]
    pub grid_spacing: f64,
    /// Distance of the first grid row from the face plane (m).
    #[arg(long, default_value_t = 0.3)]
    pub grid_offset: f64,
    /// Column heights (m), comma-separated.
    #[arg(long, default_value = "0.25,0.5,1.0,1.5")]
    pub heights: String,
    /// Extra base yaw added to facing the object (rad).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub yaw_offset: f64,
}

impl DecodeArgs {
    fn arms(&self) -> Result<Vec<Vec<f64>>> {
        crate::batch::arm_configs(self.arm_configs.as_deref())
    }

    fn grid(&self) -> Result<mpao::candidates::GridSpec> {
        let heights = parse_floats(&self.heights, "--heights")?;
        for &h in &heights {
            panda::check_mount_height(h)?;
        }
        if self.grid_rows == 0 || self.grid_cols == 0 || heights.is_empty() {
            return Err(Error::usage("the base grid needs at least one row, column and height"));
        }
        if !(self.grid_spacing.is_finite() && self.grid_spacing > 0.0)
            || !self.grid_offset.is_finite()
            || !self.yaw_offset.is_finite()
        {
            return Err(Error::usage("--grid-spacing must be positive; --grid-offset and --yaw-offset finite"));
        }
        Ok(mpao::candidates::GridSpec {
            rows: self.grid_rows,
            cols: self.grid_cols,
            spacing: self.grid_spacing,
            offset: self.grid_offset,
            heights,
            yaw_offset: self.yaw_offset,
        })
    }
}

/// Feasibility tolerances (defaults: the paper's).
#[derive(Args, Debug, Clone)]
pub struct TolArgs {
    /// Goal tolerance, translation (m).
    #[arg(long, default_value_t = 0.01)]
    pub goal_tol_m: f64,
    /// Goal tolerance, rotation (rad).
    #[arg(long, default_value_t = 0.01)]
    pub goal_tol_rad: f64,
    /// Path tracking tolerance at every interpolated state, translation (m).
    #[arg(long, default_value_t = 0.01)]
    pub path_tol_m: f64,
    /// Path tracking tolerance at every interpolated state, rotation (rad).
    #[arg(long, default_value_t = 0.01)]
    pub path_tol_rad: f64,
    /// Largest joint step of the interpolation (rad).
    #[arg(long, default_value_t = 0.01)]
    pub max_joint_step: f64,
}

impl TolArgs {
    pub fn options(&self) -> Result<mpao::feasibility::CheckOptions> {
        for (n, v) in [
            ("--goal-tol-m", self.goal_tol_m),
            ("--goal-tol-rad", self.goal_tol_rad),
            ("--path-tol-m", self.path_tol_m),
            ("--path-tol-rad", self.path_tol_rad),
            ("--max-joint-step", self.max_joint_step),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::usage(format!("{n} must be a positive number")));
            }
        }
        Ok(mpao::feasibility::CheckOptions {
            goal_translation: self.goal_tol_m,
            goal_rotation: self.goal_tol_rad,
            path_translation: self.path_tol_m,
            path_rotation: self.path_tol_rad,
            max_joint_step: self.max_joint_step,
            ..Default::default()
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
        #[arg(long)]
        json: bool,
    },
    /// Forward kinematics of one or many configurations.
    Fk {
        #[command(flatten)]
        robot: RobotArgs,
        /// Joint values in chain order (see `robot info`), comma-separated, radians / metres.
        #[arg(long, allow_hyphen_values = true, conflicts_with = "q_file", required_unless_present = "q_file")]
        q: Option<String>,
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
        target: String,
        /// Frame to place at the target (default: the tip).
        #[arg(long)]
        frame: Option<String>,
        /// Initial configuration (default: the robot's home / ready pose).
        #[arg(long, allow_hyphen_values = true)]
        seed_q: Option<String>,
        /// Random restarts after the seed fails.
        #[arg(long, default_value_t = IkOptions::default().restarts)]
        restarts: usize,
        /// Seed of the random restarts.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Position tolerance (m).
        #[arg(long, default_value_t = IkOptions::default().tol_position)]
        tol_pos: f64,
        /// Orientation tolerance (rad).
        #[arg(long, default_value_t = IkOptions::default().tol_rotation)]
        tol_rot: f64,
        /// Iteration cap per attempt.
        #[arg(long, default_value_t = IkOptions::default().max_iterations)]
        max_iters: usize,
        #[arg(long)]
        json: bool,
    },
    /// Print the embedded Panda's URDF for a column height.
    Urdf {
        /// Column height (m).
        #[arg(long, default_value_t = panda::DEFAULT_MOUNT_HEIGHT)]
        base_height: f64,
    },
}

/// Runs a command; Ok(code) is the exit code of a run that completed.
pub fn run(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Robot { command } => robot_command(command),
        Command::Demo { out } => crate::batch::demo(&out),
        Command::Inspect { scene, object, candidate, best: _, tiles, out, decode } => {
            let tiles = match tiles {
                Some(t) => {
                    let v: Vec<usize> = t
                        .split(',')
                        .map(|x| {
                            x.trim()
                                .parse()
                                .map_err(|_| Error::usage(format!("--tiles {t}: expected HEIGHT,ARM indices")))
                        })
                        .collect::<Result<_>>()?;
                    if v.len() != 2 {
                        return Err(Error::usage(format!("--tiles {t}: expected HEIGHT,ARM indices")));
                    }
                    Some((v[0], v[1]))
                }
                None => None,
            };
            crate::batch::inspect(
                &scene,
                &object,
                candidate,
                tiles,
                &out,
                decode.up,
                &decode.arms()?,
                &decode.tol.options()?,
                &decode.grid()?,
            )
        }
        Command::Failures { dataset, split, out, decode } => crate::batch::failures(
            &dataset,
            &split,
            &out,
            decode.up,
            &decode.arms()?,
            &decode.tol.options()?,
            &decode.grid()?,
        ),
        Command::Check { scene, object, up, json } => check(&scene, &object, up, json),
        Command::Generate { out, scenes, seed } => generate(&out, scenes, seed),
        Command::Label { scene, object, dataset, split, shard, out, threads, decode } => {
            if let Some(n) = threads {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n.max(1))
                    .build_global()
                    .map_err(|e| Error::usage(e.to_string()))?;
            }
            let (arms, opts, grid) = (decode.arms()?, decode.tol.options()?, decode.grid()?);
            match dataset {
                Some(d) => {
                    crate::batch::label_dataset(&d, &split, shard.as_deref(), &out, decode.up, &arms, &opts, &grid)
                }
                None => crate::batch::label_one(
                    scene.as_deref().unwrap(),
                    object.as_deref().unwrap(),
                    &out,
                    decode.up,
                    &arms,
                    &opts,
                    &grid,
                ),
            }
        }
        Command::Plan { scene, object, candidate, out, decode } => crate::batch::plan(
            &scene,
            &object,
            candidate,
            &out,
            decode.up,
            &decode.arms()?,
            &decode.tol.options()?,
            &decode.grid()?,
        ),
        Command::Stats { dir, json } => crate::batch::stats(&dir, json),
        Command::Merge { dir, dataset, split } => crate::batch::merge(&dir, &dataset, &split),
        Command::ArmConfigs { dataset, split, seed, samples, keep, out } => {
            crate::batch::choose_arm_configs(&dataset, &split, seed, samples, keep, &out)
        }
    }
}

fn parse_floats(s: &str, what: &str) -> Result<Vec<f64>> {
    s.split(',')
        .map(|t| {
            let t = t.trim();
            match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(Error::usage(format!("{what}: '{t}' is not a finite number"))),
            }
        })
        .collect()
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

fn load(args: &RobotArgs, tip: Option<&str>) -> Result<Robot> {
    let (robot, warnings) = load_robot(&args.source(tip))?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    Ok(robot)
}

fn robot_command(cmd: RobotCommand) -> Result<i32> {
    match cmd {
        RobotCommand::Info { robot, tip, json } => {
            let r = load(&robot, tip.as_deref())?;
            let info = robot_info(&r);
            if json {
                println!("{}", serde_json::to_string_pretty(&info).expect("json"));
            } else {
                print_info(&r);
            }
            Ok(0)
        }
        RobotCommand::Fk { robot, q, q_file, frame, tip, json } => {
            let r = load(&robot, tip.as_deref())?;
            let configs: Vec<(String, Vec<f64>)> = match (q, q_file) {
                (Some(q), _) => vec![("--q".to_string(), parse_floats(&q, "--q")?)],
                (None, Some(f)) => {
                    let text = std::fs::read_to_string(&f).map_err(|e| Error::io(&f, e))?;
                    let mut out = Vec::new();
                    for (i, line) in text.lines().enumerate() {
                        let line = line.split('#').next().unwrap_or("").trim();
                        if line.is_empty() {
                            continue;
                        }
                        let what = format!("{}: line {}", f.display(), i + 1);
                        out.push((what.clone(), parse_floats(line, &what)?));
                    }
                    out
                }
                (None, None) => unreachable!("clap requires --q or --q-file"),
            };
            let frame_name = frame.unwrap_or_else(|| r.kin.tip_name().to_string());
            let fi = r.kin.frame_index(&frame_name).ok_or_else(|| {
                Error::usage(format!("--frame '{frame_name}' is not a link below base '{}'", r.kin.base_name()))
            })?;
            for (what, q) in &configs {
                check_q(&r, q, what)?;
                if !r.kin.within_limits(q) {
                    eprintln!("warning: {what}: configuration is outside the joint limits");
                }
                let t = r.kin.fk_all(q)[fi];
                let tr = t.translation.vector;
                if json {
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
        RobotCommand::Ik { robot, target, frame, seed_q, restarts, seed, tol_pos, tol_rot, max_iters, json } => {
            let r = load(&robot, frame.as_deref())?;
            let v = parse_floats(&target, "--target")?;
            if v.len() != 7 {
                return Err(Error::usage(format!("--target: expected x,y,z,qx,qy,qz,qw (7 values), got {}", v.len())));
            }
            let goal = pose_from_xyz_quat([v[0], v[1], v[2]], [v[3], v[4], v[5], v[6]])
                .ok_or_else(|| Error::usage("--target: the quaternion must be non-zero"))?;
            let start = match seed_q {
                Some(s) => {
                    let q = parse_floats(&s, "--seed-q")?;
                    check_q(&r, &q, "--seed-q")?;
                    q
                }
                None => r.home.clone(),
            };
            for (name, v) in [("--tol-pos", tol_pos), ("--tol-rot", tol_rot)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(Error::usage(format!("{name} must be a positive number")));
                }
            }
            let opts = IkOptions {
                tol_position: tol_pos,
                tol_rotation: tol_rot,
                max_iterations: max_iters,
                restarts,
                seed,
                ..Default::default()
            };
            let t0 = std::time::Instant::now();
            let sol = solve_with_restarts(&r.kin, &goal, &start, &opts);
            let dt = t0.elapsed();
            let reached = r.kin.fk_tip(&sol.q);
            let (pe, re) = pose_distance(&reached, &goal);
            if json {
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
        RobotCommand::Urdf { base_height } => {
            panda::check_mount_height(base_height)?;
            print!("{}", panda::urdf(base_height));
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

fn check(
    scene_path: &std::path::Path,
    object_path: &std::path::Path,
    up: mpao::io::scene_mesh::Up,
    json: bool,
) -> Result<i32> {
    use mpao::quality::{Verdict, check_object, overall};
    let obj = mpao::io::object::load_object(object_path)?;
    let (scene, rep) = mpao::io::scene_mesh::load_scene(scene_path, up)?;
    let static_scene = scene.without_part(&obj).map_err(|e| Error::invalid(scene_path, "mesh", e))?;
    let checks = check_object(&obj, &scene, &static_scene);
    let verdict = overall(&checks);
    if json {
        let o = json!({
            "object": obj.id,
            "scene": scene_path.display().to_string(),
            "verdict": verdict,
            "degenerate_triangles_dropped": rep.degenerate_triangles_dropped,
            "checks": checks,
        });
        println!("{}", serde_json::to_string_pretty(&o).expect("json"));
    } else {
        println!("{} ({}, {}) in {}", obj.id, obj.category.name(), obj.articulation.name(), scene_path.display());
        println!("{:<20} {:>10} {:<8} {:<7} {:<34} {}", "check", "value", "unit", "verdict", "threshold", "detail");
        for c in &checks {
            let v = match c.verdict {
                Verdict::Pass => "pass",
                Verdict::Warn => "WARN",
                Verdict::Fail => "FAIL",
            };
            println!("{:<20} {:>10.4} {:<8} {:<7} {:<34} {}", c.name, c.value, c.unit, v, c.threshold, c.detail);
        }
        println!("overall: {verdict:?}");
    }
    Ok(if verdict == Verdict::Fail { 4 } else { 0 })
}

fn generate(out: &std::path::Path, scenes: usize, seed: u64) -> Result<i32> {
    if scenes == 0 {
        return Err(Error::usage("--scenes must be at least 1"));
    }
    let generated: Vec<_> = (0..scenes).map(|i| mpao::generate::generate_scene(seed, i)).collect();
    let m =
        mpao::io::dataset::write_dataset(out, &generated, &format!("mpao generate --scenes {scenes} --seed {seed}"))?;
    let mut counts = std::collections::BTreeMap::new();
    for s in &generated {
        for o in &s.objects {
            *counts.entry(o.articulation.family()).or_insert(0usize) += 1;
        }
    }
    let total: usize = counts.values().sum();
    println!("wrote {} scenes ({} objects) to {} (seed {seed})", m.scenes.len(), total, out.display());
    for (k, v) in counts {
        println!("  {k:<16} {v}");
    }
    Ok(0)
}
