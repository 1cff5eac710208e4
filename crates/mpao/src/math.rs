//! Small pose helpers shared by kinematics, IK and the CLI. World frame: right-handed, z up,
//! metres, radians.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

pub type Pose = Isometry3<f64>;

/// The median of `v` (the mean of the middle two for an even count), None for no values.
/// NaNs sort last (`f64::total_cmp`).
pub fn median(v: &[f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    Some(if s.len() % 2 == 1 { s[m] } else { 0.5 * (s[m - 1] + s[m]) })
}

/// URDF convention: fixed-axis roll-pitch-yaw, R = Rz(yaw) * Ry(pitch) * Rx(roll).
pub fn pose_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// Pose from translation and quaternion given as (x, y, z, w); the quaternion is normalised.
/// Returns None for a zero or non-finite quaternion.
pub fn pose_from_xyz_quat(xyz: [f64; 3], q_xyzw: [f64; 4]) -> Option<Pose> {
    let q = nalgebra::Quaternion::new(q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]);
    let n = q.norm();
    if !n.is_finite() || n < 1e-12 || xyz.iter().any(|v| !v.is_finite()) {
        return None;
    }
    Some(Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), UnitQuaternion::new_unchecked(q / n)))
}

/// Quaternion of a pose as (x, y, z, w) with w >= 0 (one canonical sign, so outputs compare).
pub fn quat_xyzw(p: &Pose) -> [f64; 4] {
    let q = p.rotation.quaternion();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.i, s * q.j, s * q.k, s * q.w]
}

/// The 4x4 homogeneous matrix of a pose, row-major.
pub fn matrix_row_major(p: &Pose) -> [[f64; 4]; 4] {
    let m = p.to_homogeneous();
    let mut out = [[0.0; 4]; 4];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = m[(r, c)];
        }
    }
    out
}

/// The pose of a row-major 4x4 matrix, when it is a rigid transform: finite, an orthonormal
/// rotation with determinant 1 (within 1e-4), last row 0 0 0 1.
pub fn pose_from_rows(m: &[[f64; 4]; 4]) -> Option<Pose> {
    let r = nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
    let rigid = m.iter().flatten().all(|v| v.is_finite())
        && (r * r.transpose() - nalgebra::Matrix3::identity()).abs().max() <= 1e-4
        && (r.determinant() - 1.0).abs() <= 1e-4
        && m[3] == [0.0, 0.0, 0.0, 1.0];
    rigid.then(|| {
        let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r));
        Pose::from_parts(Translation3::new(m[0][3], m[1][3], m[2][3]), rot)
    })
}

/// Error twist that moves `current` onto `target`, both in the world frame:
/// (translation difference, rotation vector of target * current^-1).
pub fn pose_error(target: &Pose, current: &Pose) -> Vector6<f64> {
    let dp = target.translation.vector - current.translation.vector;
    let dr = rotation_vector(&(target.rotation * current.rotation.inverse()));
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Translation distance (m) and rotation angle (rad) between two poses.
pub fn pose_distance(a: &Pose, b: &Pose) -> (f64, f64) {
    let dp: Vector3<f64> = a.translation.vector - b.translation.vector;
    (dp.norm(), rotation_vector(&(a.rotation * b.rotation.inverse())).norm())
}

/// The inverse right and left Jacobians of SO(3) at rotation vector `e`: how `log` changes
/// under a small turn δ applied on the right (body) or on the left,
/// log(exp(e)·exp(δ)) ≈ e + J_r⁻¹ δ and log(exp(δ)·exp(e)) ≈ e + J_l⁻¹ δ.
pub fn so3_inverse_jacobians(e: &Vector3<f64>) -> (nalgebra::Matrix3<f64>, nalgebra::Matrix3<f64>) {
    let t = e.norm();
    let k = e.cross_matrix();
    let i = nalgebra::Matrix3::identity();
    // (1/θ² − (1 + cos θ)/(2θ sin θ)), → 1/12 as θ → 0.
    let c = if t < 1e-6 { 1.0 / 12.0 } else { 1.0 / (t * t) - (1.0 + t.cos()) / (2.0 * t * t.sin()) };
    (i + 0.5 * k + c * k * k, i - 0.5 * k + c * k * k)
}

/// Axis * angle of a rotation, angle in [0, pi]. Uses atan2, which stays exact for tiny angles
/// where acos of the quaternion's w loses half the digits.
pub fn rotation_vector(r: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = r.quaternion();
    let (w, v) = if q.w < 0.0 { (-q.w, -q.vector()) } else { (q.w, q.vector().into_owned()) };
    let s = v.norm();
    if s < 1e-300 {
        return Vector3::zeros();
    }
    let angle = 2.0 * s.atan2(w);
    v * (angle / s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn so3_inverse_jacobians_map_small_turns_onto_log() {
        for e in [Vector3::new(0.3, -1.2, 0.7), Vector3::new(1e-8, 0.0, 2e-8), Vector3::new(-2.5, 0.4, 0.1)] {
            let (jr, jl) = so3_inverse_jacobians(&e);
            let r = UnitQuaternion::from_scaled_axis(e);
            for d in [Vector3::new(1e-6, 0.0, 0.0), Vector3::new(0.0, -1e-6, 0.0), Vector3::new(0.0, 0.0, 1e-6)] {
                let right = rotation_vector(&(r * UnitQuaternion::from_scaled_axis(d))) - e;
                let left = rotation_vector(&(UnitQuaternion::from_scaled_axis(d) * r)) - e;
                assert!((right - jr * d).norm() < 1e-11, "right at {e:?}: {right:?} vs {:?}", jr * d);
                assert!((left - jl * d).norm() < 1e-11, "left at {e:?}: {left:?} vs {:?}", jl * d);
            }
        }
    }
}
