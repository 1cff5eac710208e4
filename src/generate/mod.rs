//! The procedural dataset: kitchens and bathrooms in the shape of ArtObjSim (the paper's HM3D
//! dataset, not available here). Pure computation: scenes come back as meshes and objects;
//! `io::dataset` writes them. Deterministic for a seed.
//!
//! Layout conventions. A room spans x ∈ [0, L], y ∈ [0, D], floor z = 0. Cabinet runs stand
//! against a wall; each run has local coordinates (x along the wall, y out of the wall into the
//! room, z up). Fronts are inset in their carcass with a 12 mm reveal, so the carcass lies
//! outside the region `Scene::without_part` removes; anything solid behind a front starts at
//! least 15 mm behind the front's back face.

pub mod builder;

use crate::geometry::TriMesh;
use crate::object::{ArticulatedObject, ArticulationType, Axis, Category, Handle, HandleKind};
use builder::MeshBuilder;
use nalgebra::{Point3, Unit, Vector3};
use rand::{Rng, SeedableRng};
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
pub fn split_of(i: usize, n: usize) -> &'static str {
    if n < 3 {
        return "train";
    }
    let test = ((n as f64 * 15.0 / 97.0).round() as usize).max(1);
    let val = ((n as f64 * 17.0 / 97.0).round() as usize).max(1);
    if i >= n - test {
        "test"
    } else if i >= n - test - val {
        "val"
    } else {
        "train"
    }
}

/// Scene `i` of a dataset with `seed`: every third scene is a bathroom, the rest kitchens.
pub fn generate_scene(seed: u64, i: usize) -> GeneratedScene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(i as u64 + 1)));
    if i % 3 == 2 {
        bathroom(&format!("bathroom_{i:03}"), &mut rng)
    } else {
        kitchen(&format!("kitchen_{i:03}"), &mut rng)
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

/// Reveal between a front and its carcass, and gap between neighbouring fronts (m).
const REVEAL: f64 = 0.012;
const PANEL: f64 = 0.018;

/// A wall run's frame.
struct Run {
    origin: Point3<f64>,
    along: Vector3<f64>,
    out: Vector3<f64>,
}

impl Run {
    /// The run on a wall whose surface passes through `origin` with room-side normal `out`;
    /// `along` is then to the right of someone facing the wall.
    fn new(origin: Point3<f64>, out: Vector3<f64>) -> Self {
        let along = (-out).cross(&Vector3::z());
        Run { origin, along, out }
    }

    fn w(&self, x: f64, y: f64, z: f64) -> Point3<f64> {
        self.origin + self.along * x + self.out * y + Vector3::z() * z
    }

    /// Box in run coordinates.
    fn cuboid(&self, b: &mut MeshBuilder, lo: [f64; 3], hi: [f64; 3], rgb: [u8; 3]) {
        let c = self.w((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0);
        b.oriented_box(
            c,
            [self.along, self.out, Vector3::z()],
            [(hi[0] - lo[0]) / 2.0, (hi[1] - lo[1]) / 2.0, (hi[2] - lo[2]) / 2.0],
            rgb,
        );
    }
}

/// The world frame as a run (x along, y out, z up), for things placed in room coordinates.
const WORLD: Run =
    Run { origin: Point3::new(0.0, 0.0, 0.0), along: Vector3::new(1.0, 0.0, 0.0), out: Vector3::new(0.0, 1.0, 0.0) };

struct Ctx<'a> {
    b: &'a mut MeshBuilder,
    rng: &'a mut ChaCha8Rng,
    scene: String,
    objects: Vec<ArticulatedObject>,
}

#[derive(Clone, Copy)]
enum HandleStyle {
    VerticalBar { at_top: bool },
    HorizontalBar,
    Knob,
}

impl Ctx<'_> {
    /// A front panel with face plane at run-y `yf`, spanning x0..x1, z0..z1, its handle, and its
    /// annotation.
    #[allow(clippy::too_many_arguments)]
    fn front(
        &mut self,
        run: &Run,
        (x0, x1, z0, z1): (f64, f64, f64, f64),
        yf: f64,
        category: Category,
        articulation: ArticulationType,
        thickness: f64,
        range: f64,
        style: HandleStyle,
        color: [u8; 3],
    ) {
        run.cuboid(self.b, [x0, yf - thickness, z0], [x1, yf, z1], color);
        let (w, h) = (x1 - x0, z1 - z0);
        let standoff = if matches!(style, HandleStyle::Knob) { 0.03 } else { self.rng.random_range(0.03..0.045) };
        // Handle position near the free edge (hinges) or centred (drawers, down-hinges).
        let free_x = match articulation {
            ArticulationType::VerticalHingeLeft => x1 - 0.05,
            ArticulationType::VerticalHingeRight => x0 + 0.05,
            _ => (x0 + x1) / 2.0,
        };
        let (hx, hz, dir, len) = match style {
            HandleStyle::VerticalBar { at_top } => {
                let len = (h * 0.35).clamp(0.1, 0.45);
                let hz = if at_top { z1 - 0.06 - len / 2.0 } else { z0 + 0.06 + len / 2.0 };
                (free_x, hz.clamp(z0 + len / 2.0 + 0.02, z1 - len / 2.0 - 0.02), Some(Vector3::z()), len)
            }
            HandleStyle::HorizontalBar => {
                let len = (w * 0.6).clamp(0.08, 0.5);
                let hz = if articulation == ArticulationType::DownHinge { z1 - 0.06 } else { z0 + h * 0.6 };
                ((x0 + x1) / 2.0, hz, Some(run.along), len)
            }
            HandleStyle::Knob => {
                let hz = match articulation {
                    ArticulationType::Prismatic | ArticulationType::DownHinge => z0 + h * 0.6,
                    _ => z0 + h * 0.5,
                };
                (free_x, hz, None, 0.025)
            }
        };
        let point = run.w(hx, yf + standoff, hz);
        let axes = [run.along, run.out, Vector3::z()];
        let range = if articulation == ArticulationType::DownHinge {
            range.min(held_down_hinge_range(z0, hz - z0, standoff))
        } else {
            range
        };
        match dir {
            Some(d) => {
                // Bar, and two posts back to the face.
                let vertical = d == Vector3::z();
                let half = if vertical { [0.007, 0.007, len / 2.0] } else { [len / 2.0, 0.007, 0.007] };
                self.b.oriented_box(point, axes, half, HANDLE);
                for s in [-1.0, 1.0] {
                    let c = point + d * (s * (len / 2.0 - 0.015)) - run.out * (standoff / 2.0);
                    self.b.oriented_box(c, axes, [0.005, standoff / 2.0, 0.005], HANDLE);
                }
            }
            None => {
                self.b.oriented_box(point, axes, [0.012, 0.01, 0.012], HANDLE);
                self.b.oriented_box(point - run.out * (standoff / 2.0), axes, [0.005, standoff / 2.0, 0.005], HANDLE);
            }
        }
        let k = self.objects.len();
        let face = [run.w(x0, yf, z0), run.w(x1, yf, z0), run.w(x1, yf, z1), run.w(x0, yf, z1)];
        self.objects.push(ArticulatedObject {
            id: format!("{}_{:02}_{}", self.scene, k, category.name()),
            scene: self.scene.clone(),
            category,
            articulation,
            face,
            handle: Handle {
                point,
                kind: if dir.is_some() { HandleKind::Bar } else { HandleKind::Knob },
                direction: dir.map(Unit::new_normalize),
                length: len,
            },
            axis: None,
            range,
            thickness,
        });
    }

    fn door_style(&mut self, vertical_at_top: bool) -> HandleStyle {
        if self.rng.random_bool(0.2) { HandleStyle::Knob } else { HandleStyle::VerticalBar { at_top: vertical_at_top } }
    }

    /// 80 to 90 degrees: past 90 a door beside a tall unit or a wall swings back onto it.
    fn hinge_angle(&mut self) -> f64 {
        self.rng.random_range(1.4..std::f64::consts::FRAC_PI_2)
    }

    /// Open-front carcass box: sides, top, bottom, back (run coordinates), depth `d` from the
    /// wall, x0..x1, z0..z1.
    // Builders take a unit's extents as plain numbers, as the layout code computes them.
    #[allow(clippy::too_many_arguments)]
    fn carcass(&mut self, run: &Run, x0: f64, x1: f64, z0: f64, z1: f64, d: f64, rgb: [u8; 3]) {
        run.cuboid(self.b, [x0, 0.0, z0], [x0 + PANEL, d, z1], rgb);
        run.cuboid(self.b, [x1 - PANEL, 0.0, z0], [x1, d, z1], rgb);
        run.cuboid(self.b, [x0, 0.0, z0], [x1, d, z0 + PANEL], rgb);
        run.cuboid(self.b, [x0, 0.0, z1 - PANEL], [x1, d, z1], rgb);
        run.cuboid(self.b, [x0, 0.0, z0], [x1, PANEL, z1], rgb);
    }

    /// Fronts spanning the carcass opening x0..x1 (inner), z0..z1: one door, two doors, or a
    /// stack of drawers.
    #[allow(clippy::too_many_arguments)]
    fn doors(
        &mut self,
        run: &Run,
        x0: f64,
        x1: f64,
        z0: f64,
        z1: f64,
        yf: f64,
        category: Category,
        handles_at_top: bool,
        color: [u8; 3],
    ) {
        let w = x1 - x0;
        if w > 0.7 {
            let mid = (x0 + x1) / 2.0;
            let (s1, s2) = (self.door_style(handles_at_top), self.door_style(handles_at_top));
            let (a1, a2) = (self.hinge_angle(), self.hinge_angle());
            self.front(
                run,
                (x0, mid - 0.0015, z0, z1),
                yf,
                category,
                ArticulationType::VerticalHingeLeft,
                0.019,
                a1,
                s1,
                color,
            );
            self.front(
                run,
                (mid + 0.0015, x1, z0, z1),
                yf,
                category,
                ArticulationType::VerticalHingeRight,
                0.019,
                a2,
                s2,
                color,
            );
        } else {
            let t = if self.rng.random_bool(0.5) {
                ArticulationType::VerticalHingeLeft
            } else {
                ArticulationType::VerticalHingeRight
            };
            let (s, a) = (self.door_style(handles_at_top), self.hinge_angle());
            self.front(run, (x0, x1, z0, z1), yf, category, t, 0.019, a, s, color);
        }
    }

    /// A unit opening x0..x1 (carcass outer) with one drawer of height `drawer_h` over doors:
    /// the divider between them sits behind the fronts.
    #[allow(clippy::too_many_arguments)]
    fn drawer_over_doors(
        &mut self,
        run: &Run,
        (x0, x1): (f64, f64),
        (ix0, ix1, iz0, iz1): (f64, f64, f64, f64),
        drawer_h: f64,
        depth: f64,
        drawer_depth: f64,
        category: Category,
        color: [u8; 3],
    ) {
        let split = iz1 - drawer_h;
        run.cuboid(self.b, [x0 + PANEL, PANEL, split - 0.02], [x1 - PANEL, depth - 0.06, split - 0.002], CARCASS);
        self.drawers(run, ix0, ix1, split + 0.0015, iz1, depth, 1, drawer_depth, color);
        self.doors(run, ix0, ix1, iz0, split - 0.0015 - 0.02, depth, category, true, color);
    }

    #[allow(clippy::too_many_arguments)]
    fn drawers(
        &mut self,
        run: &Run,
        x0: f64,
        x1: f64,
        z0: f64,
        z1: f64,
        yf: f64,
        n: usize,
        depth: f64,
        color: [u8; 3],
    ) {
        let h = (z1 - z0 - 0.003 * (n as f64 - 1.0)) / n as f64;
        let knobs = self.rng.random_bool(0.2);
        for k in 0..n {
            let zb = z0 + k as f64 * (h + 0.003);
            let travel = (depth * self.rng.random_range(0.6..0.8)).min(0.4);
            let style = if knobs { HandleStyle::Knob } else { HandleStyle::HorizontalBar };
            self.front(
                run,
                (x0, x1, zb, zb + h),
                yf,
                Category::Drawer,
                ArticulationType::Prismatic,
                depth,
                travel,
                style,
                color,
            );
        }
    }

    /// Clutter: a box or a cylinder standing at run-local (x, y) on height z.
    fn clutter(&mut self, run: &Run, x: f64, y: f64, z: f64) {
        let rgb =
            [self.rng.random_range(40..230u8), self.rng.random_range(40..230u8), self.rng.random_range(40..230u8)];
        let h = self.rng.random_range(0.08..0.32);
        if self.rng.random_bool(0.5) {
            let r = self.rng.random_range(0.03..0.07);
            let c = run.w(x, y, 0.0);
            self.b.cylinder([c.x, c.y], z, z + h, r, 12, rgb);
        } else {
            let (a, d) = (self.rng.random_range(0.04..0.09), self.rng.random_range(0.04..0.09));
            run.cuboid(self.b, [x - a, y - d, z], [x + a, y + d, z + h], rgb);
        }
    }
}

/// Floor, four walls (outside the room), 2.6 m high.
fn room_shell(b: &mut MeshBuilder, l: f64, d: f64) {
    b.cuboid([-0.1, -0.1, -0.05], [l + 0.1, d + 0.1, 0.0], FLOOR);
    b.cuboid([-0.1, d, 0.0], [l + 0.1, d + 0.1, 2.6], WALL);
    b.cuboid([-0.1, -0.1, 0.0], [l + 0.1, 0.0, 2.6], WALL);
    b.cuboid([-0.1, 0.0, 0.0], [0.0, d, 2.6], WALL);
    b.cuboid([l, 0.0, 0.0], [l + 0.1, d, 2.6], WALL);
}

#[derive(Clone, Copy, PartialEq)]
enum UnitKind {
    Drawers,
    Door,
    DoorAndDrawer,
    Oven,
    Dishwasher,
}

fn kitchen(name: &str, rng: &mut ChaCha8Rng) -> GeneratedScene {
    let l = rng.random_range(3.6..5.4);
    let d = rng.random_range(3.8..4.8);
    let mut b = MeshBuilder::new();
    room_shell(&mut b, l, d);
    let front_color = WOOD[rng.random_range(0..WOOD.len())];
    let mut ctx = Ctx { b: &mut b, rng, scene: name.to_string(), objects: Vec::new() };
    let back = Run::new(Point3::new(0.0, d, 0.0), -Vector3::y());

    // Fridge at one end of the back run.
    let fridge_left = ctx.rng.random_bool(0.5);
    let fw = ctx.rng.random_range(0.62..0.76);
    let (fx0, run_x0, run_x1) =
        if fridge_left { (0.02, 0.02 + fw + 0.02, l - 0.02) } else { (l - 0.02 - fw, 0.02, l - 0.04 - fw) };
    fridge(&mut ctx, &back, fx0, fx0 + fw);

    // Base units along the rest.
    let mut x = run_x0;
    let mut units = Vec::new();
    let (mut oven, mut dish) = (false, false);
    while run_x1 - x > 0.35 {
        let remaining = run_x1 - x;
        let mut kind = match ctx.rng.random_range(0..10) {
            0..=2 => UnitKind::Drawers,
            3..=5 => UnitKind::Door,
            6 => UnitKind::DoorAndDrawer,
            7 | 8 if !oven => UnitKind::Oven,
            _ if !dish => UnitKind::Dishwasher,
            _ => UnitKind::Door,
        };
        let mut w = match kind {
            UnitKind::Oven | UnitKind::Dishwasher => 0.6,
            UnitKind::Door | UnitKind::DoorAndDrawer => {
                *[0.45, 0.5, 0.6, 0.8, 0.9].get(ctx.rng.random_range(0..5)).unwrap()
            }
            UnitKind::Drawers => *[0.4, 0.45, 0.5, 0.6].get(ctx.rng.random_range(0..4)).unwrap(),
        };
        if w > remaining {
            w = remaining;
            if matches!(kind, UnitKind::Oven | UnitKind::Dishwasher) {
                kind = UnitKind::Door;
            }
        }
        oven |= kind == UnitKind::Oven;
        dish |= kind == UnitKind::Dishwasher;
        units.push((x, x + w, kind));
        x += w;
    }
    let depth = 0.6;
    let (zb, zt) = (0.1, 0.87);
    for &(x0, x1, kind) in &units {
        let dark = kind == UnitKind::Oven;
        ctx.carcass(&back, x0, x1, zb, zt, depth, if dark { DARK } else { CARCASS });
        back.cuboid(ctx.b, [x0, 0.0, 0.0], [x1, depth - 0.06, zb], DARK); // plinth
        let (ix0, ix1) = (x0 + PANEL + REVEAL, x1 - PANEL - REVEAL);
        let (iz0, iz1) = (zb + PANEL + REVEAL, zt - PANEL - REVEAL);
        match kind {
            UnitKind::Drawers => {
                let n = ctx.rng.random_range(3..=4);
                ctx.drawers(&back, ix0, ix1, iz0, iz1, depth, n, 0.45, front_color);
            }
            UnitKind::Door => {
                // A shelf, set back behind the door.
                back.cuboid(ctx.b, [x0 + PANEL, PANEL, 0.45], [x1 - PANEL, depth - 0.06, 0.468], CARCASS);
                ctx.doors(&back, ix0, ix1, iz0, iz1, depth, Category::CabinetDoor, true, front_color);
            }
            UnitKind::DoorAndDrawer => {
                ctx.drawer_over_doors(
                    &back,
                    (x0, x1),
                    (ix0, ix1, iz0, iz1),
                    0.16,
                    depth,
                    0.45,
                    Category::CabinetDoor,
                    front_color,
                );
            }
            UnitKind::Oven => {
                let split = 0.3;
                ctx.drawers(&back, ix0, ix1, iz0, split, depth, 1, 0.45, DARK);
                back.cuboid(ctx.b, [x0 + PANEL, PANEL, split + 0.002], [x1 - PANEL, depth - 0.07, split + 0.02], DARK);
                ctx.front(
                    &back,
                    (ix0, ix1, split + 0.024, iz1),
                    depth,
                    Category::Oven,
                    ArticulationType::DownHinge,
                    0.05,
                    std::f64::consts::FRAC_PI_2,
                    HandleStyle::HorizontalBar,
                    DARK,
                );
            }
            UnitKind::Dishwasher => {
                ctx.front(
                    &back,
                    (ix0, ix1, iz0, iz1),
                    depth,
                    Category::Dishwasher,
                    ArticulationType::DownHinge,
                    0.05,
                    std::f64::consts::FRAC_PI_2,
                    HandleStyle::HorizontalBar,
                    STEEL,
                );
            }
        }
    }
    // Counter over the base units.
    if let (Some(first), Some(last)) = (units.first(), units.last()) {
        back.cuboid(ctx.b, [first.0, 0.0, zt], [last.1, depth + 0.03, zt + 0.04], COUNTER);
    }
    let counter_z = zt + 0.04;

    // Microwave on the counter, over a door or drawer unit.
    let mut keep_clear: Vec<(f64, f64)> = Vec::new();
    if let Some(&(x0, x1, _)) = units.iter().find(|u| u.1 - u.0 >= 0.5) {
        let mx0 = x0 + ((x1 - x0) - 0.5) / 2.0;
        microwave(&mut ctx, &back, mx0, counter_z);
        keep_clear.push((mx0 - 0.08, mx0 + 0.58));
    }
    // Wall cabinets over some base units.
    for &(x0, x1, kind) in &units {
        if kind == UnitKind::Oven || !ctx.rng.random_bool(0.75) {
            continue;
        }
        let (z0, z1) = (1.45, 1.45 + ctx.rng.random_range(0.6..0.75));
        let wd = 0.35;
        ctx.carcass(&back, x0, x1, z0, z1, wd, CARCASS);
        back.cuboid(
            ctx.b,
            [x0 + PANEL, PANEL, (z0 + z1) / 2.0],
            [x1 - PANEL, wd - 0.06, (z0 + z1) / 2.0 + 0.018],
            CARCASS,
        );
        ctx.doors(
            &back,
            x0 + PANEL + REVEAL,
            x1 - PANEL - REVEAL,
            z0 + PANEL + REVEAL,
            z1 - PANEL - REVEAL,
            wd,
            Category::WallCabinet,
            false,
            front_color,
        );
    }
    // Counter clutter near the wall, away from the microwave.
    let n_clutter = ctx.rng.random_range(2..=5);
    if let (Some(first), Some(last)) = (units.first().copied(), units.last().copied()) {
        for _ in 0..n_clutter * 3 {
            let cx = ctx.rng.random_range(first.0 + 0.12..last.1 - 0.12);
            if keep_clear.iter().any(|&(a, b)| cx > a - 0.1 && cx < b + 0.1) {
                continue;
            }
            let cy = ctx.rng.random_range(0.1..0.3);
            ctx.clutter(&back, cx, cy, counter_z);
            keep_clear.push((cx - 0.1, cx + 0.1));
            if keep_clear.len() > n_clutter {
                break;
            }
        }
    }
    // A side run of base cabinets on the left wall, sometimes. It ends 1 m before the back run
    // so the back run's corner doors and drawers open freely, and leaves 1.9 m in front.
    if ctx.rng.random_bool(0.5) {
        let len = ctx.rng.random_range(0.9..1.6f64).min(d - 1.6 - 1.9);
        if len > 0.8 {
            let side = Run::new(Point3::new(0.0, d - 1.6 - len, 0.0), Vector3::x());
            let mid = len / 2.0;
            for (x0, x1, drawers) in [(0.0, mid, true), (mid, len, false)] {
                ctx.carcass(&side, x0, x1, zb, zt, depth, CARCASS);
                side.cuboid(ctx.b, [x0, 0.0, 0.0], [x1, depth - 0.06, zb], DARK);
                let (ix0, ix1) = (x0 + PANEL + REVEAL, x1 - PANEL - REVEAL);
                if drawers {
                    ctx.drawers(&side, ix0, ix1, zb + PANEL + REVEAL, zt - PANEL - REVEAL, depth, 3, 0.45, front_color);
                } else {
                    ctx.doors(
                        &side,
                        ix0,
                        ix1,
                        zb + PANEL + REVEAL,
                        zt - PANEL - REVEAL,
                        depth,
                        Category::CabinetDoor,
                        true,
                        front_color,
                    );
                }
            }
            side.cuboid(ctx.b, [0.0, 0.0, zt], [len, depth + 0.03, zt + 0.04], COUNTER);
        }
    }
    // Floor clutter: a bin or a box somewhere in the room.
    for _ in 0..ctx.rng.random_range(0..=2) {
        // Clear of the side run's opening drawers (x < 1.0) and of the back run's swings.
        let (x, y) = (ctx.rng.random_range(1.3..l - 0.3), ctx.rng.random_range(0.3..d - 1.6));
        ctx.clutter(&WORLD, x, y, 0.0);
    }
    let objects = std::mem::take(&mut ctx.objects);
    GeneratedScene { name: name.to_string(), kind: RoomKind::Kitchen, mesh: b.finish(), objects }
}

fn fridge(ctx: &mut Ctx, run: &Run, x0: f64, x1: f64) {
    let (d, t) = (0.7, 0.06);
    let h = ctx.rng.random_range(1.75..1.95);
    run.cuboid(ctx.b, [x0, 0.0, 0.0], [x1, d - t - 0.02, h], STEEL);
    let hinge = if ctx.rng.random_bool(0.5) {
        ArticulationType::VerticalHingeLeft
    } else {
        ArticulationType::VerticalHingeRight
    };
    let split = ctx.rng.random_range(0.6..0.8);
    let (a1, a2) = (ctx.hinge_angle(), ctx.hinge_angle());
    ctx.front(
        run,
        (x0 + 0.005, x1 - 0.005, 0.05, split - 0.0015),
        d,
        Category::Freezer,
        hinge,
        t,
        a1,
        HandleStyle::VerticalBar { at_top: true },
        CERAMIC,
    );
    ctx.front(
        run,
        (x0 + 0.005, x1 - 0.005, split + 0.0015, h - 0.01),
        d,
        Category::Fridge,
        hinge,
        t,
        a2,
        HandleStyle::VerticalBar { at_top: false },
        CERAMIC,
    );
}

fn microwave(ctx: &mut Ctx, run: &Run, x0: f64, z: f64) {
    let (w, h, yf, t) = (0.5, 0.3, 0.53, 0.03);
    let back_y = yf - 0.38;
    run.cuboid(ctx.b, [x0, back_y, z], [x0 + w, yf - t - 0.02, z + h], DARK);
    // Frame around the door and the control panel, set back like a carcass.
    run.cuboid(ctx.b, [x0, back_y, z], [x0 + w, yf, z + 0.012], DARK);
    run.cuboid(ctx.b, [x0, back_y, z + h - 0.012], [x0 + w, yf, z + h], DARK);
    run.cuboid(ctx.b, [x0 + 0.37, back_y, z], [x0 + w, yf, z + h], DARK);
    let a = ctx.hinge_angle();
    ctx.front(
        run,
        (x0 + 0.012, x0 + 0.355, z + 0.025, z + h - 0.025),
        yf,
        Category::Microwave,
        ArticulationType::VerticalHingeLeft,
        t,
        a,
        HandleStyle::VerticalBar { at_top: false },
        STEEL,
    );
}

fn bathroom(name: &str, rng: &mut ChaCha8Rng) -> GeneratedScene {
    let l = rng.random_range(2.6..3.4);
    let d = rng.random_range(2.8..3.4);
    let mut b = MeshBuilder::new();
    room_shell(&mut b, l, d);
    let color = WOOD[rng.random_range(0..WOOD.len())];
    let mut ctx = Ctx { b: &mut b, rng, scene: name.to_string(), objects: Vec::new() };
    let back = Run::new(Point3::new(0.0, d, 0.0), -Vector3::y());
    let toilet_left = ctx.rng.random_bool(0.5);
    let vw = *[0.6, 0.8, 0.9, 1.0].get(ctx.rng.random_range(0..4)).unwrap();
    let (tx, vx0) = if toilet_left { (0.55, 1.1) } else { (l - 0.55, l - 1.1 - vw) };
    toilet(&mut ctx, &back, tx);

    // Vanity: carcass, doors (and a drawer on wide ones), counter with a basin.
    let (vd, zb, zt) = (0.5, 0.1, 0.82);
    let vx1 = vx0 + vw;
    ctx.carcass(&back, vx0, vx1, zb, zt, vd, CARCASS);
    back.cuboid(ctx.b, [vx0, 0.0, 0.0], [vx1, vd - 0.06, zb], DARK);
    let (ix0, ix1, iz0, iz1) = (vx0 + PANEL + REVEAL, vx1 - PANEL - REVEAL, zb + PANEL + REVEAL, zt - PANEL - REVEAL);
    if vw >= 0.8 {
        ctx.drawer_over_doors(&back, (vx0, vx1), (ix0, ix1, iz0, iz1), 0.15, vd, 0.35, Category::VanityDoor, color);
    } else {
        ctx.doors(&back, ix0, ix1, iz0, iz1, vd, Category::VanityDoor, true, color);
    }
    back.cuboid(ctx.b, [vx0, 0.0, zt], [vx1, vd + 0.02, zt + 0.03], CERAMIC);
    let bx = (vx0 + vx1) / 2.0;
    back.cuboid(ctx.b, [bx - 0.2, 0.12, zt + 0.03], [bx + 0.2, 0.42, zt + 0.06], CERAMIC);
    back.cuboid(ctx.b, [bx - 0.02, 0.02, zt + 0.03], [bx + 0.02, 0.1, zt + 0.25], STEEL); // tap
    for cx in [vx0 + 0.08, vx1 - 0.08] {
        if ctx.rng.random_bool(0.6) {
            ctx.clutter(&back, cx, 0.1, zt + 0.03);
        }
    }
    // Mirror and a towel rail on the wall.
    back.cuboid(ctx.b, [vx0 + 0.05, 0.0, 1.1], [vx1 - 0.05, 0.02, 1.8], [200, 215, 225]);
    if ctx.rng.random_bool(0.7) {
        let (x, y) = (ctx.rng.random_range(0.4..l - 0.4), ctx.rng.random_range(0.3..d - 1.6));
        ctx.clutter(&WORLD, x, y, 0.0);
    }
    let objects = std::mem::take(&mut ctx.objects);
    GeneratedScene { name: name.to_string(), kind: RoomKind::Bathroom, mesh: b.finish(), objects }
}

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

/// Toilet centred at run-x `x`: tank against the wall, bowl, seat, and the lid (up-hinge).
fn toilet(ctx: &mut Ctx, run: &Run, x: f64) {
    let tank_d = 0.18;
    let lid_w = ctx.rng.random_range(0.36..0.42);
    let lid_d = ctx.rng.random_range(0.42..0.48);
    let gap = 0.05; // hinge axis in front of the tank
    let (lid_t, seat_top) = (0.02, ctx.rng.random_range(0.39..0.43));
    // The lid overhangs the seat ring at the front, the lip one lifts it by; a pinch at the tip
    // needs it: Franka's finger pads reach 1.9 cm under the lid's edge (TCP 1 cm in).
    let overhang = 0.025;
    run.cuboid(ctx.b, [x - 0.2, 0.0, 0.42], [x + 0.2, tank_d, 0.8], CERAMIC);
    run.cuboid(ctx.b, [x - 0.13, tank_d, 0.0], [x + 0.13, tank_d + lid_d - 0.05, seat_top - 0.05], CERAMIC);
    run.cuboid(
        ctx.b,
        [x - lid_w / 2.0, tank_d + 0.02, seat_top - 0.05],
        [x + lid_w / 2.0, tank_d + gap + lid_d - overhang, seat_top - 0.002],
        CERAMIC,
    );
    // The lid: face = its top, c0 c1 at the front (away from the wall), normal up.
    let (yb, yfr, zt) = (tank_d + gap, tank_d + gap + lid_d, seat_top + lid_t);
    run.cuboid(ctx.b, [x - lid_w / 2.0, yb, seat_top], [x + lid_w / 2.0, yfr, zt], CERAMIC);
    let face = [
        run.w(x - lid_w / 2.0, yfr, zt),
        run.w(x + lid_w / 2.0, yfr, zt),
        run.w(x + lid_w / 2.0, yb, zt),
        run.w(x - lid_w / 2.0, yb, zt),
    ];
    let k = ctx.objects.len();
    ctx.objects.push(ArticulatedObject {
        id: format!("{}_{:02}_{}", ctx.scene, k, Category::ToiletLid.name()),
        scene: ctx.scene.clone(),
        category: Category::ToiletLid,
        articulation: ArticulationType::UpHinge,
        face,
        // The lid tip, 1 cm in from the front edge, mid-thickness.
        handle: Handle {
            point: run.w(x, yfr - 0.01, zt - lid_t / 2.0),
            kind: HandleKind::Knob,
            direction: None,
            length: 0.0,
        },
        axis: Some(Axis { origin: run.w(x - lid_w / 2.0, yb, zt), direction: Unit::new_normalize(run.along) }),
        range: 1.6,
        thickness: lid_t,
    });
}
