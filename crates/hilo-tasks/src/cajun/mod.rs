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
//! - [`CajunEnv`] is one robot; [`CajunVecEnv`] steps many of them in parallel (rayon) and is a
//!   hilo-learn [`VecEnv`] with auto-reset. Jump-count time-outs are `truncated`, falls and body
//!   contacts `terminated`.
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

pub mod eval;
pub mod train;

use crate::error::TaskError;
use crate::bridge::{robot_state, sim_command};
use hilo_control::controller::{Command, ControllerConfig, LocomotionController};
use hilo_control::estimator::EstimatorKind;
use hilo_control::gait::GaitPreset;
use hilo_control::legs::{LegsState, Quadruped};
use hilo_control::stance::{ComPdGains, StanceSolver};
use hilo_control::swing::SwingConfig;
use hilo_learn::checkpoint::TensorMap;
use hilo_learn::env::{EnvSpec, StepBuffers, VecEnv};
use hilo_learn::rng::Rng;
use hilo_model::config::SplitMix64;
use hilo_model::{CollisionKind, Model};
use hilo_sim::{MotorCommand as SimCommand, RandomizationRanges, SimConfig, Terrain, World};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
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

/// GRF solver of the stance legs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GrfSolver {
    /// CAJun closed-form clipped least squares (training).
    ClosedForm,
    /// Exact QP with the friction pyramid (evaluation, CAJun-QP ablation).
    Qp,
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
    /// Stance GRF solver.
    pub solver: GrfSolver,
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
            solver: GrfSolver::ClosedForm,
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
        if self.policy_every == 0 || self.max_jumps == 0 || !(self.episode_seconds > 0.0) {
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
fn decode_clipped(a: &[f32], lo: &[f64], hi: &[f64], out: &mut [f64]) -> f64 {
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
        GrfSolver::ClosedForm => StanceSolver::ClosedForm,
        GrfSolver::Qp => StanceSolver::Qp,
    };
    c
}

/// Per-policy-step outputs of one environment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOut {
    /// Observation after the step (of the new episode if it ended).
    pub obs: [f32; OBS_DIM],
    /// Observation of the state the episode ended in.
    pub final_obs: [f32; OBS_DIM],
    /// Reward terms summed over the controller steps.
    pub terms: [f64; NUM_TERMS],
    /// The episode ended, and why.
    pub end: Option<EndReason>,
    /// Diagnostics ([`METRICS`]).
    pub metrics: [f64; 4],
}

/// One CAJun environment.
pub struct CajunEnv {
    /// Settings.
    pub cfg: CajunConfig,
    model: Model,
    robot: Quadruped,
    world: World,
    ctrl: LocomotionController,
    map: ActionMap,
    sim_cmd: SimCommand,
    hold_cmd: SimCommand,
    /// Leg of each non-foot limb collision (knee/thigh/calf), per collision index.
    limb_leg: Vec<Option<usize>>,
    /// Collision is on the trunk.
    trunk: Vec<bool>,
    ranges: RandomizationRanges,
    rng: Rng,
    /// Cumulative gait phase, rad.
    phase: f64,
    jumps: usize,
    steps: usize,
    goal: [f64; 2],
    distance: f64,
    schedule_pos: usize,
    /// Outputs of the last step.
    pub out: StepOut,
    /// Last decoded command.
    pub last_command: Option<JumpCommand>,
    /// Observation after reset or step (before auto-reset replaced it).
    obs: [f32; OBS_DIM],
}

impl std::fmt::Debug for CajunEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CajunEnv").field("gait", &self.cfg.gait).field("time", &self.world.time()).field("jumps", &self.jumps).finish()
    }
}

impl CajunEnv {
    /// A new environment on `terrain`, seeded with `seed` (already reset).
    pub fn new(cfg: CajunConfig, terrain: Terrain, seed: u64) -> Result<Self, TaskError> {
        cfg.validate()?;
        let mut model = hilo_model::robots::by_name(&cfg.robot).map_err(|e| e.to_string())?;
        crate::joints::scale_dissipation(&mut model, cfg.joint_dissipation);
        let robot = Quadruped::from_model(&model).map_err(|e| e.to_string())?;
        let ctrl = LocomotionController::new(&model, controller_config(&cfg)).map_err(|e| e.to_string())?;
        let sim_cfg = SimConfig { dt: cfg.control_dt, max_delay_steps: cfg.delay_steps, ..SimConfig::default() };
        let world = World::new(model.clone(), terrain, sim_cfg).map_err(|e| e.to_string())?;
        let mut body_leg = vec![None; model.bodies.len()];
        for (l, leg) in model.legs.iter().enumerate() {
            for &j in &leg.joints {
                body_leg[j + 1] = Some(l);
            }
        }
        let limb_leg = model.collisions.iter().map(|c| if c.kind == CollisionKind::Foot { None } else { body_leg.get(c.body).copied().flatten() }).collect();
        let trunk = model.collisions.iter().map(|c| c.kind == CollisionKind::Trunk || (c.body == 0 && c.kind != CollisionKind::Foot)).collect();
        let nj = model.nj();
        let q0 = model.default_joint_pos.clone();
        let mut hold_cmd = SimCommand::zeros(nj);
        for j in 0..nj {
            hold_cmd.q_des[j] = q0[j];
            hold_cmd.kp[j] = 100.0;
            hold_cmd.kd[j] = 1.0;
        }
        let r = &cfg.randomization;
        let ranges = RandomizationRanges { payload_mass: r.payload_mass, com_shift: r.com_shift, friction_scale: r.friction_scale, motor_strength: r.motor_strength, latency_steps: [cfg.delay_steps; 2] };
        let map = ActionMap::new(cfg.gait);
        let z = [0.0f32; OBS_DIM];
        let mut env = CajunEnv {
            robot,
            world,
            ctrl,
            map,
            sim_cmd: SimCommand::zeros(nj),
            hold_cmd,
            limb_leg,
            trunk,
            ranges,
            rng: Rng::new(seed),
            phase: 0.0,
            jumps: 0,
            steps: 0,
            goal: [0.0; 2],
            distance: 1.0,
            schedule_pos: 0,
            out: StepOut { obs: z, final_obs: z, terms: [0.0; NUM_TERMS], end: None, metrics: [0.0; 4] },
            last_command: None,
            obs: z,
            model,
            cfg,
        };
        env.reset_with(seed);
        Ok(env)
    }

    /// The robot model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// The simulated world.
    pub fn world(&self) -> &World {
        &self.world
    }
    /// The controller.
    pub fn controller(&self) -> &LocomotionController {
        &self.ctrl
    }
    /// Mutable world (e.g. for pushes in evaluation).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }
    /// Jumps (gait cycles) completed in this episode.
    pub fn jumps(&self) -> usize {
        self.jumps
    }
    /// Cumulative gait phase, rad.
    pub fn phase(&self) -> f64 {
        self.phase
    }
    /// Landing goal (x, y) of the current jump and its distance.
    pub fn goal(&self) -> ([f64; 2], f64) {
        (self.goal, self.distance)
    }
    /// Current observation.
    pub fn obs(&self) -> &[f32; OBS_DIM] {
        &self.obs
    }
    /// Policy steps taken in this episode.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Starts a new episode with a fresh RNG stream `seed`.
    pub fn reset_with(&mut self, seed: u64) {
        self.rng = Rng::new(seed);
        self.reset_episode();
    }

    /// Starts a new episode (randomisation, standing pose, goal), drawing from the env's RNG.
    pub fn reset_episode(&mut self) {
        let mut sm = SplitMix64::new(self.rng.next_u64());
        let nj = self.model.nj();
        let rnd = self.ranges.sample(nj, &mut sm);
        self.world.set_randomization(&rnd).expect("validated randomisation");
        self.world.set_command(&self.hold_cmd).expect("finite hold command");
        let ground = self.world.terrain().height(0.0, 0.0);
        self.world.reset_standing(self.model.standing_height + ground).expect("standing reset of a valid model");
        let p = self.world.sensors().base_position;
        self.ctrl.config.gait = self.cfg.gait.preset().params();
        self.ctrl.gait.set_params(self.cfg.gait.preset().params());
        self.ctrl.reset(Vector3::new(p.x, p.y, p.z), Vector3::zeros());
        self.phase = 0.0;
        self.jumps = 0;
        self.steps = 0;
        self.schedule_pos = 0;
        self.last_command = None;
        self.resample_goal();
        let mut o = [0.0f32; OBS_DIM];
        self.observe(&mut o);
        self.obs = o;
    }

    fn resample_goal(&mut self) {
        let d = if self.cfg.distance_schedule.is_empty() {
            let [lo, hi] = self.cfg.distance_range;
            self.rng.uniform_range(lo, hi)
        } else {
            let d = self.cfg.distance_schedule[self.schedule_pos % self.cfg.distance_schedule.len()];
            self.schedule_pos += 1;
            d
        };
        let s = self.world.sensors();
        let yaw = hilo_model::rpy::quaternion_wxyz_to_rpy(s.base_quaternion).z;
        self.distance = d;
        self.goal = [s.base_position.x + d * yaw.cos(), s.base_position.y + d * yaw.sin()];
    }

    /// Raw observation inputs of the current state.
    pub fn obs_inputs(&self) -> ObsInputs {
        let s = self.world.sensors();
        let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy(s.base_quaternion);
        let state = robot_state(s);
        let legs = LegsState::new(&self.robot, &state);
        let bp = s.base_position;
        ObsInputs {
            goal_offset_world: [self.goal[0] - bp.x, self.goal[1] - bp.y, GOAL_HEIGHT - bp.z],
            yaw: rpy.z,
            phase: self.phase,
            height: bp.z,
            pitch: rpy.y,
            velocity: [s.base_linear_velocity.x, s.base_linear_velocity.y, s.base_linear_velocity.z],
            omega: [s.base_angular_velocity.x, s.base_angular_velocity.y, s.base_angular_velocity.z],
            feet: std::array::from_fn(|l| [legs.feet[l].x, legs.feet[l].y, legs.feet[l].z]),
        }
    }

    /// Writes the normalised observation of the current state.
    pub fn observe(&self, out: &mut [f32]) {
        observation(&self.obs_inputs(), out);
    }

    /// Limb (knee/thigh/calf) and trunk contacts of the last physics step.
    fn limb_contacts(&self) -> ([bool; 4], bool) {
        let mut knees = [false; 4];
        let mut trunk = false;
        for c in self.world.contacts() {
            if c.impulse.x <= 0.0 && c.distance > 0.0 {
                continue;
            }
            if let Some(l) = self.limb_leg[c.collision] {
                knees[l] = true;
            }
            trunk |= self.trunk[c.collision];
        }
        (knees, trunk)
    }

    fn reward_inputs(&self, cmd: &JumpCommand, desired: [bool; 4]) -> (RewardInputs, bool) {
        let s = self.world.sensors();
        let r: Matrix3<f64> = hilo_model::config::base_rotation(&self.world.q()[..7]);
        let state = robot_state(s);
        let legs = LegsState::new(&self.robot, &state);
        let (knees, trunk) = self.limb_contacts();
        let bp = s.base_position;
        let vb = Vector3::new(s.base_linear_velocity.x, s.base_linear_velocity.y, s.base_linear_velocity.z);
        let w = Vector3::new(s.base_angular_velocity.x, s.base_angular_velocity.y, s.base_angular_velocity.z);
        let terrain = self.world.terrain();
        let mut foot_vel_xy = [[0.0; 2]; 4];
        let mut foot_height = [0.0; 4];
        let mut actual = [false; 4];
        for l in 0..4 {
            let v = r * (vb + w.cross(&legs.feet[l]) + legs.feet_vel[l]);
            foot_vel_xy[l] = [v.x, v.y];
            let p = Vector3::new(bp.x, bp.y, bp.z) + r * legs.feet[l];
            foot_height[l] = p.z - terrain.height(p.x, p.y);
            actual[l] = s.foot_contact.get(l).copied().unwrap_or(false) || knees[l];
        }
        let motor_power = s.joint_torque.iter().zip(&s.joint_vel).map(|(t, v)| (0.3 * t * t + t * v).max(0.0)).sum();
        let inputs = RewardInputs {
            motor_power,
            upright: r[(2, 2)],
            desired_contact: desired,
            actual_contact: actual,
            knee_contact: knees,
            foot_vel_xy,
            foot_height,
            out_of_bound: cmd.out_of_bound,
            frequency: cmd.frequency,
            base: [bp.x, bp.y, bp.z],
            goal: self.goal,
            distance: self.distance,
        };
        (inputs, trunk)
    }

    /// The controller command of a decoded action at the current state.
    fn controller_command(&self, jc: &JumpCommand) -> Command {
        let g = &self.ctrl.config.stance.gains;
        let z = self.world.sensors().base_position.z;
        let mut c = Command::walk(jc.vx, 0.0, 0.0, z.clamp(0.12, 0.4));
        if !self.cfg.no_swing_residual {
            c.swing_residual = [jc.front, jc.front, jc.rear, jc.rear];
        }
        // v_z and the pitch rate through the CoM PD: k_d (v_des − v) = k_d v_des + k_d (0 − v)
        c.accel_ff[2] = g.kd_pos[2] * jc.vz;
        c.accel_ff[4] = g.kd_ori[1] * jc.pitch_rate;
        c
    }

    /// One policy step with a normalised action (width [`CajunConfig::act_dim`]); fills
    /// [`CajunEnv::out`]. Does not reset.
    pub fn step_policy(&mut self, action: &[f32]) -> &StepOut {
        let (mut jc, targets) = match self.cfg.policy {
            PolicyKind::Centroidal => (self.map.decode(action), None),
            PolicyKind::EndToEnd => {
                let (jc, t) = decode_e2e(action);
                (jc, Some(t))
            }
        };
        if let Some(f) = self.cfg.fixed_frequency {
            jc.frequency = f;
        }
        self.last_command = Some(jc);
        let mut gp = *self.ctrl.gait.params();
        gp.frequency_hz = jc.frequency;
        self.ctrl.gait.set_params(gp);
        let dt = self.cfg.control_dt;
        let mut terms = [0.0; NUM_TERMS];
        let mut end = None;
        let x0 = self.world.sensors().base_position.x;
        let weights = *self.cfg.reward_weights();
        for _ in 0..self.cfg.policy_every {
            let desired = if let Some(t) = &targets {
                self.ctrl.gait.step(dt);
                e2e_motor_command(&self.model, t, &self.world.sensors().joint_pos, &mut self.sim_cmd);
                self.ctrl.gait.contacts()
            } else {
                let cmd = self.controller_command(&jc);
                let state = robot_state(self.world.sensors());
                let m = self.ctrl.step(&state, &cmd, dt);
                sim_command(&m, &mut self.sim_cmd);
                self.ctrl.info().contacts
            };
            self.phase += TAU * jc.frequency * dt;
            if self.world.set_command(&self.sim_cmd).is_err() || self.world.step().is_err() {
                end = Some(EndReason::Diverged);
                break;
            }
            let (ri, trunk) = self.reward_inputs(&jc, desired);
            let bz = ri.base[2] - self.world.terrain().height(ri.base[0], ri.base[1]).max(-0.5);
            end = if !ri.base.iter().all(|x| x.is_finite()) {
                Some(EndReason::Diverged)
            } else if ri.upright < self.cfg.min_upright {
                Some(EndReason::Tilted)
            } else if ri.base[2] < self.cfg.min_height || bz < self.cfg.min_height {
                Some(EndReason::TooLow)
            } else if trunk {
                Some(EndReason::BodyContact)
            } else if self.phase / TAU > self.cfg.max_jumps as f64 {
                Some(EndReason::TimeOut)
            } else {
                None
            };
            if end.is_some() {
                break;
            }
            let t = ri.terms(&weights);
            for k in 0..NUM_TERMS {
                terms[k] += t[k];
            }
        }
        self.steps += 1;
        if end.is_none() && self.steps >= self.cfg.max_policy_steps() {
            end = Some(EndReason::TimeOut);
        }
        let new_jumps = (self.phase / TAU).floor() as usize;
        if new_jumps > self.jumps && end.is_none() {
            self.resample_goal();
        }
        self.jumps = new_jumps;
        let s = self.world.sensors();
        let vx = (s.base_position.x - x0) / (dt * self.cfg.policy_every as f64);
        let metrics = [jc.frequency, vx, s.base_position.z, self.jumps as f64];
        let mut o = [0.0f32; OBS_DIM];
        if end != Some(EndReason::Diverged) {
            self.observe(&mut o);
        }
        self.obs = o;
        self.out = StepOut { obs: o, final_obs: o, terms, end, metrics };
        &self.out
    }

    /// One policy step with auto-reset: if the episode ended, `out.final_obs` keeps its last
    /// observation and `out.obs` becomes the first observation of the next episode.
    pub fn step_auto_reset(&mut self, action: &[f32]) {
        self.step_policy(action);
        if self.out.end.is_some() {
            self.reset_episode();
            self.out.obs = self.obs;
        }
    }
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

/// Many [`CajunEnv`]s stepped in parallel with rayon (see the crate-level [`VecEnv`] contract).
#[derive(Debug)]
pub struct CajunVecEnv {
    envs: Vec<CajunEnv>,
    spec: EnvSpec,
}

impl CajunVecEnv {
    /// `num_envs` environments on flat ground.
    pub fn new(cfg: &CajunConfig, num_envs: usize) -> Result<Self, TaskError> {
        Self::with_terrain(cfg, num_envs, Terrain::Flat { height: 0.0 })
    }

    /// `num_envs` environments on `terrain`.
    pub fn with_terrain(cfg: &CajunConfig, num_envs: usize, terrain: Terrain) -> Result<Self, TaskError> {
        if num_envs == 0 {
            return Err("CajunVecEnv needs at least one environment".into());
        }
        let envs = (0..num_envs).into_par_iter().map(|i| CajunEnv::new(cfg.clone(), terrain.clone(), i as u64)).collect::<Result<Vec<_>, _>>()?;
        let spec = EnvSpec {
            num_envs,
            obs_dim: OBS_DIM,
            critic_obs_dim: OBS_DIM,
            act_dim: cfg.act_dim(),
            reward_terms: REWARD_TERMS.iter().map(|s| s.to_string()).collect(),
            metrics: METRICS.iter().map(|s| s.to_string()).collect(),
        };
        Ok(CajunVecEnv { envs, spec })
    }

    /// The environments.
    pub fn envs(&self) -> &[CajunEnv] {
        &self.envs
    }

    /// Mutable environments.
    pub fn envs_mut(&mut self) -> &mut [CajunEnv] {
        &mut self.envs
    }
}

impl VecEnv for CajunVecEnv {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64, out: &mut StepBuffers) {
        let root = Rng::new(seed);
        self.envs.par_iter_mut().enumerate().for_each(|(i, e)| e.reset_with(root.fork(i as u64).next_u64()));
        for (i, e) in self.envs.iter().enumerate() {
            out.obs[i * OBS_DIM..(i + 1) * OBS_DIM].copy_from_slice(e.obs());
            out.critic_obs[i * OBS_DIM..(i + 1) * OBS_DIM].copy_from_slice(e.obs());
        }
        out.clear_step_outputs();
    }

    fn step(&mut self, actions: &[f32], out: &mut StepBuffers) {
        let ad = self.spec.act_dim;
        assert_eq!(actions.len(), self.envs.len() * ad, "actions: [num_envs, act_dim]");
        self.envs.par_iter_mut().zip(actions.par_chunks(ad)).for_each(|(e, a)| e.step_auto_reset(a));
        let nt = REWARD_TERMS.len();
        let nm = METRICS.len();
        for (i, e) in self.envs.iter().enumerate() {
            let o = &e.out;
            out.obs[i * OBS_DIM..(i + 1) * OBS_DIM].copy_from_slice(&o.obs);
            out.critic_obs[i * OBS_DIM..(i + 1) * OBS_DIM].copy_from_slice(&o.obs);
            let mut sum = 0.0f32;
            for k in 0..nt {
                let t = o.terms[k] as f32;
                out.reward_terms[i * nt + k] = t;
                sum += t;
            }
            out.reward[i] = sum;
            for k in 0..nm {
                out.metrics[i * nm + k] = o.metrics[k] as f32;
            }
            out.terminated[i] = o.end.is_some_and(|r| r.terminal());
            out.truncated[i] = o.end == Some(EndReason::TimeOut);
            if o.end.is_some() {
                out.final_critic_obs[i * OBS_DIM..(i + 1) * OBS_DIM].copy_from_slice(&o.final_obs);
            }
        }
    }

    fn state_tensors(&self, _prefix: &str, _out: &mut TensorMap) {}
}
