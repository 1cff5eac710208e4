//! ArtObjSim from the MPAO release's files: where each annotated image was taken
//! (`scenes_dict.npy`'s per-scene pose and the image name `<scene>_<band>_<k>.png`), and the
//! merging of one part lifted from several images. No I/O (the files are read by `io::pickle`
//! and `io::scale`; `mpao import-scale` puts it together).
//!
//! Cameras. Per scene the release gives `base_position` (Habitat: y up) and `num_rotations`;
//! image `<band>_<k>` is taken at `base_position` (+1 m in y for `top`), yaw k · 360°/n,
//! pitch −30° (`top`), 0° (`cent`) or +30° (`bot`), from the quaternion of scipy's extrinsic
//! `xyz` Euler angles [180°, yaw, pitch], which scipy writes (x, y, z, w). Habitat reads a
//! quaternion w first, so the sensor rotation the images were rendered with is that
//! quaternion's four numbers read as (w, x, y, z). Read that way — and only that way — every
//! camera stands upright (image up has a positive world-up component), `top` looks down 30°,
//! `bot` up 30°, and k turns the view about the vertical by k · 60°; read as scipy meant it,
//! the cameras would hang upside down or rolled ±30° about their view axis (tests/it/release.rs
//! checks both). The rotation is Habitat's camera convention (x right, y up, looking along −z);
//! mpao's cameras are OpenCV's (y down, looking along +z): one turn of 180° about x between
//! them. Habitat's frame becomes mpao's z-up frame as scene meshes do with `--up y`.
//! Intrinsics: 90° horizontal field of view, square pixels, principal point at the centre.

use crate::math::Pose;
use crate::object::ArticulatedObject;
use crate::render::Camera;
use nalgebra::{Matrix3, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3};

/// One scene's entry of `scenes_dict.npy`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenePose {
    /// Habitat frame (y up), m.
    pub base_position: [f64; 3],
    /// Rotations per band (6 in the release: 60° apart).
    pub num_rotations: u32,
    /// As the file gives them (the release's band pitches are −30°, 0°, +30°).
    pub vertical_angles: Vec<f64>,
}

/// The three camera heights and pitches of the release.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Band {
    Top,
    Cent,
    Bot,
}

impl Band {
    pub fn parse(s: &str) -> Option<Band> {
        match s {
            "top" => Some(Band::Top),
            "cent" => Some(Band::Cent),
            "bot" => Some(Band::Bot),
            _ => None,
        }
    }

    /// Height above `base_position` (m) and pitch (deg; negative looks down).
    pub fn offset_and_pitch(self) -> (f64, f64) {
        match self {
            Band::Top => (1.0, -30.0),
            Band::Cent => (0.0, 0.0),
            Band::Bot => (0.0, 30.0),
        }
    }
}

/// An image name of the release, `<scene>_<band>_<k>.png`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImageName {
    pub scene: String,
    pub band: Band,
    pub k: u32,
}

pub fn parse_image_name(filename: &str) -> Option<ImageName> {
    let stem = filename.rsplit('/').next()?.strip_suffix(".png").unwrap_or(filename);
    let mut it = stem.rsplitn(3, '_');
    let k = it.next()?.parse().ok()?;
    let band = Band::parse(it.next()?)?;
    let scene = it.next().filter(|s| !s.is_empty())?.to_string();
    Some(ImageName { scene, band, k })
}

/// Side of the release's square images (px) and their horizontal field of view (deg).
pub const IMAGE_SIZE: u32 = 1920;
pub const HFOV_DEG: f64 = 90.0;

/// The release's quaternion (x, y, z, w) of image (yaw, pitch), deg: scipy's extrinsic `xyz`
/// Euler angles [180°, yaw, pitch] (R = Rz(pitch) · Ry(yaw) · Rx(180°)).
pub fn release_quaternion_xyzw(yaw_deg: f64, pitch_deg: f64) -> [f64; 4] {
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), pitch_deg.to_radians())
        * Rotation3::from_axis_angle(&Vector3::y_axis(), yaw_deg.to_radians())
        * Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let q = UnitQuaternion::from_rotation_matrix(&r);
    [q.i, q.j, q.k, q.w]
}

/// How the release's quaternion becomes the sensor rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QuaternionOrder {
    /// Its numbers read w first, as Habitat reads a quaternion (what the images were made with).
    WFirst,
    /// As scipy wrote it (x, y, z, w) — cameras upside down or rolled; for comparison only.
    AsWritten,
}

/// Habitat's sensor rotation (camera x right, y up, looking along −z → Habitat world) of an
/// image.
pub fn sensor_rotation(yaw_deg: f64, pitch_deg: f64, order: QuaternionOrder) -> UnitQuaternion<f64> {
    let [a, b, c, d] = release_quaternion_xyzw(yaw_deg, pitch_deg);
    let q = match order {
        QuaternionOrder::WFirst => Quaternion::new(a, b, c, d),
        QuaternionOrder::AsWritten => Quaternion::new(d, a, b, c),
    };
    UnitQuaternion::from_quaternion(q)
}

/// Habitat's y-up frame → mpao's z-up frame: (x, y, z) → (x, −z, y), as `--up y`.
fn habitat_to_mpao() -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0)
}

/// The camera of image (band, k) of a scene, in mpao's z-up frame, `size` px square.
pub fn camera(pose: &ScenePose, band: Band, k: u32, size: u32, order: QuaternionOrder) -> Camera {
    let (dy, pitch) = band.offset_and_pitch();
    let yaw = k as f64 * 360.0 / pose.num_rotations.max(1) as f64;
    let gl_to_cv = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    let t = habitat_to_mpao();
    let r = t * sensor_rotation(yaw, pitch, order).to_rotation_matrix().matrix() * gl_to_cv;
    let [x, y, z] = pose.base_position;
    let eye = t * Vector3::new(x, y + dy, z);
    let f = size as f64 / 2.0 / (HFOV_DEG.to_radians() / 2.0).tan();
    Camera {
        width: size,
        height: size,
        fx: f,
        fy: f,
        cx: size as f64 / 2.0,
        cy: size as f64 / 2.0,
        pose: Pose::from_parts(
            Translation3::from(eye),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
        ),
    }
}

/// Faces of one scene whose centres lie within this distance (m) are one part (the release's
/// rule).
pub const SAME_PART: f64 = 0.1;

/// Groups of the same part: indices into `objects`, each group's members in input order,
/// groups in the order of their first member. Single linkage: a face within `SAME_PART` of any
/// member joins the group (a chain of close sightings is one part).
pub fn same_parts(objects: &[&ArticulatedObject]) -> Vec<Vec<usize>> {
    let n = objects.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for i in 0..n {
        for j in i + 1..n {
            if (objects[i].center() - objects[j].center()).norm() < SAME_PART {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut of_root = std::collections::BTreeMap::new();
    for i in 0..n {
        let r = root(&mut parent, i);
        let g = *of_root.entry(r).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[g].push(i);
    }
    groups
}
