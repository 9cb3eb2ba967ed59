//! Single-rigid-body (SRB) model of the convex MPC (Di Carlo et al. 2018; facts §2.1).
//!
//! State x = (roll, pitch, yaw, p_x, p_y, p_z, ω_x, ω_y, ω_z, v_x, v_y, v_z, g) with p, ω, v in
//! the world frame and the constant state g = −g₀; input u = the 12 world-frame ground forces on
//! the feet (FR, FL, RR, RL). Continuous dynamics, linearised about the current yaw ψ:
//!
//! ```text
//! Θ̇ = R_z(ψ)ᵀ ω,  ṗ = v,  ω̇ = I_w⁻¹ Σ r_i × f_i,  v̇ = Σ f_i / m + (0, 0, g),
//! I_w = R_z(ψ) I_b R_z(ψ)ᵀ,
//! ```
//!
//! r_i = foot position relative to the CoM (world frame), fixed over the horizon.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// MPC state (13).
pub type State = SVector<f64, 13>;
/// Continuous or discrete state matrix (13×13).
pub type StateMatrix = SMatrix<f64, 13, 13>;
/// Input matrix (13×12), columns = (f_FR, f_FL, f_RR, f_RL) in world xyz.
pub type InputMatrix = SMatrix<f64, 13, 12>;

/// Index of the gravity state.
pub const GRAVITY_STATE: usize = 12;

/// Mass properties of the single rigid body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SrbModel {
    /// Mass, kg.
    pub mass: f64,
    /// Inertia about the CoM in the body frame, kg·m².
    pub inertia_body: Matrix3<f64>,
    /// Gravity magnitude g₀, m/s².
    pub gravity: f64,
}

/// Continuous (A, B) at yaw ψ (rad) for feet r_i (world frame, relative to the CoM, m).
/// `None` if the inertia is singular.
pub fn continuous(model: &SrbModel, yaw: f64, feet: &[Vector3<f64>; 4]) -> Option<(StateMatrix, InputMatrix)> {
    let rz = *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), yaw).matrix();
    let iw_inv = (rz * model.inertia_body * rz.transpose()).try_inverse()?;
    let mut a = StateMatrix::zeros();
    a.fixed_view_mut::<3, 3>(0, 6).copy_from(&rz.transpose());
    a.fixed_view_mut::<3, 3>(3, 9).copy_from(&Matrix3::identity());
    a[(11, GRAVITY_STATE)] = 1.0;
    let mut b = InputMatrix::zeros();
    for (i, r) in feet.iter().enumerate() {
        b.fixed_view_mut::<3, 3>(6, 3 * i).copy_from(&(iw_inv * r.cross_matrix()));
        b.fixed_view_mut::<3, 3>(9, 3 * i).copy_from(&(Matrix3::identity() / model.mass));
    }
    Some((a, b))
}

/// Exact zero-order-hold discretisation over `dt` s.
///
/// e^{[[A, B], [0, 0]]·dt} = Σ_k Φ^k dt^k / k! with Φ^k = [[A^k, A^{k−1}B], [0, 0]]. For the SRB
/// model A³ = 0 (A maps ω → Θ, v → p, g → v), so the series ends and
/// A_d = I + A dt + A² dt²/2, B_d = B dt + AB dt²/2 + A²B dt³/6 exactly — the same matrix the
/// 25×25 Padé exponential returns (checked in the tests against [`super::expm::expm`]).
pub fn discretise(a: &StateMatrix, b: &InputMatrix, dt: f64) -> (StateMatrix, InputMatrix) {
    let a2 = a * a;
    debug_assert!((a2 * a).iter().all(|v| *v == 0.0), "SRB A must be nilpotent of order 3");
    let ad = StateMatrix::identity() + a * dt + a2 * (0.5 * dt * dt);
    let ab = a * b;
    let bd = b * dt + ab * (0.5 * dt * dt) + a * ab * (dt * dt * dt / 6.0);
    (ad, bd)
}

/// State vector from its parts (world frame; rpy in rad); the gravity state is −g₀.
pub fn state(rpy: Vector3<f64>, pos: Vector3<f64>, omega: Vector3<f64>, vel: Vector3<f64>, gravity: f64) -> State {
    let mut x = State::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&rpy);
    x.fixed_rows_mut::<3>(3).copy_from(&pos);
    x.fixed_rows_mut::<3>(6).copy_from(&omega);
    x.fixed_rows_mut::<3>(9).copy_from(&vel);
    x[GRAVITY_STATE] = -gravity;
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpc::expm::expm;
    use nalgebra::DMatrix;

    #[test]
    fn closed_form_zoh_equals_pade_expm() {
        let model = SrbModel { mass: 12.0, inertia_body: Matrix3::new(0.07, 0.001, 0.002, 0.001, 0.26, 0.0, 0.002, 0.0, 0.24), gravity: 9.81 };
        let feet = [Vector3::new(0.2, -0.13, -0.27), Vector3::new(0.18, 0.14, -0.26), Vector3::new(-0.2, -0.12, -0.28), Vector3::new(-0.17, 0.13, -0.25)];
        for (yaw, dt) in [(0.0, 0.025), (0.7, 0.025), (-2.5, 0.1), (1.0, 1.0)] {
            let (a, b) = continuous(&model, yaw, &feet).unwrap();
            let (ad, bd) = discretise(&a, &b, dt);
            let mut phi = DMatrix::<f64>::zeros(25, 25);
            phi.view_mut((0, 0), (13, 13)).copy_from(&(a * dt));
            phi.view_mut((0, 13), (13, 12)).copy_from(&(b * dt));
            let e = expm(&phi).unwrap();
            let err_a = (e.view((0, 0), (13, 13)) - ad).abs().max();
            let err_b = (e.view((0, 13), (13, 12)) - bd).abs().max();
            assert!(err_a < 1e-13 && err_b < 1e-13 * (1.0 + bd.abs().max()), "yaw {yaw} dt {dt}: {err_a} {err_b}");
        }
    }

    #[test]
    fn free_fall_and_yaw_rotated_inertia() {
        let model = SrbModel { mass: 10.0, inertia_body: Matrix3::from_diagonal(&Vector3::new(0.1, 0.2, 0.3)), gravity: 9.81 };
        let feet = [Vector3::new(0.2, -0.1, -0.3); 4];
        let (a, b) = continuous(&model, std::f64::consts::FRAC_PI_2, &feet).unwrap();
        let (ad, _) = discretise(&a, &b, 0.5);
        // no force: z drops by g t²/2, v_z by g t
        let x = ad * state(Vector3::zeros(), Vector3::new(0.0, 0.0, 1.0), Vector3::zeros(), Vector3::zeros(), 9.81);
        assert!((x[5] - (1.0 - 0.5 * 9.81 * 0.25)).abs() < 1e-12);
        assert!((x[11] + 9.81 * 0.5).abs() < 1e-12);
        // at yaw 90° the world x axis is the body y axis: I_w,xx = I_b,yy
        let f = Vector3::new(0.0, 0.0, 1.0);
        let tau = feet[0].cross(&f);
        let wdot = b.fixed_view::<3, 3>(6, 0) * f;
        let iw = Matrix3::from_diagonal(&Vector3::new(0.2, 0.1, 0.3));
        assert!((wdot - iw.try_inverse().unwrap() * tau).norm() < 1e-12);
    }
}
