//! CAJun: continuous adaptive jumping with a centroidal policy over a leg controller (thesis
//! chapter 5; facts §4 "Ch.5 CAJun JumpEnv", §2.3, §2.5, §3 convention B).
//!
//! A policy at 100 Hz outputs 15 numbers (stepping frequency, CoM velocity, pitch rate, mirrored
//! front/rear swing-foot residuals); a [`LocomotionController`] with the CAJun closed-form
//! clipped GRF (or the exact QP) runs at 500 Hz in a hilo-sim [`World`]
//! (dt 2 ms, one physics step per controller step, a 5-step command delay). Every 2π of gait
//! phase is one jump; before each jump a distance d ~ U[0.3, 1.0] m is drawn and the landing goal
//! is placed d ahead of the base along its heading. An episode is 10 jumps (or 20 s).
//!
//! - [`CajunTask`] is the task on the platform's env core ([`env`]); [`CajunVecEnv`] is the
//!   generic parallel vector env of it, [`CajunEnv`] one environment with step-level access.
//!   Jump-count time-outs are `truncated`, falls and body contacts `terminated`.
//! - [`observation`] writes the 26-dim observation (fixed-range normalised to [−1, 1]);
//!   [`ActionMap`] maps the 15-dim policy output (nominally in [−1, 1]) to the facts bounds;
//!   [`RewardInputs::terms`] computes the reward terms (CAJun's nine, plus alive and energy for the
//!   end-to-end baseline), each × weight × stepping frequency.
//! - [`PolicyKind::EndToEnd`] is the thesis's baseline in the same env: the policy sets the
//!   stepping frequency and mirrored joint targets ([`decode_e2e`], [`e2e_motor_command`]).
//! - [`CajunConfig::joint_dissipation`] (default 0) runs the Go1 with the reference's undamped
//!   joints ([`crate::joints`]).
//! - [`train`] has the PPO presets, [`eval`] the thesis metrics.
//!
//! Differences from the reference (CJ:src/envs/jump_env.py), all documented in `docs/cajun.md`:
//! the swing residual moves the Raibert landing point of hilo-control's swing curve (the
//! reference offsets the whole curve); the desired vertical velocity and pitch rate enter the
//! CoM PD as the equivalent feed-forward accelerations k_d·v_z and k_d·ω_y (hilo-control's
//! command has no such fields); the delay holds back the whole motor command, not only the
//! torque; the goal offset is rotated into the yaw frame without the reference's sign flip of y.

pub mod entry;
mod env;
pub mod eval;
pub mod train;

pub use env::{CajunEnv, CajunState, CajunTask, CajunVecEnv, StepOut};
pub(crate) use env::jump_reward_inputs;

use crate::error::TaskError;
use hilo_control::controller::{Command, ControllerConfig, LocomotionController};
use hilo_control::estimator::EstimatorKind;
use hilo_control::gait::GaitPreset;
use hilo_control::legs::{LegsState, Quadruped};
use hilo_control::stance::{ComPdGains, StanceSolver};
use hilo_control::swing::SwingConfig;
use hilo_learn::rng::Rng;
use hilo_model::Model;
use hilo_sim::{MotorCommand as SimCommand, RandomizationRanges, Terrain, World};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Observation width.
pub const OBS_DIM: usize = 26;
/// Action width of the centroidal (CAJun) policy.
pub const ACT_DIM: usize = 15;
/// Action width of the end-to-end baseline: stepping frequency and mirrored front/rear joint
/// targets (CJ jump_env_e2e.py).
pub const E2E_ACT_DIM: usize = 7;
/// Number of reward terms.
pub const NUM_TERMS: usize = 11;
/// Reward term names in column order (facts §4; weights in [`REWARD_WEIGHTS`]). The last two
/// are used only by the end-to-end baseline ([`E2E_REWARD_WEIGHTS`]).
pub const REWARD_TERMS: [&str; NUM_TERMS] = ["upright", "contact_consistency", "foot_slipping", "foot_clearance", "out_of_bound_action", "knee_contact", "stepping_freq", "com_distance_to_goal_squared", "com_height", "alive", "energy_consumption"];
/// Reward weights of CAJun, same order as [`REWARD_TERMS`] (facts §4, CJ configs/{pronk,bound}.py).
pub const REWARD_WEIGHTS: [f64; NUM_TERMS] = [0.02, 0.008, 0.032, 0.008, 0.01, 0.064, 0.008, 0.016, 0.01, 0.0, 0.0];
/// Reward weights of the end-to-end baseline: CAJun's plus alive 0.02 and energy 1e-6 (CJ
/// configs/{pronk,bound}_e2e.py).
pub const E2E_REWARD_WEIGHTS: [f64; NUM_TERMS] = [0.02, 0.008, 0.032, 0.008, 0.01, 0.064, 0.008, 0.016, 0.01, 0.02, 1e-6];
/// End-to-end action bounds: f [0.5, 3.999] Hz, then (hip, thigh, calf) targets of the front
/// and of the rear legs, rad (CJ configs/{pronk,bound}_e2e.py).
pub const E2E_ACTION_LOW: [f64; E2E_ACT_DIM] = [0.5, -0.3, -0.2, -2.4, -0.3, -0.2, -2.4];
/// Upper end-to-end action bounds (see [`E2E_ACTION_LOW`]).
pub const E2E_ACTION_HIGH: [f64; E2E_ACT_DIM] = [3.999, 0.3, 2.0, -1.2, 0.3, 2.0, -1.2];
/// Joint PD of the end-to-end baseline (kp N·m/rad, kd N·m·s/rad) and the largest target offset
/// from the measured angle, rad (CJ jump_env_e2e.py: 50, 0.5, ±0.5).
pub const E2E_PD: [f64; 3] = [50.0, 0.5, 0.5];
/// Per-step diagnostics in the column order of `StepBuffers::metrics`.
pub const METRICS: [&str; 4] = ["step_freq_hz", "forward_velocity", "base_height", "jumps"];
/// Height of the landing goal, m (CJ 0.268).
pub const GOAL_HEIGHT: f64 = 0.268;
/// Foot sphere radius subtracted from foot-frame heights, m (CJ 0.02).
pub const FOOT_RADIUS: f64 = 0.02;

/// Observation ranges [lo, hi] per entry (facts §4, CJ jump_env.py); entries the reference
/// multiplies by 0 (roll, v_y, ω_x) keep their range and read 0.
#[allow(clippy::approx_constant, reason = "the reference normalises by 3.14, not by π")]
pub const OBS_LOW: [f64; OBS_DIM] = [
    -2.0, -2.0, -1.0, -1.0, -1.0, // goal in yaw frame, cos/sin phase
    0.0, -3.14, -3.14, -4.0, -4.0, -10.0, -3.14, -3.14, -3.14, // height, roll, pitch, v, ω
    -0.5, -0.5, -0.4, -0.5, -0.5, -0.4, -0.5, -0.5, -0.4, -0.5, -0.5, -0.4, // feet
];
/// Upper observation ranges (see [`OBS_LOW`]).
#[allow(clippy::approx_constant, reason = "the reference normalises by 3.14, not by π")]
pub const OBS_HIGH: [f64; OBS_DIM] = [
    2.0, 2.0, 1.0, 1.0, 1.0, //
    0.6, 3.14, 3.14, 4.0, 4.0, 10.0, 3.14, 3.14, 3.14, //
    0.5, 0.5, 0.0, 0.5, 0.5, 0.0, 0.5, 0.5, 0.0, 0.5, 0.5, 0.0,
];

/// Jumping gait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Gait {
    /// All legs together (offsets 0, swing 0.5).
    Pronk,
    /// Front and rear pairs alternate (offsets 0.05, 0.05, −0.40, −0.40 cycles, swing 0.6).
    Bound,
}

impl Gait {
    /// By CLI name.
    pub fn by_name(s: &str) -> Option<Gait> {
        match s.to_ascii_lowercase().as_str() {
            "pronk" => Some(Gait::Pronk),
            "bound" => Some(Gait::Bound),
            _ => None,
        }
    }
    /// CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Gait::Pronk => "pronk",
            Gait::Bound => "bound",
        }
    }
    /// The hilo-control preset (convention B).
    pub fn preset(self) -> GaitPreset {
        match self {
            Gait::Pronk => GaitPreset::Pronk,
            Gait::Bound => GaitPreset::Bound,
        }
    }
    /// Action bounds (lower, upper) of the 15 channels: f, height, v_x, v_y, v_z, roll, pitch,
    /// pitch rate, yaw rate, front foot (x, y, z), rear foot (x, y, z) (facts §4).
    pub fn action_bounds(self) -> ([f64; ACT_DIM], [f64; ACT_DIM]) {
        let (fy, fz) = match self {
            Gait::Pronk => ([-1e-4, 1e-3], [0.0, 0.2]),
            Gait::Bound => ([-1e-4, 1e-4], [-0.001, 0.2]),
        };
        let lo = [0.5, -0.001, -3.0, -0.001, -3.0, -0.001, -0.001, -2.5, -0.001, -0.1, fy[0], fz[0], -0.1, fy[0], fz[0]];
        let hi = [3.999, 0.001, 3.0, 0.001, 3.0, 0.001, 0.001, 2.5, 0.001, 0.1, fy[1], fz[1], 0.1, fy[1], fz[1]];
        (lo, hi)
    }
}

/// What the policy commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PolicyKind {
    /// CAJun: stepping frequency, CoM velocity and swing residuals for the leg controller.
    #[default]
    Centroidal,
    /// Baseline: stepping frequency (for the reward's contact schedule) and mirrored joint
    /// position targets tracked by a joint PD; no leg controller.
    EndToEnd,
}

/// Uniform domain-randomisation ranges, sampled per episode (all neutral by default; facts §4:
/// strength 1.0, friction 1.0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DomainRandomization {
    /// Payload on the trunk, kg.
    pub payload_mass: [f64; 2],
    /// Per-axis CoM shift of the trunk, m.
    pub com_shift: [f64; 2],
    /// Friction scale.
    pub friction_scale: [f64; 2],
    /// Motor strength factor.
    pub motor_strength: [f64; 2],
}

impl Default for DomainRandomization {
    fn default() -> Self {
        DomainRandomization { payload_mass: [0.0; 2], com_shift: [0.0; 2], friction_scale: [1.0; 2], motor_strength: [1.0; 2] }
    }
}

/// Environment settings. Defaults: the CJ pronk/bound configs (facts §4, §2.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CajunConfig {
    /// Built-in robot.
    pub robot: String,
    /// Gait.
    pub gait: Gait,
    /// Policy kind (CAJun or the end-to-end baseline).
    pub policy: PolicyKind,
    /// Stance GRF solver: `closed-form` (CAJun, training) or `qp` (exact, evaluation and the
    /// CAJun-QP ablation); the MPC does not apply.
    pub solver: StanceSolver,
    /// Physics and controller step, s (500 Hz).
    pub control_dt: f64,
    /// Controller steps per policy step (5 → 100 Hz).
    pub policy_every: usize,
    /// Jumps (gait cycles) per episode.
    pub max_jumps: usize,
    /// Episode time limit, s.
    pub episode_seconds: f64,
    /// Range of the jump distance d, m.
    pub distance_range: [f64; 2],
    /// Fixed sequence of jump distances, cycled (evaluation); empty = sample from `distance_range`.
    pub distance_schedule: Vec<f64>,
    /// Command delay, controller steps (CJ 5 = 10 ms).
    pub delay_steps: usize,
    /// Domain randomisation.
    pub randomization: DomainRandomization,
    /// Swing joint PD (kp, kd) (CJ 30, 1).
    pub swing_pd: [f64; 2],
    /// Friction coefficient of the GRF solver (CJ jump configs 0.6).
    pub grf_mu: f64,
    /// Ablation: fixed stepping frequency instead of the policy's, Hz (thesis 1.66).
    pub fixed_frequency: Option<f64>,
    /// Ablation: ignore the swing residual channels.
    pub no_swing_residual: bool,
    /// Terminate on base z below this, m.
    pub min_height: f64,
    /// Terminate when the z component of the base's up axis in the world falls below this.
    pub min_upright: f64,
    /// Scale of the model's joint viscous damping and dry friction in the simulated robot
    /// (1 = the hilo Go1 as built, with MuJoCo Menagerie damping 2 N·m·s/rad and 0.2 N·m
    /// friction; 0 = the reference's Isaac Gym URDF joints, which have neither: the default,
    /// because at jumping joint speeds of ≈ 15 rad/s the damping alone takes 30 of the calf's
    /// 35.55 N·m; see docs/cajun.md for the measurement).
    pub joint_dissipation: f64,
}

impl Default for CajunConfig {
    fn default() -> Self {
        CajunConfig {
            robot: "go1".into(),
            gait: Gait::Pronk,
            policy: PolicyKind::Centroidal,
            solver: StanceSolver::ClosedForm,
            control_dt: 0.002,
            policy_every: 5,
            max_jumps: 10,
            episode_seconds: 20.0,
            distance_range: [0.3, 1.0],
            distance_schedule: Vec::new(),
            delay_steps: 5,
            randomization: DomainRandomization::default(),
            swing_pd: [30.0, 1.0],
            grf_mu: 0.6,
            fixed_frequency: None,
            no_swing_residual: false,
            min_height: 0.15,
            min_upright: 0.5,
            joint_dissipation: 0.0,
        }
    }
}

impl CajunConfig {
    /// Settings for `gait` with the other defaults.
    pub fn for_gait(gait: Gait) -> Self {
        CajunConfig { gait, ..CajunConfig::default() }
    }

    /// The action width of the policy kind.
    pub fn act_dim(&self) -> usize {
        match self.policy {
            PolicyKind::Centroidal => ACT_DIM,
            PolicyKind::EndToEnd => E2E_ACT_DIM,
        }
    }

    /// The reward weights of the policy kind.
    pub fn reward_weights(&self) -> &'static [f64; NUM_TERMS] {
        match self.policy {
            PolicyKind::Centroidal => &REWARD_WEIGHTS,
            PolicyKind::EndToEnd => &E2E_REWARD_WEIGHTS,
        }
    }

    /// Policy steps of the time limit.
    pub fn max_policy_steps(&self) -> usize {
        (self.episode_seconds / (self.control_dt * self.policy_every as f64)).round() as usize
    }

    /// Checks the numbers.
    pub fn validate(&self) -> Result<(), TaskError> {
        if !(self.control_dt > 0.0 && self.control_dt <= 0.005) {
            return Err(format!("control_dt {} is outside (0, 0.005] s", self.control_dt).into());
        }
        if self.policy_every == 0 || self.max_jumps == 0 || self.episode_seconds.is_nan() || self.episode_seconds <= 0.0 {
            return Err("policy_every, max_jumps and episode_seconds must be positive".into());
        }
        let [d0, d1] = self.distance_range;
        if !(d0 > 0.0 && d1 >= d0 && d1 < 5.0) {
            return Err(format!("distance_range {:?} must satisfy 0 < lo <= hi < 5", self.distance_range).into());
        }
        if self.distance_schedule.iter().any(|d| !(*d > 0.0 && *d < 5.0)) {
            return Err("distance_schedule entries must be in (0, 5) m".into());
        }
        crate::joints::check_dissipation("joint_dissipation", self.joint_dissipation)?;
        if self.solver == StanceSolver::Mpc {
            return Err("solver mpc: CAJun runs closed-form or qp".into());
        }
        if let Some(f) = self.fixed_frequency.filter(|f| !(0.5..=4.0).contains(f)) {
            return Err(format!("fixed_frequency {f} is outside [0.5, 4] Hz").into());
        }
        Ok(())
    }
}

/// The policy-output → command mapping: de-normalisation x = lo + (a + 1)/2 (hi − lo), the
/// out-of-bound excess, then clipping (CJ RangeNormalize + JumpEnv.step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionMap {
    /// Lower bounds.
    pub lo: [f64; ACT_DIM],
    /// Upper bounds.
    pub hi: [f64; ACT_DIM],
}

/// A decoded action.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JumpCommand {
    /// Stepping frequency, Hz.
    pub frequency: f64,
    /// Desired forward velocity (yaw frame), m/s.
    pub vx: f64,
    /// Desired vertical velocity, m/s.
    pub vz: f64,
    /// Desired pitch rate, rad/s.
    pub pitch_rate: f64,
    /// Front-leg swing residual (x, y, z) in the yaw frame, m.
    pub front: [f64; 3],
    /// Rear-leg swing residual, m.
    pub rear: [f64; 3],
    /// Sum over channels of (excess / (hi − lo))² before clipping (≥ 0).
    pub out_of_bound: f64,
}

impl ActionMap {
    /// The map of a gait.
    pub fn new(gait: Gait) -> Self {
        let (lo, hi) = gait.action_bounds();
        ActionMap { lo, hi }
    }

    /// De-normalised, unclipped action (NaN read as 0 = mid-range).
    pub fn denormalize(&self, a: &[f32]) -> [f64; ACT_DIM] {
        std::array::from_fn(|k| denormalize(a[k], self.lo[k], self.hi[k]))
    }

    /// The normalised action that decodes to `x` (inverse of [`ActionMap::denormalize`]).
    pub fn normalize(&self, x: &[f64; ACT_DIM]) -> [f32; ACT_DIM] {
        std::array::from_fn(|k| (2.0 * (x[k] - self.lo[k]) / (self.hi[k] - self.lo[k]) - 1.0) as f32)
    }

    /// Decodes a policy output.
    pub fn decode(&self, a: &[f32]) -> JumpCommand {
        let mut c = [0.0; ACT_DIM];
        let oob = decode_clipped(a, &self.lo, &self.hi, &mut c);
        JumpCommand { frequency: c[0], vx: c[2], vz: c[4], pitch_rate: c[7], front: [c[9], c[10], c[11]], rear: [c[12], c[13], c[14]], out_of_bound: oob }
    }
}

/// `lo + (a + 1)/2 (hi − lo)`, NaN read as 0 (mid-range).
fn denormalize(a: f32, lo: f64, hi: f64) -> f64 {
    let x = a as f64;
    lo + (if x.is_finite() { x } else { 0.0 } + 1.0) * 0.5 * (hi - lo)
}

/// De-normalises `a` into `out`, clipped to [lo, hi]; returns Σ (excess / (hi − lo))² of the
/// unclipped values (CJ out_of_bound_action).
pub(crate) fn decode_clipped(a: &[f32], lo: &[f64], hi: &[f64], out: &mut [f64]) -> f64 {
    let mut oob = 0.0;
    for k in 0..out.len() {
        let x = denormalize(a[k], lo[k], hi[k]);
        let excess = (lo[k] - x).max(x - hi[k]).max(0.0);
        oob += (excess / (hi[k] - lo[k])).powi(2);
        out[k] = x.clamp(lo[k], hi[k]);
    }
    oob
}

/// What the reward terms read at one controller step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardInputs {
    /// z component of the base's up axis in the world (R\[2,2\]).
    pub upright: f64,
    /// Planned contacts.
    pub desired_contact: [bool; 4],
    /// Actual contacts (foot, or knee/thigh touching).
    pub actual_contact: [bool; 4],
    /// Knee or thigh touching, per leg.
    pub knee_contact: [bool; 4],
    /// Foot velocity in the world, (x, y), m/s.
    pub foot_vel_xy: [[f64; 2]; 4],
    /// Foot-frame height above the terrain, m (sphere centre).
    pub foot_height: [f64; 4],
    /// Out-of-bound measure of the action ([`JumpCommand::out_of_bound`]).
    pub out_of_bound: f64,
    /// Stepping frequency, Hz.
    pub frequency: f64,
    /// Base position in the world, m.
    pub base: [f64; 3],
    /// Landing goal (x, y), m.
    pub goal: [f64; 2],
    /// Distance of the current jump, m.
    pub distance: f64,
    /// Σ over joints of max(0.3 τ² + τ q̇, 0), W (CJ energy_consumption).
    pub motor_power: f64,
}

impl RewardInputs {
    /// The unweighted terms, in the order of [`REWARD_TERMS`] (facts §4, CJ go1_rewards.py).
    pub fn raw_terms(&self) -> [f64; NUM_TERMS] {
        let n = 4.0;
        let consistent = (0..4).filter(|&l| self.desired_contact[l] == self.actual_contact[l]).count() as f64 / n;
        let slip: f64 = (0..4).filter(|&l| self.desired_contact[l]).map(|l| self.foot_vel_xy[l][0].powi(2) + self.foot_vel_xy[l][1].powi(2)).sum::<f64>() / n;
        let clearance: f64 = (0..4).filter(|&l| !self.desired_contact[l]).map(|l| (self.foot_height[l] - FOOT_RADIUS).clamp(0.0, 0.02) / 0.02).sum::<f64>() / n;
        let knees = self.knee_contact.iter().filter(|&&k| k).count() as f64 / n;
        let d = self.distance.max(1e-6);
        let dist = ((self.base[0] - self.goal[0]) / d).powi(2) + ((self.base[1] - self.goal[1]) / d).powi(2);
        [self.upright, consistent, -slip.clamp(0.0, 1.0), clearance, -self.out_of_bound, -knees, 1.5 - self.frequency.clamp(1.5, 4.0), -dist, self.base[2].min(0.5), 1.0, -self.motor_power.clamp(0.0, 2000.0)]
    }

    /// The terms × `weights` × stepping frequency (CJ normalize_reward_by_phase), one controller
    /// step.
    pub fn terms(&self, weights: &[f64; NUM_TERMS]) -> [f64; NUM_TERMS] {
        let raw = self.raw_terms();
        std::array::from_fn(|k| raw[k] * weights[k] * self.frequency)
    }
}

/// Raw (unnormalised) observation quantities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObsInputs {
    /// Goal − base in the world, m (goal z = [`GOAL_HEIGHT`]).
    pub goal_offset_world: [f64; 3],
    /// Base yaw, rad.
    pub yaw: f64,
    /// Cumulative gait phase, rad.
    pub phase: f64,
    /// Base height, m.
    pub height: f64,
    /// Base pitch, rad.
    pub pitch: f64,
    /// Base linear velocity, base frame, m/s.
    pub velocity: [f64; 3],
    /// Base angular velocity, base frame, rad/s.
    pub omega: [f64; 3],
    /// Feet in the base frame, m.
    pub feet: [[f64; 3]; 4],
}

/// The raw 26-dim observation (CJ order: goal in yaw frame, cos/sin phase, height, roll·0, pitch,
/// v_x, v_y·0, v_z, ω_x·0, ω_y, ω_z, feet).
pub fn raw_observation(o: &ObsInputs) -> [f64; OBS_DIM] {
    let (s, c) = o.yaw.sin_cos();
    let g = o.goal_offset_world;
    let mut x = [0.0; OBS_DIM];
    x[0] = c * g[0] + s * g[1];
    x[1] = -s * g[0] + c * g[1];
    x[2] = g[2];
    x[3] = o.phase.cos();
    x[4] = o.phase.sin();
    x[5] = o.height;
    x[6] = 0.0;
    x[7] = o.pitch;
    x[8] = o.velocity[0];
    x[9] = 0.0;
    x[10] = o.velocity[2];
    x[11] = 0.0;
    x[12] = o.omega[1];
    x[13] = o.omega[2];
    for l in 0..4 {
        for k in 0..3 {
            x[14 + 3 * l + k] = o.feet[l][k];
        }
    }
    x
}

/// The normalised observation 2 (x − lo)/(hi − lo) − 1 (CJ RangeNormalize; not clipped).
pub fn observation(o: &ObsInputs, out: &mut [f32]) {
    let x = raw_observation(o);
    for k in 0..OBS_DIM {
        out[k] = (2.0 * (x[k] - OBS_LOW[k]) / (OBS_HIGH[k] - OBS_LOW[k]) - 1.0) as f32;
    }
}

/// Why an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum EndReason {
    /// Base below the height limit.
    TooLow,
    /// Tilted beyond the upright limit.
    Tilted,
    /// Trunk touched the ground.
    BodyContact,
    /// The simulation diverged.
    Diverged,
    /// All jumps done or the time limit reached (a time-out).
    TimeOut,
}

impl EndReason {
    /// True for a real termination (not a time-out).
    pub fn terminal(self) -> bool {
        self != EndReason::TimeOut
    }

    /// The platform's termination name of an episode end (`None` for a time-out or no end).
    pub fn termination(end: Option<EndReason>) -> Option<&'static str> {
        match end {
            Some(EndReason::TooLow) => Some("too_low"),
            Some(EndReason::Tilted) => Some("tilted"),
            Some(EndReason::BodyContact) => Some("body_contact"),
            Some(EndReason::Diverged) => Some("diverged"),
            Some(EndReason::TimeOut) | None => None,
        }
    }
}

/// Controller settings of CAJun (CJ jump configs, facts §2.3): no position feedback, roll-only
/// orientation feedback, k_d 10, μ 0.6, stance pure torque, swing without apex clearance.
pub fn controller_config(cfg: &CajunConfig) -> ControllerConfig {
    let mut c = ControllerConfig { gait: cfg.gait.preset().params(), estimator: EstimatorKind::Cheap, use_truth: true, ..ControllerConfig::default() };
    c.swing = SwingConfig { clearance: 0.0, kp: cfg.swing_pd[0], kd: cfg.swing_pd[1], ..SwingConfig::default() };
    c.stance.gains = ComPdGains { kp_pos: [0.0; 3], kd_pos: [10.0; 3], kp_ori: [50.0, 0.0, 0.0], kd_ori: [10.0; 3], ..ComPdGains::default() };
    c.stance.grf.mu = cfg.grf_mu;
    c.stance.velocity_feedback = false;
    c.stance.solver = match cfg.solver {
        StanceSolver::ClosedForm => StanceSolver::ClosedForm,
        StanceSolver::Qp | StanceSolver::Mpc => StanceSolver::Qp,
    };
    c
}

/// Decodes an end-to-end action (normalised, [`E2E_ACT_DIM`] wide): the command (frequency and
/// out-of-bound measure; the CoM fields are 0) and the clipped joint targets (front hip, thigh,
/// calf, rear hip, thigh, calf), rad.
pub fn decode_e2e(a: &[f32]) -> (JumpCommand, [f64; 6]) {
    let mut c = [0.0; E2E_ACT_DIM];
    let oob = decode_clipped(a, &E2E_ACTION_LOW, &E2E_ACTION_HIGH, &mut c);
    let jc = JumpCommand { frequency: c[0], vx: 0.0, vz: 0.0, pitch_rate: 0.0, front: [0.0; 3], rear: [0.0; 3], out_of_bound: oob };
    (jc, [c[1], c[2], c[3], c[4], c[5], c[6]])
}

/// Joint PD command of the end-to-end baseline: the front targets on FR/FL, the rear on RR/RL,
/// the hip abduction mirrored on the left legs, each target within ±0.5 rad of the measured
/// angle `q`, kp 50, kd 0.5 ([`E2E_PD`]).
pub fn e2e_motor_command(model: &Model, targets: &[f64; 6], q: &[f64], out: &mut SimCommand) {
    let [kp, kd, span] = E2E_PD;
    for (l, leg) in model.legs.iter().enumerate() {
        let src = if l < 2 { &targets[..3] } else { &targets[3..] };
        let left = leg.name.ends_with('L');
        for (k, &j) in leg.joints.iter().enumerate() {
            let x = if k == 0 && left { -src[k] } else { src[k] };
            out.q_des[j] = x.clamp(q[j] - span, q[j] + span);
            out.qd_des[j] = 0.0;
            out.kp[j] = kp;
            out.kd[j] = kd;
            out.tau_ff[j] = 0.0;
        }
    }
}

