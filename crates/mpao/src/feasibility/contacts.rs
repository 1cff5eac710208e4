//! Stage 5 of the checker: collisions state by state — self pairs (closed form for capsules),
//! the part at its opening, the static obstacles.

use super::{Checker, Contact, ContactKind, Failure, Recorder, Sphere, part_sample};
use crate::collide::{shape_contact, shapes_intersect};
use crate::geometry::{segment_closest, segment_point_closest};
use crate::math::Pose;
use nalgebra::{Point3, Vector3};
use parry3d::shape::SharedShape;

/// A capsule in the world: segment end points and radius.
type Capsule = (Point3<f64>, Point3<f64>, f64);

/// The margin of the slab test in `state_contacts` (m).
const BOX_MARGIN: f64 = 1e-3;

/// The largest gap, along the box's three face normals, between a segment (world) and a box
/// centred at `inv`'s inverse with half extents `h`: a lower bound of their distance (≤ 0 when
/// the segment's extent overlaps the box's on every axis).
fn box_gap(inv: &Pose, h: &Vector3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let (a, b) = (inv * a, inv * b);
    (0..3).map(|i| (a[i].min(b[i]) - h[i]).max(-h[i] - a[i].max(b[i]))).fold(f64::NEG_INFINITY, f64::max)
}

/// First inflation of a clearance certificate (m), and its bounds: doubled after each clear
/// test, halved after each failed one.
const CLEAR_START: f64 = 0.02;
const CLEAR_MAX: f64 = 0.08;
const CLEAR_MIN: f64 = 0.005;
/// States a capsule waits, after a failed inflated test, before the next one.
const CLEAR_WAIT: u8 = 3;

/// Clearance certificates of the moving links' capsules against the static obstacles, carried
/// from state to state of one trajectory. A capsule inflated by `d` (plus the f32 margin) that
/// the obstacles clear certifies every later position of it whose segment ends each lie within
/// `d` of the certified ones: such a capsule lies inside the inflated one (each point of its
/// segment is the same mix of its ends, so within `d` of the certified segment's point). A
/// frame whose capsules are all certified cannot touch the obstacles and skips its test; every
/// other test runs as before, so contacts (and their points) are the same. Self pairs carry
/// certificates of their own (`pair_clear`).
#[derive(Default)]
pub(super) struct Clearance {
    /// Per capsule (index into a state's flat capsule buffer).
    slots: Vec<Slot>,
    /// Per self pair (index into the model's pairs): the pose of its second frame in its first
    /// when its shapes were last measured apart, that distance, and whether it was the exact
    /// shapes' (else the capsules', the broad phase's).
    pairs: Vec<Option<(Pose, f64, bool)>>,
}

/// How far any point within `r` of `c` (in the frame) can have moved from frame pose `p0` to
/// `p1`: the centre's displacement plus `r` times the rotation's chord length. For unit
/// quaternions q₀, q₁ of a rotation by θ between them, ‖R₁v − R₀v‖ = 2 sin(θ/2)‖v‖ and
/// min(‖q₁ − q₀‖, ‖q₁ + q₀‖) = 2 sin(θ'/4) with θ' = min(θ, 2π − θ), which is at least
/// sin(θ/2): twice it bounds the chord.
fn moved(p0: &Pose, p1: &Pose, (c, r): &(Point3<f64>, f64)) -> f64 {
    let (q0, q1) = (p0.rotation.coords, p1.rotation.coords);
    let chord = 2.0 * (q1 - q0).norm().min((q1 + q0).norm());
    (p1 * c - p0 * c).norm() + r * chord
}

impl Clearance {
    /// Whether self pair `i` (frames `a`, `b`) is certified apart at `poses`: its shapes (the
    /// exact ones, or the capsules around them) were measured `d` apart, and the second frame's
    /// shapes, seen from the first (the distance is the same in any frame), have not moved so
    /// far since that the two could have come within 2 mm (1 mm for the rounding of the
    /// measured distance — parry's f32 for exact shapes —, 1 mm so that the test at this state
    /// would find them apart: its rounding is far below that). Only the joints between the two
    /// frames move one against the other. `exact` and `broad` bound each frame's shapes.
    fn pair_clear(
        &self,
        i: usize,
        (a, b): (usize, usize),
        poses: &[Pose],
        exact: &[Option<Sphere>],
        broad: &[Option<Sphere>],
    ) -> bool {
        let Some(Some((rel, d, is_exact))) = self.pairs.get(i) else {
            return false;
        };
        let Some(Some(sb)) = (if *is_exact { exact } else { broad }).get(b) else {
            return false;
        };
        moved(rel, &(poses[a].inverse() * poses[b]), sb) < d - 2.0 * BOX_MARGIN
    }

    /// Self pair `i` measured `d` apart at `poses` (`exact`: its exact shapes).
    fn certify_pair(&mut self, i: usize, (a, b): (usize, usize), poses: &[Pose], d: f64, exact: bool) {
        if self.pairs.len() <= i {
            self.pairs.resize(i + 1, None);
        }
        self.pairs[i] = (d > 2.0 * BOX_MARGIN).then(|| (poses[a].inverse() * poses[b], d, exact));
    }
}

#[derive(Clone, Copy)]
struct Slot {
    /// The certified segment and its inflation.
    seg: Option<(Point3<f64>, Point3<f64>, f64)>,
    /// The inflation of the next test.
    d: f64,
    /// States to wait before the next test.
    wait: u8,
}

impl Clearance {
    /// Whether capsules `caps` (world), at slots from `start` on, are all certified clear of
    /// `obstacles`, testing inflated capsules where a certificate is missing or outgrown.
    fn frame_clear(&mut self, start: usize, caps: &[Capsule], obstacles: &dyn super::Obstacles) -> bool {
        let fresh = Slot { seg: None, d: CLEAR_START, wait: 0 };
        if self.slots.len() < start + caps.len() {
            self.slots.resize(start + caps.len(), fresh);
        }
        for ((a, b, r), s) in caps.iter().zip(&mut self.slots[start..]) {
            if let Some((sa, sb, d)) = s.seg
                && (a - sa).norm() <= d
                && (b - sb).norm() <= d
            {
                continue;
            }
            s.seg = None;
            if s.wait > 0 {
                s.wait -= 1;
                return false;
            }
            if obstacles.capsule_clear(a, b, r + s.d + BOX_MARGIN) {
                s.seg = Some((*a, *b, s.d));
                s.d = (2.0 * s.d).min(CLEAR_MAX);
            } else {
                s.d = (0.5 * s.d).max(CLEAR_MIN);
                s.wait = CLEAR_WAIT;
                return false;
            }
        }
        true
    }
}

/// A lower bound of the distance between a segment and the cylinder around the z axis with
/// `radius` and half length `half` (all in the cylinder's frame): the distance from a point to
/// the cylinder is convex along the segment, so the tangents at 9 evenly spaced points bound it
/// from below between them (on each interval, the lowest point of the upper envelope of the two
/// end tangents). 0 when a sample lies inside.
fn segment_cylinder_gap(a: &Point3<f64>, b: &Point3<f64>, radius: f64, half: f64) -> f64 {
    const N: usize = 8;
    let ab = b - a;
    // Distance at t and its derivative along t.
    let at = |t: f64| {
        let p = a + ab * t;
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        let (dr, dz) = ((rho - radius).max(0.0), (p.z.abs() - half).max(0.0));
        let d = (dr * dr + dz * dz).sqrt();
        if d <= 0.0 {
            return (0.0, 0.0);
        }
        let radial = if dr > 0.0 { Vector3::new(p.x / rho, p.y / rho, 0.0) * dr } else { Vector3::zeros() };
        let axial = Vector3::new(0.0, 0.0, dz * p.z.signum());
        (d, (radial + axial).dot(&ab) / d)
    };
    let mut lower = f64::INFINITY;
    let (mut t0, (mut f0, mut g0)) = (0.0, at(0.0));
    for k in 1..=N {
        let t1 = k as f64 / N as f64;
        let (f1, g1) = at(t1);
        if f0 <= 0.0 || f1 <= 0.0 {
            return 0.0;
        }
        let l0 = |t: f64| f0 + g0 * (t - t0);
        let l1 = |t: f64| f1 + g1 * (t - t1);
        let mut m = f0.max(l1(t0)).min(l0(t1).max(f1));
        if g0 < g1 {
            let t = (f1 - f0 + g0 * t0 - g1 * t1) / (g0 - g1);
            if (t0..=t1).contains(&t) {
                m = m.min(l0(t));
            }
        }
        lower = lower.min(m);
        (t0, f0, g0) = (t1, f1, g1);
    }
    lower.max(0.0)
}

impl Checker<'_> {
    /// Stage 5, collisions state by state (self, the part at its opening, the obstacles): the
    /// first state in contact and its failure. Stops there unless the recorder keeps every
    /// state.
    pub fn collisions<R: Recorder>(
        &self,
        height: usize,
        base: &Pose,
        states: &[Vec<f64>],
        openings: &[f64],
        rec: &mut R,
    ) -> Option<(usize, Failure)> {
        let kin = &self.robots[height].robot.kin;
        let mut poses = Vec::new();
        let mut first = None;
        let mut clear = Clearance::default();
        for (k, q) in states.iter().enumerate() {
            kin.fk_all_into(q, &mut poses);
            for p in poses.iter_mut() {
                *p = base * *p;
            }
            let contacts = self.state_contacts(height, &poses, openings[k], R::ALL, Some(&mut clear));
            if first.is_none()
                && let Some(c0) = contacts.first()
            {
                first = Some((k, Failure::from_contact(k, c0)));
                if !R::ALL {
                    return first;
                }
            }
            rec.contacts(k, contacts);
        }
        first
    }

    /// The first contact of one robot state (self, part at `opening`, scene), if any: the
    /// per-state collision check of the plan checker, for benchmarks and tools.
    pub fn state_contact(&self, height: usize, base: &Pose, q: &[f64], opening: f64) -> Option<Contact> {
        let rh = &self.robots[height];
        let mut poses = rh.robot.kin.fk_all(q);
        for p in poses.iter_mut() {
            *p = base * *p;
        }
        self.state_contacts(height, &poses, opening, false, None).into_iter().next()
    }

    /// A state a planner may use: within the joint limits and touching nothing — itself, the
    /// scene, the part at `opening` (None: the opening of the path point nearest the tip).
    pub fn state_free(&self, height: usize, base: &Pose, q: &[f64], opening: Option<f64>) -> bool {
        let kin = &self.robots[height].robot.kin;
        let (lo, hi) = (kin.lower(), kin.upper());
        if q.iter().zip(lo.iter().zip(&hi)).any(|(v, (l, h))| v < l || v > h) {
            return false;
        }
        let s = opening.unwrap_or_else(|| {
            self.art.tracking(&(base * kin.fk_tip(q)), self.opts.path_translation, self.opts.path_rotation).s
        });
        self.state_contact(height, base, q, s.clamp(0.0, 1.0)).is_none()
    }

    /// Contacts at one state: self pairs, the part at `opening`, the static scene. With `all`
    /// false it stops at the first. `clear` carries clearance certificates from the states
    /// before (a trajectory's), to skip scene tests that cannot find a contact.
    fn state_contacts(
        &self,
        height: usize,
        poses: &[Pose],
        opening: f64,
        all: bool,
        mut clear: Option<&mut Clearance>,
    ) -> Vec<Contact> {
        let rh = &self.robots[height];
        let kin = &rh.robot.kin;
        let names: Vec<&str> = if all { kin.frame_names().collect() } else { Vec::new() };
        let name = |i: usize| -> String {
            if all { names[i].to_string() } else { kin.frame_names().nth(i).unwrap_or("").to_string() }
        };
        let mut out = Vec::new();
        // Self: closed form for capsule pairs (segment distance against the radii), parry else.
        // World capsules (enclosing ones for cylinders) of every frame in one buffer (on the
        // stack for the Panda's).
        let mut flat: smallvec::SmallVec<[Capsule; 32]> = smallvec::SmallVec::new();
        let mut ranges = [None::<(usize, usize)>; 32];
        for (fi, caps) in self.enclosing[height].iter().enumerate().take(32) {
            if let Some(caps) = caps {
                let start = flat.len();
                flat.extend(caps.iter().map(|(a, b, r)| (poses[fi] * a, poses[fi] * b, *r)));
                ranges[fi] = Some((start, flat.len()));
            }
        }
        // `enc`: capsules enclosing the frame's shapes; `seg`: the same when they are its shapes.
        let enc = |fi: usize| ranges.get(fi).copied().flatten().map(|(a, b)| &flat[a..b]);
        let seg = |fi: usize| enc(fi).filter(|_| self.capsules[fi]);
        let seg_at = |fi: usize| ranges.get(fi).copied().flatten().filter(|_| self.capsules[fi]);
        // Bounding spheres in the world, each frame's once (the same products as per pair).
        let mut spheres = [None::<(Point3<f64>, f64)>; 32];
        for (fi, b) in self.bounds[height].iter().enumerate().take(32) {
            spheres[fi] = b.map(|(c, r)| (poses[fi] * c, r));
        }
        for (i, &(a, b)) in rh.robot.collision.self_pairs.iter().enumerate() {
            // Bounding spheres apart: no contact possible.
            if let (Some(Some((ca, ra))), Some(Some((cb, rb)))) = (spheres.get(a), spheres.get(b))
                && (ca - cb).norm() > ra + rb
            {
                continue;
            }
            // Shapes measured apart at an earlier state and not moved enough since.
            if clear
                .as_deref()
                .is_some_and(|cl| cl.pair_clear(i, (a, b), poses, &rh.exact_spheres, &self.bounds[height]))
            {
                continue;
            }
            // Broad phase: closed form for capsule pairs, parry else; the exact shapes, when
            // there are any, confirm a contact.
            let broad = match (seg(a), seg(b)) {
                (Some(ca), Some(cb)) => {
                    // Apart, the least gap between the capsules certifies the next states.
                    let mut gap = f64::INFINITY;
                    let hit = ca.iter().find_map(|(a0, a1, ra)| {
                        cb.iter().find_map(|(b0, b1, rb)| {
                            let (p, q) = segment_closest(a0, a1, b0, b1);
                            let d = (p - q).norm();
                            gap = gap.min(d - (ra + rb));
                            (d < ra + rb).then(|| {
                                let m = p + (q - p) * (ra / (ra + rb));
                                [m.x, m.y, m.z]
                            })
                        })
                    });
                    if let (None, Some(cl)) = (hit, clear.as_deref_mut()) {
                        cl.certify_pair(i, (a, b), poses, gap, false);
                    }
                    hit
                }
                // Enclosing capsules apart by more than a margin (far above parry's f32
                // rounding, as for the slab test below): parry would find the shapes apart.
                // So is a capsule beyond a face of a cylinder's bounding box.
                _ if enc(a).zip(enc(b)).is_some_and(|(ca, cb)| {
                    let beyond = |fi: usize, i: usize, (c0, c1, r): &Capsule| {
                        self.cylinder_boxes[height][fi][i].is_some_and(|(o, h)| {
                            let inv = (poses[fi] * o).inverse();
                            box_gap(&inv, &h, c0, c1) > r + BOX_MARGIN
                                || segment_cylinder_gap(&(inv * c0), &(inv * c1), h.x, h.z) > r + BOX_MARGIN
                        })
                    };
                    ca.iter().enumerate().all(|(i, x)| {
                        cb.iter().enumerate().all(|(j, y)| {
                            let (p, q) = segment_closest(&x.0, &x.1, &y.0, &y.1);
                            (p - q).norm() > x.2 + y.2 + BOX_MARGIN || beyond(a, i, y) || beyond(b, j, x)
                        })
                    })
                }) =>
                {
                    None
                }
                // With exact shapes to confirm, the broad shapes' point is not wanted.
                _ if rh.exact.is_some() => rh.shapes.pair_intersects(a, b, poses).then_some([0.0; 3]),
                _ => rh.shapes.pair_contact(a, b, poses),
            };
            let hit = match (&rh.exact, broad) {
                (Some(ex), Some(_)) => {
                    let hit = ex.pair_contact(a, b, poses);
                    // Apart: how far, so that the next states may skip the pair (a trajectory's
                    // states move little from one to the next).
                    if let (None, Some(cl)) = (hit, clear.as_deref_mut())
                        && let Some(d) = ex.pair_gap(a, b, poses)
                    {
                        cl.certify_pair(i, (a, b), poses, d, true);
                    }
                    hit
                }
                (_, hit) => hit,
            };
            if let Some(p) = hit {
                out.push(Contact { kind: ContactKind::SelfPair, link: name(a), other: Some(name(b)), point: p });
                if !all {
                    return out;
                }
            }
        }
        // The part at its opening (nearest precomputed sample); links whose capsules all lie
        // outside the part's bounding sphere are skipped.
        let sample = part_sample(opening);
        let (ppose, pshape) = &self.part_shapes[sample];
        let (pc, pr) = self.part_spheres[sample];
        // A slab part (a box): a capsule whose segment lies beyond one of the box's faces by
        // more than its radius and a margin cannot touch it (the gap along a face normal is a
        // lower bound of the distance). The margin, 1 mm, is far above parry's f32 rounding, so
        // a skipped pair is one parry would find apart too.
        let slab = &self.part_slabs[sample];
        for (fi, shapes) in rh.shapes.frames.iter().enumerate() {
            if self.part_exempt[fi] {
                continue;
            }
            // A frame of capsules whose bounding sphere (around its shapes, grown 0.1 mm:
            // around these capsules too) lies 1 µm beyond the part's passes the capsules' test
            // below (each segment point then lies more than its radius and 1 µm beyond).
            if seg(fi).is_some()
                && spheres.get(fi).copied().flatten().is_some_and(|(c, r)| (c - pc).norm() > pr + r + 1e-6)
            {
                continue;
            }
            if let Some(caps) = enc(fi)
                && caps.iter().all(|(a, b, r)| {
                    (segment_point_closest(a, b, &pc) - pc).norm() > pr + r
                        || slab.as_ref().is_some_and(|(inv, h)| box_gap(inv, h, a, b) > r + BOX_MARGIN)
                })
            {
                continue;
            }
            let touch = |shapes: &[(Pose, SharedShape)]| {
                shapes.iter().find_map(|(o, s)| shape_contact(ppose, pshape.as_ref(), &(poses[fi] * o), s.as_ref()))
            };
            let touches = |shapes: &[(Pose, SharedShape)]| {
                shapes.iter().any(|(o, s)| shapes_intersect(ppose, pshape.as_ref(), &(poses[fi] * o), s.as_ref()))
            };
            // With exact shapes to confirm, the broad shapes' point is not wanted.
            let hit = match &rh.exact {
                Some(ex) => touches(shapes).then(|| touch(&ex.frames[fi])).flatten(),
                None => touch(shapes),
            };
            if let Some(p) = hit {
                out.push(Contact { kind: ContactKind::Part, link: name(fi), other: None, point: p });
                if !all {
                    return out;
                }
            }
        }
        // The static scene (frames fixed to the base were checked at placement).
        for (fi, pose) in poses.iter().enumerate().take(rh.shapes.frames.len()) {
            if rh.robot.fixed[fi] {
                continue;
            }
            if let (Some(cl), Some((start, end))) = (clear.as_deref_mut(), seg_at(fi))
                && cl.frame_clear(start, &flat[start..end], self.obstacles)
            {
                continue;
            }
            if let Some(p) = rh.frame_contact(fi, pose, self.obstacles) {
                out.push(Contact { kind: ContactKind::Scene, link: name(fi), other: None, point: p });
                if !all {
                    return out;
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The exact distance from a point to the cylinder (radius 0.1, half length 0.25).
    fn to_cylinder(p: &Point3<f64>) -> f64 {
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        ((rho - 0.1).max(0.0).powi(2) + (p.z.abs() - 0.25).max(0.0).powi(2)).sqrt()
    }

    /// The bound never exceeds the distance (the densely sampled minimum along the segment)
    /// and, on segments up to 2 m long, mostly comes within 2 cm of it, so it both keeps every
    /// pair parry must see and skips most of the others.
    #[test]
    fn segment_cylinder_gap_bounds_the_distance_from_below() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut close = 0;
        for _ in 0..20000 {
            let mut p = || Point3::from(Vector3::from_fn(|_, _| rng.random_range(-0.6..0.6)));
            let (a, b) = (p(), p());
            let true_min =
                (0..=2000).map(|k| to_cylinder(&(a + (b - a) * (k as f64 / 2000.0)))).fold(f64::MAX, f64::min);
            let gap = segment_cylinder_gap(&a, &b, 0.1, 0.25);
            assert!(gap <= true_min + 1e-12, "{a} {b}: bound {gap} above the distance {true_min}");
            close += (true_min - gap < 0.02) as usize;
        }
        assert!(close > 19000, "the bound is within 2 cm of the distance for {close} of 20000 segments");
    }
}
