//! The velocity-tracking config: defaults from legged_gym (`legged_robot_config.py`, A1
//! overrides) unless a doc says otherwise.

use crate::core::{CoreConfig, PushConfig, TerrainCurriculum};
use crate::error::TaskError;
use crate::task::TaskConfig;
use hilo_sim::RandomizationRanges;
use serde::{Deserialize, Serialize};

/// Command ranges (uniform), resampled every `resample_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CommandRanges {
    /// Forward velocity, m/s.
    pub lin_vel_x: [f64; 2],
    /// Lateral velocity, m/s.
    pub lin_vel_y: [f64; 2],
    /// Yaw rate, rad/s.
    pub yaw_rate: [f64; 2],
    /// Seconds between resamples.
    pub resample_s: f64,
    /// Planar commands with a norm below this become 0 (standing), m/s.
    pub zero_below: f64,
}

impl Default for CommandRanges {
    fn default() -> Self {
        // legged_gym: ±1 m/s, ±1 m/s, ±1 rad/s, 10 s, 0.2 m/s; forward extended to 1.5 m/s so
        // that the 1 m/s evaluation command is inside the range, lateral halved for the Go1.
        CommandRanges { lin_vel_x: [-1.0, 1.5], lin_vel_y: [-0.5, 0.5], yaw_rate: [-1.0, 1.0], resample_s: 10.0, zero_below: 0.2 }
    }
}

/// Uniform observation noise half-widths in physical units (legged_gym `noise_scales`, level 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObsNoise {
    /// Add noise to the policy observation (the critic's is always clean).
    pub enabled: bool,
    /// Base linear velocity, m/s.
    pub lin_vel: f64,
    /// Base angular velocity, rad/s.
    pub ang_vel: f64,
    /// Projected gravity (unit vector).
    pub gravity: f64,
    /// Joint angles, rad.
    pub joint_pos: f64,
    /// Joint rates, rad/s.
    pub joint_vel: f64,
}

impl Default for ObsNoise {
    fn default() -> Self {
        ObsNoise { enabled: true, lin_vel: 0.1, ang_vel: 0.2, gravity: 0.05, joint_pos: 0.01, joint_vel: 1.5 }
    }
}

/// Reward weights (each term is weight × value × policy dt).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardWeights {
    /// exp(−|v_cmd − v|² / σ), planar, base axes.
    pub tracking_lin_vel: f64,
    /// exp(−(ω_cmd − ω_z)² / σ).
    pub tracking_ang_vel: f64,
    /// v_z².
    pub lin_vel_z: f64,
    /// ω_x² + ω_y².
    pub ang_vel_xy: f64,
    /// |projected gravity_xy|² (0 in legged_gym's base config).
    pub orientation: f64,
    /// Σ τ² (A1 override −2e-4).
    pub torques: f64,
    /// Σ q̈² (finite difference over the policy step).
    pub dof_acc: f64,
    /// Σ (a − a_prev)².
    pub action_rate: f64,
    /// Σ distance outside the soft joint limits (A1 override −10).
    pub dof_pos_limits: f64,
    /// Number of legs with a thigh/calf/knee contact.
    pub collision: f64,
    /// Σ (air time − 0.5 s) at touchdown, when the planar command exceeds 0.1 m/s.
    pub feet_air_time: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights { tracking_lin_vel: 1.0, tracking_ang_vel: 0.5, lin_vel_z: -2.0, ang_vel_xy: -0.05, orientation: 0.0, torques: -2e-4, dof_acc: -2.5e-7, action_rate: -0.01, dof_pos_limits: -10.0, collision: -1.0, feet_air_time: 1.0 }
    }
}

/// Velocity-tracking settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VelocityConfig {
    /// Robot, timing (sim 5 ms × 4 = 50 Hz policy), randomisation, pushes.
    pub core: CoreConfig,
    /// Episode length, s.
    pub episode_s: f64,
    /// Joint target = `default_pose` + `action_scale` × action, rad.
    pub action_scale: f64,
    /// Joint angles the actions are offsets from, rad (model joint order FR, FL, RR, RL ×
    /// hip, thigh, calf; empty = the model's standing pose). Default legged_gym's A1 pose: hips
    /// ±0.1 (outwards), thighs 0.8 front / 1.0 rear, calves −1.5 — more upright than hilo's
    /// [0, 0.9, −1.8], which with kp 20 sags to a 0.226 m base height (measured).
    pub default_pose: Vec<f64>,
    /// Joint PD stiffness, N·m/rad (MuJoCo Playground's Go1 35; legged_gym's A1 20 lets the
    /// Go1 sag to a 0.21–0.25 m base height and, measured, it learned to kneel).
    pub kp: f64,
    /// Uniform noise half-width of the height scan, m (legged_gym 0.1).
    pub height_noise: f64,
    /// Joint PD damping, N·m·s/rad.
    pub kd: f64,
    /// σ of the tracking rewards, (m/s)².
    pub tracking_sigma: f64,
    /// Soft joint limits as a fraction of the half range.
    pub soft_joint_limit: f64,
    /// Terminate when the z of the base's up axis falls below this.
    pub min_upright: f64,
    /// Terminate on any limb (knee, calf, thigh) contact, not only on trunk contact (legged_gym
    /// ends only on base contact and penalises limbs; measured here, a Go1 under that rule
    /// learned to kneel within 100 iterations, see docs/velocity_tracking.md).
    pub terminate_on_limb_contact: bool,
    /// Terrain curriculum (off: flat ground).
    pub terrain: TerrainCurriculum,
    /// Add a 17 × 11 height scan around the base (x ±0.8 m, y ±0.5 m, 0.1 m; legged_gym rough)
    /// to the observation: 48 + 187 numbers.
    pub height_scan: bool,
    /// Clip each step's total reward at 0 (logged as the term `clip_to_positive`).
    pub only_positive_rewards: bool,
    /// Commands.
    pub commands: CommandRanges,
    /// Observation noise.
    pub noise: ObsNoise,
    /// Reward weights.
    pub rewards: RewardWeights,
}

impl Default for VelocityConfig {
    fn default() -> Self {
        let core = CoreConfig {
            robot: "go1".into(),
            sim_dt: 0.005,
            control_every: 1,
            policy_every: 4,
            // legged_gym: friction 0.5–1.25 (× hilo's 0.8 base), added base mass −1..1 kg
            // (hilo's payload is ≥ 0: 0..1 kg), pushes every 15 s up to 1 m/s
            randomization: RandomizationRanges { friction_scale: [0.625, 1.5625], payload_mass: [0.0, 1.0], ..RandomizationRanges::default() },
            push: PushConfig { interval_s: 15.0, max_velocity: 1.0 },
            ..CoreConfig::default()
        };
        let default_pose = vec![-0.1, 0.8, -1.5, 0.1, 0.8, -1.5, -0.1, 1.0, -1.5, 0.1, 1.0, -1.5];
        VelocityConfig { core, episode_s: 20.0, action_scale: 0.25, default_pose, kp: 35.0, height_noise: 0.1, kd: 0.5, tracking_sigma: 0.25, soft_joint_limit: 0.9, min_upright: 0.3, terminate_on_limb_contact: true, terrain: TerrainCurriculum::default(), height_scan: false, only_positive_rewards: true, commands: CommandRanges::default(), noise: ObsNoise::default(), rewards: RewardWeights::default() }
    }
}

impl TaskConfig for VelocityConfig {
    fn validate(&self) -> Result<(), TaskError> {
        self.core.validate()?;
        let bad = |k: &str, why: String| Err(TaskError::Invalid(format!("{k} {why}")));
        let range = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[0] <= r[1] && r[0].abs() <= 5.0 && r[1].abs() <= 5.0;
        for (k, r) in [("commands.lin_vel_x", self.commands.lin_vel_x), ("commands.lin_vel_y", self.commands.lin_vel_y), ("commands.yaw_rate", self.commands.yaw_rate)] {
            if !range(r) {
                return bad(k, format!("{r:?} must be [lo, hi] with lo <= hi within ±5"));
            }
        }
        let checks: [(&str, f64, f64, f64); 8] = [
            ("episode_s", self.episode_s, 0.1, 3600.0),
            ("action_scale", self.action_scale, 0.0, 2.0),
            ("kp", self.kp, 0.0, 500.0),
            ("kd", self.kd, 0.0, 50.0),
            ("tracking_sigma", self.tracking_sigma, 1e-4, 10.0),
            ("soft_joint_limit", self.soft_joint_limit, 0.1, 1.0),
            ("min_upright", self.min_upright, -1.0, 1.0),
            ("commands.resample_s", self.commands.resample_s, 0.02, 3600.0),
        ];
        for (k, x, lo, hi) in checks {
            if !(x >= lo && x <= hi) {
                return bad(k, format!("{x} is outside [{lo}, {hi}]"));
            }
        }
        self.terrain.validate("terrain")?;
        if !(self.default_pose.is_empty() || self.default_pose.len() == 12) || self.default_pose.iter().any(|x| !(x.abs() <= 4.0)) {
            return bad("default_pose", format!("has {} entries: give 12 joint angles within ±4 rad, or none for the model's pose", self.default_pose.len()));
        }
        let w = &self.rewards;
        if [w.tracking_lin_vel, w.tracking_ang_vel, w.lin_vel_z, w.ang_vel_xy, w.orientation, w.torques, w.dof_acc, w.action_rate, w.dof_pos_limits, w.collision, w.feet_air_time].iter().any(|x| !x.is_finite()) {
            return bad("rewards", "weights must be finite".into());
        }
        Ok(())
    }

    fn docs() -> &'static [(&'static str, &'static str)] {
        DOCS
    }
}

/// Field docs printed by `hilo config velocity-tracking`.
const DOCS: &[(&str, &str)] = &[
    ("episode_s", "episode length, s (legged_gym 20)"),
    ("action_scale", "joint target = default_pose + action_scale * action, rad (legged_gym 0.25)"),
    ("default_pose", "joint angles the actions are offsets from, rad, FR FL RR RL x (hip, thigh, calf); [] = the model's (legged_gym A1 pose)"),
    ("kp", "joint PD stiffness, N·m/rad (MuJoCo Playground Go1 35; legged_gym A1 20)"),
    ("kd", "joint PD damping, N·m·s/rad (legged_gym A1 0.5)"),
    ("tracking_sigma", "sigma of the exp tracking rewards, (m/s)^2 (legged_gym 0.25)"),
    ("soft_joint_limit", "soft joint limits as a fraction of the half range (legged_gym 0.9)"),
    ("min_upright", "terminate when the z of the base's up axis falls below this"),
    ("terminate_on_limb_contact", "end the episode on a knee/calf contact too (legged_gym: base contact only)"),
    ("terrain", "terrain curriculum: per-env type (column) and level (row); promote when the robot walks > 4 m in an episode, demote below half the commanded distance (legged_gym)"),
    ("height_scan", "add a 17 x 11 height scan (x ±0.8, y ±0.5 m) to the observation (48 + 187)"),
    ("height_noise", "uniform noise half-width of the height scan, m (legged_gym 0.1)"),
    ("only_positive_rewards", "clip each step's total reward at 0, logged as the term clip_to_positive (legged_gym true)"),
    ("commands", "commands, uniform in [lo, hi], resampled every resample_s"),
    ("commands.lin_vel_x", "forward velocity range, m/s (legged_gym ±1; extended to 1.5)"),
    ("commands.lin_vel_y", "lateral velocity range, m/s"),
    ("commands.yaw_rate", "yaw rate range, rad/s"),
    ("commands.resample_s", "seconds between command resamples (legged_gym 10)"),
    ("commands.zero_below", "planar commands with a smaller norm become 0, m/s (legged_gym 0.2)"),
    ("noise", "uniform observation noise half-widths (legged_gym noise_scales, level 1)"),
    ("noise.enabled", "noise on the policy observation (the critic's is clean)"),
    ("noise.lin_vel", "base linear velocity, m/s"),
    ("noise.ang_vel", "base angular velocity, rad/s"),
    ("noise.gravity", "projected gravity"),
    ("noise.joint_pos", "joint angles, rad"),
    ("noise.joint_vel", "joint rates, rad/s"),
    ("rewards", "reward weights; every term is weight * value * policy dt (legged_gym scales)"),
    ("rewards.tracking_lin_vel", "exp(-|v_cmd - v|^2 / sigma), planar"),
    ("rewards.tracking_ang_vel", "exp(-(w_cmd - w_z)^2 / sigma)"),
    ("rewards.lin_vel_z", "v_z^2"),
    ("rewards.ang_vel_xy", "w_x^2 + w_y^2"),
    ("rewards.orientation", "|projected gravity_xy|^2"),
    ("rewards.torques", "sum tau^2"),
    ("rewards.dof_acc", "sum qdd^2"),
    ("rewards.action_rate", "sum (a - a_prev)^2"),
    ("rewards.dof_pos_limits", "sum of distances outside the soft joint limits"),
    ("rewards.collision", "legs with a thigh/calf contact"),
    ("rewards.feet_air_time", "sum (air time - 0.5 s) at touchdown while commanded to move"),
];
