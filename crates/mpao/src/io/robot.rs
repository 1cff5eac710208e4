//! Where a robot comes from: the embedded Panda (default) or a URDF file, with optional SRDF,
//! package search path and chain overrides.

use crate::error::{Error, Result};
use crate::feasibility::RobotAtHeight;
use crate::geometry::{PlacedShape, Shape};
use crate::io::mesh::load_mesh_bytes;
use crate::io::urdf::{LoadOptions, PackagePath, load_urdf_file, parse_srdf_disabled, parse_urdf};
use crate::math::Pose;
use crate::robot::panda;
use crate::robot::{Footprint, Robot};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The embedded Panda for a column of height `mount_height` (`panda::urdf`), read by the same
/// loader as any URDF, with the shipped SRDF's excluded pairs.
pub fn panda_model(mount_height: f64) -> Result<crate::robot::RobotModel> {
    let text = panda::urdf(mount_height);
    let name = Path::new("<embedded panda.urdf>");
    let mut model = parse_urdf(&text, name, Path::new("."), &LoadOptions::default())?.model;
    model.disabled_collisions = parse_srdf_disabled(panda::SRDF, Path::new("<embedded panda.srdf>"), &model)?;
    Ok(model)
}

#[derive(Debug, Clone, Default)]
pub struct RobotSource {
    /// None: the embedded Panda on its column.
    pub urdf: Option<PathBuf>,
    pub srdf: Option<PathBuf>,
    pub package_paths: Vec<PathBuf>,
    /// Column height of the embedded Panda (m; None: `panda::DEFAULT_MOUNT_HEIGHT`); of a URDF
    /// robot, the height of its root above the floor (None: as the file says).
    pub base_height: Option<f64>,
    pub base_link: Option<String>,
    pub tip: Option<String>,
    pub visual_meshes: bool,
    /// Collision geometry of the embedded Panda.
    pub collision: CollisionGeometry,
}

/// Which collision geometry the embedded Panda is checked with.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum CollisionGeometry {
    /// The 17 capsules and the column (docs/panda.md): `--decoder paper`, fastest, conservative.
    #[default]
    Capsules,
    /// Franka's own convex collision meshes (finger boxes), with the capsules that enclose them
    /// as the broad phase: a capsule contact counts only when the meshes touch too.
    Meshes,
}

/// Heights a URDF robot's root may be raised to (m): 0 (as its file says) to 3.
pub fn check_urdf_mount_height(h: f64) -> Result<()> {
    if h.is_finite() && (0.0..=3.0).contains(&h) {
        Ok(())
    } else {
        Err(Error::flag(format!("height {h}: expected a mount height in metres, 0 to 3")))
    }
}

/// The robot and the non-fatal warnings of loading it.
pub fn load_robot(src: &RobotSource) -> Result<(Robot, Vec<String>)> {
    let no_held = |_: &str| None;
    match &src.urdf {
        None => {
            let h = src.base_height.unwrap_or(panda::DEFAULT_MOUNT_HEIGHT);
            panda::check_mount_height(h)?;
            let mut model = panda_model(h)?;
            if let Some(s) = &src.srdf {
                model.disabled_collisions = read_srdf(s, &model)?;
            }
            let base = src.base_link.as_deref().unwrap_or(panda::BASE_LINK);
            let tip = src.tip.as_deref().unwrap_or(panda::TIP_FRAME);
            let mut robot = Robot::new(model, Some(base), Some(tip), Some(panda::READY.to_vec()), &no_held)?;
            // The column is the base only when the chain starts at it.
            if base == panda::BASE_LINK {
                robot.footprint = Some(Footprint {
                    radius: panda::COLUMN_RADIUS,
                    mount_height: h,
                    clear_above_mount: panda::LINK1_TOP,
                });
            }
            if src.collision == CollisionGeometry::Meshes {
                robot.collision.exact = Some(panda_exact_shapes(&robot)?);
            }
            Ok((robot, Vec::new()))
        }
        Some(path) => {
            if src.collision != CollisionGeometry::Capsules {
                return Err(Error::flag(
                    "--collision-model applies to the embedded Panda only (a URDF robot uses its own collision elements)",
                ));
            }
            let opts = LoadOptions {
                package_path: PackagePath::from_env(&src.package_paths),
                visual_meshes: src.visual_meshes,
                ..LoadOptions::default()
            };
            let loaded = load_urdf_file(path, &opts)?;
            let mut model = loaded.model;
            if let Some(s) = &src.srdf {
                model.disabled_collisions = read_srdf(s, &model)?;
            }
            // A Panda description (same joint names) starts cold IK from Franka's ready pose.
            let home = (model.joint_index("panda_joint1").is_some()).then(|| panda::READY.to_vec());
            let mut base = src.base_link.clone();
            if let Some(h) = src.base_height {
                check_urdf_mount_height(h)?;
            }
            // On a pedestal the URDF does not model: the chain starts on the floor under it.
            if let Some(h) = src.base_height.filter(|h| *h > 0.0) {
                let root = model.links[model.root].name.clone();
                if base.as_ref().is_some_and(|b| *b != root) {
                    return Err(Error::flag(format!(
                        "a mount height puts the URDF's root '{root}' on a pedestal: the chain then starts at its root, not --base-link {}",
                        base.unwrap_or_default()
                    )));
                }
                model = model.mounted(h);
                base = Some(crate::robot::model::MOUNT_LINK.to_string());
            }
            let robot = Robot::new(model, base.as_deref(), src.tip.as_deref(), home, &no_held)?;
            Ok((robot, loaded.warnings))
        }
    }
}

/// The robots a candidate grid is decoded with, one per column height: the embedded Panda on
/// a column of each height, a URDF robot with its root raised that high (0: as its file says).
pub fn robots_for_heights(src: &RobotSource, heights: &[f64]) -> Result<Vec<RobotAtHeight>> {
    heights
        .iter()
        .map(|&h| {
            let (robot, _) = load_robot(&RobotSource { base_height: Some(h), ..src.clone() })?;
            Ok(RobotAtHeight::new(robot))
        })
        .collect()
}

/// The embedded Panda at every column height of a grid.
pub fn panda_robots(heights: &[f64]) -> Result<Vec<RobotAtHeight>> {
    robots_for_heights(&RobotSource::default(), heights)
}

/// Per kinematic frame of the embedded Panda: Franka's collision meshes (links 0–7, hand) and
/// finger boxes; frames without them (the column) keep their own shapes.
fn panda_exact_shapes(robot: &Robot) -> Result<Vec<Vec<PlacedShape>>> {
    use nalgebra::{Translation3, UnitQuaternion, Vector3};
    let mut meshes = Vec::new();
    for (link, file, bytes) in panda::COLLISION_MESHES {
        let path = PathBuf::from(format!("<embedded {file}>"));
        let (mesh, _) = load_mesh_bytes(bytes, &path, "stl")?;
        meshes.push((*link, Shape::Mesh { mesh: Arc::new(mesh), source: file.to_string() }));
    }
    let finger = |mirror: f64| -> Vec<PlacedShape> {
        panda::FINGER_BOXES
            .iter()
            .map(|&(c, roll, size)| PlacedShape {
                origin: Pose::from_parts(
                    Translation3::new(c[0], mirror * c[1], c[2]),
                    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), mirror * roll),
                ),
                shape: Shape::Cuboid { half_extents: Vector3::new(size[0], size[1], size[2]) * 0.5 },
                rgba: None,
                name: None,
            })
            .collect()
    };
    let kin = &robot.kin;
    Ok((0..kin.frame_names().count())
        .map(|fi| {
            let name = robot.model.links[kin.frame_link(fi)].name.as_str();
            if let Some((_, shape)) = meshes.iter().find(|(l, _)| *l == name) {
                return vec![PlacedShape { origin: Pose::identity(), shape: shape.clone(), rgba: None, name: None }];
            }
            match name {
                "panda_leftfinger" => finger(1.0),
                "panda_rightfinger" => finger(-1.0),
                _ => robot.collision.frames[fi].clone(),
            }
        })
        .collect())
}

fn read_srdf(path: &PathBuf, model: &crate::robot::RobotModel) -> Result<Vec<(String, String, String)>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_srdf_disabled(&text, path, model)
}
