//! A bathroom: a toilet with its up-hinged lid against the back wall, a vanity with doors (and
//! a drawer on wide ones) under a basin, a mirror, and clutter.

use super::builder::MeshBuilder;
use super::layout::{Ctx, Fronts, Rect, Run, WORLD, room_shell};
use super::{CERAMIC, DARK, GeneratedScene, RoomKind, STEEL, Style};
use crate::object::{ArticulatedObject, ArticulationType, Axis, Category, Handle, HandleKind};
use nalgebra::{Point3, Unit, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

pub(super) fn bathroom(name: &str, rng: &mut ChaCha8Rng, style: &Style) -> GeneratedScene {
    let l = rng.random_range(2.6..3.4);
    let d = rng.random_range(2.8..3.4);
    let mut b = MeshBuilder::new();
    room_shell(&mut b, l, d, style);
    let color = style.front_color(rng);
    let mut ctx = Ctx::new(&mut b, rng, style, name);
    let back = Run::new(Point3::new(0.0, d, 0.0), -Vector3::y());
    let toilet_left = ctx.rng.random_bool(0.5);
    let vw = *[0.6, 0.8, 0.9, 1.0].get(ctx.rng.random_range(0..4)).unwrap();
    let (tx, vx0) = if toilet_left { (0.55, 1.1) } else { (l - 0.55, l - 1.1 - vw) };
    toilet(&mut ctx, &back, tx);

    // Vanity: carcass, doors (and a drawer on wide ones), counter with a basin.
    let (vd, zb, zt) = (0.5, 0.1, style.vanity_top);
    let vx1 = vx0 + vw;
    let carcass = ctx.carcass_color();
    ctx.carcass(&back, Rect::new(vx0, vx1, zb, zt), vd, carcass);
    back.cuboid(ctx.b, [vx0, 0.0, 0.0], [vx1, vd - 0.06, zb], DARK);
    let outline = Rect::new(vx0, vx1, zb, zt);
    let fronts = Fronts { yf: vd, color };
    if vw >= 0.8 {
        ctx.drawer_over_doors(&back, (outline, outline.inner()), fronts, (0.15, 0.35), Category::VanityDoor);
    } else {
        ctx.doors(&back, outline.inner(), fronts, Category::VanityDoor, true);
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
    GeneratedScene { name: name.to_string(), kind: RoomKind::Bathroom, mesh: b.finish(), objects, real: Vec::new() }
}

/// Toilet centred at run-x `x`: tank against the wall, bowl, seat, and the lid (up-hinge).
fn toilet(ctx: &mut Ctx, run: &Run, x: f64) {
    let tank_d = 0.18;
    let s = ctx.style;
    let lid_w = ctx.rng.random_range(s.lid_w.0..s.lid_w.1);
    let lid_d = ctx.rng.random_range(s.lid_d.0..s.lid_d.1);
    let gap = 0.05; // hinge axis in front of the tank
    let (lid_t, seat_top) = (s.lid_t, ctx.rng.random_range(s.seat.0..s.seat.1));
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
            synthesized: false,
        },
        axis: Some(Axis { origin: run.w(x - lid_w / 2.0, yb, zt), direction: Unit::new_normalize(run.along) }),
        range: 1.6,
        thickness: lid_t,
        part: None,
    });
}
