//! The low level of chapter 7: A1 walking a [`Trail`] under convex MPC at 500 Hz, with a skill
//! (speed and gait) applied at each decision (3 Hz). A fall (base within 0.12 m of the ground,
//! tilted past 60°, a trunk contact, or a diverged simulation) or getting stuck (less than
//! 0.3 m of progress in 6 s) counts as a failure; the robot is then set back on its feet where
//! it failed, as the thesis's operators did, and goes on.

use super::skill::Skill;
use crate::core::{CoreConfig, EnvCore};
use crate::error::TaskError;
use hilo_control::controller::{Command, ControllerConfig};
use hilo_control::gait::GaitPreset;
use hilo_control::stance::StanceSolver;
use hilo_model::spatial::{Mat3, Vec3};
use hilo_sim::{SensorNoise, Terrain, Trail};
use serde::{Deserialize, Serialize};

/// Settings of the low level.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WalkerConfig {
    /// Built-in robot (A1 as in the thesis).
    pub robot: String,
    /// Physics step (s).
    pub sim_dt: f64,
    /// Controller period (s), a multiple of `sim_dt` (MPC at 500 Hz; the thesis ran 400 Hz).
    pub control_dt: f64,
    /// Skill decisions per second (thesis: 3 Hz).
    pub decision_hz: f64,
    /// Largest change of the speed command per second (m/s²): the command ramps to a new
    /// skill's speed instead of stepping.
    pub max_acceleration: f64,
    /// IMU noise on (MIT simulator magnitudes).
    pub noise: bool,
    /// Seconds without 0.3 m of progress that count as stuck.
    pub stuck_seconds: f64,
    /// Lay the base parallel to the ground under the feet (§7.2.4,
    /// `ControllerConfig::ground_orientation`).
    pub ground_orientation: bool,
    /// Stance impedance stiffness (N/m, 0 = off; §7.2.4, `ControllerConfig::stance_impedance`).
    pub stance_impedance: f64,
}

impl Default for WalkerConfig {
    fn default() -> Self {
        WalkerConfig { robot: "a1".into(), sim_dt: 0.001, control_dt: 0.002, decision_hz: 3.0, max_acceleration: 1.0, noise: true, stuck_seconds: 6.0, ground_orientation: false, stance_impedance: 0.0 }
    }
}

/// Why a stretch of walking ended in a failure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// Base too low, tipped over, or the trunk touched the ground.
    Fall,
    /// Not enough progress.
    Stuck,
    /// The simulation diverged (counted as a fall).
    Diverged,
}

/// The robot on a trail.
pub struct SkillWalker {
    core: EnvCore,
    cfg: WalkerConfig,
    ctrl: ControllerConfig,
    skill: Skill,
    speed_cmd: f64,
    seed: u64,
    resets: u64,
    progress: (f64, f64),
    /// Simulated seconds before the last reset (a reset restarts the world's clock).
    clock_base: f64,
}

impl SkillWalker {
    /// A walker on `trail`, standing at `x0`; `seed` draws the sensor noise.
    pub fn new(cfg: &WalkerConfig, trail: &Trail, x0: f64, seed: u64) -> Result<Self, TaskError> {
        let every = (cfg.control_dt / cfg.sim_dt).round() as usize;
        if every == 0 || ((every as f64) * cfg.sim_dt - cfg.control_dt).abs() > 1e-9 {
            return Err(TaskError::Invalid(format!("walker.control_dt {} is not a multiple of sim_dt {}", cfg.control_dt, cfg.sim_dt)));
        }
        if !(cfg.decision_hz > 0.0 && cfg.decision_hz <= 50.0) {
            return Err(TaskError::Invalid(format!("walker.decision_hz {} is outside (0, 50]", cfg.decision_hz)));
        }
        trail.validate()?;
        let sensor_noise = if cfg.noise { SensorNoise { gyro: 0.005, accel: 0.005, orientation: 0.003, ..SensorNoise::default() } } else { SensorNoise::default() };
        let core_cfg = CoreConfig { robot: cfg.robot.clone(), joint_dissipation: 1.0, sim_dt: cfg.sim_dt, control_every: every, policy_every: 1, sensor_noise, controller: true, ..CoreConfig::default() };
        let mut ctrl = ControllerConfig { gait: GaitPreset::SlowTrot.params(), ground_orientation: cfg.ground_orientation, stance_impedance: cfg.stance_impedance, ..ControllerConfig::default() };
        ctrl.stance.solver = StanceSolver::Mpc;
        let core = EnvCore::new(&core_cfg, Terrain::Trail(trail.clone()), Some(ctrl))?;
        let skill = super::skill::GaitSelector::THESIS.skill(0.5);
        let mut w = SkillWalker { core, cfg: cfg.clone(), ctrl, skill, speed_cmd: 0.0, seed, resets: 0, progress: (0.0, 0.0), clock_base: 0.0 };
        w.reset_at(x0)?;
        Ok(w)
    }

    /// Stands the robot up at rest at `x` (y = 0) with the speed command at zero.
    pub fn reset_at(&mut self, x: f64) -> Result<(), TaskError> {
        self.resets += 1;
        self.clock_base += self.core.world().time();
        self.core.set_noise_seed(Some(self.seed.wrapping_mul(1000).wrapping_add(self.resets)));
        self.core.reset_standing(self.seed.wrapping_add(self.resets), [x, 0.0, 0.0])?;
        self.speed_cmd = 0.0;
        self.progress = (self.core.world().time(), x);
        let skill = self.skill;
        self.set_skill(skill);
        Ok(())
    }

    /// Applies a skill from the next control tick on (gait at once, speed ramped).
    pub fn set_skill(&mut self, skill: Skill) {
        self.skill = skill;
        self.ctrl.gait.frequency_hz = skill.frequency;
        self.ctrl.swing.clearance = skill.swing_height;
        if let Some(c) = self.core.controller_mut() {
            c.set_config(self.ctrl);
        }
    }

    /// The skill in force.
    pub fn skill(&self) -> Skill {
        self.skill
    }

    /// Seconds between decisions.
    pub fn decision_dt(&self) -> f64 {
        1.0 / self.cfg.decision_hz
    }

    /// Simulated time since the walker was made, across resets (s).
    pub fn time(&self) -> f64 {
        self.clock_base + self.core.world().time()
    }

    /// Base position (world, m).
    pub fn position(&self) -> Vec3 {
        self.core.world().sensors().base_position
    }

    /// Base rotation (world ← base).
    pub fn rotation(&self) -> Mat3 {
        hilo_model::config::base_rotation(&self.core.world().q()[..7])
    }

    /// Forward speed in the world x direction (m/s).
    pub fn speed(&self) -> f64 {
        self.core.world().sensors().base_linear_velocity_world.x
    }

    /// The simulated world.
    pub fn world(&self) -> &hilo_sim::World {
        self.core.world()
    }

    /// Walks for `seconds` under the current skill; returns the failure that ended it early, if
    /// any (the robot is not reset here: [`SkillWalker::reset_at`]). `on_tick` sees the world
    /// after each control tick.
    pub fn walk(&mut self, seconds: f64, mut on_tick: impl FnMut(&hilo_sim::World)) -> Option<Failure> {
        let dt = self.cfg.control_dt;
        let ticks = (seconds / dt).round().max(1.0) as usize;
        for _ in 0..ticks {
            let dv = self.cfg.max_acceleration * dt;
            self.speed_cmd += (self.skill.speed - self.speed_cmd).clamp(-dv, dv);
            // steer back to the trail's centre line (an operator's steering command, §7.2.1)
            let s = self.core.world().sensors();
            let yaw = hilo_model::rpy::quaternion_wxyz_to_rpy(s.base_quaternion).z;
            let yaw_rate = (-1.5 * yaw - 0.8 * s.base_position.y).clamp(-0.6, 0.6);
            let command = Command::walk(self.speed_cmd, 0.0, yaw_rate, self.skill.base_height);
            if self.core.control_tick(&command).is_err() {
                return Some(Failure::Diverged);
            }
            let w = self.core.world();
            on_tick(w);
            let s = w.sensors();
            let ground = w.terrain().height(s.base_position.x, s.base_position.y);
            let r = hilo_model::config::base_rotation(&w.q()[..7]);
            let trunk = self.core.last_step_contacts().trunk;
            if s.base_position.z - ground < 0.12 || r[(2, 2)] < 0.5 || trunk {
                return Some(Failure::Fall);
            }
            if s.base_position.x > self.progress.1 + 0.3 {
                self.progress = (w.time(), s.base_position.x);
            } else if w.time() - self.progress.0 > self.cfg.stuck_seconds {
                return Some(Failure::Stuck);
            }
        }
        None
    }
}
