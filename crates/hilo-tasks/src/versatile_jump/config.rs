//! The versatile-jumping config (`[task]` of `hilo config versatile-jumping`): thesis §4.2 where
//! it gives a number (1 s pronk cycles of 0.5 s stance and 0.5 s flight, the jump sequence,
//! reward weights and early termination), hilo-sim tuning otherwise (named per field).

use crate::config_struct::{check_interval, prefixed};
use crate::error::TaskError;
use crate::task::TaskConfig;
use hilo_control::jump::AccelConfig;
use hilo_control::params;
use serde::{Deserialize, Serialize};

/// What the policy's action drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JumpMode {
    /// The thesis's framework: acceleration controller + learned residual → WBIC.
    Residual,
    /// Ablation "policy only" (Fig. 4.5): the policy's output alone → WBIC (no acceleration
    /// controller).
    PolicyOnly,
    /// End-to-end baseline (§4.3.4): joint-position targets at the policy rate, no controller.
    EndToEnd,
}

crate::config_struct! {
    /// Reward of eq. 4.2 (penalties enter with a negative sign: r = r_alive + w_p r_p + w_o r_o
    /// + w_c r_c, with r_p = −d²/D, r_o = −(roll² + pitch²), r_c = −#mismatched feet).
    pub struct JumpRewards {
        /// r_alive per policy step (thesis 4).
        pub alive: f64 = 4.0, range -100.0..=100.0;
        /// w_p, position (thesis 1).
        pub position: f64 = 1.0, range 0.0..=100.0;
        /// w_o, orientation (thesis 5).
        pub orientation: f64 = 5.0, range 0.0..=100.0;
        /// w_c, contact consistency (thesis 0.4).
        pub contact: f64 = 0.4, range 0.0..=100.0;
        /// Weight of −(heading error)², rad²: not in the thesis, whose reward has no heading term
        /// although it trains jump-turns; without it a turn jump scores the same as a jump in
        /// place.
        pub heading: f64 = 1.0, range 0.0..=100.0;
        /// Floor of the jump distance D normalising r_p, m (an in-place jump has D = 0).
        pub min_distance: f64 = 0.2, range 0.01..=10.0;
        /// Which target the position and heading terms measure against: false — the jump being
        /// prepared or flown (switches at touch-down, when the next jump's target is placed);
        /// true — the target of the last jump that lifted off (switches at lift-off), so the
        /// landing error counts over the whole landing stance instead of the distance still to
        /// cover before the next push. The thesis says "the desired landing position".
        pub from_liftoff: bool = false;
    }
}

crate::config_struct! {
    /// Acceleration controller (hilo_control::jump; thesis §4.2.3).
    pub struct AccelSettings {
        /// Half-widths of the feasible CoM box around the stance feet (x, y), m.
        pub box_half_xy: [f64; 2] = params::JUMP_BOX_HALF_XY;
        /// Feasible base heights above the stance feet [min, max], m.
        pub box_z: [f64; 2] = params::JUMP_BOX_Z;
        /// Base height of the preparation pose, m.
        pub prep_height: f64 = params::JUMP_PREP_HEIGHT, range 0.05..=0.5;
        /// Preparation PD position gains (x, y, z), 1/s².
        pub prep_kp: [f64; 3] = params::JUMP_PREP_KP;
        /// Preparation PD velocity gains (x, y, z, yaw), 1/s.
        pub prep_kd: [f64; 4] = params::JUMP_PREP_KD;
        /// Acceleration clip (x, y, z m/s², yaw rad/s²).
        pub accel_max: [f64; 4] = params::JUMP_ACCEL_MAX;
        /// Re-plan the lift-off velocity from the current position every tick (off: the
        /// thesis's fixed displacement, which overshoots by the push's own travel).
        pub replan: bool = true;
        /// Separate push-or-prepare decisions for the horizontal axes and the vertical (off: the
        /// thesis's single decision; on, with `windup = 0.8`, the controller alone jumps 0.72 m
        /// of the 1 m forward jump instead of 0.52 m but tips on the landing, and 240 ARS
        /// iterations did not recover it: docs/versatile_jumping.md).
        pub split_axes: bool = false;
        /// Wind-up of the preparation pose behind the feet, fraction of the box half-width.
        pub windup: f64 = params::JUMP_WINDUP, range 0.0..=1.0;
        /// Lift-off speed of the full wind-up, m/s.
        pub windup_speed: f64 = params::JUMP_WINDUP_SPEED, range 0.01..=10.0;
    }
}

impl AccelSettings {
    /// The controller settings.
    pub fn to_config(&self) -> AccelConfig {
        AccelConfig { box_half_xy: self.box_half_xy, box_z: self.box_z, prep_height: self.prep_height, prep_kp: self.prep_kp, prep_kd: self.prep_kd, accel_max: self.accel_max, replan: self.replan, split_axes: self.split_axes, windup: self.windup, windup_speed: self.windup_speed, ..AccelConfig::default() }
    }
}

fn default_jumps() -> Vec<[f64; 3]> {
    let q = std::f64::consts::FRAC_PI_2;
    vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [-0.5, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, -0.2, 0.0], [0.0, 0.0, q], [0.0, 0.0, -q]]
}

crate::config_struct! {
    /// Environment settings (Go1, thesis §4.2).
    pub struct VersatileJumpConfig {
        /// Built-in robot.
        pub robot: String = "go1".into();
        /// What the action drives.
        pub mode: JumpMode = JumpMode::Residual;
        /// Jumps of an episode in order, each (x forward m, y left m, yaw rad) in the heading
        /// frame at the jump's start: thesis §4.2.4 (in place, 1 m forward, 0.5 m back, 0.2 m
        /// left, 0.2 m right) plus two 90° jump-turns (the jump-turn row of Table 4.1).
        pub jumps: Vec<[f64; 3]> = default_jumps();
        /// Stance time per jump, s (thesis 0.5).
        pub stance_time: f64 = 0.5, range 0.1..=2.0;
        /// Flight (swing) time per jump, s (thesis 0.5).
        pub swing_time: f64 = 0.5, range 0.1..=2.0;
        /// Physics and control step, s (thesis: the pipeline at 500 Hz).
        pub sim_dt: f64 = 0.002, range 0.0005..=0.005;
        /// Control ticks per policy step (10: 50 Hz, the E2E rate of §4.3.4; the thesis does not
        /// give the residual policy's rate).
        pub policy_every: usize = 10, range 1..=100;
        /// Residual scale per action entry: a_x, a_y, a_z (m/s²), yaw acceleration (rad/s²),
        /// roll, pitch (rad) = scale × tanh output.
        pub residual_scale: [f64; 6] = [5.0, 5.0, 8.0, 10.0, 0.2, 0.2];
        /// Base roll/pitch PD of the stance, gains kp (1/s²), kd (1/s) (CJ jump configs: kd 10).
        pub orientation_pd: [f64; 2] = [50.0, 10.0];
        /// Landing leg height below the base during flight (the swing target), m. Near the
        /// lift-off stretch (≈ 0.38 m): retracting the legs in flight pitches the trunk (all Go1
        /// knees point back), and the stretched legs have the most travel to absorb the landing.
        /// The controller alone lands all 7 jumps at 0.36, its first forward jump at 0.34.
        pub flight_height: f64 = 0.36, range 0.1..=0.45;
        /// Swing apex clearance, m.
        pub swing_clearance: f64 = 0.03, range 0.0..=0.2;
        /// Joint PD in stance (kp N·m/rad, kd N·m·s/rad) around the WBIC's q_des, q̇_des (MIT
        /// KinWBC joints 3 / 0.2–1).
        pub stance_pd: [f64; 2] = [3.0, 0.5];
        /// Joint PD in swing around the WBIC's targets (hilo's tuned 60 / 2; at CJ/JC's 30 / 1
        /// the legs are not back under the trunk at touch-down and the first forward jump ends
        /// in a knee contact).
        pub swing_pd: [f64; 2] = [60.0, 2.0];
        /// The controller uses the simulator's true base state (off: MIT Kalman filter, as in
        /// the thesis).
        pub use_truth: bool = false;
        /// End-to-end mode: joint PD (kp, kd) and target scale around the standing pose, rad
        /// per unit action.
        pub e2e_pd: [f64; 3] = [60.0, 1.5, 0.6];
        /// Terminate when the base is below this height above the terrain, m (thesis 0.08).
        pub min_height: f64 = 0.08, range 0.0..=0.5;
        /// Terminate when the up axis's z is below this (thesis 0.6).
        pub min_upright: f64 = 0.6, range -1.0..=1.0;
        /// Reward of eq. 4.2.
        pub rewards: JumpRewards = JumpRewards::default();
        /// Acceleration controller.
        pub accel: AccelSettings = AccelSettings::default();
        /// Domain randomisation at every reset (hilo-sim ranges): payload 0–1 kg, CoM ±1 cm,
        /// friction ×0.8–1.2, motor strength ×0.9–1.1, 0–1 physics steps of latency — mild, the
        /// spread of the randomised trials of the evaluation (the thesis does not say what it
        /// randomised).
        pub randomization: hilo_sim::RandomizationRanges = super::eval::mild_randomization();
    }
}

impl VersatileJumpConfig {
    /// One jump cycle, s.
    pub fn cycle(&self) -> f64 {
        self.stance_time + self.swing_time
    }
    /// Policy period, s.
    pub fn policy_dt(&self) -> f64 {
        self.sim_dt * self.policy_every as f64
    }
    /// Policy steps of an episode: every jump plus the landing stance of the last.
    pub fn episode_steps(&self) -> usize {
        ((self.jumps.len() as f64 * self.cycle() + self.stance_time) / self.policy_dt()).round().max(1.0) as usize
    }
}

impl TaskConfig for VersatileJumpConfig {
    fn validate(&self) -> Result<(), TaskError> {
        self.check_ranges("")?;
        self.rewards.check_ranges("rewards")?;
        self.accel.check_ranges("accel")?;
        hilo_model::robots::by_name(&self.robot)?;
        if self.jumps.is_empty() || self.jumps.len() > 1000 {
            return Err(TaskError::Invalid(format!("jumps has {} entries; give 1 to 1000 (x, y, yaw) jumps", self.jumps.len())));
        }
        for (i, j) in self.jumps.iter().enumerate() {
            if !(j[0].abs() <= 3.0 && j[1].abs() <= 3.0 && j[2].abs() <= std::f64::consts::PI) {
                return Err(TaskError::Invalid(format!("jumps[{i}] {j:?} must have |x|, |y| <= 3 m and |yaw| <= pi")));
            }
        }
        let finite_pos = |k: &str, xs: &[f64]| -> Result<(), TaskError> {
            if xs.iter().all(|x| x.is_finite() && *x >= 0.0 && *x <= 1e4) {
                Ok(())
            } else {
                Err(TaskError::Invalid(format!("{k} {xs:?} must be finite and in [0, 10000]")))
            }
        };
        finite_pos("residual_scale", &self.residual_scale)?;
        finite_pos("orientation_pd", &self.orientation_pd)?;
        finite_pos("stance_pd", &self.stance_pd)?;
        finite_pos("swing_pd", &self.swing_pd)?;
        finite_pos("e2e_pd", &self.e2e_pd)?;
        finite_pos("accel.box_half_xy", &self.accel.box_half_xy)?;
        finite_pos("accel.prep_kp", &self.accel.prep_kp)?;
        finite_pos("accel.prep_kd", &self.accel.prep_kd)?;
        finite_pos("accel.accel_max", &self.accel.accel_max)?;
        check_interval("accel.box_z", self.accel.box_z, 1.0)?;
        crate::core::CoreConfig { robot: self.robot.clone(), randomization: self.randomization.clone(), ..Default::default() }.validate()
    }

    fn docs() -> Vec<(String, String)> {
        let mut d = prefixed("", Self::FIELD_DOCS);
        d.extend(prefixed("rewards", JumpRewards::FIELD_DOCS));
        d.extend(prefixed("accel", AccelSettings::FIELD_DOCS));
        d.extend(crate::core::CORE_DOCS.iter().filter_map(|(k, v)| k.strip_prefix("core.randomization.").map(|k| (format!("randomization.{k}"), v.to_string()))));
        d
    }
}
