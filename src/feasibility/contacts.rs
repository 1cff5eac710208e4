//! Stage 5 of the checker: collisions state by state — self pairs (closed form for capsules),
//! the part at its opening, the static obstacles.

use super::{Checker, Contact, ContactKind, Failure, PART_SAMPLES, Recorder};
use crate::collide::shape_contact;
use crate::geometry::segment_closest;
use crate::math::Pose;
use nalgebra::{Point3, Vector3};
use parry3d::shape::SharedShape;

/// The margin of the slab test in `state_contacts` (m).
const BOX_MARGIN: f64 = 1e-3;

/// The largest gap, along the box's three face normals, between a segment (world) and a box
/// centred at `inv`'s inverse with half extents `h`: a lower bound of their distance (≤ 0 when
/// the segment's extent overlaps the box's on every axis).
fn box_gap(inv: &Pose, h: &Vector3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let (a, b) = (inv * a, inv * b);
    (0..3).map(|i| (a[i].min(b[i]) - h[i]).max(-h[i] - a[i].max(b[i]))).fold(f64::NEG_INFINITY, f64::max)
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
        for (k, q) in states.iter().enumerate() {
            kin.fk_all_into(q, &mut poses);
            for p in poses.iter_mut() {
                *p = base * *p;
            }
            let contacts = self.state_contacts(height, &poses, openings[k], R::ALL);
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
        self.state_contacts(height, &poses, opening, false).into_iter().next()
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
    /// false it stops at the first.
    fn state_contacts(&self, height: usize, poses: &[Pose], opening: f64, all: bool) -> Vec<Contact> {
        let rh = &self.robots[height];
        let kin = &rh.robot.kin;
        let names: Vec<&str> = if all { kin.frame_names().collect() } else { Vec::new() };
        let name = |i: usize| -> String {
            if all { names[i].to_string() } else { kin.frame_names().nth(i).unwrap_or("").to_string() }
        };
        let mut out = Vec::new();
        // Self: closed form for capsule pairs (segment distance against the radii), parry else.
        // World capsules of every frame in one buffer (one allocation per state).
        let mut flat: Vec<(Point3<f64>, Point3<f64>, f64)> = Vec::with_capacity(32);
        let mut ranges = [None::<(usize, usize)>; 32];
        for (fi, caps) in self.capsules.iter().enumerate().take(32) {
            if let Some(caps) = caps {
                let start = flat.len();
                flat.extend(caps.iter().map(|(a, b, r)| (poses[fi] * a, poses[fi] * b, *r)));
                ranges[fi] = Some((start, flat.len()));
            }
        }
        let seg = |fi: usize| ranges.get(fi).copied().flatten().map(|(a, b)| &flat[a..b]);
        let bounds = &self.bounds[height];
        for &(a, b) in &rh.robot.collision.self_pairs {
            // Bounding spheres apart: no contact possible.
            if let (Some((ca, ra)), Some((cb, rb))) = (bounds[a], bounds[b])
                && (poses[a] * ca - poses[b] * cb).norm() > ra + rb
            {
                continue;
            }
            // Broad phase: closed form for capsule pairs, parry else; the exact shapes, when
            // there are any, confirm a contact.
            let broad = match (seg(a), seg(b)) {
                (Some(ca), Some(cb)) => ca.iter().find_map(|(a0, a1, ra)| {
                    cb.iter().find_map(|(b0, b1, rb)| {
                        let (p, q) = segment_closest(a0, a1, b0, b1);
                        ((p - q).norm() < ra + rb).then(|| {
                            let m = p + (q - p) * (ra / (ra + rb));
                            [m.x, m.y, m.z]
                        })
                    })
                }),
                _ => rh.shapes.pair_contact(a, b, poses),
            };
            let hit = match (&rh.exact, broad) {
                (Some(ex), Some(_)) => ex.pair_contact(a, b, poses),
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
        let sample = (opening.clamp(0.0, 1.0) * PART_SAMPLES as f64).round() as usize;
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
            if let Some(caps) = seg(fi)
                && caps.iter().all(|(a, b, r)| {
                    let (q, _) = segment_closest(a, b, &pc, &pc);
                    (q - pc).norm() > pr + r
                        || slab.as_ref().is_some_and(|(inv, h)| box_gap(inv, h, a, b) > r + BOX_MARGIN)
                })
            {
                continue;
            }
            let touch = |shapes: &[(Pose, SharedShape)]| {
                shapes.iter().find_map(|(o, s)| shape_contact(ppose, pshape.as_ref(), &(poses[fi] * o), s.as_ref()))
            };
            let hit = match (&rh.exact, touch(shapes)) {
                (Some(ex), Some(_)) => touch(&ex.frames[fi]),
                (_, hit) => hit,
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
