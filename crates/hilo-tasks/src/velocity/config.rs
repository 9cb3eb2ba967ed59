//! The velocity-tracking config: legged_gym's numbers (`legged_robot_config.py`, A1 overrides)
//! unless a field doc names another source. Each field's default, doc and range sit together
//! ([`crate::config_struct!`]); `hilo config velocity-tracking` prints them.

use crate::config_struct::prefixed;
use crate::core::{CommandRanges, CoreConfig, PushConfig, TerrainCurriculum, CORE_DOCS, CURRICULUM_DOCS};
use crate::error::TaskError;
use crate::task::TaskConfig;
use hilo_sim::RandomizationRanges;

crate::config_struct! {
    /// Uniform observation noise half-widths in physical units (legged_gym `noise_scales`,
    /// noise level 1).
    pub struct ObsNoise {
        /// Noise on the policy observation (the critic's is always clean).
        pub enabled: bool = true;
        /// Base linear velocity, m/s.
        pub lin_vel: f64 = 0.1, range 0.0..=10.0;
        /// Base angular velocity, rad/s.
        pub ang_vel: f64 = 0.2, range 0.0..=10.0;
        /// Projected gravity (unit vector).
        pub gravity: f64 = 0.05, range 0.0..=1.0;
        /// Joint angles, rad.
        pub joint_pos: f64 = 0.01, range 0.0..=1.0;
        /// Joint rates, rad/s.
        pub joint_vel: f64 = 1.5, range 0.0..=50.0;
    }
}

crate::config_struct! {
    /// Reward weights (legged_gym scales, A1 overrides); every term is weight × value × policy dt.
    pub struct RewardWeights {
        /// exp(−|v_cmd − v|² / σ), planar, base axes.
        pub tracking_lin_vel: f64 = 1.0, range -1e3..=1e3;
        /// exp(−(ω_cmd − ω_z)² / σ).
        pub tracking_ang_vel: f64 = 0.5, range -1e3..=1e3;
        /// v_z².
        pub lin_vel_z: f64 = -2.0, range -1e3..=1e3;
        /// ω_x² + ω_y².
        pub ang_vel_xy: f64 = -0.05, range -1e3..=1e3;
        /// |projected gravity_xy|² (0 in legged_gym's base config).
        pub orientation: f64 = 0.0, range -1e3..=1e3;
        /// Σ τ² (A1 −2e-4).
        pub torques: f64 = -2e-4, range -1e3..=1e3;
        /// Σ q̈², finite difference over the policy step.
        pub dof_acc: f64 = -2.5e-7, range -1e3..=1e3;
        /// Σ (a − a_prev)².
        pub action_rate: f64 = -0.01, range -1e3..=1e3;
        /// Σ distance outside the soft joint limits (A1 −10).
        pub dof_pos_limits: f64 = -10.0, range -1e3..=1e3;
        /// Legs with a thigh/calf/knee contact.
        pub collision: f64 = -1.0, range -1e3..=1e3;
        /// Σ (air time − 0.5 s) at touchdown while the planar command exceeds 0.1 m/s.
        pub feet_air_time: f64 = 1.0, range -1e3..=1e3;
    }
}

fn core_default() -> CoreConfig {
    CoreConfig {
        robot: "go1".into(),
        sim_dt: 0.005,
        control_every: 1,
        policy_every: 4,
        // legged_gym: friction 0.5–1.25 (× hilo's 0.8 base), added base mass −1..1 kg (hilo's
        // payload is ≥ 0: 0..1 kg), pushes every 15 s up to 1 m/s
        randomization: RandomizationRanges { friction_scale: [0.625, 1.5625], payload_mass: [0.0, 1.0], ..RandomizationRanges::default() },
        push: PushConfig { interval_s: 15.0, max_velocity: 1.0 },
        ..CoreConfig::default()
    }
}

crate::config_struct! {
    /// Velocity-tracking settings.
    pub struct VelocityConfig {
        /// Robot, timing (physics 5 ms × 4 = 50 Hz policy), randomisation, pushes.
        pub core: CoreConfig = core_default();
        /// Episode length, s (legged_gym 20).
        pub episode_s: f64 = 20.0, range 0.1..=3600.0;
        /// Joint target = default_pose + action_scale × action, rad (legged_gym 0.25).
        pub action_scale: f64 = 0.25, range 0.0..=2.0;
        /// Joint angles the actions are offsets from, rad, FR FL RR RL × (hip, thigh, calf);
        /// [] = the model's pose. Default legged_gym's A1 pose, more upright than hilo's
        /// [0, 0.9, −1.8].
        pub default_pose: Vec<f64> = vec![-0.1, 0.8, -1.5, 0.1, 0.8, -1.5, -0.1, 1.0, -1.5, 0.1, 1.0, -1.5];
        /// Joint PD stiffness, N·m/rad (MuJoCo Playground's Go1 35; legged_gym's A1 20 lets the
        /// Go1 sag to 0.21–0.25 m and, measured, learn to kneel).
        pub kp: f64 = 35.0, range 0.0..=500.0;
        /// Joint PD damping, N·m·s/rad (legged_gym 0.5).
        pub kd: f64 = 0.5, range 0.0..=50.0;
        /// σ of the exponential tracking rewards, (m/s)² (legged_gym 0.25).
        pub tracking_sigma: f64 = 0.25, range 1e-4..=10.0;
        /// Soft joint limits as a fraction of the half range (legged_gym 0.9).
        pub soft_joint_limit: f64 = 0.9, range 0.1..=1.0;
        /// Terminate when the z of the base's up axis falls below this.
        pub min_upright: f64 = 0.3, range -1.0..=1.0;
        /// End the episode on a knee/calf contact too (legged_gym: base contact only; measured
        /// here, the Go1 learned to kneel under that rule).
        pub terminate_on_limb_contact: bool = true;
        /// Terrain curriculum (off: flat ground).
        pub terrain: TerrainCurriculum = TerrainCurriculum::default();
        /// Add the 17 × 11 height scan (x ±0.8 m, y ±0.5 m) to the observation (48 + 187).
        pub height_scan: bool = false;
        /// Uniform noise half-width of the height scan, m (legged_gym 0.1).
        pub height_noise: f64 = 0.1, range 0.0..=1.0;
        /// Clip each step's total reward at 0, logged as the term clip_to_positive (legged_gym
        /// only_positive_rewards).
        pub only_positive_rewards: bool = true;
        /// Commands.
        pub commands: CommandRanges = CommandRanges::default();
        /// Observation noise.
        pub noise: ObsNoise = ObsNoise::default();
        /// Reward weights.
        pub rewards: RewardWeights = RewardWeights::default();
    }
}

impl TaskConfig for VelocityConfig {
    fn validate(&self) -> Result<(), TaskError> {
        self.core.validate()?;
        self.terrain.validate("terrain")?;
        self.check_ranges("")?;
        self.commands.validate("commands")?;
        self.noise.check_ranges("noise")?;
        self.rewards.check_ranges("rewards")?;
        if !(self.default_pose.is_empty() || self.default_pose.len() == 12) || self.default_pose.iter().any(|x| x.is_nan() || x.abs() > 4.0) {
            return Err(TaskError::Invalid(format!("default_pose has {} entries: give 12 joint angles within ±4 rad, or none for the model's pose", self.default_pose.len())));
        }
        Ok(())
    }

    fn docs() -> Vec<(String, String)> {
        let mut d = prefixed("", Self::FIELD_DOCS);
        for (p, docs) in [("commands", CommandRanges::FIELD_DOCS), ("noise", ObsNoise::FIELD_DOCS), ("rewards", RewardWeights::FIELD_DOCS), ("terrain", CURRICULUM_DOCS), ("", CORE_DOCS)] {
            d.extend(prefixed(p, docs));
        }
        d
    }
}
