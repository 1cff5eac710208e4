//! Command-line interface: raw flags (clap) → one checked config per command → `app::*::run`.
//! Nothing here does the work; it parses, validates and dispatches. Exit codes: 0 ok, 1 bad
//! input or files, 2 usage (clap), 3 no solution (IK), 4 a quality check failed (`check`).

use crate::app;
use clap::{Args, Parser, Subcommand};
use mpao::io::labels::LabelFormat;
use mpao::io::robot::{CollisionGeometry, RobotSource};
use mpao::math::pose_from_xyz_quat;
use mpao::robot::ik::IkOptions;
use mpao::{Error, Result, panda};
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
        /// The recording file (default recordings/demo.rrd, unless streamed live).
        #[arg(short, long, visible_alias = "save")]
        out: Option<PathBuf>,
        #[command(flatten)]
        live: LiveArgs,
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
        /// Heat maps of this scorer beside the ground truth's: random[:SEED], prior:FILE,
        /// onnx[:MODEL.onnx] (the learned scorer; default: the shipped model).
        #[arg(long)]
        scorer: Option<String>,
        /// The recording file (or stream it live: --connect, --spawn, --stdout).
        #[arg(short, long, visible_alias = "save")]
        out: Option<PathBuf>,
        #[command(flatten)]
        live: LiveArgs,
        /// Show this camera's view (a `mpao.views` file, view --view-index, or one camera)
        /// instead of view 0.
        #[arg(long)]
        view: Option<PathBuf>,
        #[arg(long, default_value_t = 0, requires = "view")]
        view_index: usize,
        /// A 2D annotation (`mpao.annotation`) drawn on the view with the object projected back.
        #[arg(long)]
        annotation: Option<PathBuf>,
        #[command(flatten)]
        decode: DecodeArgs,
    },
    /// A whole dataset in one recording: every scene side by side, objects coloured by state
    /// (solved, unsolved, unlabelled; red: a quality check failed), per-type bar charts and a
    /// table of quality-check failures.
    Overview {
        #[arg(long)]
        dataset: PathBuf,
        #[arg(long, default_value = "all")]
        split: String,
        /// Labels folder of the dataset (`label --dataset`): objects solved or not.
        #[arg(long)]
        labels: Option<PathBuf>,
        /// The recording file (or stream it live: --connect, --spawn, --stdout).
        #[arg(short, long, visible_alias = "save")]
        out: Option<PathBuf>,
        #[command(flatten)]
        live: LiveArgs,
        /// Up axis of the scene files.
        #[arg(long, default_value = "z")]
        up: mpao::io::scene_mesh::Up,
    },
    /// Recordings of failure cases of a dataset split for review, with an index.
    Failures {
        #[arg(long)]
        dataset: PathBuf,
        #[arg(long, default_value = "all")]
        split: String,
        #[arg(long)]
        out: PathBuf,
        /// Also stream each new object's recording live (--connect [URL] or --spawn).
        #[command(flatten)]
        live: LiveArgs,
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
        /// A view of the object (`mpao.views` file, view --index, or one camera): adds the
        /// checks against its depth image (face plane fit, corners on the depth surface).
        #[arg(long)]
        view: Option<PathBuf>,
        #[arg(long, default_value_t = 0, requires = "view")]
        index: usize,
        /// The view's depth image (default: the one the view names).
        #[arg(long, requires = "view")]
        depth: Option<PathBuf>,
        /// The 2D annotation the object was lifted from: adds the reprojection checks.
        #[arg(long, requires = "view")]
        annotation: Option<PathBuf>,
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
        /// Storage of the labels written into a dataset folder: parquet (one row per
        /// candidate) or json. One object's file takes the format its name ends with
        /// (.labels.parquet or .labels.json).
        #[arg(long, value_enum, default_value = "parquet")]
        format: LabelFormat,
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
        /// Also read every candidate: the reason of the furthest candidate of each unsolved
        /// object, and how far deviation failures miss the path.
        #[arg(long)]
        detail: bool,
    },
    /// Check that every object of a dataset split has labels in DIR (after sharded runs) and
    /// write DIR/index.json.
    Merge {
        dir: PathBuf,
        #[arg(long)]
        dataset: PathBuf,
        #[arg(long, default_value = "all")]
        split: String,
        /// Format of the labels to look for (as `label --format`).
        #[arg(long, value_enum, default_value = "parquet")]
        format: LabelFormat,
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
        /// Up axis of the scene files (y for HM3D / Habitat / glTF sources).
        #[arg(long, default_value = "z")]
        up: mpao::io::scene_mesh::Up,
        /// The decoder whose successes rank the sampled configurations (as `label --decoder`).
        #[arg(long, value_enum, default_value = "dense")]
        decoder: Decoder,
        #[arg(long)]
        out: PathBuf,
    },
    /// The paper's "No NN" baseline: each candidate's success rate per articulation type over
    /// a split's labels.
    Prior {
        /// Labels folder (`label --dataset`).
        #[arg(long)]
        labels: PathBuf,
        #[arg(long)]
        dataset: PathBuf,
        #[arg(long, default_value = "train")]
        split: String,
        #[arg(long)]
        out: PathBuf,
    },
    /// A scorer's scores of one object's candidates, in index order.
    Score {
        #[arg(long)]
        scene: PathBuf,
        #[arg(long)]
        object: PathBuf,
        /// random[:SEED], prior:FILE, labels, onnx[:MODEL.onnx] (the learned scorer; default: the shipped model).
        #[arg(long)]
        scorer: String,
        /// The object's labels file (input of the labels scorer).
        #[arg(long)]
        labels: Option<PathBuf>,
        /// Also write the exact input tensor an image scorer (learned) is given, as .npy.
        #[arg(long)]
        save_input: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        decode: DecodeArgs,
    },
    /// Decode one object's candidates in a scorer's order until the first feasible plan.
    Search {
        #[arg(long)]
        scene: PathBuf,
        #[arg(long)]
        object: PathBuf,
        /// random[:SEED], prior:FILE, labels, ik-init[:SEED], onnx[:MODEL.onnx] (the learned scorer; default: the shipped model).
        #[arg(long)]
        scorer: String,
        #[command(flatten)]
        budget: BudgetArgs,
        /// The object's labels file: heat maps beside the scorer's (and the labels scorer's input).
        #[arg(long)]
        labels: Option<PathBuf>,
        /// Write the plan found (mpao.plan; if none, the try that got furthest).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write a recording that plays the search back (`try` timeline) and animates the plan.
        #[arg(short = 'o', long = "recording", visible_alias = "save")]
        recording: Option<PathBuf>,
        #[command(flatten)]
        live: LiveArgs,
        #[command(flatten)]
        decode: DecodeArgs,
    },
    /// Lift a 2D annotation (face polygon + handle line, `mpao.annotation`) to an `mpao.object`
    /// file with the image's camera and depth image.
    Lift {
        /// The camera: a `mpao.views` file (`mpao render`; view --index) or one camera object.
        #[arg(long)]
        view: PathBuf,
        #[arg(long, default_value_t = 0)]
        index: usize,
        /// Depth image (.npy, float32 metres, rows × columns); default: the one the view names.
        #[arg(long)]
        depth: Option<PathBuf>,
        #[arg(long)]
        annotation: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// The lift's report (fit residual, reprojection errors) as JSON.
        #[arg(long)]
        report: Option<PathBuf>,
    },
    /// Import the paper's Scale annotation files: one `mpao.annotation` per face with a handle
    /// (handles matched to faces by containment), a summary, and with --cameras the lifted
    /// objects.
    ImportScale {
        /// A Scale task list (`scale_annotations_*.json`).
        file: PathBuf,
        /// Cameras and depth images per image file name (`mpao.cameras`, see docs/formats.md).
        #[arg(long)]
        cameras: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
        /// Image size the annotations were made on (px; the release's renders are 1920 × 1920).
        #[arg(long, default_value_t = 1920)]
        width: u32,
        #[arg(long, default_value_t = 1920)]
        height: u32,
    },
    /// The annotation round trip on a split: true corners and handle projected into view 0 with
    /// pixel noise, lifted, compared with the truth (median errors per type and noise level);
    /// with --decode, drawers decoded from the lift and re-checked against the true drawer.
    LiftEval {
        #[arg(long)]
        dataset: PathBuf,
        #[arg(long, default_value = "test")]
        split: String,
        /// Image side (px) of the rendered view.
        #[arg(long, default_value_t = 960, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(32..=4096))]
        size: u32,
        /// Pixel noise levels (each coordinate moved by up to this much, uniform), comma-separated.
        #[arg(long, default_value = "1.5")]
        noise: String,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Also decode drawers from the lifted annotation and re-check against the truth.
        #[arg(long = "decode")]
        decode_drawers: bool,
        #[arg(long)]
        out: Option<PathBuf>,
        /// The drawers' curve (valid plans vs noise, needs --decode) as a PNG.
        #[arg(long, requires = "decode_drawers")]
        plot: Option<PathBuf>,
        #[command(flatten)]
        decode: DecodeArgs,
    },
    /// Two label folders of a split compared candidate by candidate (e.g. `label --obstacles
    /// depth` against full-scene labels): per type false feasible / false infeasible candidates,
    /// objects solved, and each scorer's search on `--labels` re-checked against `--reference`.
    Compare {
        #[arg(long)]
        dataset: PathBuf,
        #[arg(long, default_value = "test")]
        split: String,
        /// The labels taken as the truth (e.g. checked against the full scene).
        #[arg(long)]
        reference: PathBuf,
        /// The labels under test (e.g. checked against depth obstacles).
        #[arg(long)]
        labels: PathBuf,
        /// Scorers whose searches are re-checked (repeatable; as for eval, not ik-init).
        #[arg(long)]
        scorer: Vec<String>,
        #[command(flatten)]
        budget: BudgetArgs,
        /// The comparison as JSON (per type and per object).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        decode: DecodeArgs,
    },
    /// Tries each scorer needs on every object of a split: the paper's table and
    /// success-vs-tries curves (JSON, CSV, PNG, recording).
    Eval {
        #[arg(long)]
        dataset: PathBuf,
        #[arg(long, default_value = "test")]
        split: String,
        /// Labels folder of the dataset (`label --dataset`).
        #[arg(long)]
        labels: PathBuf,
        /// Scorers to compare (repeatable): random[:SEED], prior:FILE, labels, ik-init[:SEED],
        /// onnx[:MODEL.onnx] (the learned scorer; default: the shipped model).
        #[arg(long, required = true)]
        scorer: Vec<String>,
        /// Really search (decode every try, timed) and check that the search agrees with the
        /// labels exactly.
        #[arg(long = "decode")]
        decode_search: bool,
        #[command(flatten)]
        budget: BudgetArgs,
        /// Folder of the results (eval.json, tables, curves, eval.rrd).
        #[arg(long)]
        out: PathBuf,
        /// Also stream the curves' recording live (--connect [URL] or --spawn).
        #[command(flatten)]
        live: LiveArgs,
        #[command(flatten)]
        decode: DecodeArgs,
    },
    /// RGB-D views of one object in its scene (closed part in place) with the paper's marker
    /// on the handle: PNG + depth .npy per view, and a views.json with the cameras.
    Render {
        #[arg(long)]
        scene: PathBuf,
        #[arg(long)]
        object: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Image width and height (pixels).
        #[arg(long, default_value_t = mpao::render::DEFAULT_SIZE, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(8..=4096))]
        size: u32,
        /// Views: the first straight in front of the handle, the others jittered (seeded).
        #[arg(long, default_value_t = 1, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
        views: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Up axis of the scene file.
        #[arg(long, default_value = "z")]
        up: mpao::io::scene_mesh::Up,
    },
    /// Training data for the learned scorer: per object of a split, rendered views as input
    /// tensors (4 × S × S: RGB + depth) and its labels as a 40 × 11 × 16 target, .npy files with
    /// a manifest.
    ExportTraining {
        #[arg(long)]
        dataset: PathBuf,
        /// Labels folder of the dataset (`label --dataset`).
        #[arg(long)]
        labels: PathBuf,
        #[arg(long, default_value = "train")]
        split: String,
        #[arg(long, default_value_t = 4, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
        views: usize,
        #[arg(long, default_value_t = mpao::render::DEFAULT_SIZE, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(8..=4096))]
        size: u32,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long)]
        out: PathBuf,
        /// Up axis of the scene files.
        #[arg(long, default_value = "z")]
        up: mpao::io::scene_mesh::Up,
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

/// The robot's description files: the same options for `robot` and every command that decodes.
#[derive(Args, Debug, Clone, Default)]
pub struct RobotFileArgs {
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
}

impl RobotFileArgs {
    fn source(&self) -> RobotSource {
        RobotSource {
            urdf: self.urdf.clone(),
            srdf: self.srdf.clone(),
            package_paths: self.package_path.clone(),
            base_link: self.base_link.clone(),
            // A user's description is drawn as it looks (the embedded Panda has no meshes).
            visual_meshes: self.urdf.is_some(),
            ..RobotSource::default()
        }
    }
}

#[derive(Args, Debug, Clone, Default)]
pub struct RobotArgs {
    #[command(flatten)]
    pub files: RobotFileArgs,
    /// Column height of the embedded Panda in metres (default 0.5); a URDF robot's root is
    /// raised this high (default: as its file says).
    #[arg(long)]
    pub base_height: Option<f64>,
}

impl RobotArgs {
    fn source(&self, tip: Option<&str>) -> RobotSource {
        RobotSource {
            base_height: self.base_height,
            tip: tip.map(str::to_string),
            visual_meshes: false,
            collision: CollisionGeometry::Capsules,
            ..self.files.source()
        }
    }
}

/// Limits of a search.
#[derive(Args, Debug, Clone)]
pub struct BudgetArgs {
    /// Candidates decoded at most per object (default: all of Θ, 7040).
    #[arg(long)]
    pub max_tries: Option<usize>,
    /// IK attempts at most per object for ik-init.
    #[arg(long, default_value_t = 7040)]
    pub ik_attempts: usize,
}

impl BudgetArgs {
    fn budget(&self, d: &app::Decode) -> Result<app::search::Budget> {
        let max_tries = self.max_tries.unwrap_or(d.grid.count(d.arms.len()));
        if max_tries == 0 || self.ik_attempts == 0 {
            return Err(Error::usage("--max-tries and --ik-attempts must be at least 1"));
        }
        Ok(app::search::Budget { max_tries, ik_attempts: self.ik_attempts })
    }
}

/// Live sinks of a recording, as in Rerun's examples (a file is the command's `-o FILE`).
#[derive(Args, Debug, Clone)]
pub struct LiveArgs {
    /// Stream the recording to a running viewer (default: the address `rerun` listens on).
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = mpao::record::DEFAULT_CONNECT_URL)]
    pub connect: Option<String>,
    /// Start a viewer (`rerun` from PATH) and stream the recording to it.
    #[arg(long)]
    pub spawn: bool,
    /// Write the recording's .rrd bytes to stdout (e.g. `| rerun -`); reports go to stderr.
    #[arg(long)]
    pub stdout: bool,
}

impl LiveArgs {
    /// The one sink asked for with `file` (the command's `-o`), or None.
    pub fn sink(&self, file: Option<PathBuf>) -> Result<Option<mpao::record::Sink>> {
        use mpao::record::Sink;
        let mut all: Vec<Sink> = Vec::new();
        all.extend(file.map(Sink::File));
        all.extend(self.connect.clone().map(Sink::Connect));
        if self.spawn {
            all.push(Sink::Spawn);
        }
        if self.stdout {
            all.push(Sink::Stdout);
        }
        match all.len() {
            0 | 1 => Ok(all.pop()),
            _ => Err(Error::usage("give one of -o FILE, --connect [URL], --spawn, --stdout")),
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
    #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
    pub grid_offset: f64,
    /// Distance of a toilet lid's first grid row from its front edge (m; default: the
    /// decoder's, 0.2, or for `paper` mpao 0.x's: --grid-offset).
    #[arg(long, allow_hyphen_values = true)]
    pub lid_grid_offset: Option<f64>,
    /// Column heights (m), comma-separated (default 0.25,0.5,1.0,1.5; a URDF robot: heights of
    /// its root above the floor, default 0, as its file says).
    #[arg(long)]
    pub heights: Option<String>,
    /// Extra base yaw added to facing the object (rad).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub yaw_offset: f64,
    /// Collision geometry of the Panda: capsules, or Franka's convex collision meshes (with
    /// the capsules enclosing them as the broad phase; default: the decoder's, meshes or
    /// capsules; a URDF robot: its own collision elements).
    #[arg(long = "collision-model", value_enum)]
    pub collision: Option<CollisionGeometry>,
    #[command(flatten)]
    pub robot: RobotFileArgs,
    /// What the plan is checked against: `full` (the scene without the part) or `depth[:K+K..]`:
    /// only what the depth images of views K (default 0, the view straight at the handle; as
    /// `render` draws them with seed 0) show, voxelised (the paper's test-time setting).
    #[arg(long, default_value = "full")]
    pub obstacles: String,
    /// Depth obstacles: image side (pixels) and voxel side (m).
    #[arg(long, default_value_t = mpao::render::DEFAULT_SIZE, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(8..=4096))]
    pub depth_size: u32,
    #[arg(long, default_value_t = mpao::depth::DEFAULT_VOXEL)]
    pub voxel: f64,
}

/// `full`, `depth`, `depth:K` or `depth:K+K+…` (view indices).
fn parse_obstacles(text: &str, size: u32, voxel: f64) -> Result<app::ObstacleSource> {
    let bad = || Error::usage(format!("--obstacles {text}: expected full, depth or depth:K[+K...] (view indices)"));
    let views = match text.split_once(':') {
        None if text == "full" => return Ok(app::ObstacleSource::Full),
        None if text == "depth" => vec![0],
        Some(("depth", list)) => {
            let v: Vec<usize> = list.split('+').map(|k| k.trim().parse().map_err(|_| bad())).collect::<Result<_>>()?;
            if v.is_empty() || v.iter().any(|&k| k > 1000) {
                return Err(bad());
            }
            v
        }
        _ => return Err(bad()),
    };
    if !(voxel.is_finite() && (0.002..=0.2).contains(&voxel)) {
        return Err(Error::usage(format!("--voxel {voxel}: expected 0.002 to 0.2 m")));
    }
    Ok(app::ObstacleSource::Depth(mpao::depth::DepthSpec { views, size, seed: 0, voxel }))
}

impl DecodeArgs {
    /// The checked decode settings: the robot, and arm configurations for its joints.
    fn config(&self) -> Result<app::Decode> {
        let urdf = self.robot.urdf.is_some();
        let collision = match (urdf, self.collision) {
            (_, Some(c)) => c,
            (false, None) => self.tol.decoder.collision(),
            (true, None) => CollisionGeometry::Capsules,
        };
        let robot = RobotSource { collision, ..self.robot.source() };
        let dof = match urdf {
            false => panda::LIMITS.len(),
            true => mpao::io::robot::load_robot(&robot)?.0.kin.dof(),
        };
        if urdf && self.arm_configs.is_none() && dof != panda::LIMITS.len() {
            return Err(Error::usage(format!(
                "the shipped arm configurations are the Panda's ({} joints); this URDF's chain has {dof}: give --arm-configs FILE (`mpao arm-configs` makes one)",
                panda::LIMITS.len()
            )));
        }
        Ok(app::Decode {
            up: self.up,
            arms: mpao::io::arm_configs::load_arm_configs(self.arm_configs.as_deref(), dof)?,
            opts: self.tol.options()?,
            grid: self.grid()?,
            collision,
            robot,
            obstacles: parse_obstacles(&self.obstacles, self.depth_size, self.voxel)?,
        })
    }

    fn grid(&self) -> Result<mpao::candidates::GridSpec> {
        let urdf = self.robot.urdf.is_some();
        let text = self.heights.as_deref().unwrap_or(if urdf { "0" } else { "0.25,0.5,1.0,1.5" });
        let heights = parse_floats(text, "--heights")?;
        // A URDF robot's heights are checked where it is mounted (io::robot).
        for &h in heights.iter().filter(|_| !urdf) {
            panda::check_mount_height(h)?;
        }
        if self.grid_rows == 0 || self.grid_cols == 0 || heights.is_empty() {
            return Err(Error::usage("the base grid needs at least one row, column and height"));
        }
        let lid_offset = self.lid_grid_offset.or(self.tol.decoder.lid_grid_offset());
        let finite = [self.grid_spacing, self.grid_offset, self.yaw_offset, lid_offset.unwrap_or(0.0)]
            .iter()
            .all(|v| v.is_finite());
        if !(finite && self.grid_spacing > 0.0) {
            return Err(Error::usage(
                "--grid-spacing must be positive; --grid-offset, --lid-grid-offset and --yaw-offset finite",
            ));
        }
        Ok(mpao::candidates::GridSpec {
            rows: self.grid_rows,
            cols: self.grid_cols,
            spacing: self.grid_spacing,
            offset: self.grid_offset,
            lid_offset,
            heights,
            yaw_offset: self.yaw_offset,
        })
    }
}

/// The decoder presets of `--decoder`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Decoder {
    Dense,
    Paper,
}

impl Decoder {
    fn options(self) -> mpao::feasibility::CheckOptions {
        match self {
            Decoder::Dense => mpao::feasibility::CheckOptions::dense(),
            Decoder::Paper => mpao::feasibility::CheckOptions::paper(),
        }
    }

    /// A toilet lid's first grid row: for `paper` as any other part's, so its labels stay
    /// those of mpao 0.x.
    fn lid_grid_offset(self) -> Option<f64> {
        match self {
            Decoder::Dense => Some(mpao::candidates::LID_OFFSET),
            Decoder::Paper => None,
        }
    }

    fn collision(self) -> CollisionGeometry {
        match self {
            Decoder::Dense => CollisionGeometry::Meshes,
            Decoder::Paper => CollisionGeometry::Capsules,
        }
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
    /// Decoder and checker preset: dense (SeqIK through 4 substeps per waypoint gap with
    /// adaptive refinement, Franka's collision meshes) or paper (the 10 waypoints only,
    /// capsules, toilet lids' grid as far as the others': the labels of mpao 0.x). --substeps,
    /// --refine, --collision-model and --lid-grid-offset override.
    #[arg(long, value_enum, default_value = "dense")]
    pub decoder: Decoder,
    /// Dense tracking: SeqIK also solves K − 1 targets on the handle's path between
    /// consecutive waypoints (1: the 10 waypoints only; default: the decoder's, 4 or 1).
    #[arg(long, value_name = "K", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100))]
    pub substeps: Option<usize>,
    /// Adaptive refinement: up to D bisections of a segment between consecutive targets,
    /// where the solve fails or the joint-linear motion leaves the path (0: off; default: the
    /// decoder's, 3 or 0).
    #[arg(long, value_name = "D", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(0..=8))]
    pub refine: Option<usize>,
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
        let preset = self.decoder.options();
        Ok(mpao::feasibility::CheckOptions {
            goal_translation: self.goal_tol_m,
            goal_rotation: self.goal_tol_rad,
            path_translation: self.path_tol_m,
            path_rotation: self.path_tol_rad,
            max_joint_step: self.max_joint_step,
            substeps: self.substeps.unwrap_or(preset.substeps),
            refine: self.refine.unwrap_or(preset.refine),
            ..preset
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
        Command::Robot { command } => app::robot::run(&robot_config(command)?),
        Command::Demo { out, live } => {
            let sink = live.sink(out)?.unwrap_or_else(|| mpao::record::Sink::File("recordings/demo.rrd".into()));
            app::demo::run(&app::demo::Config { sink })
        }
        Command::Inspect {
            scene,
            object,
            candidate,
            best: _,
            tiles,
            scorer,
            out,
            live,
            view,
            view_index,
            annotation,
            decode,
        } => {
            let sink = live
                .sink(out)?
                .ok_or_else(|| Error::usage("inspect: give -o FILE, --connect [URL], --spawn or --stdout"))?;
            let tiles = match tiles {
                Some(t) => {
                    let bad = || Error::usage(format!("--tiles {t}: expected HEIGHT,ARM indices"));
                    let v: Vec<usize> =
                        t.split(',').map(|x| x.trim().parse().map_err(|_| bad())).collect::<Result<_>>()?;
                    match v[..] {
                        [h, a] => Some((h, a)),
                        _ => return Err(bad()),
                    }
                }
                None => None,
            };
            let scorer = scorer.as_deref().map(app::search::ScorerSpec::parse).transpose()?;
            app::inspect::run(&app::inspect::Config {
                scene,
                object,
                candidate,
                tiles,
                sink,
                decode: decode.config()?,
                scorer,
                view: view.map(|v| (v, view_index)),
                annotation,
            })
        }
        Command::Overview { dataset, split, labels, out, live, up } => {
            let sink = live
                .sink(out)?
                .ok_or_else(|| Error::usage("overview: give -o FILE, --connect [URL], --spawn or --stdout"))?;
            app::overview::run(&app::overview::Config { dataset, split, labels, sink, up })
        }
        Command::Failures { dataset, split, out, live, decode } => {
            let live = live.sink(None)?;
            if live.as_ref().is_some_and(|s| s.is_stdout()) {
                return Err(Error::usage(
                    "failures writes one recording per object: stream them with --connect or --spawn",
                ));
            }
            app::failures::run(&app::failures::Config { dataset, split, out, live, decode: decode.config()? })
        }
        Command::Check { scene, object, up, json, view, index, depth, annotation } => {
            app::check::run(&app::check::Config { scene, object, up, json, view, index, depth, annotation })
        }
        Command::Generate { out, scenes, seed } => app::generate::run(&app::generate::Config { out, scenes, seed }),
        Command::Label { scene, object, dataset, split, shard, out, threads, format, decode } => {
            let target = match (dataset, scene, object) {
                (Some(dataset), _, _) => {
                    let shard =
                        shard.as_deref().map(app::label::Shard::parse).transpose()?.unwrap_or(app::label::Shard::ALL);
                    app::label::Target::Dataset { dataset, split, shard }
                }
                (None, Some(scene), Some(object)) => app::label::Target::Object { scene, object },
                _ => return Err(Error::usage("give --scene and --object, or --dataset")),
            };
            let config = app::label::Config { target, out, format, decode: decode.config()? };
            if let Some(n) = threads {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n.max(1))
                    .build_global()
                    .map_err(|e| Error::usage(e.to_string()))?;
            }
            app::label::run(&config)
        }
        Command::Plan { scene, object, candidate, out, decode } => {
            app::plan::run(&app::plan::Config { scene, object, candidate, out, decode: decode.config()? })
        }
        Command::Stats { dir, json, detail } => app::stats::run(&app::stats::Config { dir, json, detail }),
        Command::Merge { dir, dataset, split, format } => {
            app::merge::run(&app::merge::Config { dir, dataset, split, format })
        }
        Command::Render { scene, object, out, size, views, seed, up } => {
            app::render::run(&app::render::Config { scene, object, out, size, views, seed, up })
        }
        Command::ExportTraining { dataset, labels, split, views, size, seed, out, up } => {
            app::export_training::run(&app::export_training::Config {
                dataset,
                labels,
                split,
                views,
                size,
                seed,
                out,
                up,
            })
        }
        Command::Prior { labels, dataset, split, out } => {
            app::prior::run(&app::prior::Config { labels, dataset, split, out })
        }
        Command::Score { scene, object, scorer, labels, save_input, out, decode } => {
            app::score::run(&app::score::Config {
                scene,
                object,
                scorer: app::search::ScorerSpec::parse(&scorer)?,
                labels,
                save_input,
                out,
                decode: decode.config()?,
            })
        }
        Command::Search { scene, object, scorer, budget, labels, out, recording, live, decode } => {
            let recording = live.sink(recording)?;
            let decode = decode.config()?;
            app::search::run(&app::search::Config {
                scene,
                object,
                scorer: app::search::ScorerSpec::parse(&scorer)?,
                budget: budget.budget(&decode)?,
                labels,
                plan_out: out,
                recording,
                decode,
            })
        }
        Command::Lift { view, index, depth, annotation, out, report } => {
            app::lift::run(&app::lift::Config { view, index, depth, annotation, out, report })
        }
        Command::ImportScale { file, cameras, out, width, height } => {
            if width == 0 || height == 0 {
                return Err(Error::usage("--width and --height must be positive"));
            }
            app::import_scale::run(&app::import_scale::Config { file, cameras, out, width, height })
        }
        Command::LiftEval { dataset, split, size, noise, seed, decode_drawers, out, plot, decode } => {
            let noise = parse_floats(&noise, "--noise")?;
            if noise.iter().any(|n| *n < 0.0) {
                return Err(Error::usage("--noise: pixel noise levels must be non-negative"));
            }
            let decode = decode.config()?;
            if decode.obstacles != app::ObstacleSource::Full {
                return Err(Error::usage("lift-eval re-checks against the full scene: leave --obstacles full"));
            }
            app::lift_eval::run(&app::lift_eval::Config {
                dataset,
                split,
                size,
                noise,
                seed,
                decode: decode_drawers.then_some(decode),
                out,
                plot,
            })
        }
        Command::Compare { dataset, split, reference, labels, scorer, budget, out, decode } => {
            let decode = decode.config()?;
            let scorers = scorer.iter().map(|s| app::search::ScorerSpec::parse(s)).collect::<Result<Vec<_>>>()?;
            let max_tries = budget.budget(&decode)?.max_tries;
            app::compare::run(&app::compare::Config {
                dataset,
                split,
                reference,
                labels,
                scorers,
                max_tries,
                out,
                decode,
            })
        }
        Command::Eval { dataset, split, labels, scorer, decode_search, budget, out, live, decode } => {
            let decode = decode.config()?;
            let live = live.sink(None)?;
            if live.as_ref().is_some_and(|s| s.is_stdout()) {
                return Err(Error::usage(
                    "eval prints its table on stdout: stream the curves with --connect or --spawn",
                ));
            }
            let scorers = scorer.iter().map(|s| app::search::ScorerSpec::parse(s)).collect::<Result<Vec<_>>>()?;
            let mut names: Vec<String> = scorers.iter().map(|s| s.short()).collect();
            names.sort();
            names.dedup();
            if names.len() != scorers.len() {
                return Err(Error::usage("give each scorer kind once (random, prior, labels, ik-init, onnx)"));
            }
            app::eval::run(&app::eval::Config {
                dataset,
                split,
                labels,
                scorers,
                out,
                decode_mode: decode_search,
                budget: budget.budget(&decode)?,
                decode,
                live,
            })
        }
        Command::ArmConfigs { dataset, split, seed, samples, keep, up, decoder, out } => {
            app::arm_configs::run(&app::arm_configs::Config {
                dataset,
                split,
                seed,
                samples,
                keep,
                up,
                opts: decoder.options(),
                collision: decoder.collision(),
                lid_grid_offset: decoder.lid_grid_offset(),
                decoder: format!("{decoder:?}").to_lowercase(),
                out,
            })
        }
    }
}

fn robot_config(cmd: RobotCommand) -> Result<app::robot::Config> {
    Ok(match cmd {
        RobotCommand::Info { robot, tip, json } => {
            app::robot::Config::Info { source: robot.source(tip.as_deref()), json }
        }
        RobotCommand::Fk { robot, q, q_file, frame, tip, json } => {
            let configs = match (q, q_file) {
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
                        let q = parse_floats(line, "q")
                            .map_err(|e| Error::invalid(&f, format!("line {}", i + 1), e.to_string()))?;
                        out.push((what, q));
                    }
                    out
                }
                (None, None) => return Err(Error::usage("give --q or --q-file")),
            };
            app::robot::Config::Fk { source: robot.source(tip.as_deref()), configs, frame, json }
        }
        RobotCommand::Ik { robot, target, frame, seed_q, restarts, seed, tol_pos, tol_rot, max_iters, json } => {
            let v = parse_floats(&target, "--target")?;
            if v.len() != 7 {
                return Err(Error::usage(format!("--target: expected x,y,z,qx,qy,qz,qw (7 values), got {}", v.len())));
            }
            let target = pose_from_xyz_quat([v[0], v[1], v[2]], [v[3], v[4], v[5], v[6]])
                .ok_or_else(|| Error::usage("--target: the quaternion must be non-zero"))?;
            let seed_q = seed_q.map(|s| parse_floats(&s, "--seed-q")).transpose()?;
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
            app::robot::Config::Ik { source: robot.source(frame.as_deref()), target, seed_q, opts, json }
        }
        RobotCommand::Urdf { base_height } => app::robot::Config::Urdf { base_height },
    })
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
