//! A kitchen: a fridge at one end of the back wall, base units (drawers, doors, an oven, a
//! dishwasher) under a counter, a microwave and clutter on it, wall cabinets over some units,
//! sometimes a side run on the left wall, and floor clutter.
//!
//! The random draws happen in a fixed order (the order of the steps below), so a seed always
//! gives the same kitchen.

use super::builder::MeshBuilder;
use super::layout::{Ctx, Front, Fronts, HandleStyle, PANEL, Rect, Run, WORLD, room_shell};
use super::real::{RealEntry, RealSlots};
use super::{CERAMIC, COUNTER, DARK, GeneratedScene, RoomKind, STEEL, Style, tinted};
use crate::geometry::TriMesh;
use crate::object::{ArticulatedObject, ArticulationType, Category};
use nalgebra::{Point3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

#[derive(Clone, Copy, PartialEq)]
enum UnitKind {
    Drawers,
    Door,
    DoorAndDrawer,
    Oven,
    Dishwasher,
    /// A real object (`generate --objects`) stands here.
    Real,
}

/// A base unit: x0..x1 along the back run.
type Unit = (f64, f64, UnitKind);

/// Base units stand `style.depth` deep (classic 0.6 m), on a `style.plinth` plinth (0.1 m),
/// `style.top` tall (0.87 m); the counter on them is 4 cm.
pub(super) fn kitchen(name: &str, rng: &mut ChaCha8Rng, style: &Style, real: RealSlots) -> GeneratedScene {
    let l = rng.random_range(3.6..5.4);
    let d = rng.random_range(3.8..4.8);
    let mut b = MeshBuilder::new();
    room_shell(&mut b, l, d, style);
    let front_color = style.front_color(rng);
    let mut ctx = Ctx::new(&mut b, rng, style, name);
    let (top, depth) = (style.top, style.depth);
    let back = Run::new(Point3::new(0.0, d, 0.0), -Vector3::y());

    // Fridge at one end of the back run (a real one at its own width instead, if given).
    let mut placed = Placed::default();
    let fridge_left = ctx.rng.random_bool(0.5);
    let fw = ctx.rng.random_range(0.62..0.76);
    let fw = real.tall.map_or(fw, |r| r.size[0]);
    let (fx0, run_x0, run_x1) =
        if fridge_left { (0.02, 0.02 + fw + 0.02, l - 0.02) } else { (l - 0.02 - fw, 0.02, l - 0.04 - fw) };
    match real.tall {
        Some(r) => placed.add(r.place(&back, [fx0, 0.0, 0.0], 1.0, name, placed.objects.len())),
        None => fridge(&mut ctx, &back, fx0, fx0 + fw),
    }

    // Base units along the rest, under a counter; a real base unit first, scaled so that its
    // top stands 2 mm under the counter.
    let under_scale = real.under.map(|r| (top - 0.002) / r.size[2]);
    let under_width = real.under.zip(under_scale).map(|(r, s)| r.size[0] * s);
    let units = base_units(&mut ctx, run_x0, run_x1, under_width);
    for &unit in &units {
        match (unit.2, real.under, under_scale) {
            (UnitKind::Real, Some(r), Some(s)) => {
                placed.add(r.place(&back, [unit.0, 0.0, 0.0], s, name, placed.objects.len()))
            }
            _ => base_unit(&mut ctx, &back, unit, front_color),
        }
    }
    if let (Some(first), Some(last)) = (units.first(), units.last()) {
        back.cuboid(ctx.b, [first.0, 0.0, top], [last.1, depth + 0.03, top + 0.04], tinted(COUNTER, style.room_tint));
    }
    let counter_z = top + 0.04;

    // Microwave on the counter, over a door or drawer unit (a real one, its front where the
    // procedural one's is, if given).
    let mut keep_clear: Vec<(f64, f64)> = Vec::new();
    let mw = real.counter.map_or(0.5, |r| r.size[0]);
    if let Some(&(x0, x1, _)) = units.iter().find(|u| u.1 - u.0 >= mw) {
        let mx0 = x0 + ((x1 - x0) - mw) / 2.0;
        match real.counter {
            Some(r) => {
                let y0 = (0.53 - r.size[1]).max(0.0);
                placed.add(r.place(&back, [mx0, y0, counter_z], 1.0, name, placed.objects.len()));
            }
            None => microwave(&mut ctx, &back, mx0, counter_z),
        }
        keep_clear.push((mx0 - 0.08, mx0 + mw + 0.08));
    }
    wall_cabinets(&mut ctx, &back, &units, front_color);
    counter_clutter(&mut ctx, &back, &units, counter_z, &mut keep_clear);
    side_run(&mut ctx, d, front_color);
    // Floor clutter: a bin or a box somewhere in the room.
    let (f0, f1) = style.floor_clutter;
    for _ in 0..ctx.rng.random_range(f0..=f1) {
        // Clear of the side run's opening drawers (x < 1.0) and of the back run's swings.
        let (x, y) = (ctx.rng.random_range(1.3..l - 0.3), ctx.rng.random_range(0.3..d - 1.6));
        ctx.clutter(&WORLD, x, y, 0.0);
    }
    let mut objects = std::mem::take(&mut ctx.objects);
    let mut mesh = b.finish();
    mesh.append(&placed.mesh);
    objects.extend(placed.objects);
    GeneratedScene { name: name.to_string(), kind: RoomKind::Kitchen, mesh, objects, real: placed.entries }
}

/// Real objects placed so far: their geometry, objects and records.
#[derive(Default)]
struct Placed {
    mesh: TriMesh,
    objects: Vec<ArticulatedObject>,
    entries: Vec<RealEntry>,
}

impl Placed {
    fn add(&mut self, (mesh, objects, entries): (TriMesh, Vec<ArticulatedObject>, Vec<RealEntry>)) {
        self.mesh.append(&mesh);
        self.objects.extend(objects);
        self.entries.extend(entries);
    }
}

/// The base units' kinds and widths along x0..x1 of the back run: one oven and one
/// dishwasher at most; first a real unit `real` wide, if given and it fits.
fn base_units(ctx: &mut Ctx, run_x0: f64, run_x1: f64, real: Option<f64>) -> Vec<Unit> {
    let mut x = run_x0;
    let mut units = Vec::new();
    if let Some(w) = real.filter(|&w| w <= run_x1 - run_x0) {
        units.push((x, x + w, UnitKind::Real));
        x += w;
    }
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
            UnitKind::Drawers | UnitKind::Real => *[0.4, 0.45, 0.5, 0.6].get(ctx.rng.random_range(0..4)).unwrap(),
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
    units
}

/// One base unit: carcass, plinth and its fronts.
fn base_unit(ctx: &mut Ctx, back: &Run, (x0, x1, kind): Unit, front_color: [u8; 3]) {
    let dark = kind == UnitKind::Oven;
    let (depth, plinth) = (ctx.style.depth, ctx.style.plinth);
    let outline = Rect::new(x0, x1, plinth, ctx.style.top);
    let carcass = ctx.carcass_color();
    ctx.carcass(back, outline, depth, if dark { DARK } else { carcass });
    back.cuboid(ctx.b, [x0, 0.0, 0.0], [x1, depth - 0.06, plinth], DARK); // plinth
    let inner = outline.inner();
    let fronts = Fronts { yf: depth, color: front_color };
    match kind {
        UnitKind::Drawers => {
            let n = ctx.rng.random_range(3..=4);
            ctx.drawers(back, inner, fronts, n, 0.45);
        }
        UnitKind::Door => {
            // A shelf, set back behind the door.
            let z = 0.45 + (ctx.style.top - 0.87) * 0.5;
            back.cuboid(ctx.b, [x0 + PANEL, PANEL, z], [x1 - PANEL, depth - 0.06, z + 0.018], carcass);
            ctx.doors(back, inner, fronts, Category::CabinetDoor, true);
        }
        UnitKind::DoorAndDrawer => {
            ctx.drawer_over_doors(back, (outline, inner), fronts, (0.16, 0.45), Category::CabinetDoor);
        }
        UnitKind::Oven => {
            let split = 0.3 + (ctx.style.plinth - 0.1);
            let dark = Fronts { yf: depth, color: DARK };
            ctx.drawers(back, Rect { z1: split, ..inner }, dark, 1, 0.45);
            back.cuboid(ctx.b, [x0 + PANEL, PANEL, split + 0.002], [x1 - PANEL, depth - 0.07, split + 0.02], DARK);
            ctx.front(back, &down_hinged(Rect { z0: split + 0.024, ..inner }, dark, Category::Oven));
        }
        UnitKind::Dishwasher => {
            ctx.front(back, &down_hinged(inner, Fronts { yf: depth, color: STEEL }, Category::Dishwasher));
        }
        // Placed by the caller.
        UnitKind::Real => {}
    }
}

/// An oven's or dishwasher's door: down-hinged, 5 cm thick, a horizontal bar at its top.
fn down_hinged(rect: Rect, fronts: Fronts, category: Category) -> Front {
    Front {
        rect,
        fronts,
        category,
        articulation: ArticulationType::DownHinge,
        thickness: 0.05,
        range: std::f64::consts::FRAC_PI_2,
        style: HandleStyle::HorizontalBar,
    }
}

/// Wall cabinets over some base units (never over the oven).
fn wall_cabinets(ctx: &mut Ctx, back: &Run, units: &[Unit], front_color: [u8; 3]) {
    for &(x0, x1, kind) in units {
        if kind == UnitKind::Oven || !ctx.rng.random_bool(0.75) {
            continue;
        }
        let z0 = ctx.style.wall_z0;
        let z1 = z0 + ctx.rng.random_range(0.6..0.75);
        let wd = ctx.style.wall_depth;
        let outline = Rect::new(x0, x1, z0, z1);
        let carcass = ctx.carcass_color();
        ctx.carcass(back, outline, wd, carcass);
        back.cuboid(
            ctx.b,
            [x0 + PANEL, PANEL, (z0 + z1) / 2.0],
            [x1 - PANEL, wd - 0.06, (z0 + z1) / 2.0 + 0.018],
            carcass,
        );
        ctx.doors(back, outline.inner(), Fronts { yf: wd, color: front_color }, Category::WallCabinet, false);
    }
}

/// Counter clutter near the wall, away from the microwave and from each other.
fn counter_clutter(ctx: &mut Ctx, back: &Run, units: &[Unit], counter_z: f64, keep_clear: &mut Vec<(f64, f64)>) {
    let (c0, c1) = ctx.style.counter_clutter;
    let n_clutter = ctx.rng.random_range(c0..=c1);
    if let (Some(first), Some(last)) = (units.first().copied(), units.last().copied()) {
        for _ in 0..n_clutter * 3 {
            let cx = ctx.rng.random_range(first.0 + 0.12..last.1 - 0.12);
            if keep_clear.iter().any(|&(a, b)| cx > a - 0.1 && cx < b + 0.1) {
                continue;
            }
            let cy = ctx.rng.random_range(0.1..0.3);
            ctx.clutter(back, cx, cy, counter_z);
            keep_clear.push((cx - 0.1, cx + 0.1));
            if keep_clear.len() > n_clutter {
                break;
            }
        }
    }
}

/// A side run of base cabinets on the left wall, sometimes. It ends 1 m before the back run
/// so the back run's corner doors and drawers open freely, and leaves 1.9 m in front.
fn side_run(ctx: &mut Ctx, d: f64, front_color: [u8; 3]) {
    if !ctx.rng.random_bool(0.5) {
        return;
    }
    let len = ctx.rng.random_range(0.9..1.6f64).min(d - 1.6 - 1.9);
    if len <= 0.8 {
        return;
    }
    let side = Run::new(Point3::new(0.0, d - 1.6 - len, 0.0), Vector3::x());
    let mid = len / 2.0;
    let (top, depth, plinth) = (ctx.style.top, ctx.style.depth, ctx.style.plinth);
    let fronts = Fronts { yf: depth, color: front_color };
    for (x0, x1, drawers) in [(0.0, mid, true), (mid, len, false)] {
        let outline = Rect::new(x0, x1, plinth, top);
        let carcass = ctx.carcass_color();
        ctx.carcass(&side, outline, depth, carcass);
        side.cuboid(ctx.b, [x0, 0.0, 0.0], [x1, depth - 0.06, plinth], DARK);
        if drawers {
            ctx.drawers(&side, outline.inner(), fronts, 3, 0.45);
        } else {
            ctx.doors(&side, outline.inner(), fronts, Category::CabinetDoor, true);
        }
    }
    side.cuboid(ctx.b, [0.0, 0.0, top], [len, depth + 0.03, top + 0.04], tinted(COUNTER, ctx.style.room_tint));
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
    let door = |rect: Rect, category: Category, range: f64, at_top: bool| Front {
        rect,
        fronts: Fronts { yf: d, color: CERAMIC },
        category,
        articulation: hinge,
        thickness: t,
        range,
        style: HandleStyle::VerticalBar { at_top },
    };
    ctx.front(run, &door(Rect::new(x0 + 0.005, x1 - 0.005, 0.05, split - 0.0015), Category::Freezer, a1, true));
    ctx.front(run, &door(Rect::new(x0 + 0.005, x1 - 0.005, split + 0.0015, h - 0.01), Category::Fridge, a2, false));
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
        &Front {
            rect: Rect::new(x0 + 0.012, x0 + 0.355, z + 0.025, z + h - 0.025),
            fronts: Fronts { yf, color: STEEL },
            category: Category::Microwave,
            articulation: ArticulationType::VerticalHingeLeft,
            thickness: t,
            range: a,
            style: HandleStyle::VerticalBar { at_top: false },
        },
    );
}
