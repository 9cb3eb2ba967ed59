//! The env core every task runs on: one robot in one [`World`], optionally under a
//! [`LocomotionController`], with the sub-stepping (policy → control → physics), standing and
//! randomised resets, contact classes (feet, limbs, trunk), hilo-sim's domain randomisation,
//! pushes, and the robot's state computed once per step ([`Snapshot`]) so observation, reward and
//! termination read the same numbers.
//!
//! The set-up (`robots::by_name → scale_dissipation → LocomotionController::new → World::new →
//! reset_standing`) and the inner loop (`robot_state → ctrl.step → sim_command → set_command →
//! world.step`) live here and nowhere else in hilo-tasks.

pub mod backend;
mod commands;
mod contacts;
pub mod curriculum;
mod obs;
mod snapshot;
pub mod terms;

pub use commands::{CommandRanges, VelocityCommand};
pub use contacts::{ContactClass, ContactSummary};
pub use curriculum::{TerrainCurriculum, CURRICULUM_DOCS, TERRAIN_TYPES};
pub use obs::{add_uniform_noise, HeightScan, ObsWriter};
pub use snapshot::Snapshot;

use crate::bridge::{robot_state, sim_command};
use crate::error::TaskError;
use hilo_control::controller::{Command, ControllerConfig, LocomotionController};
use hilo_model::config::SplitMix64;
use hilo_model::spatial::Vec3;
use hilo_model::{Data, Model};
use hilo_sim::{MotorCommand as SimCommand, RandomizationRanges, SensorNoise, SimConfig, Terrain, World};
use serde::{Deserialize, Serialize};

/// Random pushes on the base (legged_gym `push_robots`: every 15 s, up to 1 m/s in x and y).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PushConfig {
    /// Seconds between pushes (0 = no pushes).
    pub interval_s: f64,
    /// Largest velocity change per horizontal axis, m/s (uniform in ±this).
    pub max_velocity: f64,
}

impl Default for PushConfig {
    fn default() -> Self {
        PushConfig { interval_s: 0.0, max_velocity: 1.0 }
    }
}

/// What the core is built from; every task config embeds one as `[core]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CoreConfig {
    /// Built-in robot (`go1`, `a1`).
    pub robot: String,
    /// Scale of the model's joint damping and dry friction (0 = the reference simulators' ideal
    /// URDF joints, 1 = hilo's model as built; [`crate::joints`]).
    pub joint_dissipation: f64,
    /// Physics step, s.
    pub sim_dt: f64,
    /// Physics steps per control tick.
    pub control_every: usize,
    /// Control ticks per policy step.
    pub policy_every: usize,
    /// Domain randomisation, sampled at every reset (hilo-sim's ranges).
    pub randomization: RandomizationRanges,
    /// Sensor noise of the simulated sensors (the controller reads them; policies read the
    /// task's own noisy observation).
    pub sensor_noise: SensorNoise,
    /// Random pushes.
    pub push: PushConfig,
    /// Run a [`LocomotionController`] (hierarchical tasks); end-to-end tasks set joint targets.
    pub controller: bool,
}

impl Default for CoreConfig {
    fn default() -> Self {
        CoreConfig {
            robot: "go1".into(),
            joint_dissipation: 0.0,
            sim_dt: 0.002,
            control_every: 1,
            policy_every: 5,
            randomization: RandomizationRanges::default(),
            sensor_noise: SensorNoise::default(),
            push: PushConfig::default(),
            controller: false,
        }
    }
}

impl CoreConfig {
    /// Policy period, s.
    pub fn policy_dt(&self) -> f64 {
        self.sim_dt * (self.control_every * self.policy_every) as f64
    }

    /// Control period, s.
    pub fn control_dt(&self) -> f64 {
        self.sim_dt * self.control_every as f64
    }

    /// Checks the values; errors name the key (`core.<field>`).
    pub fn validate(&self) -> Result<(), TaskError> {
        hilo_model::robots::by_name(&self.robot)?;
        self.validate_except_robot()
    }

    /// [`CoreConfig::validate`] without the robot name, for a core built on a given model.
    fn validate_except_robot(&self) -> Result<(), TaskError> {
        let bad = |k: &str, why: String| Err(TaskError::Invalid(format!("core.{k} {why}")));
        if !(self.sim_dt > 0.0 && self.sim_dt <= 0.01) {
            return bad("sim_dt", format!("{} is outside (0, 0.01] s", self.sim_dt));
        }
        if self.control_every == 0 || self.control_every > 100 {
            return bad("control_every", format!("{} is outside [1, 100]", self.control_every));
        }
        if self.policy_every == 0 || self.policy_every > 1000 {
            return bad("policy_every", format!("{} is outside [1, 1000]", self.policy_every));
        }
        if !(0.0..=1.0).contains(&self.joint_dissipation) {
            return bad("joint_dissipation", format!("{} is outside [0, 1]", self.joint_dissipation));
        }
        if !(self.push.interval_s >= 0.0 && self.push.interval_s.is_finite() && (0.0..=5.0).contains(&self.push.max_velocity)) {
            return bad("push", format!("interval_s {} must be >= 0 and max_velocity {} in [0, 5] m/s", self.push.interval_s, self.push.max_velocity));
        }
        let r = &self.randomization;
        let ordered = |x: [f64; 2]| x[0].is_finite() && x[1].is_finite() && x[0] <= x[1];
        if !(ordered(r.payload_mass) && r.payload_mass[0] >= 0.0 && ordered(r.com_shift) && ordered(r.friction_scale) && r.friction_scale[0] >= 0.0 && ordered(r.motor_strength) && r.motor_strength[0] >= 0.0 && r.latency_steps[0] <= r.latency_steps[1]) {
            return bad("randomization", "ranges must be finite [lo, hi] with lo <= hi (mass, friction, strength >= 0)".into());
        }
        Ok(())
    }
}

/// One robot, its world and (optionally) its controller.
#[derive(Debug, Clone)]
pub struct EnvCore {
    model: Model,
    world: World,
    ctrl: Option<Box<LocomotionController>>,
    cfg: CoreConfig,
    classes: Vec<ContactClass>,
    data: Data,
    cmd: SimCommand,
    sm: SplitMix64,
    noise_seed: Option<u64>,
    snapshot_on: bool,
    next_push: f64,
    /// Contacts seen during the last [`EnvCore::step_policy`] (any sub-step).
    pub contacts: ContactSummary,
    /// Contacts of the last physics step alone.
    last_contacts: ContactSummary,
    /// Robot state after the last reset or policy step.
    pub snap: Snapshot,
}

impl EnvCore {
    /// Builds the robot (with the configured joint dissipation), the world on `terrain` and, if
    /// configured, a controller with `controller` settings.
    pub fn new(cfg: &CoreConfig, terrain: Terrain, controller: Option<ControllerConfig>) -> Result<Self, TaskError> {
        cfg.validate()?;
        Self::build(cfg.clone(), hilo_model::robots::by_name(&cfg.robot)?, terrain, controller)
    }

    /// [`EnvCore::new`] on a given model (e.g. imported from URDF) instead of the built-in robot
    /// `cfg.robot`, which is neither used nor checked; [`EnvCore::config`] then reports the
    /// model's name as `robot`.
    pub fn with_model(cfg: &CoreConfig, model: Model, terrain: Terrain, controller: Option<ControllerConfig>) -> Result<Self, TaskError> {
        cfg.validate_except_robot()?;
        let cfg = CoreConfig { robot: model.name.clone(), ..cfg.clone() };
        Self::build(cfg, model, terrain, controller)
    }

    fn build(cfg: CoreConfig, mut model: Model, terrain: Terrain, controller: Option<ControllerConfig>) -> Result<Self, TaskError> {
        crate::joints::scale_dissipation(&mut model, cfg.joint_dissipation);
        let ctrl = match (cfg.controller, controller) {
            (true, c) => Some(Box::new(LocomotionController::new(&model, c.unwrap_or_default())?)),
            (false, _) => None,
        };
        let max_delay = cfg.randomization.latency_steps[1].max(SimConfig::default().max_delay_steps);
        let sim = SimConfig { dt: cfg.sim_dt, max_delay_steps: max_delay, ..SimConfig::default() };
        let mut world = World::new(model.clone(), terrain, sim)?;
        backend::attach(&mut world)?;
        world.set_sensor_noise(cfg.sensor_noise.clone());
        let classes = contacts::classify(&model);
        let nj = model.nj();
        let mut cmd = SimCommand::zeros(nj);
        hold_pose(&model, &mut cmd);
        let data = Data::new(&model);
        let snap = Snapshot::new(model.legs.len(), nj);
        let mut core = EnvCore { model, world, ctrl, cfg, classes, data, cmd, sm: SplitMix64::new(0), noise_seed: None, snapshot_on: true, next_push: f64::INFINITY, contacts: ContactSummary::default(), last_contacts: ContactSummary::default(), snap };
        core.reset_standing(0, [0.0; 3])?;
        Ok(core)
    }

    /// The (nominal) robot model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }
    /// Mutable world (pushes, wrenches, tests).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }
    /// The controller, if the core runs one.
    pub fn controller(&self) -> Option<&LocomotionController> {
        self.ctrl.as_deref()
    }
    /// Mutable controller (gait changes through its API).
    pub fn controller_mut(&mut self) -> Option<&mut LocomotionController> {
        self.ctrl.as_deref_mut()
    }
    /// The configuration.
    pub fn config(&self) -> &CoreConfig {
        &self.cfg
    }
    /// The contact class of every collision geometry (model order).
    pub fn contact_classes(&self) -> &[ContactClass] {
        &self.classes
    }
    /// The motor command held during the next policy step (end-to-end tasks write it).
    pub fn command_mut(&mut self) -> &mut SimCommand {
        &mut self.cmd
    }

    /// End-to-end actions: joint PD targets `q0 + scale × a` with gains `kp`, `kd` and no
    /// feed-forward, held during the next [`EnvCore::step_policy`]; each action is clipped to
    /// ±`clip` (NaN read as 0) and the clipped values are written to `applied`.
    pub fn set_joint_targets(&mut self, q0: &[f64], scale: f64, action: &[f32], (kp, kd): (f64, f64), clip: f64, applied: &mut [f64]) {
        for j in 0..self.model.nj() {
            let a = if action[j].is_finite() { (action[j] as f64).clamp(-clip, clip) } else { 0.0 };
            applied[j] = a;
            (self.cmd.q_des[j], self.cmd.qd_des[j], self.cmd.kp[j], self.cmd.kd[j], self.cmd.tau_ff[j]) = (q0[j] + scale * a, 0.0, kp, kd, 0.0);
        }
    }

    /// The motor command and the latest sensor readings together (a joint-space policy writes
    /// targets relative to the measured angles).
    pub fn command_with_sensors(&mut self) -> (&mut SimCommand, &hilo_sim::Sensors) {
        (&mut self.cmd, self.world.sensors())
    }

    /// Whether resets and policy steps refresh [`EnvCore::snap`] (on by default); a task that
    /// reads only the world and the controller turns it off ([`crate::task::Task::uses_snapshot`])
    /// and saves its forward kinematics and terrain queries.
    pub fn set_snapshot(&mut self, on: bool) {
        self.snapshot_on = on;
    }

    /// Seeds the sensor-noise stream of every later reset with `seed` itself instead of a value
    /// drawn from the reset seed (`None`, the default): a controller run keyed by its noise seed
    /// (`hilo walk --seed`) sees the same noise as on a bare [`World`] seeded with it.
    pub fn set_noise_seed(&mut self, seed: Option<u64>) {
        self.noise_seed = seed;
    }

    /// Replaces the terrain (curriculum level changes); call before a reset.
    pub fn set_terrain(&mut self, terrain: Terrain) -> Result<(), TaskError> {
        self.world.set_terrain(terrain)?;
        if self.world.has_external_physics() {
            // the engine models the ground too: a new terrain needs a new engine
            backend::attach(&mut self.world)?;
        }
        Ok(())
    }

    /// Terrain height (m, world) at the point (`dx`, `dy`) m ahead/left of the base in its yaw
    /// frame (height scans).
    pub fn height_at_yaw_offset(&self, dx: f64, dy: f64) -> f64 {
        let (s, c) = self.snap.rpy.z.sin_cos();
        let p = self.snap.position;
        self.world.terrain().height(p.x + c * dx - s * dy, p.y + s * dx + c * dy)
    }

    /// Resets to the standing pose at rest, `offset` (world, m) from the origin with the feet on
    /// the terrain below, after drawing a fresh randomisation and sensor-noise stream from `seed`.
    pub fn reset_standing(&mut self, seed: u64, offset: [f64; 3]) -> Result<(), TaskError> {
        let mut q = self.model.standing_configuration();
        q[0] += offset[0];
        q[1] += offset[1];
        let ground = self.world.terrain().height(q[0], q[1]);
        q[2] = self.model.standing_height + ground + offset[2];
        // on uneven ground (rough, slopes, stair edges) lift the robot until no foot is below
        // the terrain under it (a foot spawned inside a bump is a penetration the simulator
        // reports as divergence); flat ground is unchanged
        hilo_model::forward_kinematics(&self.model, &mut self.data, &q);
        let terrain = self.world.terrain();
        let lift = self.model.legs.iter().map(|l| self.data.o_m_f[l.foot_frame].trans).map(|p| terrain.height(p.x, p.y) - ground).fold(0.0, f64::max);
        q[2] += lift;
        let v = vec![0.0; self.model.nv()];
        self.reset_to(seed, &q, &v)?;
        // any other collision geometry (trunk, knees) more than 5 mm inside the terrain (a course
        // that starts under the robot): lift by the depth, so the start is not a penetration the
        // simulator would report as divergence at its first step
        let depth = -self.world.min_distance();
        if depth > 5e-3 {
            q[2] += depth + 1e-3;
            self.reset_to(seed, &q, &v)?;
        }
        Ok(())
    }

    /// Resets to `(q, v)` (model convention) with a fresh randomisation drawn from `seed`, the
    /// standing PD hold as the pending command, and the controller (if any) restarted there.
    pub fn reset_to(&mut self, seed: u64, q: &[f64], v: &[f64]) -> Result<(), TaskError> {
        self.sm = SplitMix64::new(seed);
        let rnd = self.cfg.randomization.sample(self.model.nj(), &mut self.sm);
        self.world.set_randomization(&rnd)?;
        let drawn = self.sm.next_u64();
        self.world.seed(self.noise_seed.unwrap_or(drawn));
        hold_pose(&self.model, &mut self.cmd);
        self.world.set_command(&self.cmd)?;
        self.world.reset(q, v)?;
        let p = self.world.sensors().base_position;
        if let Some(c) = self.ctrl.as_deref_mut() {
            let vw = self.world.sensors().base_linear_velocity_world;
            c.reset(nalgebra::Vector3::new(p.x, p.y, p.z), nalgebra::Vector3::new(vw.x, vw.y, vw.z));
        }
        self.next_push = if self.cfg.push.interval_s > 0.0 { self.cfg.push.interval_s } else { f64::INFINITY };
        self.contacts = ContactSummary::default();
        self.last_contacts = ContactSummary::default();
        self.end_policy_step();
        Ok(())
    }

    /// One policy step holding the motor command of [`EnvCore::command_mut`]:
    /// `policy_every × control_every` physics steps. Updates contacts and the snapshot.
    pub fn step_policy(&mut self) -> Result<(), TaskError> {
        self.begin_policy_step();
        for _ in 0..self.cfg.policy_every {
            self.command_tick()?;
        }
        self.end_policy_step();
        Ok(())
    }

    /// One control tick under the controller with `command`: controller step, then
    /// `control_every` physics steps. Contacts accumulate until [`EnvCore::begin_policy_step`];
    /// call [`EnvCore::end_policy_step`] after the last tick to refresh the snapshot.
    pub fn control_tick(&mut self, command: &Command) -> Result<(), TaskError> {
        self.control_tick_with(command, |_| {})
    }

    /// [`EnvCore::control_tick`] calling `after_physics(world)` after each of its physics steps
    /// (quantities integrated at the physics rate: battery energy, mechanical work).
    pub fn control_tick_with(&mut self, command: &Command, mut after_physics: impl FnMut(&World)) -> Result<(), TaskError> {
        let Some(ctrl) = self.ctrl.as_deref_mut() else {
            return Err(TaskError::Invalid("control_tick needs core.controller = true".into()));
        };
        let state = robot_state(self.world.sensors());
        let m = ctrl.step(&state, command, self.cfg.control_dt());
        sim_command(&m, &mut self.cmd);
        self.world.set_command(&self.cmd)?;
        for _ in 0..self.cfg.control_every {
            self.physics_step()?;
            after_physics(&self.world);
        }
        Ok(())
    }

    /// One control tick holding the motor command of [`EnvCore::command_mut`] (no controller):
    /// `control_every` physics steps. Contacts accumulate as in [`EnvCore::control_tick`].
    pub fn command_tick(&mut self) -> Result<(), TaskError> {
        self.command_tick_with(|_| {})
    }

    /// [`EnvCore::command_tick`] calling `after_physics(world)` after each of its physics steps
    /// (as [`EnvCore::control_tick_with`], for joint-space policies).
    pub fn command_tick_with(&mut self, mut after_physics: impl FnMut(&World)) -> Result<(), TaskError> {
        self.world.set_command(&self.cmd)?;
        for _ in 0..self.cfg.control_every {
            self.physics_step()?;
            after_physics(&self.world);
        }
        Ok(())
    }

    /// The common ends of a legged episode after a policy step, in this order: a non-finite
    /// state, a trunk contact, a limb (thigh/calf/knee) contact when `limb_contact` ends one,
    /// and a tipped base (the z of its up axis below `min_upright`).
    pub fn fallen(&self, limb_contact: bool, min_upright: f64) -> Option<&'static str> {
        if !self.snap.is_finite() {
            Some("non_finite")
        } else if self.contacts.trunk {
            Some("trunk_contact")
        } else if limb_contact && self.contacts.limbs.iter().any(|c| *c) {
            Some("limb_contact")
        } else if self.snap.upright() < min_upright {
            Some("tipped")
        } else {
            None
        }
    }

    /// Limb contacts per leg and trunk contact of the last physics step alone.
    pub fn last_step_contacts(&self) -> ContactSummary {
        self.last_contacts
    }

    /// Clears the contact summary before the ticks of a policy step.
    pub fn begin_policy_step(&mut self) {
        self.contacts = ContactSummary::default();
    }

    /// Refreshes the snapshot after the ticks of a policy step.
    pub fn end_policy_step(&mut self) {
        if self.snapshot_on {
            self.snap.update(&self.model, &mut self.data, &self.world);
        }
    }

    fn physics_step(&mut self) -> Result<(), TaskError> {
        if self.world.time() >= self.next_push {
            let m = self.cfg.push.max_velocity;
            let dv = Vec3::new(self.sm.uniform(-m, m), self.sm.uniform(-m, m), 0.0);
            self.world.push_base(dv);
            self.next_push += self.cfg.push.interval_s;
        }
        self.world.step()?;
        self.last_contacts = ContactSummary::default();
        self.last_contacts.record(&self.classes, self.world.contacts(), &self.world.sensors().foot_contact);
        self.contacts.merge(&self.last_contacts);
        Ok(())
    }
}

/// The standing PD hold: default joint angles, kp 100 N·m/rad, kd 1 N·m·s/rad (the tasks'
/// settle-and-reset command).
fn hold_pose(model: &Model, cmd: &mut SimCommand) {
    for j in 0..model.nj() {
        cmd.q_des[j] = model.default_joint_pos[j];
        cmd.qd_des[j] = 0.0;
        cmd.kp[j] = 100.0;
        cmd.kd[j] = 1.0;
        cmd.tau_ff[j] = 0.0;
    }
}

/// Docs of the `[core]` keys, printed by `hilo config`.
pub const CORE_DOCS: &[(&str, &str)] = &[
    ("core", "env core: robot, timing (policy dt = sim_dt * control_every * policy_every), randomisation, pushes"),
    ("core.robot", "built-in robot: go1, a1"),
    ("core.joint_dissipation", "scale of the joints' damping and dry friction, [0, 1] (0 = the reference simulators' ideal joints)"),
    ("core.sim_dt", "physics step, s, (0, 0.01]"),
    ("core.control_every", "physics steps per control tick"),
    ("core.policy_every", "control ticks per policy step"),
    ("core.controller", "run hilo-control's LocomotionController (hierarchical tasks)"),
    ("core.randomization", "hilo-sim domain randomisation, uniform [lo, hi], drawn at every reset"),
    ("core.randomization.payload_mass", "payload on the trunk, kg"),
    ("core.randomization.com_shift", "per-axis trunk CoM shift, m"),
    ("core.randomization.friction_scale", "factor on the ground friction (hilo-sim base 0.8)"),
    ("core.randomization.motor_strength", "factor on every motor's torque"),
    ("core.randomization.latency_steps", "command latency, physics steps"),
    ("core.sensor_noise", "Gaussian noise of the simulated sensors (what the controller reads)"),
    ("core.sensor_noise.gyro", "rad/s"),
    ("core.sensor_noise.accel", "m/s^2"),
    ("core.sensor_noise.orientation", "rad"),
    ("core.sensor_noise.joint_pos", "rad"),
    ("core.sensor_noise.joint_vel", "rad/s"),
    ("core.sensor_noise.joint_torque", "N·m"),
    ("core.push", "random pushes on the base"),
    ("core.push.interval_s", "seconds between pushes (0 = none)"),
    ("core.push.max_velocity", "largest velocity change per horizontal axis, m/s"),
];
