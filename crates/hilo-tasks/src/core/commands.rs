//! Commanded base velocities for joystick-style tasks (legged_gym `commands`): (v_x, v_y, yaw
//! rate) drawn uniformly from [`CommandRanges`], resampled on a timer, small planar commands
//! zeroed, and optionally a commanded heading whose yaw rate steers towards it.

use crate::config_struct::check_interval;
use crate::error::TaskError;
use hilo_learn::rng::Rng;
use std::f64::consts::{PI, TAU};

crate::config_struct! {
    /// Command ranges (uniform), resampled every `resample_s`.
    pub struct CommandRanges {
        /// Forward velocity range, m/s (legged_gym ±1; extended to 1.5 so that the 1 m/s
        /// evaluation command is inside it).
        pub lin_vel_x: [f64; 2] = [-1.0, 1.5];
        /// Lateral velocity range, m/s (legged_gym ±1; halved for the smaller Go1).
        pub lin_vel_y: [f64; 2] = [-0.5, 0.5];
        /// Yaw rate range, rad/s (also the clip of the heading controller's output).
        pub yaw_rate: [f64; 2] = [-1.0, 1.0];
        /// Command a heading instead of a yaw rate: the yaw-rate command is then 0.5 × the
        /// heading error each step, clipped to `yaw_rate` (legged_gym `heading_command`), so
        /// the robot walks straight lines and the curriculum's distance rule measures it.
        pub heading_command: bool = false;
        /// Seconds between command resamples (legged_gym 10).
        pub resample_s: f64 = 10.0, range 0.02..=3600.0;
        /// Planar commands with a smaller norm become 0 (standing), m/s (legged_gym 0.2).
        pub zero_below: f64 = 0.2, range 0.0..=5.0;
    }
}

impl CommandRanges {
    /// Checks the declared ranges and that each command range is `[lo, hi]` within ±5; errors
    /// name `<prefix>.<field>`.
    pub fn validate(&self, prefix: &str) -> Result<(), TaskError> {
        self.check_ranges(prefix)?;
        for (k, r) in [("lin_vel_x", self.lin_vel_x), ("lin_vel_y", self.lin_vel_y), ("yaw_rate", self.yaw_rate)] {
            check_interval(&format!("{prefix}.{k}"), r, 5.0)?;
        }
        Ok(())
    }
}

/// The command of one environment.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VelocityCommand {
    /// (v_x, v_y in the base's yaw frame, m/s; yaw rate, rad/s).
    pub command: [f64; 3],
    /// Commanded heading (world yaw), rad, with `heading_command`.
    pub heading: f64,
    /// Policy steps until the next resample.
    pub until_resample: usize,
    /// Fixed by the caller (evaluation, play): never resampled or steered.
    pub fixed: bool,
}

impl VelocityCommand {
    /// At an episode start: a fresh command (unless fixed), the timer restarted, the yaw rate
    /// steered from the base's `yaw` (rad).
    pub fn reset(&mut self, r: &CommandRanges, policy_dt: f64, yaw: f64, rng: &mut Rng) {
        if !self.fixed {
            self.sample(r, rng);
        }
        self.until_resample = (r.resample_s / policy_dt).round() as usize;
        self.steer(r, yaw);
    }

    /// After a policy step: resample when the timer runs out, then steer.
    pub fn step(&mut self, r: &CommandRanges, policy_dt: f64, yaw: f64, rng: &mut Rng) {
        self.until_resample = self.until_resample.saturating_sub(1);
        if self.until_resample == 0 && !self.fixed {
            self.sample(r, rng);
            self.until_resample = (r.resample_s / policy_dt).round() as usize;
        }
        self.steer(r, yaw);
    }

    fn sample(&mut self, r: &CommandRanges, rng: &mut Rng) {
        self.command = [rng.uniform_range(r.lin_vel_x[0], r.lin_vel_x[1]), rng.uniform_range(r.lin_vel_y[0], r.lin_vel_y[1]), rng.uniform_range(r.yaw_rate[0], r.yaw_rate[1])];
        if r.heading_command {
            self.heading = rng.uniform_range(-PI, PI);
        }
        if self.command[0].hypot(self.command[1]) < r.zero_below {
            (self.command[0], self.command[1]) = (0.0, 0.0);
        }
    }

    fn steer(&mut self, r: &CommandRanges, yaw: f64) {
        if r.heading_command && !self.fixed {
            let err = (self.heading - yaw + PI).rem_euclid(TAU) - PI;
            self.command[2] = (0.5 * err).clamp(r.yaw_rate[0], r.yaw_rate[1]);
        }
    }
}
