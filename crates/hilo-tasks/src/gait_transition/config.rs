//! The gait-transition config (`[task]` of `hilo config gait-transition`): fast_and_efficient's
//! timing, reward and fall limits (facts §4 "Ch.3 GaitChangeEnv") unless a field doc names
//! another source. Each field's default, doc and range sit together ([`crate::config_struct!`]).

use crate::config_struct::prefixed;
use crate::error::TaskError;
use crate::task::TaskConfig;
use hilo_model::Model;

/// r / k² of the A1 motor at the motor side (thesis eq. 3.19), W/(N·m)².
pub const A1_MOTOR_R_OVER_K2: f64 = 25.0;

crate::config_struct! {
    /// The desired forward speed over an episode: linear ramp from 0 to `max_speed` over
    /// `ramp_seconds`, then hold.
    pub struct SpeedProfile {
        /// Top speed, m/s.
        pub max_speed: f64 = 2.5, range 0.0..=5.0;
        /// Ramp duration, s (15 s in the reference code, so that every speed bin gets the same
        /// training time; 2.5 s is the thesis text's 1 m/s²).
        pub ramp_seconds: f64 = 15.0, range 0.0..=3600.0;
    }
}

impl SpeedProfile {
    /// Desired speed at time `t`, m/s.
    pub fn at(&self, t: f64) -> f64 {
        if self.ramp_seconds <= 0.0 {
            return self.max_speed;
        }
        self.max_speed * (t / self.ramp_seconds).clamp(0.0, 1.0)
    }
}

crate::config_struct! {
    /// Environment settings. Defaults: A1, thesis observation, FE timing and reward.
    pub struct GaitTransitionConfig {
        /// Built-in robot ("a1" as in the thesis, or "go1").
        pub robot: String = "a1".into();
        /// What the policy commands: `hierarchical` (a gait for the convex MPC, the thesis's
        /// framework), or the non-hierarchical baselines of thesis §3.4.4, `e2e` (joint targets)
        /// and `pmtg` (a trot trajectory generator modulated by the policy, plus joint
        /// residuals); the baselines also observe IMU and joint angles (docs/gait_transition.md).
        pub architecture: super::Architecture = super::Architecture::Hierarchical;
        /// Extended observation (IMU, joint angles, gait phases).
        pub extended_obs: bool = false;
        /// Physics step, s (1 or 2 ms).
        pub sim_dt: f64 = 0.002, range 0.0001..=0.002;
        /// Controller period, s (2 ms, thesis eq. 3.1), a multiple of `sim_dt`.
        pub control_dt: f64 = 0.002, range 0.0001..=0.02;
        /// Controller steps per policy step (25 → 20 Hz).
        pub policy_every: usize = 25, range 1..=1000;
        /// Policy steps per episode (400 × 50 ms = 20 s).
        pub episode_steps: usize = 400, range 1..=100000;
        /// Desired speed profile.
        pub profile: SpeedProfile = SpeedProfile::default();
        /// Survival bonus c per controller step.
        pub alive: f64 = 3.0, range -1e3..=1e3;
        /// Speed-penalty weight w_v.
        pub w_speed: f64 = 1.0, range 0.0..=1e3;
        /// Energy-penalty weight w_e.
        pub w_energy: f64 = 0.37, range 0.0..=1e3;
        /// Heat coefficient α of eq. 3.20 (unset: 0.3 for A1, 25 / gear² for other robots).
        pub alpha: Option<f64> = None;
        /// Mass m in the energy penalty and the CoT, kg (unset: 15 kg for A1 as in the thesis,
        /// the model's mass otherwise).
        pub reward_mass: Option<f64> = None;
        /// Floor of v̄ in the relative-error and CoT denominators, m/s (FE 0.3).
        pub min_speed: f64 = 0.3, range 0.01..=5.0;
        /// Fall when the base is at most this high, m (FE 0.18).
        pub fall_height: f64 = 0.18, range 0.0..=1.0;
        /// Fall when `R[2,2]` (cosine of the tilt) is at most this (FE 0.85).
        pub fall_upright: f64 = 0.85, range -1.0..=1.0;
        /// IMU sensor noise in the simulator (MIT simulator magnitudes).
        pub noise: bool = false;
        /// Controller uses the simulator's true base velocity (off: Kalman filter, as the thesis).
        pub use_truth: bool = false;
        /// Scale of the robot's joint damping and dry friction in the simulator (0, the default
        /// = the reference's PyBullet URDF joints, which have neither; 1 = hilo's model as
        /// built, whose damping roughly triples every gait's CoT through the α τ² heat;
        /// docs/gait_transition.md).
        pub joint_dissipation: f64 = 0.0, range 0.0..=1.0;
        /// ES policies start from the slow-trot action prior (`prior_action`); off: the
        /// reference's zero output (f = 2 Hz, swing 0.5, all offsets 0: a pronk, which falls
        /// within ~1.6 s).
        pub trot_prior: bool = true;
        /// Weight of the lateral velocity v_y in the MPC's state cost (unset: hilo's tuned 30;
        /// FE 0.1). Three-leg support shares the load only when the body may sway sideways:
        /// at 0.01 the walk's least-loaded stance foot carries 0.44–0.52 of the most-loaded
        /// one's force, at 30 0.17–0.29 (docs/decisions.md, `examples/gait_energy.rs`).
        pub mpc_lateral_velocity_weight: Option<f64> = None;
        /// Swing apex above the higher of lift-off and landing, m (unset: hilo's tuned 0.06).
        pub swing_clearance: Option<f64> = None;
        /// Factor on every reward term as the learner sees it (1: the thesis's returns, max
        /// 30 000 per episode; PPO trains better near 1/75, which makes a policy step's
        /// reward O(1)). Evaluation reports the unscaled terms.
        pub reward_scale: f64 = 1.0, range 1e-6..=1e3;
    }
}

impl GaitTransitionConfig {
    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        match self.architecture {
            super::Architecture::Hierarchical if self.extended_obs => super::OBS_DIM_EXTENDED,
            super::Architecture::Hierarchical => super::OBS_DIM,
            super::Architecture::E2e => super::OBS_DIM + 6 + 12,
            super::Architecture::Pmtg => super::OBS_DIM + 6 + 12 + 2,
        }
    }

    /// Action width.
    pub fn act_dim(&self) -> usize {
        self.architecture.act_dim()
    }

    /// Episode length in seconds.
    pub fn episode_seconds(&self) -> f64 {
        self.episode_steps as f64 * self.policy_every as f64 * self.control_dt
    }

    /// α of eq. 3.20 for `model`.
    pub fn alpha_for(&self, model: &Model) -> f64 {
        if let Some(a) = self.alpha {
            return a;
        }
        if model.name.eq_ignore_ascii_case("a1") {
            return 0.3;
        }
        let g = model.joints.first().map(|j| j.motor.gear_ratio).unwrap_or(1.0);
        super::heat_coefficient(A1_MOTOR_R_OVER_K2, g)
    }

    /// Mass of the energy penalty for `model`, kg.
    pub fn mass_for(&self, model: &Model) -> f64 {
        self.reward_mass.unwrap_or(if model.name.eq_ignore_ascii_case("a1") { 15.0 } else { model.total_mass() })
    }
}

impl TaskConfig for GaitTransitionConfig {
    fn validate(&self) -> Result<(), TaskError> {
        self.check_ranges("")?;
        self.profile.check_ranges("profile")?;
        hilo_model::robots::by_name(&self.robot)?;
        let sub = (self.control_dt / self.sim_dt).round();
        if sub < 1.0 || (sub * self.sim_dt - self.control_dt).abs() > 1e-9 {
            return Err(TaskError::Invalid(format!("control_dt {} is not a multiple of sim_dt {}", self.control_dt, self.sim_dt)));
        }
        if self.architecture.is_flat() && self.extended_obs {
            return Err(TaskError::Invalid(format!("extended_obs applies to the hierarchical architecture only; {} always observes IMU and joint angles", self.architecture.name())));
        }
        if let Some(w) = self.mpc_lateral_velocity_weight.filter(|w| !(w.is_finite() && (0.0..=1e4).contains(w))) {
            return Err(TaskError::Invalid(format!("mpc_lateral_velocity_weight {w} is outside [0, 10000]")));
        }
        if let Some(c) = self.swing_clearance.filter(|c| !(c.is_finite() && (0.0..=0.3).contains(c))) {
            return Err(TaskError::Invalid(format!("swing_clearance {c} is outside [0, 0.3] m")));
        }
        for (k, v) in [("alpha", self.alpha), ("reward_mass", self.reward_mass)] {
            if let Some(x) = v.filter(|x| !(x.is_finite() && *x >= 0.0 && *x <= 1e3)) {
                return Err(TaskError::Invalid(format!("{k} {x} is outside [0, 1000]")));
            }
        }
        Ok(())
    }

    fn docs() -> Vec<(String, String)> {
        let mut d = prefixed("", Self::FIELD_DOCS);
        d.extend(prefixed("profile", SpeedProfile::FIELD_DOCS));
        d
    }
}
