//! One-step ground-reaction-force (GRF) solvers for the stance legs.
//!
//! Both solvers find foot forces f = (f_FR, f_FL, f_RR, f_RL) that make the single rigid body
//! reach a desired 6-D acceleration a_des = (linear m/s², angular rad/s²):
//!
//! ```text
//! M f − g ≈ a_des,   M_i = [ I₃/m ; I⁻¹[p_i]× ],   g = [ R_WFᵀ(0, 0, g₀) ; 0 ]
//! ```
//!
//! where p_i is the position of foot i relative to the centre of mass and I the inertia about the
//! CoM, both in the problem frame F (the world, a yaw-aligned frame, or the body frame), and R_WF
//! is the orientation of F in the world. Swing feet carry no force.
//!
//! - [`closed_form`]: CAJun's clipped least squares (Yang et al. 2023, facts §2.3).
//! - [`qp`]: the exact QP with a 4-face friction pyramid and normal-force bounds (facts §2.2–2.3).
//!
//! **Sign convention.** `f_i` is the force the ground exerts on foot i (on the robot), expressed
//! in frame F; it is positive along world z when the foot pushes down. The leg joint torques
//! that produce it are τ_i = −J_iᵀ f_i ([`stance_torques`]), where J_i = ∂p_i/∂q_i is the 3×3
//! Jacobian of the foot position (relative to the trunk, in frame F) with respect to the leg's
//! joint angles (hip abduction, hip pitch, knee): the leg pushes on the ground with −f_i, and the
//! static torque for an end-effector force F is JᵀF.

pub mod closed_form;
pub mod qp;

use crate::NUM_LEGS;
use nalgebra::{Matrix3, Vector3, Vector6};

pub use closed_form::ClosedFormGrf;
pub use qp::GrfQp;

/// One GRF problem: the rigid body, the stance feet and the acceleration wanted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrfProblem {
    /// Desired base acceleration in frame F: linear (m/s², of the CoM) then angular (rad/s²).
    pub accel_des: Vector6<f64>,
    /// Mass of the body, kg.
    pub mass: f64,
    /// Inertia about the CoM in frame F, kg·m².
    pub inertia: Matrix3<f64>,
    /// Foot positions relative to the CoM in frame F, m (FR, FL, RR, RL).
    pub feet: [Vector3<f64>; NUM_LEGS],
    /// Which feet are in stance.
    pub contacts: [bool; NUM_LEGS],
    /// Orientation R_WF of frame F in the world (identity if F is the world or yaw-aligned).
    pub rot_world_frame: Matrix3<f64>,
    /// Gravity magnitude g₀, m/s² (acts along world −z).
    pub gravity: f64,
}

/// Weights and bounds shared by both GRF solvers.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GrfConfig {
    /// Acceleration weights Q = diag (linear x, y, z, angular x, y, z), all > 0.
    pub acc_weight: [f64; 6],
    /// Force regulariser w_f > 0 (weight of ‖f‖²).
    pub force_reg: f64,
    /// Friction coefficient μ.
    pub mu: f64,
    /// Normal-force bounds of a stance foot along world z, N.
    pub fz_min: f64,
    /// Upper normal-force bound, N.
    pub fz_max: f64,
}

impl Default for GrfConfig {
    /// CAJun defaults (facts §2.3): Q diag(1, 1, 10, 10, 10, 1), w_f 1e-4, μ 0.7, fz ∈ [10, 130] N.
    fn default() -> Self {
        use crate::params::*;
        GrfConfig { acc_weight: CAJUN_ACC_WEIGHT, force_reg: CAJUN_FORCE_REG, mu: CAJUN_MU, fz_min: CAJUN_FZ_BOUNDS[0], fz_max: CAJUN_FZ_BOUNDS[1] }
    }
}

/// Result of a GRF solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrfSolution {
    /// Force of the ground on each foot in frame F, N (zero for swing feet).
    pub forces: [Vector3<f64>; NUM_LEGS],
    /// Acceleration these forces produce, M f − g (frame F; linear m/s², angular rad/s²).
    pub accel: Vector6<f64>,
    /// Tracking residual (a − a_des)ᵀ Q (a − a_des).
    pub cost: f64,
    /// Number of stance legs whose force was clipped (closed form; 0 for the QP).
    pub clipped_legs: usize,
    /// Solver status (always `Solved` for the closed form).
    pub status: crate::qp::QpStatus,
}

/// The 6×3 block `M_i = [I₃/m; I⁻¹[p_i]×]` of foot i.
pub fn foot_block(mass: f64, inertia_inv: &Matrix3<f64>, foot: &Vector3<f64>) -> nalgebra::Matrix6x3<f64> {
    let mut m = nalgebra::Matrix6x3::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() / mass));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(inertia_inv * foot.cross_matrix()));
    m
}

/// b = g + a_des with g = [R_WFᵀ(0, 0, g₀); 0].
pub fn target(p: &GrfProblem) -> Vector6<f64> {
    let gw = p.rot_world_frame.transpose() * Vector3::new(0.0, 0.0, p.gravity);
    let mut b = p.accel_des;
    b[0] += gw[0];
    b[1] += gw[1];
    b[2] += gw[2];
    b
}

/// Achieved acceleration M f − g and residual (a − a_des)ᵀQ(a − a_des) of given forces.
pub fn evaluate(p: &GrfProblem, q: &[f64; 6], forces: &[Vector3<f64>; NUM_LEGS]) -> (Vector6<f64>, f64) {
    let inv = p.inertia.try_inverse().unwrap_or_else(Matrix3::zeros);
    let mut mf = Vector6::zeros();
    for i in 0..NUM_LEGS {
        mf += foot_block(p.mass, &inv, &p.feet[i]) * forces[i];
    }
    let b = target(p);
    let a = mf - (b - p.accel_des);
    let e = a - p.accel_des;
    let cost = (0..6).map(|k| q[k] * e[k] * e[k]).sum();
    (a, cost)
}

/// Joint torques of one stance leg, τ = −Jᵀf (N·m): `jac` is the 3×3 foot-position Jacobian of
/// the leg w.r.t. its joints, `force` the ground force on the foot, both in the same frame.
pub fn stance_torques(jac: &Matrix3<f64>, force: &Vector3<f64>) -> Vector3<f64> {
    -(jac.transpose() * force)
}

#[cfg(test)]
mod tests;
