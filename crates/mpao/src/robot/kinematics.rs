//! Forward kinematics and the geometric Jacobian of a serial chain picked out of a robot tree.
//!
//! All poses are in the frame of the chosen base link; callers that place the robot in a world
//! compose with the base pose themselves (one `Kinematics` then serves every base position).

use super::model::{JointKind, RobotModel};
use crate::error::{Error, Result};
use crate::math::Pose;
use nalgebra::{Isometry3, Matrix6xX, Translation3, Unit, UnitQuaternion, Vector3};

/// Where a joint's position comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum QRef {
    /// Index into the chain's joint vector.
    Active(usize),
    /// `multiplier * q[active] + offset`.
    Mimic { active: usize, multiplier: f64, offset: f64 },
    /// A movable joint off the chain (e.g. fingers), held at a fixed value.
    Held(f64),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Motion {
    Fixed,
    Rotate(Unit<Vector3<f64>>, QRef),
    Slide(Unit<Vector3<f64>>, QRef),
}

impl Motion {
    #[inline]
    fn pose(&self, q: &[f64]) -> Pose {
        match *self {
            Motion::Fixed => Pose::identity(),
            Motion::Rotate(axis, r) => {
                Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&axis, value(r, q)))
            }
            Motion::Slide(axis, r) => {
                Isometry3::from_parts(Translation3::from(axis.into_inner() * value(r, q)), UnitQuaternion::identity())
            }
        }
    }
}

/// `t * motion.pose(q)`, bit for bit, without turning a joint's zero offset: nalgebra's
/// quaternion–vector product ends by adding the vector, so a zero vector comes out as +0 in
/// every coordinate whatever the rotation, and the product's translation is `t`'s plus +0.
#[inline(always)]
fn then(t: &Pose, motion: &Motion, q: &[f64]) -> Pose {
    match *motion {
        Motion::Rotate(axis, r) => Isometry3::from_parts(
            Translation3::from(t.translation.vector + Vector3::zeros()),
            t.rotation * UnitQuaternion::from_axis_angle(&axis, value(r, q)),
        ),
        _ => t * motion.pose(q),
    }
}

#[inline]
fn value(r: QRef, q: &[f64]) -> f64 {
    match r {
        QRef::Active(i) => q[i],
        QRef::Mimic { active, multiplier, offset } => multiplier * q[active] + offset,
        QRef::Held(v) => v,
    }
}

/// One link frame of the subtree below the base: `T = T_parent * origin * motion(q)`.
#[derive(Debug, Clone)]
struct Frame {
    name: String,
    parent: Option<usize>,
    origin: Pose,
    motion: Motion,
}

/// A step of the base-to-tip path with fixed transforms folded into the next joint.
#[derive(Debug, Clone)]
struct PathStep {
    origin: Pose,
    motion: Motion,
    /// The Jacobian column this step's joint adds to (None: the joint is held).
    column: Option<Column>,
}

impl PathStep {
    fn new(origin: Pose, motion: Motion) -> Self {
        let column = match motion {
            Motion::Rotate(a, r) | Motion::Slide(a, r) => {
                let (col, scale) = match r {
                    QRef::Active(i) => (i, 1.0),
                    QRef::Mimic { active, multiplier, .. } => (active, multiplier),
                    QRef::Held(_) => return PathStep { origin, motion, column: None },
                };
                Some(Column { col, scale, axis: a.into_inner(), rotates: matches!(motion, Motion::Rotate(..)) })
            }
            Motion::Fixed => None,
        };
        PathStep { origin, motion, column }
    }
}

/// What a path step's joint adds to the Jacobian: `scale` times its velocity twist, in column
/// `col` (a mimic joint moves `scale` times as fast as its master).
#[derive(Debug, Clone, Copy)]
struct Column {
    col: usize,
    scale: f64,
    /// The joint's axis in its own frame.
    axis: Vector3<f64>,
    rotates: bool,
}

/// An independent degree of freedom of the chain, in chain order (base to tip).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    pub name: String,
    pub kind: JointKind,
    pub lower: f64,
    pub upper: f64,
}

#[derive(Debug, Clone)]
pub struct Kinematics {
    frames: Vec<Frame>,
    /// Model link index of each frame (frames are in topological order, base first).
    frame_link: Vec<usize>,
    joints: Vec<ChainJoint>,
    path: Vec<PathStep>,
    tip_offset: Pose,
    base: usize,
    tip: usize,
}

impl Kinematics {
    /// The chain from `base` to `tip` (link names). Movable joints on the path become the
    /// chain's joints (mimic joints follow their master); movable joints off the path are held
    /// at `held(name)` or, by default, at 0 clamped into their limits.
    pub fn new(model: &RobotModel, base: &str, tip: &str, held: &dyn Fn(&str) -> Option<f64>) -> Result<Self> {
        let base_link = model
            .link_index(base)
            .ok_or_else(|| Error::mismatch(format!("base link '{base}' is not in robot '{}'", model.name)))?;
        let tip_link = model
            .link_index(tip)
            .ok_or_else(|| Error::mismatch(format!("tip frame '{tip}' is not in robot '{}'", model.name)))?;

        // Path from tip up to base, via parent joints.
        let up = model.parent_joints();
        let mut path_joints = Vec::new();
        let mut l = tip_link;
        while l != base_link {
            let j =
                up[l].ok_or_else(|| Error::mismatch(format!("tip frame '{tip}' is not below base link '{base}'")))?;
            path_joints.push(j);
            l = model.joints[j].parent;
        }
        path_joints.reverse();

        // Active joints: movable, on the path, not mimics of another joint.
        let mut joints = Vec::new();
        let mut active_of = vec![None; model.joints.len()];
        for &j in &path_joints {
            let mj = &model.joints[j];
            if mj.kind.is_movable() && mj.mimic.is_none() {
                active_of[j] = Some(joints.len());
                joints.push(ChainJoint {
                    name: mj.name.clone(),
                    kind: mj.kind,
                    lower: mj.limits.0,
                    upper: mj.limits.1,
                });
            }
        }

        let by_name: std::collections::HashMap<&str, usize> =
            model.joints.iter().enumerate().map(|(i, j)| (j.name.as_str(), i)).collect();
        let joint_index = |name: &str| by_name.get(name).copied();
        let held_value = |j: usize| {
            let mj = &model.joints[j];
            held(&mj.name).unwrap_or(0.0).clamp(mj.limits.0, mj.limits.1)
        };
        let qref = |j: usize| -> QRef {
            let mj = &model.joints[j];
            if let Some(a) = active_of[j] {
                return QRef::Active(a);
            }
            if let Some(m) = &mj.mimic {
                // Validated at load: the master exists and mimic chains are acyclic; a master
                // that is itself a mimic is resolved by composing.
                let (mut mult, mut off, mut master) = (m.multiplier, m.offset, joint_index(&m.joint));
                let mut guard = 0;
                while let Some(mi) = master {
                    if let Some(a) = active_of[mi] {
                        return QRef::Mimic { active: a, multiplier: mult, offset: off };
                    }
                    match &model.joints[mi].mimic {
                        Some(mm) if guard < model.joints.len() => {
                            off += mult * mm.offset;
                            mult *= mm.multiplier;
                            master = joint_index(&mm.joint);
                            guard += 1;
                        }
                        _ => return QRef::Held(mult * held_value(mi) + off),
                    }
                }
            }
            QRef::Held(held_value(j))
        };
        let motion = |j: usize| -> Motion {
            let mj = &model.joints[j];
            match mj.kind {
                JointKind::Fixed => Motion::Fixed,
                JointKind::Revolute | JointKind::Continuous => Motion::Rotate(mj.axis, qref(j)),
                JointKind::Prismatic => Motion::Slide(mj.axis, qref(j)),
            }
        };

        // Frames of the whole subtree below base, breadth first.
        let mut frames = vec![Frame {
            name: model.links[base_link].name.clone(),
            parent: None,
            origin: Pose::identity(),
            motion: Motion::Fixed,
        }];
        let mut frame_link = vec![base_link];
        let down = model.child_joints();
        let mut head = 0;
        while head < frames.len() {
            let parent_link = frame_link[head];
            for &j in &down[parent_link] {
                let mj = &model.joints[j];
                frames.push(Frame {
                    name: model.links[mj.child].name.clone(),
                    parent: Some(head),
                    origin: mj.origin,
                    motion: motion(j),
                });
                frame_link.push(mj.child);
            }
            head += 1;
        }

        // Base-to-tip path with fixed joints folded into the following step.
        let mut path = Vec::new();
        let mut acc = Pose::identity();
        for &j in &path_joints {
            let mj = &model.joints[j];
            acc *= mj.origin;
            match motion(j) {
                Motion::Fixed => {}
                m => {
                    path.push(PathStep::new(acc, m));
                    acc = Pose::identity();
                }
            }
        }
        let tip = frame_link.iter().position(|&l| l == tip_link).expect("tip is below base");
        Ok(Kinematics { frames, frame_link, joints, path, tip_offset: acc, base: 0, tip })
    }

    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    pub fn joints(&self) -> &[ChainJoint] {
        &self.joints
    }

    pub fn lower(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.lower).collect()
    }

    pub fn upper(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.upper).collect()
    }

    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.dof() && self.joints.iter().zip(q).all(|(j, &v)| v >= j.lower && v <= j.upper)
    }

    /// Clamps each joint into its limits.
    pub fn clamp(&self, q: &mut [f64]) {
        for (j, v) in self.joints.iter().zip(q.iter_mut()) {
            *v = v.clamp(j.lower, j.upper);
        }
    }

    pub fn base_name(&self) -> &str {
        &self.frames[self.base].name
    }

    pub fn tip_name(&self) -> &str {
        &self.frames[self.tip].name
    }

    /// Names of all link frames below the base (including it), in the order `fk_all` returns.
    pub fn frame_names(&self) -> impl Iterator<Item = &str> {
        self.frames.iter().map(|f| f.name.as_str())
    }

    /// Frame `i`'s pose in its parent's frame at `q`: its joint's origin, then the joint's
    /// motion (`fk_all_into`'s factor, bit for bit).
    pub fn local_pose(&self, i: usize, q: &[f64]) -> Pose {
        then(&self.frames[i].origin, &self.frames[i].motion, q)
    }

    /// Frame `i`'s joint origin: its pose in its parent's frame with the joint at zero, as the
    /// URDF writes it.
    pub fn frame_origin(&self, i: usize) -> Pose {
        self.frames[i].origin
    }

    /// Whether frame `i` has a joint of its own that is not fixed: a joint of the chain, a
    /// mimic of one, or one held at a value (fingers held open), whose pose in its parent is
    /// not the joint's origin alone.
    pub fn frame_has_motion(&self, i: usize) -> bool {
        !matches!(self.frames[i].motion, Motion::Fixed)
    }

    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Model link index of frame `i`.
    pub fn frame_link(&self, i: usize) -> usize {
        self.frame_link[i]
    }

    /// The parent of frame `i` (None: the base).
    pub fn frame_parent(&self, i: usize) -> Option<usize> {
        self.frames[i].parent
    }

    /// Per frame: true when it moves with some joint of the chain (false for the base and
    /// frames fixed to it, whose pose never changes). One pass: frames come parents first.
    pub fn moving_frames(&self) -> Vec<bool> {
        self.frames_with(|m| {
            !matches!(m, Motion::Rotate(_, QRef::Held(_)) | Motion::Slide(_, QRef::Held(_)) | Motion::Fixed)
        })
    }

    /// Per frame: true when it or an ancestor is moved by a joint off the chain (held at a
    /// fixed value, e.g. a gripper's fingers).
    pub fn held_frames(&self) -> Vec<bool> {
        self.frames_with(|m| matches!(m, Motion::Rotate(_, QRef::Held(_)) | Motion::Slide(_, QRef::Held(_))))
    }

    /// Per frame: whether its own motion or an ancestor's has property `own`.
    fn frames_with(&self, own: impl Fn(&Motion) -> bool) -> Vec<bool> {
        let mut out: Vec<bool> = Vec::with_capacity(self.frames.len());
        for f in &self.frames {
            let v = own(&f.motion) || f.parent.is_some_and(|p| out[p]);
            out.push(v);
        }
        out
    }

    /// Poses of every frame (see `frame_names`), written into `out` (resized as needed).
    pub fn fk_all_into(&self, q: &[f64], out: &mut Vec<Pose>) {
        debug_assert_eq!(q.len(), self.dof());
        out.clear();
        for f in &self.frames {
            let local = then(&f.origin, &f.motion, q);
            let t = match f.parent {
                Some(p) => out[p] * local,
                None => local,
            };
            out.push(t);
        }
    }

    pub fn fk_all(&self, q: &[f64]) -> Vec<Pose> {
        let mut out = Vec::with_capacity(self.frames.len());
        self.fk_all_into(q, &mut out);
        out
    }

    /// Pose of the tip frame in the base frame.
    ///
    /// The embedded Panda (on its 0.5 m column) at Franka's ready pose holds its TCP in front of
    /// the column, pointing down:
    ///
    /// ```
    /// use mpao::io::robot::{RobotSource, load_robot};
    /// let (panda, _) = load_robot(&RobotSource::default()).unwrap();
    /// let tcp = panda.kin.fk_tip(&mpao::robot::panda::READY);
    /// let p = tcp.translation.vector;
    /// assert!((p.x - 0.307).abs() < 1e-3 && p.y.abs() < 1e-9 && (p.z - (0.5 + 0.487)).abs() < 1e-3, "{p:?}");
    /// let down = tcp.rotation * nalgebra::Vector3::z();
    /// assert!((down.z + 1.0).abs() < 1e-9, "the gripper points down");
    /// ```
    #[inline]
    pub fn fk_tip(&self, q: &[f64]) -> Pose {
        let mut t = Pose::identity();
        for s in &self.path {
            t = then(&(t * s.origin), &s.motion, q);
        }
        t * self.tip_offset
    }

    /// Tip pose and geometric Jacobian (rows: linear velocity, angular velocity, both in the base
    /// frame; columns: chain joints).
    pub fn fk_jacobian(&self, q: &[f64], jac: &mut Matrix6xX<f64>) -> Pose {
        debug_assert_eq!(jac.ncols(), self.dof());
        // World axis and origin of every path step's joint, then the tip, then the columns. The
        // buffer stays on the stack for any arm (a chain of more than 16 steps goes to the heap).
        let mut local = [(Vector3::zeros(), Vector3::zeros()); 16];
        let n = self.path.len();
        let mut heap = Vec::new();
        let store: &mut [(Vector3<f64>, Vector3<f64>)] = if n <= local.len() {
            &mut local[..n]
        } else {
            heap.resize(n, (Vector3::zeros(), Vector3::zeros()));
            &mut heap[..]
        };
        let mut t = Pose::identity();
        for (s, slot) in self.path.iter().zip(store.iter_mut()) {
            t *= s.origin;
            if let Some(c) = &s.column {
                *slot = (t.rotation * c.axis, t.translation.vector);
            }
            t = then(&t, &s.motion, q);
        }
        let tip = t * self.tip_offset;
        let cols = jac.as_mut_slice();
        cols.fill(0.0);
        let p = tip.translation.vector;
        for (s, (axis, o)) in self.path.iter().zip(store.iter()) {
            let Some(c) = &s.column else { continue };
            let (lin, ang) = if c.rotates { (axis.cross(&(p - o)), *axis) } else { (*axis, Vector3::zeros()) };
            let col = &mut cols[6 * c.col..6 * c.col + 6];
            for k in 0..3 {
                col[k] += c.scale * lin[k];
                col[k + 3] += c.scale * ang[k];
            }
        }
        tip
    }

    /// The chain's reach bound (`reach::Reach`): None when a joint on it slides (a prismatic
    /// joint has no fixed point to chain through).
    pub fn reach(&self) -> Option<super::reach::Reach> {
        let steps = self
            .path
            .iter()
            .map(|s| match s.motion {
                Motion::Rotate(a, _) => Some((s.origin, a.into_inner())),
                Motion::Slide(..) | Motion::Fixed => None,
            })
            .collect::<Option<Vec<_>>>()?;
        super::reach::Reach::of_revolute_chain(&steps, &self.tip_offset)
    }

    pub fn jacobian(&self, q: &[f64]) -> Matrix6xX<f64> {
        let mut j = Matrix6xX::zeros(self.dof());
        self.fk_jacobian(q, &mut j);
        j
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The Jacobian as first written: every step's axis stored with its motion, the columns
    /// worked out from the motion afterwards (the reference for `fk_jacobian`).
    fn fk_jacobian_plain(k: &Kinematics, q: &[f64], jac: &mut Matrix6xX<f64>) -> Pose {
        let mut store = Vec::new();
        let mut t = Pose::identity();
        for s in &k.path {
            t *= s.origin;
            let axis = match s.motion {
                Motion::Rotate(a, _) | Motion::Slide(a, _) => t.rotation * a.into_inner(),
                Motion::Fixed => Vector3::zeros(),
            };
            store.push((axis, t.translation.vector, s.motion));
            t *= s.motion.pose(q);
        }
        let tip = t * k.tip_offset;
        jac.fill(0.0);
        let p = tip.translation.vector;
        for (axis, o, m) in &store {
            let (col, scale, rot) = match *m {
                Motion::Rotate(_, QRef::Active(i)) => (i, 1.0, true),
                Motion::Rotate(_, QRef::Mimic { active, multiplier, .. }) => (active, multiplier, true),
                Motion::Slide(_, QRef::Active(i)) => (i, 1.0, false),
                Motion::Slide(_, QRef::Mimic { active, multiplier, .. }) => (active, multiplier, false),
                _ => continue,
            };
            let (lin, ang) = if rot { (axis.cross(&(p - o)), *axis) } else { (*axis, Vector3::zeros()) };
            for r in 0..3 {
                jac[(r, col)] += scale * lin[r];
                jac[(r + 3, col)] += scale * ang[r];
            }
        }
        tip
    }

    fn pose_bits(p: &Pose) -> [u64; 7] {
        let (v, q) = (p.translation.vector, p.rotation.quaternion().coords);
        [v.x, v.y, v.z, q.x, q.y, q.z, q.w].map(f64::to_bits)
    }

    /// `fk_jacobian` gives the plain chain's bits (tip and every Jacobian entry, zero signs
    /// included) for the embedded Panda on each column height and for random chains of
    /// revolute, prismatic, mimic and held joints, some longer than its stack buffer.
    #[test]
    fn fk_jacobian_is_the_plain_chain_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let mut chains = Vec::new();
        for h in [0.25, 0.5, 1.0, 1.5] {
            let src = crate::io::robot::RobotSource { base_height: Some(h), ..Default::default() };
            chains.push(crate::io::robot::load_robot(&src).unwrap().0.kin);
        }
        for case in 0..300 {
            let dof = rng.random_range(1..9);
            let steps = if case % 10 == 0 { rng.random_range(17..24) } else { rng.random_range(1..12) };
            let mut path = Vec::new();
            for s in 0..steps {
                let origin = Isometry3::from_parts(
                    Translation3::new(rng.random_range(-0.3..0.3), 0.0, rng.random_range(-0.3..0.3)),
                    if s % 3 == 0 {
                        UnitQuaternion::identity()
                    } else {
                        UnitQuaternion::from_scaled_axis(Vector3::from_fn(|_, _| rng.random_range(-2.0..2.0)))
                    },
                );
                let axis = match rng.random_range(0..3) {
                    0 => Vector3::z_axis(),
                    1 => -Vector3::x_axis(),
                    _ => Unit::new_normalize(Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0))),
                };
                let r = match rng.random_range(0..6) {
                    0 => QRef::Mimic { active: s % dof, multiplier: rng.random_range(-2.0..2.0), offset: 0.1 },
                    1 => QRef::Held(rng.random_range(-1.0..1.0)),
                    _ => QRef::Active(s % dof),
                };
                let motion = match rng.random_range(0..8) {
                    0 => Motion::Fixed,
                    1 | 2 => Motion::Slide(axis, r),
                    _ => Motion::Rotate(axis, r),
                };
                path.push(PathStep::new(origin, motion));
            }
            let joints = (0..dof)
                .map(|i| ChainJoint { name: format!("j{i}"), kind: JointKind::Revolute, lower: -3.0, upper: 3.0 })
                .collect();
            let tip_offset = Isometry3::translation(0.0, 0.0, rng.random_range(0.0..0.2));
            chains.push(Kinematics {
                frames: Vec::new(),
                frame_link: Vec::new(),
                joints,
                path,
                tip_offset,
                base: 0,
                tip: 0,
            });
        }
        for k in &chains {
            let (mut a, mut b) = (Matrix6xX::zeros(k.dof()), Matrix6xX::zeros(k.dof()));
            for _ in 0..50 {
                let q: Vec<f64> = (0..k.dof())
                    .map(|_| match rng.random_range(0..8) {
                        0 => 0.0,
                        1 => -0.0,
                        _ => rng.random_range(-3.0..3.0),
                    })
                    .collect();
                let (ta, tb) = (k.fk_jacobian(&q, &mut a), fk_jacobian_plain(k, &q, &mut b));
                assert_eq!(pose_bits(&ta), pose_bits(&tb));
                assert_eq!(
                    a.as_slice().iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    b.as_slice().iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    "{q:?}"
                );
            }
        }
    }

    /// `then` must give `t * motion.pose(q)`'s bits (zero signs included) for any pose,
    /// joint axis and angle, also where `t` holds zeros of either sign, or FK would change.
    #[test]
    fn then_is_the_product_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let bits = |p: &Pose| {
            let (v, q) = (p.translation.vector, p.rotation.quaternion().coords);
            [v.x, v.y, v.z, q.x, q.y, q.z, q.w].map(f64::to_bits)
        };
        for case in 0..100_000 {
            let mut v = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            // Zeros of either sign in the translation.
            for k in 0..3 {
                match rng.random_range(0..4) {
                    0 => v[k] = 0.0,
                    1 => v[k] = -0.0,
                    _ => {}
                }
            }
            let rot = match case % 3 {
                0 => UnitQuaternion::identity(),
                _ => UnitQuaternion::from_scaled_axis(Vector3::from_fn(|_, _| rng.random_range(-3.0..3.0))),
            };
            let t = Isometry3::from_parts(Translation3::from(v), rot);
            let axis = match case % 4 {
                0 => Vector3::z_axis(),
                1 => -Vector3::y_axis(),
                _ => Unit::new_normalize(Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0))),
            };
            let q = [rng.random_range(-3.0..3.0), if case % 5 == 0 { 0.0 } else { -0.0 }];
            let r = if case % 7 == 0 { QRef::Active(1) } else { QRef::Active(0) };
            for m in [Motion::Rotate(axis, r), Motion::Slide(axis, r), Motion::Fixed] {
                assert_eq!(bits(&then(&t, &m, &q)), bits(&(t * m.pose(&q))), "{m:?} after {t:?}");
            }
        }
    }
}
