//! Flag groups several commands share (clap `Args`, flattened into each command's own struct),
//! each with the check that turns it into the library's value. Defaults come from the library's
//! constants. A mistake found here is `Error::Flag`: exit code 2, like the ones clap finds. The
//! Python module parses its keyword arguments with the same groups, so both check them alike
//! and say so in the same words.

use crate::candidates::GridSpec;
use crate::depth::ObstacleSource;
use crate::feasibility::CheckOptions;
use crate::io::robot::{CollisionGeometry, RobotSource};
use crate::io::scene_mesh::Up;
use crate::pipeline::{Decode, Decoder};
#[cfg(feature = "record")]
use crate::record::Sink;
use crate::robot::panda;
use crate::search::Budget;
use crate::{Error, Result};
use clap::Args;
use std::path::PathBuf;

/// Comma-separated finite numbers (`--heights 0.25,0.5`, `--q 0,1,...`).
#[derive(Debug, Clone, PartialEq)]
pub struct Floats(pub Vec<f64>);

impl std::str::FromStr for Floats {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Floats, String> {
        parse_floats(s).map(Floats)
    }
}

/// Comma-separated finite numbers; the message names the bad one.
pub fn parse_floats(s: &str) -> std::result::Result<Vec<f64>, String> {
    s.split(',')
        .map(|t| {
            let t = t.trim();
            match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!("'{t}' is not a finite number")),
            }
        })
        .collect()
}

/// A finite number (clap's f64 parser takes NaN and infinities).
pub fn finite(s: &str) -> std::result::Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("'{s}' is not a finite number")),
    }
}

/// A positive finite number.
pub fn positive(s: &str) -> std::result::Result<f64, String> {
    finite(s).and_then(|v| if v > 0.0 { Ok(v) } else { Err(format!("'{s}' must be positive")) })
}

/// One object in its scene: the flags of every command about one object.
#[derive(Args, Debug, Clone)]
pub struct ObjectFiles {
    /// Scene mesh (OBJ, STL, GLB/glTF).
    #[arg(long)]
    pub scene: PathBuf,
    /// Object file (`mpao.object`).
    #[arg(long)]
    pub object: PathBuf,
}

/// The image a robot's camera took, for image scorers (`--view VIEWS.json [--view-index K]`:
/// an entry of a `mpao.views` file, or a bare camera, naming its `rgb` PNG and `depth` .npy).
#[derive(Args, Debug, Clone, Default)]
pub struct GivenViewArgs {
    /// The image image scorers (onnx, imitation) look at instead of rendering view 0.
    #[arg(long)]
    pub view: Option<PathBuf>,
    /// Which view of the --view file.
    #[arg(long, default_value_t = 0, requires = "view")]
    pub view_index: usize,
}

impl GivenViewArgs {
    /// The image, read and checked (None: the scorers render view 0).
    pub fn load(&self) -> Result<Option<crate::render::View>> {
        self.view.as_deref().map(|p| crate::io::annotation::load_view(p, self.view_index)).transpose()
    }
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
    pub fn source(&self) -> RobotSource {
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

/// Limits of a search.
#[derive(Args, Debug, Clone)]
pub struct BudgetArgs {
    #[command(flatten)]
    pub tries: TriesArgs,
    /// IK attempts at most per object for ik-init.
    #[arg(long, default_value_t = 7040, value_parser = clap::value_parser!(u64).range(1..))]
    pub ik_attempts: u64,
}

impl BudgetArgs {
    pub fn budget(&self, d: &Decode) -> Budget {
        Budget { max_tries: self.tries.max_tries(d), ik_attempts: self.ik_attempts as usize }
    }
}

/// The tries of a search, for commands without ik-init (whose IK attempts would go unused).
#[derive(Args, Debug, Clone)]
pub struct TriesArgs {
    /// Candidates decoded at most per object (default: all of them, 7040 per grasp).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_tries: Option<u64>,
}

impl TriesArgs {
    pub fn max_tries(&self, d: &Decode) -> usize {
        self.max_tries.map(|v| v as usize).unwrap_or(d.count())
    }
}

#[cfg(feature = "record")]
/// A viewer to stream to, for commands whose recordings are files anyway (`eval`, `failures`):
/// their stdout carries a report, so they take no `--stdout`.
#[derive(Args, Debug, Clone)]
pub struct ViewerArgs {
    /// Stream the recording to a running viewer (default: the address `rerun` listens on).
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = crate::record::DEFAULT_CONNECT_URL)]
    pub connect: Option<String>,
    /// Start a viewer (`rerun` from PATH) and stream the recording to it.
    #[arg(long)]
    pub spawn: bool,
}

#[cfg(feature = "record")]
impl ViewerArgs {
    /// The viewer asked for, if any.
    pub fn sink(&self) -> Result<Option<Sink>> {
        match (&self.connect, self.spawn) {
            (Some(_), true) => Err(Error::flag("give one of --connect [URL], --spawn")),
            (Some(url), false) => Ok(Some(Sink::Connect(url.clone()))),
            (None, true) => Ok(Some(Sink::Spawn)),
            (None, false) => Ok(None),
        }
    }
}

#[cfg(feature = "record")]
/// Live sinks of a recording, as in Rerun's examples (a file is the command's `-o FILE`).
#[derive(Args, Debug, Clone)]
pub struct LiveArgs {
    #[command(flatten)]
    pub viewer: ViewerArgs,
    /// Write the recording's .rrd bytes to stdout (e.g. `| rerun -`); reports go to stderr.
    #[arg(long)]
    pub stdout: bool,
}

#[cfg(feature = "record")]
impl LiveArgs {
    /// The one sink asked for with `file` (the command's `-o`), or None.
    pub fn sink(&self, file: Option<PathBuf>) -> Result<Option<Sink>> {
        let mut all: Vec<Sink> = Vec::new();
        all.extend(file.map(Sink::File));
        all.extend(self.viewer.connect.clone().map(Sink::Connect));
        if self.viewer.spawn {
            all.push(Sink::Spawn);
        }
        if self.stdout {
            all.push(Sink::Stdout);
        }
        match all.len() {
            0 | 1 => Ok(all.pop()),
            _ => Err(Error::flag("give one of -o FILE, --connect [URL], --spawn, --stdout")),
        }
    }

    /// The sink of a command that must record somewhere.
    pub fn required(&self, file: Option<PathBuf>, command: &str) -> Result<Sink> {
        self.sink(file)?
            .ok_or_else(|| Error::flag(format!("{command}: give -o FILE, --connect [URL], --spawn or --stdout")))
    }
}

/// Feasibility tolerances (defaults: the paper's, `CheckOptions::default()`) and the decoder.
#[derive(Args, Debug, Clone)]
pub struct TolArgs {
    /// Goal tolerance, translation (m).
    #[arg(long, default_value_t = CheckOptions::default().goal_translation, value_parser = positive)]
    pub goal_tol_m: f64,
    /// Goal tolerance, rotation (rad).
    #[arg(long, default_value_t = CheckOptions::default().goal_rotation, value_parser = positive)]
    pub goal_tol_rad: f64,
    /// Path tracking tolerance at every interpolated state, translation (m).
    #[arg(long, default_value_t = CheckOptions::default().path_translation, value_parser = positive)]
    pub path_tol_m: f64,
    /// Path tracking tolerance at every interpolated state, rotation (rad).
    #[arg(long, default_value_t = CheckOptions::default().path_rotation, value_parser = positive)]
    pub path_tol_rad: f64,
    /// Largest joint step of the interpolation (rad).
    #[arg(long, default_value_t = CheckOptions::default().max_joint_step, value_parser = positive)]
    pub max_joint_step: f64,
    /// Decoder and checker preset: dense (SeqIK through 4 substeps per waypoint gap with
    /// adaptive refinement, Franka's collision meshes) or paper (the 10 waypoints only,
    /// capsules, toilet lids' grid as far as the others': the labels of mpao 0.x). --substeps,
    /// --refine, --collision-model and --lid-grid-offset override.
    #[arg(long, value_enum, default_value_t = Decoder::default())]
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
    pub fn options(&self) -> CheckOptions {
        let preset = self.decoder.options();
        CheckOptions {
            goal_translation: self.goal_tol_m,
            goal_rotation: self.goal_tol_rad,
            path_translation: self.path_tol_m,
            path_rotation: self.path_tol_rad,
            max_joint_step: self.max_joint_step,
            substeps: self.substeps.unwrap_or(preset.substeps),
            refine: self.refine.unwrap_or(preset.refine),
            ..preset
        }
    }
}

/// The base grid Θ is laid on (defaults: the paper's, `GridSpec::default()`).
#[derive(Args, Debug, Clone)]
pub struct GridArgs {
    /// Base grid: rows (away from the face).
    #[arg(long, default_value_t = GridSpec::default().rows, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    pub grid_rows: usize,
    /// Base grid: columns (sideways, centred on the handle).
    #[arg(long, default_value_t = GridSpec::default().cols, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    pub grid_cols: usize,
    /// Base grid spacing (m).
    #[arg(long, default_value_t = GridSpec::default().spacing, value_parser = positive)]
    pub grid_spacing: f64,
    /// Distance of the first grid row from the face plane (m).
    #[arg(long, default_value_t = GridSpec::default().offset, allow_hyphen_values = true, value_parser = finite)]
    pub grid_offset: f64,
    /// Distance of a toilet lid's first grid row from its front edge (m; default: the
    /// decoder's, 0.2, or for `paper` mpao 0.x's: --grid-offset).
    #[arg(long, allow_hyphen_values = true, value_parser = finite)]
    pub lid_grid_offset: Option<f64>,
    /// Column heights (m), comma-separated (default 0.25,0.5,1.0,1.5; a URDF robot: heights of
    /// its root above the floor, default 0, as its file says).
    #[arg(long)]
    pub heights: Option<Floats>,
    /// Extra base yaw added to facing the object (rad).
    #[arg(long, default_value_t = GridSpec::default().yaw_offset, allow_hyphen_values = true, value_parser = finite)]
    pub yaw_offset: f64,
}

impl GridArgs {
    /// The grid for a robot (`urdf`: a URDF robot's heights are its root's above the floor) and
    /// a decoder (its lid row).
    pub fn grid(&self, urdf: bool, decoder: Decoder) -> Result<GridSpec> {
        let heights = match (&self.heights, urdf) {
            (Some(h), _) => h.0.clone(),
            (None, false) => GridSpec::default().heights,
            (None, true) => vec![0.0],
        };
        // A URDF robot's heights are checked where it is mounted (io::robot).
        for &h in heights.iter().filter(|_| !urdf) {
            panda::check_mount_height(h)
                .map_err(|_| Error::flag(format!("--heights {h}: expected column heights in metres, 0.05 to 3")))?;
        }
        Ok(GridSpec {
            rows: self.grid_rows,
            cols: self.grid_cols,
            spacing: self.grid_spacing,
            offset: self.grid_offset,
            lid_offset: self.lid_grid_offset.or(decoder.lid_grid_offset()),
            heights,
            yaw_offset: self.yaw_offset,
        })
    }
}

/// What plans are checked against.
#[derive(Args, Debug, Clone)]
pub struct ObstacleArgs {
    /// What the plan is checked against: `full` (the scene without the part) or `depth[:K+K..]`:
    /// only what the depth images of views K show, voxelised (the paper's test-time setting):
    /// `render`'s views with seed 0, or `floor` (from view 0's eye down at the floor where the
    /// robot stands); default `0+floor`; `depth:0` is the paper's single image.
    #[arg(long, default_value = "full")]
    pub obstacles: String,
    /// Depth obstacles: image side (pixels) and voxel side (m).
    #[arg(long, default_value_t = crate::render::DEFAULT_SIZE, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(8..=4096))]
    pub depth_size: u32,
    /// Side of the depth voxels (m), with --obstacles depth.
    #[arg(long, default_value_t = crate::depth::DEFAULT_VOXEL, value_parser = positive)]
    pub voxel: f64,
    /// Depth obstacles: what space no view saw free is taken to be — `unknown`: all of it is
    /// occupied (behind seen surfaces and outside every view); `occluded`: the space behind
    /// seen surfaces inside the views is occupied, outside them free; `free`: only seen surfaces
    /// are obstacles (the paper).
    #[arg(long, default_value = "unknown", value_parser = unseen)]
    pub unseen: crate::depth::Unseen,
}

fn unseen(text: &str) -> std::result::Result<crate::depth::Unseen, String> {
    crate::depth::Unseen::from_name(text).ok_or_else(|| format!("'{text}': expected free, occluded or unknown"))
}

impl ObstacleArgs {
    pub fn source(&self) -> Result<ObstacleSource> {
        ObstacleSource::from_flag(&self.obstacles, self.depth_size, self.voxel, self.unseen)
            .map_err(|e| Error::flag(format!("--obstacles {e}")))
    }
}

/// How candidates are decoded: scene up axis, arm configurations, tolerances, grid, robot,
/// obstacles.
#[derive(Args, Debug, Clone)]
pub struct DecodeArgs {
    /// Up axis of the scene file (y for HM3D / Habitat / glTF sources).
    #[arg(long, default_value = "z")]
    pub up: Up,
    /// Arm configurations file (default: the shipped assets/arm_configs.json).
    #[arg(long)]
    pub arm_configs: Option<PathBuf>,
    #[command(flatten)]
    pub tol: TolArgs,
    #[command(flatten)]
    pub grid: GridArgs,
    /// Collision geometry of the Panda: capsules, or Franka's convex collision meshes (with
    /// the capsules enclosing them as the broad phase; default: the decoder's, meshes or
    /// capsules; a URDF robot: its own collision elements).
    #[arg(long = "collision-model", value_enum)]
    pub collision: Option<CollisionGeometry>,
    #[command(flatten)]
    pub robot: RobotFileArgs,
    #[command(flatten)]
    pub obstacles: ObstacleArgs,
}

impl DecodeArgs {
    /// Whether every decode flag but `--up` is left at its default: a command that decodes only
    /// on request refuses them otherwise (the defaults are clap's, so parsed, not restated).
    pub fn only_up_given(&self) -> bool {
        #[derive(clap::Parser)]
        struct Defaults {
            #[command(flatten)]
            d: DecodeArgs,
        }
        <Defaults as clap::Parser>::try_parse_from(["mpao"]).is_ok_and(|x| {
            let d = DecodeArgs { up: self.up, ..x.d };
            format!("{d:?}") == format!("{self:?}")
        })
    }

    /// The checked decode settings: the robot, and arm configurations for its joints.
    pub fn config(&self) -> Result<Decode> {
        let urdf = self.robot.urdf.is_some();
        let decoder = self.tol.decoder;
        let collision = match (urdf, self.collision) {
            (_, Some(c)) => c,
            (false, None) => decoder.collision(),
            (true, None) => CollisionGeometry::Capsules,
        };
        let robot = RobotSource { collision, ..self.robot.source() };
        let dof = match urdf {
            false => panda::LIMITS.len(),
            true => crate::io::robot::load_robot(&robot)?.0.kin.dof(),
        };
        if urdf && self.arm_configs.is_none() && dof != panda::LIMITS.len() {
            return Err(Error::flag(format!(
                "the shipped arm configurations are the Panda's ({} joints); this URDF's chain has {dof}: give --arm-configs FILE (`mpao arm-configs` makes one)",
                panda::LIMITS.len()
            )));
        }
        Ok(Decode {
            up: self.up,
            arms: crate::io::arm_configs::load_arm_configs(self.arm_configs.as_deref(), dof)?,
            opts: self.tol.options(),
            grid: self.grid.grid(urdf, decoder)?,
            robot,
            obstacles: self.obstacles.source()?,
            grasps: 1,
        })
    }
}

/// How many grasps per handle are candidates (`object::grasp`).
#[derive(Args, Debug, Clone)]
pub struct GraspArgs {
    /// Grasps per handle, 1 to 6: the paper's one grasp (the TCP at the handle's centre), then
    /// the fingertips, the wrist flipped, both, and two positions along the handle
    /// (docs/grasps.md). Candidates are Θ × grasps; labels say which grasp.
    #[arg(long, default_value_t = 1, value_parser = grasp_count)]
    pub grasps: usize,
}

fn grasp_count(text: &str) -> std::result::Result<usize, String> {
    let max = crate::object::grasp::MAX_GRASPS;
    let bad = || format!("expected 1 (the paper's grasp) to {max} grasps per handle");
    let k: usize = text.parse().map_err(|_| bad())?;
    crate::object::grasp::check_count(k).map_err(|_| bad())
}
