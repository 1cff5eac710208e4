//! The generator's building blocks: a wall run's frame, and the builders of carcasses, fronts
//! (with their handle and annotation), door pairs, drawer stacks and clutter. A front's
//! rectangle is always a `Rect` in run coordinates (x along the wall, z up), its plane and
//! colour `Fronts`.

use super::builder::MeshBuilder;
use super::{CARCASS, FLOOR, Grip, Style, WALL, held_down_hinge_range, tinted};
use crate::environment::SYNTHESIZED_INSET;
use crate::object::{ArticulatedObject, ArticulationType, Category, Handle, HandleKind};
use nalgebra::{Point3, Unit, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Reveal between a front and its carcass, and gap between neighbouring fronts (m).
pub(super) const REVEAL: f64 = 0.012;
pub(super) const PANEL: f64 = 0.018;
/// How far a shaker front's panel sits behind its frame, and a finger groove's width and depth
/// (m; the groove at most a quarter of the front across it, at most half a door's thickness).
const FRAME_DEPTH: f64 = 0.006;
const GROOVE: f64 = 0.025;
const GROOVE_DEPTH: f64 = 0.012;

/// A wall run's frame.
pub(super) struct Run {
    origin: Point3<f64>,
    pub(super) along: Vector3<f64>,
    out: Vector3<f64>,
}

impl Run {
    /// The run on a wall whose surface passes through `origin` with room-side normal `out`;
    /// `along` is then to the right of someone facing the wall.
    pub(super) fn new(origin: Point3<f64>, out: Vector3<f64>) -> Self {
        let along = (-out).cross(&Vector3::z());
        Run { origin, along, out }
    }

    pub(super) fn w(&self, x: f64, y: f64, z: f64) -> Point3<f64> {
        self.origin + self.along * x + self.out * y + Vector3::z() * z
    }

    /// Box in run coordinates.
    pub(super) fn cuboid(&self, b: &mut MeshBuilder, lo: [f64; 3], hi: [f64; 3], rgb: [u8; 3]) {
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
pub(super) const WORLD: Run =
    Run { origin: Point3::new(0.0, 0.0, 0.0), along: Vector3::new(1.0, 0.0, 0.0), out: Vector3::new(0.0, 1.0, 0.0) };

/// A rectangle in a run's wall plane: x0..x1 along the wall, z0..z1 up.
#[derive(Clone, Copy, Debug)]
pub(super) struct Rect {
    pub x0: f64,
    pub x1: f64,
    pub z0: f64,
    pub z1: f64,
}

impl Rect {
    pub(super) fn new(x0: f64, x1: f64, z0: f64, z1: f64) -> Rect {
        Rect { x0, x1, z0, z1 }
    }

    /// The opening inside a carcass of this outline: panels and reveals taken off each side.
    pub(super) fn inner(self) -> Rect {
        Rect::new(
            self.x0 + PANEL + REVEAL,
            self.x1 - PANEL - REVEAL,
            self.z0 + PANEL + REVEAL,
            self.z1 - PANEL - REVEAL,
        )
    }
}

/// Where a unit's fronts are: their face plane (run-y) and colour.
#[derive(Clone, Copy, Debug)]
pub(super) struct Fronts {
    pub yf: f64,
    pub color: [u8; 3],
}

/// Which edge of a front is its free one (run coordinates: left is low x).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Edge {
    Top,
    Left,
    Right,
}

/// A finger groove's width across its edge: `GROOVE`, at most a quarter of the front.
fn groove(f: &Front, free: Edge) -> f64 {
    let across = if free == Edge::Top { f.rect.z1 - f.rect.z0 } else { f.rect.x1 - f.rect.x0 };
    GROOVE.min(across / 4.0)
}

#[derive(Clone, Copy)]
pub(super) enum HandleStyle {
    VerticalBar { at_top: bool },
    HorizontalBar,
    Knob,
}

/// One front panel to build: its rectangle and plane, what it is, how it opens.
pub(super) struct Front {
    pub rect: Rect,
    pub fronts: Fronts,
    pub category: Category,
    pub articulation: ArticulationType,
    /// Panel thickness, or a drawer's depth (m).
    pub thickness: f64,
    /// Travel (m) or opening angle (rad).
    pub range: f64,
    pub style: HandleStyle,
}

pub(super) struct Ctx<'a> {
    pub b: &'a mut MeshBuilder,
    pub rng: &'a mut ChaCha8Rng,
    pub style: &'a Style,
    /// The panels' shades, drawn apart from `rng` so that they leave the layout as it is.
    shade: ChaCha8Rng,
    pub scene: String,
    pub objects: Vec<ArticulatedObject>,
}

impl<'a> Ctx<'a> {
    pub(super) fn new(b: &'a mut MeshBuilder, rng: &'a mut ChaCha8Rng, style: &'a Style, scene: &str) -> Self {
        use rand::SeedableRng;
        let shade = ChaCha8Rng::seed_from_u64(style.shade_seed);
        Ctx { b, rng, style, shade, scene: scene.to_string(), objects: Vec::new() }
    }

    pub(super) fn carcass_color(&self) -> [u8; 3] {
        tinted(CARCASS, self.style.room_tint)
    }

    /// A front panel with its handle and its annotation.
    pub(super) fn front(&mut self, run: &Run, f: &Front) {
        let Rect { x0, x1, z0, z1 } = f.rect;
        let (yf, articulation, style) = (f.fronts.yf, f.articulation, f.style);
        let r = self.style.panel_shade;
        let color = if r == 0 { f.fronts.color } else { tinted(f.fronts.color, [self.shade.random_range(-r..=r); 3]) };
        // The scene's looks are the furniture's: appliances keep their bars (`Looks`).
        let furniture = matches!(
            f.category,
            Category::Drawer | Category::CabinetDoor | Category::WallCabinet | Category::VanityDoor
        );
        let looks = if furniture { self.style.looks } else { super::Looks::default() };
        let (w, h) = (x1 - x0, z1 - z0);
        // The free edge: where a hinged door's handle goes, a drawer's top (the importer's rule).
        let free = match articulation {
            ArticulationType::VerticalHingeLeft => Edge::Right,
            ArticulationType::VerticalHingeRight => Edge::Left,
            _ => Edge::Top,
        };
        self.slab(run, f, color, &looks, free);
        let standoff = if matches!(style, HandleStyle::Knob) {
            0.03
        } else {
            self.rng.random_range(looks.standoff.0..looks.standoff.1)
        };
        // Handle position near the free edge (hinges) or centred (drawers, down-hinges).
        let edge = self.style.edge;
        let free_x = match articulation {
            ArticulationType::VerticalHingeLeft => x1 - edge,
            ArticulationType::VerticalHingeRight => x0 + edge,
            _ => (x0 + x1) / 2.0,
        };
        let (hx, hz, dir, len) = match style {
            HandleStyle::VerticalBar { at_top } => {
                let len = (h * self.style.bar_share).clamp(0.1, 0.45);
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
        let range = if articulation == ArticulationType::DownHinge {
            f.range.min(held_down_hinge_range(z0, hz - z0, standoff))
        } else {
            f.range
        };
        let handle = match looks.grip {
            Grip::Handles => {
                let point = run.w(hx, yf + standoff, hz);
                self.handle(run, point, dir, len, standoff, &looks);
                Handle {
                    point,
                    kind: if dir.is_some() { HandleKind::Bar } else { HandleKind::Knob },
                    direction: dir.map(Unit::new_normalize),
                    length: len,
                    synthesized: false,
                }
            }
            // On the face, inside the free edge's middle: the groove's middle, or the
            // importer's synthesized point (at most half-way to the face's centre).
            grip => {
                let across = if free == Edge::Top { h / 2.0 } else { w / 2.0 };
                let inset =
                    if grip == Grip::Groove { groove(f, free) / 2.0 } else { SYNTHESIZED_INSET.min(across / 2.0) };
                let (u, v) = match free {
                    Edge::Top => ((x0 + x1) / 2.0, z1 - inset),
                    Edge::Right => (x1 - inset, (z0 + z1) / 2.0),
                    Edge::Left => (x0 + inset, (z0 + z1) / 2.0),
                };
                Handle {
                    point: run.w(u, yf, v),
                    kind: HandleKind::Knob,
                    direction: None,
                    length: 0.01,
                    synthesized: true,
                }
            }
        };
        let k = self.objects.len();
        let face = [run.w(x0, yf, z0), run.w(x1, yf, z0), run.w(x1, yf, z1), run.w(x0, yf, z1)];
        self.objects.push(ArticulatedObject {
            id: format!("{}_{:02}_{}", self.scene, k, f.category.name()),
            scene: self.scene.clone(),
            category: f.category,
            articulation,
            face,
            handle,
            axis: None,
            range,
            thickness: f.thickness,
            part: None,
        });
    }

    /// The front's body: a flat slab, a shaker front (a frame around a panel set back), or a
    /// slab with a finger groove along its free edge — all within the part's box.
    fn slab(&mut self, run: &Run, f: &Front, color: [u8; 3], looks: &super::Looks, free: Edge) {
        let Rect { x0, x1, z0, z1 } = f.rect;
        let (yf, t) = (f.fronts.yf, f.thickness);
        if looks.grip == Grip::Groove {
            let (g, deep) = (groove(f, free), GROOVE_DEPTH.min(t / 2.0));
            let shadow = tinted(color, [-60; 3]);
            let (body, strip) = match free {
                Edge::Top => (Rect::new(x0, x1, z0, z1 - g), Rect::new(x0, x1, z1 - g, z1)),
                Edge::Right => (Rect::new(x0, x1 - g, z0, z1), Rect::new(x1 - g, x1, z0, z1)),
                Edge::Left => (Rect::new(x0 + g, x1, z0, z1), Rect::new(x0, x0 + g, z0, z1)),
            };
            run.cuboid(self.b, [body.x0, yf - t, body.z0], [body.x1, yf, body.z1], color);
            run.cuboid(self.b, [strip.x0, yf - t, strip.z0], [strip.x1, yf - deep, strip.z1], shadow);
        } else if looks.frame > 0.0 {
            let fw = looks.frame.min(0.25 * (x1 - x0).min(z1 - z0));
            let y = yf - FRAME_DEPTH;
            run.cuboid(self.b, [x0, yf - t, z0], [x1, y, z1], color);
            run.cuboid(self.b, [x0, y, z0], [x0 + fw, yf, z1], color);
            run.cuboid(self.b, [x1 - fw, y, z0], [x1, yf, z1], color);
            run.cuboid(self.b, [x0 + fw, y, z0], [x1 - fw, yf, z0 + fw], color);
            run.cuboid(self.b, [x0 + fw, y, z1 - fw], [x1 - fw, yf, z1], color);
        } else {
            run.cuboid(self.b, [x0, yf - t, z0], [x1, yf, z1], color);
        }
    }

    /// A bar (and two posts back to the face) or a knob at `point`, `standoff` off the face.
    fn handle(
        &mut self,
        run: &Run,
        point: Point3<f64>,
        dir: Option<Vector3<f64>>,
        len: f64,
        standoff: f64,
        looks: &super::Looks,
    ) {
        let axes = [run.along, run.out, Vector3::z()];
        let c = looks.handle_color;
        match dir {
            Some(d) => {
                let (r, post) = (looks.bar_half, looks.bar_half.min(0.005));
                let half = if d == Vector3::z() { [r, r, len / 2.0] } else { [len / 2.0, r, r] };
                self.b.oriented_box(point, axes, half, c);
                for s in [-1.0, 1.0] {
                    let p = point + d * (s * (len / 2.0 - 0.015)) - run.out * (standoff / 2.0);
                    self.b.oriented_box(p, axes, [post, standoff / 2.0, post], c);
                }
            }
            None => {
                self.b.oriented_box(point, axes, [0.012, 0.01, 0.012], c);
                self.b.oriented_box(point - run.out * (standoff / 2.0), axes, [0.005, standoff / 2.0, 0.005], c);
            }
        }
    }

    pub(super) fn door_style(&mut self, vertical_at_top: bool) -> HandleStyle {
        if self.rng.random_bool(self.style.knob) {
            HandleStyle::Knob
        } else {
            HandleStyle::VerticalBar { at_top: vertical_at_top }
        }
    }

    /// 80 to 90 degrees: past 90 a door beside a tall unit or a wall swings back onto it.
    pub(super) fn hinge_angle(&mut self) -> f64 {
        self.rng.random_range(1.4..std::f64::consts::FRAC_PI_2)
    }

    /// Open-front carcass box of outline `r`: sides, top, bottom, back (run coordinates),
    /// depth `d` from the wall.
    pub(super) fn carcass(&mut self, run: &Run, r: Rect, d: f64, rgb: [u8; 3]) {
        let Rect { x0, x1, z0, z1 } = r;
        run.cuboid(self.b, [x0, 0.0, z0], [x0 + PANEL, d, z1], rgb);
        run.cuboid(self.b, [x1 - PANEL, 0.0, z0], [x1, d, z1], rgb);
        run.cuboid(self.b, [x0, 0.0, z0], [x1, d, z0 + PANEL], rgb);
        run.cuboid(self.b, [x0, 0.0, z1 - PANEL], [x1, d, z1], rgb);
        run.cuboid(self.b, [x0, 0.0, z0], [x1, PANEL, z1], rgb);
    }

    /// Fronts spanning a carcass opening: one door, or two on wide ones.
    pub(super) fn doors(&mut self, run: &Run, opening: Rect, fronts: Fronts, category: Category, handles_at_top: bool) {
        let Rect { x0, x1, z0, z1 } = opening;
        let door = |rect: Rect, articulation: ArticulationType, range: f64, style: HandleStyle| Front {
            rect,
            fronts,
            category,
            articulation,
            thickness: 0.019,
            range,
            style,
        };
        let w = x1 - x0;
        if w > 0.7 {
            let mid = (x0 + x1) / 2.0;
            let (s1, s2) = (self.door_style(handles_at_top), self.door_style(handles_at_top));
            let (a1, a2) = (self.hinge_angle(), self.hinge_angle());
            self.front(run, &door(Rect::new(x0, mid - 0.0015, z0, z1), ArticulationType::VerticalHingeLeft, a1, s1));
            self.front(run, &door(Rect::new(mid + 0.0015, x1, z0, z1), ArticulationType::VerticalHingeRight, a2, s2));
        } else {
            let t = if self.rng.random_bool(0.5) {
                ArticulationType::VerticalHingeLeft
            } else {
                ArticulationType::VerticalHingeRight
            };
            let (s, a) = (self.door_style(handles_at_top), self.hinge_angle());
            self.front(run, &door(opening, t, a, s));
        }
    }

    /// A unit of outline x0..x1 (`outer`) and opening `inner` with one drawer of height
    /// `drawer_h` (and box depth `drawer_depth`) over doors: the divider between them sits
    /// behind the fronts, which stand at the carcass depth `fronts.yf`.
    pub(super) fn drawer_over_doors(
        &mut self,
        run: &Run,
        (outer, inner): (Rect, Rect),
        fronts: Fronts,
        (drawer_h, drawer_depth): (f64, f64),
        category: Category,
    ) {
        let depth = fronts.yf;
        let split = inner.z1 - drawer_h;
        run.cuboid(
            self.b,
            [outer.x0 + PANEL, PANEL, split - 0.02],
            [outer.x1 - PANEL, depth - 0.06, split - 0.002],
            CARCASS,
        );
        self.drawers(run, Rect { z0: split + 0.0015, ..inner }, fronts, 1, drawer_depth);
        self.doors(run, Rect { z1: split - 0.0015 - 0.02, ..inner }, fronts, category, true);
    }

    /// A stack of `n` drawers in `opening`, boxes `depth` deep.
    pub(super) fn drawers(&mut self, run: &Run, opening: Rect, fronts: Fronts, n: usize, depth: f64) {
        let Rect { x0, x1, z0, z1 } = opening;
        let h = (z1 - z0 - 0.003 * (n as f64 - 1.0)) / n as f64;
        let knobs = self.rng.random_bool(self.style.knob);
        for k in 0..n {
            let zb = z0 + k as f64 * (h + 0.003);
            let travel = (depth * self.rng.random_range(0.6..0.8)).min(0.4);
            let style = if knobs { HandleStyle::Knob } else { HandleStyle::HorizontalBar };
            self.front(
                run,
                &Front {
                    rect: Rect::new(x0, x1, zb, zb + h),
                    fronts,
                    category: Category::Drawer,
                    articulation: ArticulationType::Prismatic,
                    thickness: depth,
                    range: travel,
                    style,
                },
            );
        }
    }

    /// Clutter: a box or a cylinder standing at run-local (x, y) on height z.
    pub(super) fn clutter(&mut self, run: &Run, x: f64, y: f64, z: f64) {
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
pub(super) fn room_shell(b: &mut MeshBuilder, l: f64, d: f64, style: &Style) {
    let (floor, wall) = (tinted(FLOOR, style.room_tint), tinted(WALL, style.room_tint.map(|t| -t)));
    b.cuboid([-0.1, -0.1, -0.05], [l + 0.1, d + 0.1, 0.0], floor);
    b.cuboid([-0.1, d, 0.0], [l + 0.1, d + 0.1, 2.6], wall);
    b.cuboid([-0.1, -0.1, 0.0], [l + 0.1, 0.0, 2.6], wall);
    b.cuboid([-0.1, 0.0, 0.0], [0.0, d, 2.6], wall);
    b.cuboid([l, 0.0, 0.0], [l + 0.1, d, 2.6], wall);
}
