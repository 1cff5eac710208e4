//! The procedural dataset: kitchens and bathrooms in the shape of ArtObjSim (the paper's HM3D
//! dataset, not available here). Pure computation: scenes come back as meshes and objects;
//! `io::dataset` writes them. Deterministic for a seed.
//!
//! Layout conventions. A room spans x ∈ [0, L], y ∈ [0, D], floor z = 0. Cabinet runs stand
//! against a wall; each run has local coordinates (x along the wall, y out of the wall into the
//! room, z up). Fronts are inset in their carcass with a 12 mm reveal, so the carcass lies
//! outside the region `Scene::without_part` removes; anything solid behind a front starts at
//! least 15 mm behind the front's back face.

mod bathroom;
pub mod builder;
mod kitchen;
mod layout;

use crate::geometry::TriMesh;
use crate::object::ArticulatedObject;
use crate::split::Split;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoomKind {
    Kitchen,
    Bathroom,
}

pub struct GeneratedScene {
    pub name: String,
    pub kind: RoomKind,
    pub mesh: TriMesh,
    pub objects: Vec<ArticulatedObject>,
}

/// Seed and size of the embedded default dataset (`assets/dataset`).
pub const DEFAULT_SEED: u64 = 7;
pub const DEFAULT_SCENES: usize = 9;

/// Which split a scene of `n` goes to: about 65 : 17 : 15 like ArtObjSim, every split non-empty
/// when n >= 3 (test and val take the last scenes).
pub fn split_of(i: usize, n: usize) -> Split {
    if n < 3 {
        return Split::Train;
    }
    let test = ((n as f64 * 15.0 / 97.0).round() as usize).max(1);
    let val = ((n as f64 * 17.0 / 97.0).round() as usize).max(1);
    if i >= n - test {
        Split::Test
    } else if i >= n - test - val {
        Split::Val
    } else {
        Split::Train
    }
}

/// Scene `i` of a dataset with `seed`: every third scene is a bathroom, the rest kitchens.
pub fn generate_scene(seed: u64, i: usize) -> GeneratedScene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(i as u64 + 1)));
    if i % 3 == 2 {
        bathroom::bathroom(&format!("bathroom_{i:03}"), &mut rng)
    } else {
        kitchen::kitchen(&format!("kitchen_{i:03}"), &mut rng)
    }
}

const WOOD: [[u8; 3]; 4] = [[205, 180, 140], [240, 238, 230], [120, 140, 160], [90, 110, 90]];
const CARCASS: [u8; 3] = [225, 222, 215];
const COUNTER: [u8; 3] = [70, 70, 75];
const STEEL: [u8; 3] = [170, 172, 178];
const DARK: [u8; 3] = [40, 40, 45];
const HANDLE: [u8; 3] = [150, 150, 155];
const FLOOR: [u8; 3] = [150, 120, 95];
const WALL: [u8; 3] = [235, 232, 225];
const CERAMIC: [u8; 3] = [248, 248, 250];

/// How far a down-hinged door (oven, dishwasher) opens while a gripper holds its handle: the
/// handle's face turns towards the floor as the door falls open, and the hand holding it lies
/// behind the grasp along the face normal — Franka's hand and wrist reach `HAND_DEPTH` behind
/// the grasp point. The door opens until that hand would come within `FLOOR_CLEARANCE` of the
/// floor, at most 90°. `hinge_z`: hinge height; `up`: handle height above the hinge; `out`:
/// the handle's standoff from the face.
pub fn held_down_hinge_range(hinge_z: f64, up: f64, out: f64) -> f64 {
    const HAND_DEPTH: f64 = 0.30;
    const FLOOR_CLEARANCE: f64 = 0.05;
    let clear = |a: f64| hinge_z + up * a.cos() - (out + HAND_DEPTH) * a.sin() >= FLOOR_CLEARANCE;
    let step = 0.5f64.to_radians();
    let mut a = 0.0;
    while a + step <= std::f64::consts::FRAC_PI_2 + 1e-12 && clear(a + step) {
        a += step;
    }
    a
}
