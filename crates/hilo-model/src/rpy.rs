//! Roll-pitch-yaw helpers.
//!
//! Convention (URDF, ROS REP 103, and the controllers of hilo-control): fixed-axis X-Y-Z, i.e.
//! `R = Rz(yaw) · Ry(pitch) · Rx(roll)`. Pitch is kept in [-π/2, π/2]; at |pitch| = π/2 the
//! angles are singular, which is why the floating base itself is a unit quaternion.

use crate::spatial::{Mat3, Vec3};
use nalgebra::{Quaternion, UnitQuaternion};

/// Rotation matrix of (roll, pitch, yaw) in rad.
pub fn rpy_to_matrix(rpy: &Vec3) -> Mat3 {
    let (sr, cr) = rpy.x.sin_cos();
    let (sp, cp) = rpy.y.sin_cos();
    let (sy, cy) = rpy.z.sin_cos();
    Mat3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// (roll, pitch, yaw) of a rotation matrix, pitch in [-π/2, π/2].
pub fn matrix_to_rpy(r: &Mat3) -> Vec3 {
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    if r[(2, 0)].abs() < 1.0 - 1e-12 {
        Vec3::new(r[(2, 1)].atan2(r[(2, 2)]), pitch, r[(1, 0)].atan2(r[(0, 0)]))
    } else {
        // gimbal lock: put all of the rotation about z into yaw
        Vec3::new(0.0, pitch, (-r[(0, 1)]).atan2(r[(1, 1)]))
    }
}

/// Unit quaternion of (roll, pitch, yaw).
pub fn rpy_to_quaternion(rpy: &Vec3) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z)
}

/// (roll, pitch, yaw) of a quaternion given as (w, x, y, z); normalised first.
pub fn quaternion_wxyz_to_rpy(q: [f64; 4]) -> Vec3 {
    let uq = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
    matrix_to_rpy(uq.to_rotation_matrix().matrix())
}

/// Matrix `E` with `ω_world = E(rpy) · d(rpy)/dt`.
pub fn rpy_rate_to_world_angular_velocity(rpy: &Vec3) -> Mat3 {
    let (sp, cp) = rpy.y.sin_cos();
    let (sy, cy) = rpy.z.sin_cos();
    Mat3::new(cy * cp, -sy, 0.0, sy * cp, cy, 0.0, -sp, 0.0, 1.0)
}

/// d(rpy)/dt from the world-frame angular velocity; `None` at the pitch singularity.
pub fn world_angular_velocity_to_rpy_rate(rpy: &Vec3, omega_world: &Vec3) -> Option<Vec3> {
    rpy_rate_to_world_angular_velocity(rpy).try_inverse().map(|e| e * omega_world)
}

/// Angle wrapped to [−π, π), rad.
pub fn wrap_angle(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// Rotation about world z by `yaw` (rad): the yaw-only frame the convex MPC works in.
pub fn yaw_matrix(yaw: f64) -> Mat3 {
    let (s, c) = yaw.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::{axis_angle, skew};

    #[test]
    fn rpy_round_trip_and_composition() {
        for &(r, p, y) in &[(0.1, -0.4, 2.0), (-2.5, 1.2, -3.0), (0.0, 0.0, 0.0), (3.0, -1.5, 0.3)] {
            let rpy = Vec3::new(r, p, y);
            let m = rpy_to_matrix(&rpy);
            let expected = axis_angle(&Vec3::z(), y) * axis_angle(&Vec3::y(), p) * axis_angle(&Vec3::x(), r);
            assert!((m - expected).norm() < 1e-12);
            assert!((matrix_to_rpy(&m) - rpy).norm() < 1e-9);
            let q = rpy_to_quaternion(&rpy);
            assert!((q.to_rotation_matrix().matrix() - m).norm() < 1e-12);
            let qv = q.quaternion();
            assert!((quaternion_wxyz_to_rpy([qv.w, qv.i, qv.j, qv.k]) - rpy).norm() < 1e-9);
        }
    }

    #[test]
    fn rate_matrix_matches_finite_difference() {
        let rpy = Vec3::new(0.3, -0.7, 1.1);
        let rate = Vec3::new(0.5, -0.2, 0.9);
        let h = 1e-6;
        let r1 = rpy_to_matrix(&(rpy + rate * h));
        let r0 = rpy_to_matrix(&(rpy - rate * h));
        let rdot = (r1 - r0) / (2.0 * h);
        let w_skew = rdot * rpy_to_matrix(&rpy).transpose();
        let w = Vec3::new(w_skew[(2, 1)], w_skew[(0, 2)], w_skew[(1, 0)]);
        assert!((skew(&w) - w_skew).norm() < 1e-6);
        assert!((rpy_rate_to_world_angular_velocity(&rpy) * rate - w).norm() < 1e-7);
        let back = world_angular_velocity_to_rpy_rate(&rpy, &w).unwrap();
        assert!((back - rate).norm() < 1e-6);
    }
}
