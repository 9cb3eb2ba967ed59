//! Stance-leg control, one step or MPC: CoM PD → 6-D reference acceleration, ground forces by
//! the chosen solver, τ = −Jᵀf, and the velocity-feedback term of thesis eq. 6.8–6.10.
//!
//! **Frames.** The one-step GRF solvers work in the yaw-aligned frame F (origin at the CoM, axes
//! R_yaw): feet are R_rp (r_i − c), the inertia R_rp I_b R_rpᵀ, forces come back in F and are
//! rotated into the base frame by R_rpᵀ. The MPC works in the world (see [`crate::mpc`]); its
//! forces are rotated into the base frame by Rᵀ. Torques are τ_i = −J_iᵀ f_i^base with J_i the
//! base-frame foot Jacobian of `LegGeometry::jacobian` ([`crate::grf::stance_torques`]).
//!
//! **CoM PD** (CAJun, facts §2.3), in F: a_lin = Kp_pos ⊙ e_pos (height only) + Kd_pos ⊙
//! (v_des − v); a_ang = Kp_ori ⊙ log(R_des R_rpᵀ) + Kd_ori ⊙ (ω_des − ω), R_des = rpy(roll_des,
//! pitch_des, 0), ω_des = (0, 0, yaw rate); then clipped to [−30, −30, −10]..[30, 30, 30] and ±20.
//!
//! **Velocity feedback** (thesis eq. 6.8–6.10, JC): v_foot = −v_des − ω_des × p_foot (base
//! frame), q̇_des = J⁻¹ v_foot, applied through the joint PD as kd (q̇_des − q̇) with q_des = the
//! measured q (so the kp term is zero; JC kp 10, kd 1).

use crate::NUM_LEGS;
use crate::gait::ContactSchedule;
use crate::grf::{ClosedFormGrf, GrfConfig, GrfProblem, GrfQp, stance_torques};
use crate::legs::{LegsState, Quadruped};
use crate::mpc::{ConvexMpc, MpcConfig, MpcInput, State, srb, velocity_reference};
use crate::params;
use crate::qp::QpStatus;
use crate::swing::level_rotation;
use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};

/// Which force solver the stance legs use; the one enum for configs (`closed-form`, `qp`,
/// `mpc` in TOML) and the command line ([`std::str::FromStr`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StanceSolver {
    /// CAJun closed-form clipped least squares ([`ClosedFormGrf`]).
    ClosedForm,
    /// One-step friction-pyramid QP ([`GrfQp`]).
    Qp,
    /// Convex MPC ([`ConvexMpc`]) with its one-step QP fallback.
    Mpc,
}

impl StanceSolver {
    /// Every solver, in the order of the names.
    pub const ALL: [StanceSolver; 3] = [StanceSolver::ClosedForm, StanceSolver::Qp, StanceSolver::Mpc];

    /// Name in configs and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            StanceSolver::ClosedForm => "closed-form",
            StanceSolver::Qp => "qp",
            StanceSolver::Mpc => "mpc",
        }
    }
}

impl std::str::FromStr for StanceSolver {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL.into_iter().find(|x| x.name() == s).ok_or_else(|| format!("unknown stance solver `{s}` (choose closed-form, qp or mpc)"))
    }
}

/// CoM PD gains and clips (`Default`: CAJun, facts §2.3).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ComPdGains {
    /// Position gains (x, y, z), 1/s²; CAJun uses height only.
    pub kp_pos: [f64; 3],
    /// Velocity gains (x, y, z), 1/s.
    pub kd_pos: [f64; 3],
    /// Orientation gains (roll, pitch, yaw axes), 1/s².
    pub kp_ori: [f64; 3],
    /// Angular-velocity gains, 1/s.
    pub kd_ori: [f64; 3],
    /// Lower clip of the linear acceleration, m/s².
    pub lin_min: [f64; 3],
    /// Upper clip of the linear acceleration, m/s².
    pub lin_max: [f64; 3],
    /// Symmetric clip of the angular acceleration, rad/s².
    pub ang_max: [f64; 3],
}

impl ComPdGains {
    /// Gains tuned in hilo-sim ([`params::TUNED_KD_POS`] and following; CAJun height gain and
    /// linear clips).
    pub fn tuned() -> Self {
        ComPdGains { kd_pos: params::TUNED_KD_POS, kp_ori: params::TUNED_KP_ORI, kd_ori: params::TUNED_KD_ORI, ang_max: params::TUNED_ANG_MAX, ..ComPdGains::default() }
    }
}

impl Default for ComPdGains {
    fn default() -> Self {
        ComPdGains {
            kp_pos: [0.0, 0.0, 50.0],
            kd_pos: [10.0; 3],
            kp_ori: [50.0, 50.0, 0.0],
            kd_ori: [10.0; 3],
            lin_min: [-30.0, -30.0, -10.0],
            lin_max: [30.0, 30.0, 30.0],
            ang_max: [20.0; 3],
        }
    }
}

/// Stance settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StanceConfig {
    /// Force solver.
    pub solver: StanceSolver,
    /// CoM PD of the one-step solvers.
    pub gains: ComPdGains,
    /// GRF weights and bounds of the one-step solvers.
    pub grf: GrfConfig,
    /// MPC settings.
    pub mpc: MpcConfig,
    /// Apply the velocity-feedback term (eq. 6.8–6.10).
    pub velocity_feedback: bool,
    /// Joint kp in stance (acts on q_des = q, i.e. not at all; JC 10).
    pub kp: f64,
    /// Joint kd in stance on q̇_des − q̇ (JC 1; FE 0).
    pub kd: f64,
}

impl StanceConfig {
    /// The settings tuned in hilo-sim (defaults of `ControllerConfig`): [`ComPdGains::tuned`],
    /// stance kd [`params::TUNED_STANCE_KD`], MPC state weights [`params::TUNED_MPC_STATE_WEIGHT`].
    pub fn tuned() -> Self {
        let mpc = MpcConfig { state_weight: params::TUNED_MPC_STATE_WEIGHT, ..MpcConfig::default() };
        StanceConfig { gains: ComPdGains::tuned(), mpc, kd: params::TUNED_STANCE_KD, ..StanceConfig::default() }
    }
}

impl Default for StanceConfig {
    /// Closed form with CAJun gains and weights, MPC with FE weights, velocity feedback on
    /// with JC kp 10 / kd 1.
    fn default() -> Self {
        StanceConfig { solver: StanceSolver::ClosedForm, gains: ComPdGains::default(), grf: GrfConfig::default(), mpc: MpcConfig::default(), velocity_feedback: true, kp: 10.0, kd: 1.0 }
    }
}

/// Estimated body state (world axes; base-frame origin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// Orientation R_WB.
    pub rot: Matrix3<f64>,
    /// Angular velocity, base frame, rad/s.
    pub omega: Vector3<f64>,
    /// Base origin position, world, m (z = height above flat ground).
    pub position: Vector3<f64>,
    /// Base origin velocity, world, m/s.
    pub velocity: Vector3<f64>,
}

/// What the body should do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyTarget {
    /// Linear velocity in the yaw-aligned frame (x forward, y left, z up), m/s.
    pub velocity: Vector3<f64>,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Pitch rate (about the yaw frame's y axis), rad/s; 0 for walking.
    pub pitch_rate: f64,
    /// Base height above the ground, m.
    pub height: f64,
    /// Roll and pitch, rad.
    pub roll_pitch: [f64; 2],
    /// Feed-forward acceleration added to the PD output (F frame; linear, angular).
    pub accel_ff: Vector6<f64>,
}

impl BodyTarget {
    /// Desired angular velocity (0, pitch rate, yaw rate) in the yaw frame, rad/s.
    pub fn angular_velocity(&self) -> Vector3<f64> {
        Vector3::new(0.0, self.pitch_rate, self.yaw_rate)
    }
}

/// Result of one stance computation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceOutput {
    /// Ground force on each foot, base frame, N (zero for swing legs).
    pub forces_base: [Vector3<f64>; NUM_LEGS],
    /// Feed-forward torques τ = −Jᵀf per leg, N·m.
    pub tau: [[f64; 3]; NUM_LEGS],
    /// Reference joint rates of the velocity feedback per leg, rad/s (zero if off).
    pub qd_des: [[f64; 3]; NUM_LEGS],
    /// Reference acceleration of the CoM PD (F frame; zero for the MPC).
    pub accel_des: Vector6<f64>,
    /// Solver status (MPC or QP; `Solved` for the closed form).
    pub status: QpStatus,
    /// True if the MPC fell back to the one-step QP.
    pub fallback_used: bool,
    /// Tracking residual (a − a_des)ᵀQ(a − a_des) of the one-step GRF solution (Q the GRF
    /// acceleration weights; the cost of the stance QP that JC's `qp_cost` reward reads); 0 for
    /// the MPC, which does not track a one-step acceleration.
    pub grf_cost: f64,
}

/// log(R) as a rotation vector (axis × angle, rad) of a rotation matrix `r`.
/// `Rotation3::scaled_axis` takes acos((tr R − 1)/2), which is NaN when rounding pushes the trace
/// of a near-identity product above 3 (measured: an orientation task at the current pose in
/// WBIC), and only ~1e-8 rad accurate near the identity; then the quaternion route gives the
/// (near-zero) answer. Where the direct formula is finite it is kept, so the committed runs of
/// the stance controllers are unchanged bit for bit.
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let rot = Rotation3::from_matrix_unchecked(*r);
    let e = rot.scaled_axis();
    if e.iter().all(|x| x.is_finite()) { e } else { nalgebra::UnitQuaternion::from_rotation_matrix(&rot).scaled_axis() }
}

/// CAJun CoM PD: the reference acceleration in F (see the module documentation).
pub fn desired_acceleration(g: &ComPdGains, body: &BodyState, target: &BodyTarget) -> Vector6<f64> {
    let r_level = level_rotation(&body.rot);
    let yaw = body.rot[(1, 0)].atan2(body.rot[(0, 0)]);
    let r_yaw = hilo_model::rpy::yaw_matrix(yaw);
    let v = r_yaw.transpose() * body.velocity;
    let w = r_level * body.omega;
    let e_pos = Vector3::new(0.0, 0.0, target.height - body.position.z);
    let r_des = hilo_model::rpy::rpy_to_matrix(&Vector3::new(target.roll_pitch[0], target.roll_pitch[1], 0.0));
    let e_ori = rotation_log(&(r_des * r_level.transpose()));
    let w_des = target.angular_velocity();
    let mut a = target.accel_ff;
    for k in 0..3 {
        let lin = a[k] + g.kp_pos[k] * e_pos[k] + g.kd_pos[k] * (target.velocity[k] - v[k]);
        a[k] = lin.clamp(g.lin_min[k], g.lin_max[k]);
        let ang = a[3 + k] + g.kp_ori[k] * e_ori[k] + g.kd_ori[k] * (w_des[k] - w[k]);
        a[3 + k] = ang.clamp(-g.ang_max[k], g.ang_max[k]);
    }
    a
}

/// Velocity-feedback reference rates of stance leg l (eq. 6.8–6.9): J⁻¹(−v_des − ω_des × p_foot),
/// all in the base frame (zero at a singular J).
pub fn feedback_joint_rates(robot: &Quadruped, legs: &LegsState, l: usize, v_des_base: &Vector3<f64>, w_des_base: &Vector3<f64>) -> [f64; 3] {
    let v_foot = -v_des_base - w_des_base.cross(&legs.feet[l]);
    robot.legs[l].joint_velocities(legs.q[l], v_foot).map(|x| [x.x, x.y, x.z]).unwrap_or([0.0; 3])
}

/// Stance controller with all solver workspaces preallocated.
#[derive(Debug, Clone)]
pub struct StanceController {
    /// Settings (the MPC horizon is fixed at construction).
    pub config: StanceConfig,
    closed_form: ClosedFormGrf,
    qp: GrfQp,
    mpc: ConvexMpc,
    reference: [State; params::MPC_MAX_HORIZON],
}

impl StanceController {
    /// A controller for `robot`.
    pub fn new(robot: &Quadruped, config: StanceConfig) -> Self {
        StanceController {
            config,
            closed_form: ClosedFormGrf::new(config.grf),
            qp: GrfQp::new(config.grf),
            mpc: ConvexMpc::new(config.mpc, robot.srb()),
            reference: [State::zeros(); params::MPC_MAX_HORIZON],
        }
    }

    /// The MPC (its solver and last problem).
    pub fn mpc(&self) -> &ConvexMpc {
        &self.mpc
    }

    /// Forces and torques of the legs in `contacts`; `schedule` (MPC only) is the planned contact
    /// sequence at the MPC's dt, row 0 = now.
    pub fn compute(&mut self, robot: &Quadruped, legs: &LegsState, body: &BodyState, target: &BodyTarget, contacts: [bool; NUM_LEGS], schedule: &ContactSchedule) -> StanceOutput {
        let r = body.rot;
        let r_level = level_rotation(&r);
        let yaw = r[(1, 0)].atan2(r[(0, 0)]);
        let mut out = StanceOutput { forces_base: [Vector3::zeros(); NUM_LEGS], tau: [[0.0; 3]; NUM_LEGS], qd_des: [[0.0; 3]; NUM_LEGS], accel_des: Vector6::zeros(), status: QpStatus::Solved, fallback_used: false, grf_cost: 0.0 };
        let c = robot.com_base;
        match self.config.solver {
            StanceSolver::ClosedForm | StanceSolver::Qp => {
                self.closed_form.config = self.config.grf;
                self.qp.config = self.config.grf;
                let a = desired_acceleration(&self.config.gains, body, target);
                out.accel_des = a;
                let p = GrfProblem {
                    accel_des: a,
                    mass: robot.mass,
                    inertia: r_level * robot.inertia_base * r_level.transpose(),
                    feet: std::array::from_fn(|l| r_level * (legs.feet[l] - c)),
                    contacts,
                    rot_world_frame: hilo_model::rpy::yaw_matrix(yaw),
                    gravity: robot.gravity,
                };
                let sol = if self.config.solver == StanceSolver::Qp { self.qp.solve(&p) } else { self.closed_form.solve(&p) };
                out.status = sol.status;
                out.grf_cost = sol.cost;
                for l in 0..NUM_LEGS {
                    out.forces_base[l] = r_level.transpose() * sol.forces[l];
                }
            }
            StanceSolver::Mpc => {
                let rpy = hilo_model::rpy::matrix_to_rpy(&r);
                let com = body.position + r * c;
                let w_world = r * body.omega;
                let v_com = body.velocity + w_world.cross(&(r * c));
                let x0 = srb::state(rpy, com, w_world, v_com, robot.gravity);
                let n = self.mpc.config.horizon;
                let vxy = hilo_model::rpy::yaw_matrix(yaw) * target.velocity;
                let com_height = target.height + (r_level * c).z;
                velocity_reference(&x0, [vxy.x, vxy.y], target.yaw_rate, com_height, self.mpc.config.dt, robot.gravity, &mut self.reference[..n]);
                // the commanded body roll and pitch (level unless a task or the ground estimate sets them)
                for r in &mut self.reference[..n] {
                    r[0] = target.roll_pitch[0];
                    r[1] = target.roll_pitch[1];
                }
                let feet = std::array::from_fn(|l| r * (legs.feet[l] - c));
                let input = MpcInput { x0, reference: &self.reference[..n], feet, contacts: schedule };
                let sol = self.mpc.build_and_solve(&input);
                out.status = sol.status;
                out.fallback_used = sol.fallback_used;
                for l in 0..NUM_LEGS {
                    out.forces_base[l] = if contacts[l] { r.transpose() * sol.forces[l] } else { Vector3::zeros() };
                }
            }
        }
        let v_des_base = r_level.transpose() * target.velocity;
        let w_des_base = r_level.transpose() * target.angular_velocity();
        for l in 0..NUM_LEGS {
            if !contacts[l] {
                continue;
            }
            let t = stance_torques(&legs.jac[l], &out.forces_base[l]);
            out.tau[l] = [t.x, t.y, t.z];
            if self.config.velocity_feedback {
                out.qd_des[l] = feedback_joint_rates(robot, legs, l, &v_des_base, &w_des_base);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests;
