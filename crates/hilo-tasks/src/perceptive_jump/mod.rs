//! Perceptive continuous jumping over stairs, stepping stones, gaps and pits (thesis chapter 6;
//! JC = jumping_cod: src/envs/jump_env.py, configs/bound_together.py; facts §4 "Ch.6").
//!
//! CAJun's hierarchy with terrain perception: a motion policy at 100 Hz sees 30 terrain heights
//! along the body's x axis (−0.4 … 0.8 m, relative to the base) besides its proprioception and
//! outputs 16 numbers (stepping frequency, CoM velocity and rates, mirrored swing residuals); the
//! leg controller runs at 500 Hz with the bounding gait, the CAJun closed-form GRF (the exact QP
//! at evaluation) **plus the velocity feedback of eq. 6.8–6.10** (k_d = 1), and the cost of the
//! stance QP enters the reward (`qp_cost`, the low-level-aware term). Every 2π of phase is one
//! jump with a landing goal 1 m ahead; an episode is 10 jumps or 20 s on one sub-terrain of the
//! [`grid`], whose level rises and falls with the distance travelled.
//!
//! - [`PerceptiveJumpTask`] ([`env`]) is the task on the env core; [`PerceptiveJumpConfig`] its
//!   settings with the ablations of Table 6.6 (`velocity_feedback = false` is *No Feedback*,
//!   `qp_cost_weight = 0` is *No LL Reward*).
//! - [`observation`] writes the 71-dim observation in JC's order, fixed-range normalised;
//!   [`decode_action`] maps the 16-dim output to JC's bounds.
//!
//! Differences from JC, documented in `docs/perceptive_jumping.md`: analytic per-environment
//! sub-terrains instead of one triangle mesh; d = level/(levels − 1); the pitch perturbation is a
//! world-axis torque; the swing-foot height limit of JC's swing controller is hilo-control's reach
//! clamp.

pub mod entry;
mod env;
pub mod eval;
pub mod grid;
pub mod predictor;
pub mod train;

pub use env::{PerceptiveJumpState, PerceptiveJumpTask};
pub use grid::TerrainGrid;

use crate::error::TaskError;
use serde::{Deserialize, Serialize};

/// Number of height samples.
pub const NUM_HEIGHTS: usize = 30;
/// Width of the task block: goal (x, y) in the yaw frame, desired contacts, per-leg phase.
pub const TASK_DIM: usize = 10;
/// Width of the robot block (JC order, entries the reference multiplies by 0 read 0).
pub const ROBOT_DIM: usize = 31;
/// Observation width (71).
pub const OBS_DIM: usize = TASK_DIM + ROBOT_DIM + NUM_HEIGHTS;
/// Action width: f, height, v_x, v_y, v_z, roll, pitch, roll rate, pitch rate, yaw rate, then the
/// mirrored front and rear swing residuals (x, y, z).
pub const ACT_DIM: usize = 16;
/// x of the height samples in the body's yaw frame, from / to (m), evenly spaced (JC
/// `np.linspace(-0.4, 0.8, 30)`).
pub const HEIGHT_X: [f64; 2] = [-0.4, 0.8];

/// x of height sample `k` ahead of the base along its heading (bias excluded), m.
pub fn height_sample_x(k: usize) -> f64 {
    HEIGHT_X[0] + (HEIGHT_X[1] - HEIGHT_X[0]) * k as f64 / (NUM_HEIGHTS - 1) as f64
}

/// Lower action bounds (JC configs/bound_together.py `action_lb`).
pub const ACTION_LOW: [f64; ACT_DIM] = [0.5, -0.001, -3.0, -0.01, -3.0, -0.001, -0.001, -0.01, -6.0, -0.01, -0.2, -0.07, 0.0, -0.2, -0.07, 0.0];
/// Upper action bounds (JC `action_ub`).
pub const ACTION_HIGH: [f64; ACT_DIM] = [3.999, 0.001, 3.0, 0.01, 3.0, 0.001, 0.001, 0.01, 6.0, 0.01, 0.2, 0.07, 0.4, 0.2, 0.07, 0.4];

/// Lower observation ranges of the task and robot blocks (JC `task_lb`, `robot_lb`); the height
/// block is ±3 m.
#[allow(clippy::approx_constant, reason = "the reference normalises by 3.14, not by π")]
pub const OBS_LOW: [f64; TASK_DIM + ROBOT_DIM] = [
    -2.0, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, // goal, desired contact, phase
    0.0, -3.14, -3.14, -1.0, -1.0, -4.0, -4.0, -10.0, -3.14, -3.14, -3.14, // base
    -0.5, -0.5, -0.4, -0.5, -0.5, -0.4, -0.5, -0.5, -0.4, -0.5, -0.5, -0.4, // feet
    -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, // foot velocities (x, z)
];
/// Upper observation ranges (see [`OBS_LOW`]).
#[allow(clippy::approx_constant, reason = "the reference normalises by 3.14, not by π")]
pub const OBS_HIGH: [f64; TASK_DIM + ROBOT_DIM] = [
    2.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, //
    0.6, 3.14, 3.14, 1.0, 1.0, 4.0, 4.0, 10.0, 3.14, 3.14, 3.14, //
    0.5, 0.5, 0.0, 0.5, 0.5, 0.0, 0.5, 0.5, 0.0, 0.5, 0.5, 0.0, //
    4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0,
];
/// Range of the height samples, m.
pub const HEIGHT_RANGE: f64 = 3.0;

/// Number of reward terms.
pub const NUM_TERMS: usize = 12;
/// Reward terms in order (JC configs/bound_together.py `rewards`).
pub const REWARD_TERMS: [&str; NUM_TERMS] = ["alive", "contact_consistency", "foot_slipping", "foot_clearance", "out_of_bound_action", "knee_contact", "stepping_freq", "com_distance_to_goal_squared", "vertical_distance", "com_yaw", "com_height", "qp_cost"];
/// Reward weights; `qp_cost`'s is [`PerceptiveJumpConfig::qp_cost_weight`] (JC 1e-4).
pub const REWARD_WEIGHTS: [f64; NUM_TERMS - 1] = [0.02, 0.008, 0.032, 0.008, 0.01, 0.064, 0.008, 0.016, 0.016, 0.016, 0.01];
/// Per-step diagnostics.
pub const METRICS: [&str; 6] = ["step_freq_hz", "forward_velocity", "base_height", "jumps", "terrain_level", "travelled"];
/// Height of the landing goal above the terrain under it, m (JC 0.268).
pub const GOAL_HEIGHT: f64 = 0.268;

/// Environment settings; defaults are JC's `bound_together` config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptiveJumpConfig {
    /// Built-in robot.
    pub robot: String,
    /// Stance GRF solver: `closed-form` (training) or `qp` (evaluation).
    pub solver: hilo_control::stance::StanceSolver,
    /// Velocity feedback of the stance legs (eq. 6.8–6.10); off = the *No Feedback* ablation.
    pub velocity_feedback: bool,
    /// Stance joint k_d of the feedback, N·m·s/rad (JC 1).
    pub feedback_kd: f64,
    /// Weight of the `qp_cost` reward (JC 1e-4); 0 = the *No LL Reward* ablation.
    pub qp_cost_weight: f64,
    /// Physics and controller step, s (500 Hz).
    pub control_dt: f64,
    /// Controller steps per policy step (5 → 100 Hz).
    pub policy_every: usize,
    /// Jumps per episode (JC 10).
    pub max_jumps: usize,
    /// Episode time limit, s (JC 20).
    pub episode_seconds: f64,
    /// Distance of the landing goal ahead of the base per jump, m (JC 1).
    pub goal_distance: f64,
    /// Command delay, controller steps (JC 5).
    pub delay_steps: usize,
    /// Swing joint PD (kp, kd) (JC 30, 1).
    pub swing_pd: [f64; 2],
    /// Friction coefficient of the GRF solver (JC 0.6).
    pub grf_mu: f64,
    /// Largest pitch torque of the random perturbation, N·m (JC 4).
    pub pitch_torque: f64,
    /// Rate at which the perturbation is redrawn, Hz (JC 2).
    pub perturbation_rate: f64,
    /// Heightmap bias drawn per episode: largest x shift of the sample points and largest height
    /// offset, m (JC ±0.08, ±0.05).
    pub height_bias: [f64; 2],
    /// Trunk CoM shift along x, m (Table 6.6's shifted dynamics: −0.046).
    pub com_shift_x: f64,
    /// Foot friction scale.
    pub friction_scale: f64,
    /// Scale of the joints' damping and dry friction (0 = the reference's Isaac Gym joints).
    pub joint_dissipation: f64,
    /// Terminate when the base is less than this above the terrain under it, m (JC 0.1).
    pub min_height: f64,
    /// Terminate when the z of the base's up axis falls below this (JC 0.1).
    pub min_upright: f64,
    /// Base height the swing legs plan their landing from: the height above the terrain under
    /// the base (JC's `base_position` z), or, `false`, the world z (hilo until 2026-12-24, kept
    /// for the checkpoints trained with it: a config without the key reads `false`). On stairs
    /// the world z grows with every step and pinned the landing at the reach clamp, so the
    /// policy's z residual did nothing there.
    #[serde(default)]
    pub height_above_terrain: bool,
    /// Terrain grid and curriculum.
    pub terrain: TerrainGrid,
}

impl Default for PerceptiveJumpConfig {
    fn default() -> Self {
        PerceptiveJumpConfig {
            robot: "go1".into(),
            solver: hilo_control::stance::StanceSolver::ClosedForm,
            velocity_feedback: true,
            feedback_kd: 1.0,
            qp_cost_weight: 1e-4,
            control_dt: 0.002,
            policy_every: 5,
            max_jumps: 10,
            episode_seconds: 20.0,
            goal_distance: 1.0,
            delay_steps: 5,
            swing_pd: [30.0, 1.0],
            grf_mu: 0.6,
            pitch_torque: 4.0,
            perturbation_rate: 2.0,
            height_bias: [0.08, 0.05],
            com_shift_x: 0.0,
            friction_scale: 1.0,
            joint_dissipation: 0.0,
            min_height: 0.1,
            min_upright: 0.1,
            height_above_terrain: true,
            terrain: TerrainGrid::default(),
        }
    }
}

/// Keys of `[task]` for `hilo config perceptive-jumping`.
pub const CONFIG_DOCS: &[(&str, &str)] = &[
    ("robot", "built-in robot (JC: go1)"),
    ("solver", "stance GRF solver: closed-form (training) or qp (evaluation)"),
    ("velocity_feedback", "stance velocity feedback, eq. 6.8-6.10 (false = the No Feedback ablation)"),
    ("feedback_kd", "stance joint kd of the feedback, N m s/rad (JC 1)"),
    ("qp_cost_weight", "weight of the qp_cost reward (JC 1e-4; 0 = the No LL Reward ablation)"),
    ("control_dt", "physics and controller step, s (JC 0.002)"),
    ("policy_every", "controller steps per policy step (JC 5 = 100 Hz)"),
    ("max_jumps", "jumps per episode (JC 10)"),
    ("episode_seconds", "episode time limit, s (JC 20)"),
    ("goal_distance", "landing goal ahead of the base per jump, m (JC 1)"),
    ("delay_steps", "command delay, controller steps (JC 5 = 10 ms)"),
    ("swing_pd", "swing joint PD (kp, kd) (JC 30, 1)"),
    ("grf_mu", "friction coefficient of the GRF solver (JC 0.6)"),
    ("pitch_torque", "largest random pitch torque on the trunk, N m (JC 4)"),
    ("perturbation_rate", "rate at which the pitch torque is redrawn, Hz (JC 2)"),
    ("height_bias", "heightmap bias per episode: largest x shift and height offset, m (JC 0.08, 0.05)"),
    ("com_shift_x", "trunk CoM shift along x, m (Table 6.6 shifted: -0.046)"),
    ("friction_scale", "foot friction scale"),
    ("joint_dissipation", "scale of the joints' damping and dry friction (0 = the reference's Isaac Gym joints)"),
    ("min_height", "terminate below this height above the terrain, m (JC 0.1)"),
    ("min_upright", "terminate when the z of the base's up axis falls below this (JC 0.1)"),
    ("height_above_terrain", "swing landing planned from the base height above the terrain under it (JC; true) or from the world z (false: checkpoints before 2026-12-24)"),
];

impl PerceptiveJumpConfig {
    /// Policy steps of the time limit.
    pub fn max_policy_steps(&self) -> usize {
        (self.episode_seconds / (self.control_dt * self.policy_every as f64)).round() as usize
    }

    /// Checks the numbers; errors name the key.
    pub fn validate(&self) -> Result<(), TaskError> {
        let bad = |k: &str, why: String| Err(TaskError::Invalid(format!("task.{k} {why}")));
        if !(self.control_dt > 0.0 && self.control_dt <= 0.005) {
            return bad("control_dt", format!("{} is outside (0, 0.005] s", self.control_dt));
        }
        if self.policy_every == 0 || self.max_jumps == 0 || !(self.episode_seconds > 0.0 && self.episode_seconds < 3600.0) {
            return bad("policy_every/max_jumps/episode_seconds", "must be positive (episode under an hour)".into());
        }
        if self.solver == hilo_control::stance::StanceSolver::Mpc {
            return bad("solver", "mpc: perceptive jumping runs closed-form or qp".into());
        }
        let within = |k: &str, v: f64, lo: f64, hi: f64| if v >= lo && v <= hi { Ok(()) } else { bad(k, format!("{v} is outside [{lo}, {hi}]")) };
        within("feedback_kd", self.feedback_kd, 0.0, 20.0)?;
        within("qp_cost_weight", self.qp_cost_weight, 0.0, 1.0)?;
        within("goal_distance", self.goal_distance, 0.05, 3.0)?;
        within("grf_mu", self.grf_mu, 0.05, 2.0)?;
        within("pitch_torque", self.pitch_torque, 0.0, 50.0)?;
        within("perturbation_rate", self.perturbation_rate, 0.01, 100.0)?;
        within("height_bias[0]", self.height_bias[0], 0.0, 0.5)?;
        within("height_bias[1]", self.height_bias[1], 0.0, 0.5)?;
        within("com_shift_x", self.com_shift_x, -0.2, 0.2)?;
        within("friction_scale", self.friction_scale, 0.05, 5.0)?;
        within("min_height", self.min_height, 0.0, 0.3)?;
        within("min_upright", self.min_upright, -1.0, 1.0)?;
        crate::joints::check_dissipation("joint_dissipation", self.joint_dissipation)?;
        self.terrain.validate()
    }
}

/// A decoded action (JC `_split_action` and the clipping of `step`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PerceptiveCommand {
    /// Stepping frequency, Hz.
    pub frequency: f64,
    /// Desired (v_x, v_y, v_z) in the yaw frame before clipping to the measured velocity ± 1, m/s.
    pub velocity: [f64; 3],
    /// Desired (roll rate, pitch rate, yaw rate), rad/s.
    pub rates: [f64; 3],
    /// Desired roll, pitch, rad.
    pub roll_pitch: [f64; 2],
    /// Swing residuals per leg (FR, FL, RR, RL) in the yaw frame, m: the front pair's and the
    /// rear pair's, y mirrored on the left legs.
    pub residuals: [[f64; 3]; 4],
    /// Σ over channels of (excess / (hi − lo))² before clipping.
    pub out_of_bound: f64,
}

/// Decodes a normalised policy output (x = lo + (a + 1)/2 (hi − lo), clipped to the bounds).
pub fn decode_action(a: &[f32]) -> PerceptiveCommand {
    let mut c = [0.0; ACT_DIM];
    let oob = crate::cajun::decode_clipped(a, &ACTION_LOW, &ACTION_HIGH, &mut c);
    let front = [c[10], c[11], c[12]];
    let rear = [c[13], c[14], c[15]];
    let flip = |v: [f64; 3]| [v[0], -v[1], v[2]];
    PerceptiveCommand { frequency: c[0], velocity: [c[2], c[3], c[4]], rates: [c[7], c[8], c[9]], roll_pitch: [c[5], c[6]], residuals: [front, flip(front), rear, flip(rear)], out_of_bound: oob }
}

/// Raw (unnormalised) observation quantities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObsInputs {
    /// Goal − base in the yaw frame (x, y), m.
    pub goal_local: [f64; 2],
    /// Planned contacts.
    pub desired_contact: [bool; 4],
    /// Per-leg phase within its cycle, [0, 1).
    pub leg_phase: [f64; 4],
    /// Base pitch, rad.
    pub pitch: f64,
    /// Base velocity in the yaw frame (x, z used), m/s.
    pub velocity: [f64; 3],
    /// Base angular velocity in the yaw frame (y used), rad/s.
    pub omega: [f64; 3],
    /// Feet relative to the base in the gravity-aligned (yaw) frame, m.
    pub feet: [[f64; 3]; 4],
}

/// The normalised 71-dim observation 2 (x − lo)/(hi − lo) − 1 (not clipped): task block, robot
/// block, then `heights` (terrain height − base height at the samples, m) over ±3 m.
pub fn observation(o: &ObsInputs, heights: &[f64; NUM_HEIGHTS], out: &mut [f32]) {
    let mut x = [0.0; TASK_DIM + ROBOT_DIM];
    x[0] = o.goal_local[0];
    x[1] = o.goal_local[1];
    for l in 0..4 {
        x[2 + l] = if o.desired_contact[l] { 1.0 } else { 0.0 };
        x[6 + l] = o.leg_phase[l];
    }
    // base height, roll, cos/sin of the yaw error, v_y, ω_x, ω_z and the foot velocities read
    // 0 (JC multiplies them by 0)
    x[12] = o.pitch;
    x[15] = o.velocity[0];
    x[17] = o.velocity[2];
    x[19] = o.omega[1];
    for l in 0..4 {
        for k in 0..3 {
            x[21 + 3 * l + k] = o.feet[l][k];
        }
    }
    for k in 0..x.len() {
        out[k] = (2.0 * (x[k] - OBS_LOW[k]) / (OBS_HIGH[k] - OBS_LOW[k]) - 1.0) as f32;
    }
    for (k, h) in heights.iter().enumerate() {
        out[TASK_DIM + ROBOT_DIM + k] = (h / HEIGHT_RANGE) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_decoding_mirrors_the_left_residuals_and_measures_excess() {
        let mut a = [0.0f32; ACT_DIM];
        a[0] = 1.0; // f at its top
        a[10] = 1.0; // front x at +0.2
        a[11] = 1.0; // front y at +0.07
        a[15] = 3.0; // rear z two ranges above: clipped, excess 1 range
        let c = decode_action(&a);
        assert!((c.frequency - 3.999).abs() < 1e-12);
        assert_eq!(c.residuals[0][1], 0.07);
        assert_eq!(c.residuals[1][1], -0.07);
        assert_eq!(c.residuals[0][0], 0.2);
        assert_eq!(c.residuals[3][2], 0.4);
        assert!((c.out_of_bound - 1.0).abs() < 1e-12, "{}", c.out_of_bound);
        let mid = decode_action(&[0.0; ACT_DIM]);
        assert_eq!(mid.velocity, [0.0; 3]);
        assert!((mid.rates[1]).abs() < 1e-12 && mid.out_of_bound == 0.0);
    }

    #[test]
    fn observation_has_71_entries_in_jc_order() {
        let o = ObsInputs { goal_local: [1.0, 0.0], desired_contact: [true, true, false, false], leg_phase: [0.25; 4], pitch: 0.0, velocity: [2.0, 0.0, 0.0], omega: [0.0; 3], feet: [[0.0, 0.0, -0.2]; 4] };
        let mut out = [9.0f32; OBS_DIM];
        observation(&o, &[-0.3; NUM_HEIGHTS], &mut out);
        assert_eq!(OBS_DIM, 71);
        assert_eq!(out[0], 0.5); // 1 m of ±2
        assert_eq!(out[2], 1.0); // desired contact FR
        assert_eq!(out[4], -1.0);
        assert_eq!(out[15], 0.5); // v_x 2 of ±4
        assert_eq!(out[10], -1.0); // base height reads 0 of [0, 0.6]
        assert_eq!(out[23], 0.0); // FR foot z −0.2 of [−0.4, 0]
        assert!((out[41] + 0.1).abs() < 1e-7); // first height −0.3 of ±3
        assert!(out.iter().all(|x| *x != 9.0));
    }
}
