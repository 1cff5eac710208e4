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
pub mod real;

use crate::geometry::TriMesh;
use crate::object::ArticulatedObject;
use crate::split::Split;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// Which of `objects` are real ones placed in the room (`generate --objects`).
    pub real: Vec<real::RealEntry>,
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

/// Scene `i` of a dataset with `seed` in the classic style: every third scene is a bathroom,
/// the rest kitchens.
pub fn generate_scene(seed: u64, i: usize) -> GeneratedScene {
    generate_scene_with(seed, i, Variety::Classic)
}

/// A dataset's scenes 0..n with `seed` and `variety`, and the command that makes them (the
/// manifest's `generator`).
pub fn generate_dataset(scenes: usize, seed: u64, variety: Variety) -> (Vec<GeneratedScene>, String) {
    let generated = (0..scenes).map(|i| generate_scene_with(seed, i, variety)).collect();
    (generated, generator_command(scenes, seed, variety))
}

/// The command that makes a dataset (its manifest's `generator`).
pub fn generator_command(scenes: usize, seed: u64, variety: Variety) -> String {
    let mut how = format!("mpao generate --scenes {scenes} --seed {seed}");
    if variety != Variety::Classic {
        how += &format!(" --variety {}", variety.name());
    }
    how
}

impl std::str::FromStr for Variety {
    type Err = crate::Error;
    fn from_str(s: &str) -> crate::Result<Variety> {
        [Variety::Classic, Variety::Varied, Variety::Shifted, Variety::Wide]
            .into_iter()
            .find(|v| v.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| crate::Error::flag(format!("--variety {s}: expected classic, varied, shifted or wide")))
    }
}

/// Scene `i` of a dataset with `seed` and `variety`.
pub fn generate_scene_with(seed: u64, i: usize, variety: Variety) -> GeneratedScene {
    generate_scene_real(seed, i, variety, &[])
}

/// A dataset's scenes like `generate_dataset`, with `reals` placed in its kitchens: kitchen k
/// gets, per slot, the k-th real object of that slot (in turn), instead of the procedural one.
/// Without real objects, the scenes are `generate_dataset`'s.
pub fn generate_dataset_real(
    scenes: usize,
    seed: u64,
    variety: Variety,
    reals: &[real::RealObject],
) -> Vec<GeneratedScene> {
    (0..scenes).map(|i| generate_scene_real(seed, i, variety, reals)).collect()
}

/// Scene `i` with `reals` placed (see `generate_dataset_real`).
pub fn generate_scene_real(seed: u64, i: usize, variety: Variety, reals: &[real::RealObject]) -> GeneratedScene {
    let key = seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(i as u64 + 1));
    let mut rng = ChaCha8Rng::seed_from_u64(key);
    let style = Style::draw(variety, &mut ChaCha8Rng::seed_from_u64(key ^ 0x5354_594C_4521_u64));
    if i % 3 == 2 {
        bathroom::bathroom(&format!("bathroom_{i:03}"), &mut rng, &style)
    } else {
        // The k-th kitchen (two of every three scenes).
        let slots = real::RealSlots::for_kitchen(reals, i - i / 3);
        kitchen::kitchen(&format!("kitchen_{i:03}"), &mut rng, &style, slots)
    }
}

/// How much a dataset varies beyond its layout (`mpao generate --variety`). `Classic` is the
/// generator as it always was (the embedded dataset, every earlier seed reproduces); `Varied`
/// draws per scene sizes, heights, handles, clutter and colours from wider ranges (the learned
/// scorer's training data); `Shifted` draws them outside `Varied`'s ranges — taller counters,
/// higher wall cabinets, denser clutter, more knobs, higher seats — to evaluate a model on
/// settings it was not trained on; `Wide` draws `Varied`'s ranges and also how fronts look and
/// open, as real kitchens differ: bars, knobs, routed finger grooves or no handle at all
/// (push-to-open fronts, taken at the importer's synthesized point), thin or thick bars close to
/// the front or far from it, flat or framed (shaker) fronts, one-colour kitchens whose fronts are
/// the carcass's colour, and a wider palette of fronts and handles (`Looks`). The style's draws
/// come from their own random stream, so a classic scene is what it always was.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Variety {
    #[default]
    Classic,
    Varied,
    Shifted,
    Wide,
}

impl Variety {
    pub fn name(self) -> &'static str {
        match self {
            Variety::Classic => "classic",
            Variety::Varied => "varied",
            Variety::Shifted => "shifted",
            Variety::Wide => "wide",
        }
    }
}

/// One scene's dimensions and looks, drawn from its `Variety`.
#[derive(Debug, Clone)]
pub(crate) struct Style {
    /// Base units: top of the carcass (the counter lies on it, 4 cm), depth, plinth height (m).
    pub top: f64,
    pub depth: f64,
    pub plinth: f64,
    /// Wall cabinets: bottom height and depth (m).
    pub wall_z0: f64,
    pub wall_depth: f64,
    /// Chance that a door or a drawer stack has knobs instead of bars.
    pub knob: f64,
    /// A vertical bar's length as a share of its front's height; the handle's distance from a
    /// door's free edge (m).
    pub bar_share: f64,
    pub edge: f64,
    /// Counter and floor clutter counts, inclusive.
    pub counter_clutter: (usize, usize),
    pub floor_clutter: (usize, usize),
    /// Vanity top (m); toilet seat height range, lid width and depth ranges, lid thickness (m).
    pub vanity_top: f64,
    pub seat: (f64, f64),
    pub lid_w: (f64, f64),
    pub lid_d: (f64, f64),
    pub lid_t: f64,
    /// Colours: added to each front's, and to the room's surfaces' (per channel, per scene).
    pub front_tint: [i16; 3],
    pub room_tint: [i16; 3],
    /// Each front panel's own shade offset is drawn within ± this, from a stream of this seed.
    pub panel_shade: i16,
    pub shade_seed: u64,
    /// How fronts look and open beyond the above (`Wide` only; the others: `Looks::default()`).
    pub looks: Looks,
}

/// How a scene's doors and drawers are opened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum Grip {
    /// Bars and knobs (`Style::knob`).
    #[default]
    Handles,
    /// A finger groove routed along the free edge (a drawer's top edge): the point is the
    /// groove's middle, on the face, taken like the importer's synthesized points.
    Groove,
    /// No handle (push-to-open): the importer's synthesized point, `SYNTHESIZED_INSET` inside the
    /// free edge.
    Plain,
}

/// Fronts' looks that only `Variety::Wide` draws. Appliances (fridge, freezer, oven,
/// dishwasher) keep their bars and colours: only the furniture's fronts take these.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Looks {
    pub grip: Grip,
    /// Bars' half thickness (m) and the range their standoff from the front is drawn in (m).
    pub bar_half: f64,
    pub standoff: (f64, f64),
    /// Shaker fronts: a frame this wide (m) around a panel set `FRAME_DEPTH` back; 0: flat.
    pub frame: f64,
    /// Fronts in the carcass's colour (one-colour kitchens, like a lab's grey one).
    pub monochrome: bool,
    /// The furniture's fronts drawn from `PALETTE` instead of `WOOD`.
    pub palette: bool,
    pub handle_color: [u8; 3],
}

impl Default for Looks {
    /// The other varieties' fronts: bars 14 mm thick, 3–4.5 cm off the front, flat fronts.
    fn default() -> Looks {
        Looks {
            grip: Grip::Handles,
            bar_half: 0.007,
            standoff: (0.03, 0.045),
            frame: 0.0,
            monochrome: false,
            palette: false,
            handle_color: HANDLE,
        }
    }
}

impl Looks {
    fn draw(rng: &mut ChaCha8Rng) -> Looks {
        let grip = match rng.random_range(0..10) {
            0..6 => Grip::Handles,
            6..8 => Grip::Groove,
            _ => Grip::Plain,
        };
        // Standoffs from 2 cm: nearer, the paper's grasp puts a finger on the front.
        let near = rng.random_range(0.02..0.035);
        let frame = if grip == Grip::Handles && rng.random_bool(0.35) { rng.random_range(0.04..0.08) } else { 0.0 };
        let monochrome = rng.random_bool(0.3);
        let handle_color = if monochrome && rng.random_bool(0.5) {
            CARCASS
        } else {
            HANDLE_COLORS[rng.random_range(0..HANDLE_COLORS.len())]
        };
        Looks {
            grip,
            bar_half: rng.random_range(0.004..0.01),
            standoff: (near, near + rng.random_range(0.005..0.015)),
            frame,
            monochrome,
            palette: true,
            handle_color,
        }
    }
}

impl Style {
    /// The generator's fixed values: the classic style draws nothing.
    pub(crate) fn classic() -> Style {
        Style {
            top: 0.87,
            depth: 0.6,
            plinth: 0.1,
            wall_z0: 1.45,
            wall_depth: 0.35,
            knob: 0.2,
            bar_share: 0.35,
            edge: 0.05,
            counter_clutter: (2, 5),
            floor_clutter: (0, 2),
            vanity_top: 0.82,
            seat: (0.39, 0.43),
            lid_w: (0.36, 0.42),
            lid_d: (0.42, 0.48),
            lid_t: 0.02,
            front_tint: [0; 3],
            room_tint: [0; 3],
            panel_shade: 0,
            shade_seed: 0,
            looks: Looks::default(),
        }
    }

    pub(crate) fn draw(variety: Variety, rng: &mut ChaCha8Rng) -> Style {
        let mut tint = |r: i16| [0; 3].map(|_: i16| rng.random_range(-r..=r));
        let (front_tint, room_tint) = match variety {
            Variety::Classic => return Style::classic(),
            _ => (tint(45), tint(30)),
        };
        let shifted = variety == Variety::Shifted;
        // Varied ranges, and the shifted ones beside them (never overlapping).
        let pick = |rng: &mut ChaCha8Rng, varied: (f64, f64), shift: (f64, f64)| {
            let (a, b) = if shifted { shift } else { varied };
            rng.random_range(a..=b)
        };
        let top = pick(rng, (0.80, 0.92), (0.95, 1.0));
        let depth = pick(rng, (0.55, 0.65), (0.66, 0.70));
        let plinth = pick(rng, (0.08, 0.14), (0.15, 0.18));
        let wall_z0 = pick(rng, (1.35, 1.55), (1.60, 1.70));
        let wall_depth = pick(rng, (0.30, 0.40), (0.41, 0.45));
        let knob = pick(rng, (0.0, 0.4), (0.5, 0.8));
        let bar_share = pick(rng, (0.25, 0.45), (0.5, 0.6));
        let edge = pick(rng, (0.035, 0.08), (0.09, 0.11));
        // Varied: 1 to a per-scene maximum of 2-5 counter items and 0 to 0-2 floor items.
        let counter_clutter = if shifted { (6, 9) } else { (1, rng.random_range(2..=5)) };
        let floor_clutter = if shifted { (3, 4) } else { (0, rng.random_range(0..=2)) };
        let vanity_top = pick(rng, (0.76, 0.88), (0.90, 0.95));
        let seat_lo = pick(rng, (0.37, 0.43), (0.46, 0.48));
        let lid_w_lo = pick(rng, (0.34, 0.40), (0.45, 0.46));
        let lid_d_lo = pick(rng, (0.40, 0.46), (0.51, 0.52));
        let lid_t = pick(rng, (0.015, 0.03), (0.035, 0.04));
        let panel_shade = if shifted { 25 } else { 12 };
        Style {
            top,
            depth,
            plinth,
            wall_z0,
            wall_depth,
            knob,
            bar_share,
            edge,
            counter_clutter,
            floor_clutter,
            vanity_top,
            seat: (seat_lo, seat_lo + 0.02),
            lid_w: (lid_w_lo, lid_w_lo + 0.04),
            lid_d: (lid_d_lo, lid_d_lo + 0.04),
            lid_t,
            front_tint,
            room_tint,
            panel_shade,
            shade_seed: rng.random(),
            looks: if variety == Variety::Wide { Looks::draw(rng) } else { Looks::default() },
        }
    }

    /// The furniture's front colour of a scene: one draw from `rng` (the palette's), then the
    /// scene's tint, or the carcass's colour in one-colour scenes.
    pub(crate) fn front_color(&self, rng: &mut ChaCha8Rng) -> [u8; 3] {
        let palette: &[[u8; 3]] = if self.looks.palette { &PALETTE } else { &WOOD };
        let c = tinted(palette[rng.random_range(0..palette.len())], self.front_tint);
        if self.looks.monochrome { tinted(CARCASS, self.room_tint) } else { c }
    }
}

/// `c` moved by `d` per channel, kept in 0..=255.
pub(crate) fn tinted(c: [u8; 3], d: [i16; 3]) -> [u8; 3] {
    [0, 1, 2].map(|k| (c[k] as i16 + d[k]).clamp(0, 255) as u8)
}

const WOOD: [[u8; 3]; 4] = [[205, 180, 140], [240, 238, 230], [120, 140, 160], [90, 110, 90]];
/// `Wide`'s fronts: `WOOD` and white, two greys, anthracite, oak, walnut, red, navy.
const PALETTE: [[u8; 3]; 12] = [
    [205, 180, 140],
    [240, 238, 230],
    [120, 140, 160],
    [90, 110, 90],
    [250, 250, 250],
    [185, 185, 185],
    [128, 128, 130],
    [60, 62, 66],
    [170, 130, 85],
    [95, 65, 45],
    [150, 40, 35],
    [40, 50, 90],
];
/// `Wide`'s handles: steel, black, brass, white.
const HANDLE_COLORS: [[u8; 3]; 4] = [HANDLE, [30, 30, 32], [180, 150, 90], [245, 245, 245]];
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
