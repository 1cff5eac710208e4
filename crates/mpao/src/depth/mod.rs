//! Obstacles seen by a depth camera (the paper's test-time setting): the static geometry a plan
//! is checked against is only what one or more depth images show, not the full scene.
//!
//! Representation. Every valid depth pixel is back-projected to a world point; points inside
//! the closed part's region are dropped (the part is simulated from its annotation) and so are
//! points outside the robot's workspace. The rest mark voxels of a regular grid (side
//! `voxel`, `DEFAULT_VOXEL` = 2 cm, aligned so that z = 0 is a layer of voxel centres: a floor
//! at z = 0 fills [−1, 1] cm, below the column's 2 cm floor gap). **An obstacle is an occupied
//! voxel's cube.** Cubes close the gaps between neighbouring pixels' points (a pixel covers
//! ≤ 2 cm up to 3 m away at 224 px and 80°), so a thin link cannot slip between samples of a
//! seen surface — except where the surface is seen at a grazing angle: a side wall 10 cm beside
//! the camera is sampled every ~14 cm in depth near the handle, wide enough for a hand to slip
//! through (doors next to a room's side wall). So **the space behind the seen
//! surfaces is occupied too** (`Unseen::Occluded`): every voxel of the workspace whose centre
//! lies inside some view's image at or beyond the depth its pixel sees, unless another view saw
//! it free; the part's region stays free (it is simulated). And by default (`Unseen::Unknown`)
//! so is the space outside every view: below view 0 of a wall cabinet the robot's column can meet
//! a low drawer handle no image shows. Rays that meet no surface (the rooms have no
//! ceiling) are free along their length. `Unseen::Free`, the paper's reading, keeps only the
//! seen surfaces. With view 0 alone `Unseen::Unknown` loses half the doors (the column's foot
//! is below the image), so the default views are 0 and `render::FLOOR_VIEW`, down at the floor
//! where the robot will stand.
//!
//! Query. A Euclidean distance transform (Felzenszwalb–Huttenlocher, exact, on voxel centres)
//! gives every voxel the distance to the nearest occupied centre. A capsule is free when, at
//! samples along its segment, that distance minus the offsets of the sample from its cell
//! centre, of a cube's half diagonal and of half the sample spacing still exceeds its radius — a
//! few memory reads per capsule. Otherwise (near a surface) the occupied cubes inside the shape's
//! bounds are tested exactly with parry. Other shapes use their bounding sphere for the quick
//! test. The grid (MBs) is read only where a table of per-block minima (4³ voxels, KBs) and one
//! read at a capsule's midpoint cannot decide: exact bounds, so every answer is the grid's.
//! Rays walk the grid cell by cell (Amanatides–Woo); the normal of a hit is the mean of
//! its points' surface normals, turned towards the camera that saw them.

use crate::candidates::GridSpec;
use crate::collide::{Obstacles, parry_pose};
use crate::math::Pose;
use crate::object::ArticulatedObject;
use crate::render::{View, render_view};
use crate::scene::{Scene, part_region, part_region_bounds};
use nalgebra::{Point3, Vector3};
use parry3d::math::Vector as PV;
use parry3d::shape::{Cuboid, Shape};
use std::collections::HashMap;

mod edt;
mod grid;
mod sight;

pub use grid::DepthObstacles;

/// Depth obstacles as recordings draw them (`DepthObstacles::drawing`): centres of the voxels
/// holding seen points and of the surface of the unseen space taken as occupied, and the voxel
/// side.
#[derive(Debug, Clone, Default)]
pub struct DepthDrawing {
    pub seen: Vec<Point3<f64>>,
    pub unseen: Vec<Point3<f64>>,
    pub voxel: f64,
}

/// Voxel side (m) unless told otherwise.
pub const DEFAULT_VOXEL: f64 = 0.02;

/// Distance of an empty grid line in the transform (voxels²): effectively infinite.
const FAR: f64 = 1e12;

/// A test of world points (shared by the voxelising threads).
pub type PointTest<'a> = dyn Fn(&Point3<f64>) -> bool + Sync + 'a;

/// What depth obstacles assume about space no view saw free (`--unseen`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Unseen {
    /// Only the seen surfaces are obstacles (the paper's setting).
    Free,
    /// Also the space behind the seen surfaces, inside some view's image, within the robot's
    /// workspace; space outside every view is free.
    Occluded,
    /// Only what some view saw free is free: behind surfaces and outside every view occupied.
    /// The default: the only setting with no false feasible candidate on the datasets measured
    /// (docs/partial.md).
    #[default]
    Unknown,
}

impl Unseen {
    pub const ALL: [Unseen; 3] = [Unseen::Free, Unseen::Occluded, Unseen::Unknown];

    pub fn name(self) -> &'static str {
        match self {
            Unseen::Free => "free",
            Unseen::Occluded => "occluded",
            Unseen::Unknown => "unknown",
        }
    }

    pub fn from_name(text: &str) -> Option<Unseen> {
        Unseen::ALL.into_iter().find(|u| u.name() == text)
    }
}

/// A world point seen in a depth image and the surface normal there (unit, towards the camera).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    pub point: Point3<f64>,
    pub normal: Vector3<f64>,
}

/// The world points of a view's valid depth pixels (pixel centres) with their normals: the
/// cross product of the steps to the right and down neighbours where both lie on the same
/// surface (depth within 5 cm + 3 % of the pixel's), else the direction back to the camera.
pub fn surface_points(view: &View) -> Vec<SurfacePoint> {
    let cam = &view.camera;
    let (w, h) = (cam.width as usize, cam.height as usize);
    let eye = Point3::from(cam.pose.translation.vector);
    let at = |u: usize, v: usize| -> Option<Point3<f64>> {
        let d = *view.depth.get(v * w + u)? as f64;
        (d > 0.0 && d.is_finite()).then(|| cam.back_project(u as f64 + 0.5, v as f64 + 0.5, d))
    };
    let mut out = Vec::with_capacity(w * h);
    for v in 0..h {
        for u in 0..w {
            let Some(p) = at(u, v) else { continue };
            let depth = view.depth[v * w + u] as f64;
            let same = |q: Option<Point3<f64>>, qd: Option<f32>| match (q, qd) {
                (Some(q), Some(qd)) if ((qd as f64) - depth).abs() < 0.05 + 0.03 * depth => Some(q),
                _ => None,
            };
            let right = if u + 1 < w { same(at(u + 1, v), view.depth.get(v * w + u + 1).copied()) } else { None };
            let down = if v + 1 < h { same(at(u, v + 1), view.depth.get((v + 1) * w + u).copied()) } else { None };
            let to_eye = (eye - p).normalize();
            let n = match (right, down) {
                (Some(r), Some(d)) => {
                    let n = (r - p).cross(&(d - p));
                    if n.norm() > 1e-12 { n.normalize() } else { to_eye }
                }
                _ => to_eye,
            };
            let normal = if n.dot(&to_eye) < 0.0 { -n } else { n };
            out.push(SurfacePoint { point: p, normal });
        }
    }
    out
}

/// How far (m) from a base of the grid, horizontally, and above the highest column the robot can
/// reach: a Panda reaches 0.855 m from its shoulder, plus the hand (0.21 m) and its collision
/// radii; 1.4 m leaves room for larger arms.
pub const REACH: f64 = 1.4;

/// The box the robot can touch from any base of the grid: points outside it are dropped.
pub fn workspace(grid: &GridSpec, obj: &ArticulatedObject) -> (Point3<f64>, Point3<f64>) {
    let (mut lo, mut hi) =
        (Point3::new(f64::INFINITY, f64::INFINITY, 0.0), Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, 0.0));
    for (r, c) in [
        (0, 0),
        (grid.rows.saturating_sub(1), 0),
        (0, grid.cols.saturating_sub(1)),
        (grid.rows.saturating_sub(1), grid.cols.saturating_sub(1)),
    ] {
        let b = grid.base_pose(obj, r, c).translation.vector;
        lo = lo.inf(&Point3::new(b.x, b.y, 0.0));
        hi = hi.sup(&Point3::new(b.x, b.y, 0.0));
    }
    let top = grid.heights.iter().copied().fold(0.0, f64::max) + REACH;
    (Point3::new(lo.x - REACH, lo.y - REACH, -0.1), Point3::new(hi.x + REACH, hi.y + REACH, top))
}

/// A view of the obstacle setting's list: an index of `render::view_spec` (0 to 1000), or
/// `floor` (`render::FLOOR_VIEW`).
fn view_index(text: &str) -> Option<usize> {
    match text {
        "floor" => Some(crate::render::FLOOR_VIEW),
        _ => text.parse().ok().filter(|&k| k <= 1000),
    }
}

fn view_name(k: usize) -> String {
    if k == crate::render::FLOOR_VIEW { "floor".into() } else { k.to_string() }
}

/// What plans are checked against: the full static scene (the scene without the part), or only
/// what depth images of the object show (the paper's test-time setting).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum ObstacleSource {
    #[default]
    Full,
    Depth(DepthSpec),
}

impl ObstacleSource {
    /// The command line's form: `full`, `depth` (views 0 and floor) or `depth:K+K+…` (view
    /// indices, `floor` for `render::FLOOR_VIEW`), with the image side and voxel size of the
    /// depth obstacles.
    pub fn from_flag(text: &str, size: u32, voxel: f64, unseen: Unseen) -> Result<ObstacleSource, String> {
        let bad = || format!("'{text}': expected full, depth or depth:K[+K...] (view indices 0-1000, or floor)");
        let views = match text.split_once(':') {
            None if text == "full" => return Ok(ObstacleSource::Full),
            // View 0 and the floor where the robot will stand: one image cannot say whether the
            // base is free below it (docs/partial.md).
            None if text == "depth" => vec![0, crate::render::FLOOR_VIEW],
            Some(("depth", list)) => {
                let v: Vec<usize> =
                    list.split('+').map(|k| view_index(k.trim()).ok_or_else(bad)).collect::<Result<_, _>>()?;
                if v.is_empty() {
                    return Err(bad());
                }
                v
            }
            _ => return Err(bad()),
        };
        if !(voxel.is_finite() && (0.002..=0.2).contains(&voxel)) {
            return Err(format!("voxel {voxel}: expected 0.002 to 0.2 m"));
        }
        Ok(ObstacleSource::Depth(DepthSpec { views, size, seed: 0, voxel, unseen }))
    }

    /// The name label files record: `full`, or `depth:K+K@SIZEpx/VOXELm`, followed by
    /// `/occluded` or `/unknown` unless unseen space is free (the names of older files).
    pub fn name(&self) -> String {
        match self {
            ObstacleSource::Full => "full".into(),
            ObstacleSource::Depth(d) => {
                let v: Vec<String> = d.views.iter().map(|&k| view_name(k)).collect();
                let unseen = match d.unseen {
                    Unseen::Free => String::new(),
                    u => format!("/{}", u.name()),
                };
                format!("depth:{}@{}px/{}m{unseen}", v.join("+"), d.size, d.voxel)
            }
        }
    }

    /// Reads back what `name` writes.
    pub fn from_name(name: &str) -> Option<ObstacleSource> {
        if name == "full" {
            return Some(ObstacleSource::Full);
        }
        let rest = name.strip_prefix("depth:")?;
        let (views, rest) = rest.split_once('@')?;
        let (size, voxel) = rest.split_once("px/")?;
        let views = views.split('+').map(view_index).collect::<Option<Vec<usize>>>()?;
        let (voxel, unseen) = match voxel.split_once('/') {
            None => (voxel, Unseen::Free),
            Some((v, u)) => (v, Unseen::from_name(u).filter(|&u| u != Unseen::Free)?),
        };
        let voxel: f64 = voxel.strip_suffix('m')?.parse().ok()?;
        Some(ObstacleSource::Depth(DepthSpec { views, size: size.parse().ok()?, seed: 0, voxel, unseen }))
    }

    pub fn is_full(&self) -> bool {
        *self == ObstacleSource::Full
    }
}

impl std::fmt::Display for ObstacleSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(&self.name())
    }
}

impl serde::Serialize for ObstacleSource {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

impl<'de> serde::Deserialize<'de> for ObstacleSource {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        ObstacleSource::from_name(&s).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "obstacles '{s}': expected full or depth:K[+K...]@SIZEpx/VOXELm[/occluded|/unknown]"
            ))
        })
    }
}

// The name `name` writes, as a schema: `full` or `depth:…`.
#[cfg(feature = "schema")]
impl schemars::JsonSchema for ObstacleSource {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "ObstacleSource".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "type": "string",
            "description": "What plans were checked against: `full`, or `depth:K+K@SIZEpx/VOXELm` with `/occluded` or `/unknown` where unseen space is not free.",
            "pattern": r"^(full|depth:(\d+|floor)(\+(\d+|floor))*@\d+px/[0-9.eE+-]+m(/occluded|/unknown)?)$"
        })
    }
}

/// Where depth obstacles come from: views `views` of the object (`render::view_spec` with
/// `seed`) at `size` × `size`, voxels of `voxel` m, and what unseen space is taken to be.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthSpec {
    pub views: Vec<usize>,
    pub size: u32,
    pub seed: u64,
    pub voxel: f64,
    pub unseen: Unseen,
}

impl DepthSpec {
    /// Renders the views in the full scene (closed part in place, as a camera sees it) and keeps
    /// what the robot could touch outside the part. None when nothing is left.
    pub fn obstacles(&self, full: &Scene, obj: &ArticulatedObject, grid: &GridSpec) -> Option<DepthObstacles> {
        let views: Vec<View> = self.views.iter().map(|&k| render_view(full, obj, k, self.seed, self.size).1).collect();
        DepthObstacles::from_views(&views, workspace(grid, obj), obj, self.voxel, self.unseen)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obstacle_names_round_trip_and_older_names_mean_unseen_space_free() {
        for unseen in Unseen::ALL {
            for views in [vec![0], vec![0, 2, 5], vec![0, crate::render::FLOOR_VIEW]] {
                let s = ObstacleSource::Depth(DepthSpec { views, size: 96, seed: 0, voxel: 0.01, unseen });
                assert_eq!(ObstacleSource::from_name(&s.name()), Some(s.clone()), "{}", s.name());
            }
        }
        let old = ObstacleSource::from_name("depth:0@224px/0.02m").unwrap();
        assert!(matches!(old, ObstacleSource::Depth(DepthSpec { unseen: Unseen::Free, .. })));
        assert_eq!(
            ObstacleSource::from_flag("depth", 224, 0.02, Unseen::Occluded).unwrap().name(),
            "depth:0+floor@224px/0.02m/occluded"
        );
        assert_eq!(
            ObstacleSource::from_flag("depth:3+floor+0", 224, 0.02, Unseen::Unknown).unwrap().name(),
            "depth:3+floor+0@224px/0.02m/unknown"
        );
        for bad in ["depth:1001", "depth:flor", "depth:0+"] {
            assert!(ObstacleSource::from_flag(bad, 224, 0.02, Unseen::Unknown).is_err(), "{bad}");
        }
        for bad in ["depth:0@224px/0.02m/free", "depth:0@224px/0.02m/x", "depth:0@224px/0.02m/"] {
            assert_eq!(ObstacleSource::from_name(bad), None, "{bad}");
        }
    }
}
