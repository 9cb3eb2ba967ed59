//! Gait transitions on the task platform: [`GaitTransitionTask`] implements [`Task`] over the
//! env core (world, convex-MPC controller, bridge, resets), and [`GaitTransitionEnv`] is one
//! environment with the step-level access that evaluation and play use (a fixed gait, logged
//! planned contacts, rendered frames).
//!
//! A policy step sets the gait through the controller's API and runs `policy_every` control
//! ticks; the battery power is integrated at the physics rate and the reward terms summed over
//! the ticks, and the fall check runs after every tick (FE gait_change_env.py).

use super::energy::EnergyLedger;
use super::flat::JointDriver;
use super::{power, GaitAction, GaitTransitionConfig, RewardWeights, REWARD_TERMS};
use crate::core::{CoreConfig, EnvCore};
use crate::error::TaskError;
use crate::run::{Policy, PolicyRunner};
use crate::task::{ActionSpec, ObsGroup, ObsSpec, RewardSink, Task};
use crate::vec_env::Slot;
use hilo_control::controller::{Command, ControllerConfig, LocomotionController};
use hilo_control::gait::GaitPreset;
use hilo_control::stance::StanceSolver;
use hilo_learn::rng::Rng;
use hilo_model::Model;
use hilo_sim::{SensorNoise, World};
use serde::Serialize;
use std::sync::Arc;

/// What one policy step measured (sums over its controller steps).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StepMetrics {
    /// Simulated time at the end of the step, s.
    pub time: f64,
    /// Desired speed at the end of the step, m/s.
    pub v_des: f64,
    /// Mean forward speed over the step (truth; yaw frame, or world x for a flat baseline), m/s.
    pub v: f64,
    /// Battery energy of the step (eq. 3.20 power × dt), J.
    pub energy: f64,
    /// Forward distance covered in the step, m.
    pub distance: f64,
    /// The reward terms (alive, speed, energy), weighted and summed over the step (unscaled).
    pub terms: [f64; 3],
    /// The robot fell during the step.
    pub fell: bool,
}

/// The robot's state at one rendered frame.
#[derive(Debug, Clone)]
pub struct PlayFrame {
    /// Simulated time (s).
    pub time: f64,
    /// Configuration (model convention).
    pub q: Vec<f64>,
    /// Foot contacts (simulator truth).
    pub contacts: [bool; 4],
    /// Desired forward speed (m/s).
    pub v_des: f64,
}

/// Per-environment state of [`GaitTransitionTask`]: recording switches (kept across resets)
/// and what the last step measured.
#[derive(Debug, Clone, Default)]
pub struct GaitState {
    /// Desired-speed override: `Some(v)` holds v̄ = v after a 1 m/s² ramp (evaluation bins).
    pub hold_speed: Option<f64>,
    /// Desired-speed schedule: piecewise-linear v̄(t) through the points (t s since the reset,
    /// v̄ m/s), held at the first and last values outside them (generalisation tests,
    /// [`super::generalise::schedule_speed`]); takes precedence over `hold_speed`.
    pub speed_schedule: Option<Vec<(f64, f64)>>,
    /// Record planned contacts into `contact_log`.
    pub log_contacts: bool,
    /// Record a [`PlayFrame`] every this many seconds of simulated time (play).
    pub frame_every: Option<f64>,
    /// Metrics of the last policy step.
    pub last: StepMetrics,
    /// Planned contacts of the last policy step, one row per controller step (the MPC's gait;
    /// PMTG's trajectory generator; E2E plans nothing and logs the simulator's contacts).
    pub contact_log: Vec<[bool; 4]>,
    /// The simulator's foot contacts of the last policy step, one row per controller step
    /// (logged with `contact_log`).
    pub foot_log: Vec<[bool; 4]>,
    /// Frames recorded during the last policy step.
    pub frames: Vec<PlayFrame>,
    /// Policy steps of the episode.
    pub steps: usize,
    /// Energy breakdown per joint and leg phase, filled every physics substep while set
    /// (cleared, not removed, by a reset). A tick's energy goes to the phases the controller
    /// planned on the tick before (one 2 ms tick late at each lift-off and touch-down).
    pub ledger: Option<Box<EnergyLedger>>,
    /// Joint targets and trajectory generator of a non-hierarchical policy (`None` for the
    /// hierarchical one).
    pub flat: Option<JointDriver>,
    raw: [f64; 3],
    next_frame: f64,
}

impl GaitState {
    /// Desired speed at time `t` (s since the reset) under `cfg`, or the schedule, or the held
    /// speed, m/s.
    pub fn desired_speed(&self, cfg: &GaitTransitionConfig, t: f64) -> f64 {
        if let Some(points) = &self.speed_schedule {
            return super::generalise::schedule_speed(points, t);
        }
        match self.hold_speed {
            Some(v) => v.min(t * 1.0),
            None => cfg.profile.at(t),
        }
    }
}

/// The gait-transition task: a gait policy (20 Hz) over the convex-MPC [`LocomotionController`].
#[derive(Debug, Clone)]
pub struct GaitTransitionTask {
    cfg: GaitTransitionConfig,
    core: CoreConfig,
    ctrl: ControllerConfig,
    alpha: f64,
    weights: RewardWeights,
    height: f64,
    driver: Option<JointDriver>,
}

impl GaitTransitionTask {
    /// The controller settings [`Task::new`] gives `cfg`: hilo's tuned locomotion controller
    /// with the convex-MPC stance solver (and `cfg`'s MPC lateral-velocity weight and swing
    /// clearance where set).
    pub fn default_controller(cfg: &GaitTransitionConfig) -> ControllerConfig {
        let mut ctrl = ControllerConfig { gait: GaitPreset::SlowTrot.params(), use_truth: cfg.use_truth, ..ControllerConfig::default() };
        ctrl.stance.solver = StanceSolver::Mpc;
        if let Some(w) = cfg.mpc_lateral_velocity_weight {
            ctrl.stance.mpc.state_weight[10] = w;
        }
        if let Some(c) = cfg.swing_clearance {
            ctrl.swing.clearance = c;
        }
        ctrl
    }

    /// This task with the controller settings `ctrl` and commanded base height `height` (m)
    /// instead (studies of the low level, e.g. `examples/gait_energy.rs`).
    pub fn with_controller(mut self, ctrl: ControllerConfig, height: f64) -> Self {
        self.ctrl = ctrl;
        self.height = height;
        self
    }

    /// Commanded base height, m.
    pub fn height(&self) -> f64 {
        self.height
    }

    /// α of eq. 3.20 in use.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Reward weights in use.
    pub fn weights(&self) -> RewardWeights {
        self.weights
    }

    /// Sets gait `g` and runs one policy step (fills `st.last`, the contact log and frames);
    /// an error for the non-hierarchical architectures, which have no gait to set.
    pub fn step_gait(&self, core: &mut EnvCore, st: &mut GaitState, g: &GaitAction) -> Result<(), TaskError> {
        let arch = self.cfg.architecture;
        core.controller_mut().ok_or_else(|| TaskError::Invalid(format!("a fixed gait needs the hierarchical architecture, this task is {}", arch.name())))?.set_gait(g.params());
        self.run_ticks(core, st, None)
    }

    /// One policy step: `policy_every` control ticks under the MPC with the gait in force
    /// (`joint_action` `None`) or under the joint PD of a non-hierarchical policy's action.
    fn run_ticks(&self, core: &mut EnvCore, st: &mut GaitState, joint_action: Option<&[f32]>) -> Result<(), TaskError> {
        st.contact_log.clear();
        st.foot_log.clear();
        st.frames.clear();
        st.raw = [0.0; 3];
        let dt = self.cfg.control_dt;
        let sub = core.config().control_every as f64;
        let nj = core.model().nj();
        let mut m = StepMetrics::default();
        let x0 = core.world().sensors().base_position.x;
        let (mut vsum, mut n) = (0.0, 0usize);
        core.begin_policy_step();
        for _ in 0..self.cfg.policy_every {
            let v_des = st.desired_speed(&self.cfg, core.world().time() + dt);
            let mut p_mean = 0.0;
            let alpha = self.alpha;
            let mut ledger = st.ledger.as_deref_mut();
            // the flat policies plan no stance: their ledger splits by the simulator's contacts
            let (planned, joints) = if ledger.is_some() {
                let planned = core.controller().map(|c| c.info().contacts).unwrap_or_else(|| foot_contacts(core.world()));
                (planned, std::array::from_fn(|l| core.model().legs.get(l).map_or([0; 3], |g| g.joints)))
            } else {
                ([true; 4], [[0; 3]; 4])
            };
            let mut after = |w: &World| {
                let s = w.sensors();
                p_mean += power(&s.joint_torque[..nj], &s.joint_vel[..nj], alpha) / sub;
                if let Some(l) = ledger.as_deref_mut() {
                    let fz = std::array::from_fn(|k| s.foot_force.get(k).map_or(0.0, |f| f.z));
                    l.add(&s.joint_torque, &s.joint_vel, &joints, planned, fz, s.base_position.z, alpha, dt / sub);
                }
            };
            match (joint_action, st.flat.as_mut()) {
                (Some(a), Some(d)) => {
                    d.tick(a, dt, core.command_mut());
                    core.command_tick_with(&mut after)?;
                }
                (Some(_), None) => return Err(TaskError::Invalid("a joint action needs a flat architecture".into())),
                (None, _) => core.control_tick_with(&Command::walk(v_des, 0.0, 0.0, self.height), &mut after)?,
            }
            if st.log_contacts {
                let foot = foot_contacts(core.world());
                let plan = match (core.controller(), st.flat.as_ref()) {
                    (Some(c), _) => c.info().contacts,
                    (None, Some(d)) if self.cfg.architecture == super::Architecture::Pmtg => std::array::from_fn(|l| d.planned_stance(l)),
                    _ => foot,
                };
                st.contact_log.push(plan);
                st.foot_log.push(foot);
            }
            let world = core.world();
            let s = world.sensors();
            if let Some(every) = st.frame_every.filter(|_| s.time + 1e-9 >= st.next_frame) {
                st.next_frame += every;
                let contacts = foot_contacts(world);
                st.frames.push(PlayFrame { time: s.time, q: world.q().to_vec(), contacts, v_des });
            }
            let r = hilo_model::config::base_rotation(&world.q()[..7]);
            let yaw = r[(1, 0)].atan2(r[(0, 0)]);
            let vw = s.base_linear_velocity_world;
            // the MPC holds the heading, so its yaw frame is the command's +x; a flat policy has
            // no heading control and, scored in its own yaw frame, learns to run in circles
            let v = if st.flat.is_some() { vw.x } else { yaw.cos() * vw.x + yaw.sin() * vw.y };
            let raw = self.weights.raw(v_des, v, p_mean);
            let terms = self.weights.terms(v_des, v, p_mean);
            for k in 0..3 {
                st.raw[k] += raw[k];
                m.terms[k] += terms[k];
            }
            m.energy += p_mean * dt;
            vsum += v;
            n += 1;
            m.v_des = v_des;
            if !s.base_position.z.is_finite() || s.base_position.z <= self.cfg.fall_height || r[(2, 2)] <= self.cfg.fall_upright {
                m.fell = true;
                break;
            }
        }
        core.end_policy_step();
        m.time = core.world().time();
        m.v = vsum / n.max(1) as f64;
        m.distance = core.world().sensors().base_position.x - x0;
        st.last = m;
        st.steps += 1;
        Ok(())
    }
}

/// The simulator's foot contacts (FR, FL, RR, RL).
fn foot_contacts(w: &World) -> [bool; 4] {
    let s = w.sensors();
    std::array::from_fn(|l| s.foot_contact.get(l).copied().unwrap_or(false))
}

impl Task for GaitTransitionTask {
    type Config = GaitTransitionConfig;
    type State = GaitState;

    fn new(cfg: GaitTransitionConfig) -> Result<Self, TaskError> {
        crate::task::TaskConfig::validate(&cfg)?;
        let model = hilo_model::robots::by_name(&cfg.robot)?;
        let sensor_noise = if cfg.noise { SensorNoise { gyro: 0.005, accel: 0.005, orientation: 0.003, ..SensorNoise::default() } } else { SensorNoise::default() };
        let core = CoreConfig {
            robot: cfg.robot.clone(),
            joint_dissipation: cfg.joint_dissipation,
            sim_dt: cfg.sim_dt,
            control_every: (cfg.control_dt / cfg.sim_dt).round() as usize,
            policy_every: cfg.policy_every,
            sensor_noise,
            controller: !cfg.architecture.is_flat(),
            ..CoreConfig::default()
        };
        let ctrl = Self::default_controller(&cfg);
        let weights = RewardWeights { alive: cfg.alive, w_speed: cfg.w_speed, w_energy: cfg.w_energy, mass: cfg.mass_for(&model), min_speed: cfg.min_speed };
        let driver = if cfg.architecture.is_flat() { Some(JointDriver::new(&model, cfg.architecture)?) } else { None };
        Ok(GaitTransitionTask { alpha: cfg.alpha_for(&model), weights, height: model.standing_height - 0.02, core, ctrl, cfg, driver })
    }
    fn config(&self) -> &GaitTransitionConfig {
        &self.cfg
    }
    fn core_config(&self) -> &CoreConfig {
        &self.core
    }
    fn controller_config(&self) -> Option<ControllerConfig> {
        (!self.cfg.architecture.is_flat()).then_some(self.ctrl)
    }
    fn obs_spec(&self) -> ObsSpec {
        use super::Architecture::*;
        let mut g = vec![ObsGroup::vector("speeds", super::OBS_DIM)];
        if self.cfg.extended_obs || self.cfg.architecture.is_flat() {
            g.extend([ObsGroup::vector("imu", 6), ObsGroup::vector("joints", 12)]);
        }
        match self.cfg.architecture {
            Hierarchical if self.cfg.extended_obs => g.push(ObsGroup::vector("phases", 8)),
            Pmtg => g.push(ObsGroup::vector("tg_phase", 2)),
            _ => {}
        }
        ObsSpec { policy: g.clone(), critic: g }
    }
    fn action_spec(&self) -> ActionSpec {
        let joints = || hilo_model::LEG_NAMES.iter().flat_map(|l| ["hip", "thigh", "calf"].map(|j| format!("{l}_{j}"))).collect::<Vec<_>>();
        let names: Vec<String> = match self.cfg.architecture {
            super::Architecture::Hierarchical => ["frequency", "sin_FL", "cos_FL", "sin_RR", "cos_RR", "sin_RL", "cos_RL", "swing_ratio"].map(String::from).to_vec(),
            super::Architecture::E2e => joints(),
            super::Architecture::Pmtg => ["tg_frequency", "tg_stride", "tg_lift"].map(String::from).into_iter().chain(joints().into_iter().map(|j| format!("residual_{j}"))).collect(),
        };
        let n = names.len();
        debug_assert_eq!(n, self.cfg.act_dim());
        ActionSpec { names, low: vec![-1.0; n], high: vec![1.0; n] }
    }
    fn metric_names(&self) -> Vec<&'static str> {
        vec!["v_des", "v", "energy"]
    }
    fn uses_snapshot(&self) -> bool {
        false
    }
    fn max_episode_steps(&self) -> usize {
        self.cfg.episode_steps
    }
    fn reward_scale(&self) -> f64 {
        self.cfg.reward_scale
    }
    fn action_prior(&self) -> Option<Vec<f32>> {
        (self.cfg.trot_prior && !self.cfg.architecture.is_flat()).then(|| super::prior_action(&super::trot_prior()).to_vec())
    }
    fn new_state(&self, _index: usize) -> GaitState {
        GaitState { flat: self.driver.clone(), ..GaitState::default() }
    }
    fn reset(&self, core: &mut EnvCore, st: &mut GaitState, rng: &mut Rng, _level: usize) -> Result<(), TaskError> {
        // the gait is set before the controller restarts, so its clock starts on it
        if let Some(c) = core.controller_mut() {
            c.set_gait(GaitPreset::SlowTrot.params());
        }
        core.reset_standing(rng.next_u64(), [0.0; 3])?;
        let flat = st.flat.take().map(|mut d| {
            d.reset();
            d
        });
        *st = GaitState { hold_speed: st.hold_speed, speed_schedule: st.speed_schedule.take(), log_contacts: st.log_contacts, frame_every: st.frame_every, ledger: st.ledger.as_ref().map(|_| Box::default()), flat, ..GaitState::default() };
        Ok(())
    }
    fn step(&self, core: &mut EnvCore, st: &mut GaitState, action: &[f32], _rng: &mut Rng) -> Result<(), TaskError> {
        if self.cfg.architecture.is_flat() {
            self.run_ticks(core, st, Some(action))
        } else {
            self.step_gait(core, st, &GaitAction::from_action(action))
        }
    }
    fn observe(&self, core: &EnvCore, st: &GaitState, _rng: &mut Rng, policy: &mut [f32], critic: &mut [f32]) {
        let s = core.world().sensors();
        let ctrl = core.controller();
        // the flat baselines have no estimator: they see the simulator's velocity
        let est = match ctrl {
            Some(c) if !self.cfg.use_truth => c.estimate().velocity,
            _ => s.base_linear_velocity_world,
        };
        policy[0] = st.desired_speed(&self.cfg, core.world().time()) as f32;
        for k in 0..3 {
            policy[1 + k] = est[k] as f32;
        }
        if self.cfg.extended_obs || st.flat.is_some() {
            let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy(s.imu.quaternion);
            for k in 0..3 {
                policy[4 + k] = rpy[k] as f32;
                policy[7 + k] = s.imu.angular_velocity[k] as f32;
            }
            for j in 0..12 {
                policy[10 + j] = s.joint_pos_measured.get(j).copied().unwrap_or(0.0) as f32;
            }
        }
        match (st.flat.as_ref(), ctrl) {
            (Some(d), _) if self.cfg.architecture == super::Architecture::Pmtg => {
                policy[22] = d.phase().sin() as f32;
                policy[23] = d.phase().cos() as f32;
            }
            (None, Some(ctrl)) if self.cfg.extended_obs => {
                for l in 0..4 {
                    let ph = ctrl.gait().leg_phase(l).cycle_phase;
                    policy[22 + 2 * l] = ph.sin() as f32;
                    policy[23 + 2 * l] = ph.cos() as f32;
                }
            }
            _ => {}
        }
        critic.copy_from_slice(policy);
    }
    fn rewards(&self, _core: &EnvCore, st: &GaitState, r: &mut RewardSink) {
        let w = self.weights;
        r.term(REWARD_TERMS[0], w.alive, st.raw[0]);
        r.term(REWARD_TERMS[1], -w.w_speed, st.raw[1]);
        r.term(REWARD_TERMS[2], -w.w_energy, st.raw[2]);
    }
    fn terminated(&self, _core: &EnvCore, st: &GaitState) -> Option<&'static str> {
        st.last.fell.then_some("fell")
    }
    fn metrics(&self, _core: &EnvCore, st: &GaitState, out: &mut [f32]) {
        out.copy_from_slice(&[st.last.v_des as f32, st.last.v as f32, st.last.energy as f32]);
    }
}

/// One gait-transition environment with step-level access (evaluation, play, probes).
pub struct GaitTransitionEnv {
    task: Arc<GaitTransitionTask>,
    slot: Slot<GaitTransitionTask>,
}

impl std::fmt::Debug for GaitTransitionEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GaitTransitionEnv").field("cfg", self.cfg()).field("time", &self.time()).finish()
    }
}

impl GaitTransitionEnv {
    /// A new environment (call [`GaitTransitionEnv::reset_episode`] before stepping).
    pub fn new(cfg: GaitTransitionConfig) -> Result<Self, TaskError> {
        Self::with_task(GaitTransitionTask::new(cfg)?)
    }
    /// An environment of `task` (e.g. one with another controller).
    pub fn with_task(task: GaitTransitionTask) -> Result<Self, TaskError> {
        let task = Arc::new(task);
        let slot = Slot::new(&*task, 0, 0)?;
        Ok(GaitTransitionEnv { task, slot })
    }
    /// Settings.
    pub fn cfg(&self) -> &GaitTransitionConfig {
        self.task.config()
    }
    /// The task.
    pub fn task(&self) -> &GaitTransitionTask {
        &self.task
    }
    /// The robot model.
    pub fn model(&self) -> &Model {
        self.slot.core.model()
    }
    /// α in use.
    pub fn alpha(&self) -> f64 {
        self.task.alpha
    }
    /// Reward weights in use.
    pub fn weights(&self) -> RewardWeights {
        self.task.weights
    }
    /// The controller (gait generator, estimate).
    pub fn controller(&self) -> &LocomotionController {
        self.slot.core.controller().expect("controller")
    }
    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.slot.core.world().time()
    }
    /// The task state (recording switches and the last step's measurements).
    pub fn state(&self) -> &GaitState {
        &self.slot.state
    }
    /// Mutable task state (set `hold_speed`, `log_contacts`, `frame_every`).
    pub fn state_mut(&mut self) -> &mut GaitState {
        &mut self.slot.state
    }
    /// Metrics of the last policy step.
    pub fn last(&self) -> &StepMetrics {
        &self.slot.state.last
    }
    /// Observation after the last reset or [`GaitTransitionEnv::step_action`].
    pub fn obs(&self) -> &[f32] {
        self.slot.obs()
    }
    /// Writes the observation of the current state (also after [`GaitTransitionEnv::step_gait`]).
    pub fn observe(&self, obs: &mut [f32]) {
        let mut critic = vec![0.0; obs.len()];
        self.task.observe(&self.slot.core, &self.slot.state, &mut Rng::new(0), obs, &mut critic);
    }
    /// Resets the robot standing at rest (the episode is deterministic without noise; `seed`
    /// seeds the sensor noise).
    pub fn reset_episode(&mut self, seed: u64) -> Result<(), TaskError> {
        self.slot.reset_with(&*self.task, seed)
    }
    /// Applies a gait for one policy step; returns whether the robot fell (or the simulation
    /// failed).
    pub fn step_gait(&mut self, g: &GaitAction) -> bool {
        let r = self.task.step_gait(&mut self.slot.core, &mut self.slot.state, g);
        r.is_err() || self.slot.state.last.fell
    }
    /// One policy step with a policy action (observation updated); returns whether the episode
    /// ended in a fall or divergence.
    pub fn step_action(&mut self, action: &[f32]) -> bool {
        self.slot.step(&*self.task, action);
        matches!(self.slot.end, Some(crate::task::EpisodeEnd::Terminated(_)))
    }
    /// Replaces the world's terrain (flat at z = 0 from the constructor; courses run along +x
    /// from the start at the origin); call before [`GaitTransitionEnv::reset_episode`].
    pub fn set_terrain(&mut self, terrain: hilo_sim::Terrain) -> Result<(), TaskError> {
        self.slot.core.set_terrain(terrain)
    }
}

/// Sums of one episode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct EpisodeSummary {
    /// Total return (unscaled).
    pub ret: f64,
    /// Per-term returns (alive, speed, energy).
    pub terms: [f64; 3],
    /// Policy steps taken.
    pub steps: usize,
    /// Whether the episode ended in a fall.
    pub fell: bool,
    /// Battery energy, J.
    pub energy: f64,
    /// Forward distance, m.
    pub distance: f64,
}

/// Runs one episode of `policy` (deterministic actions) from a reset with `seed`; `on_step`
/// sees the env and the decoded gait after every step.
pub fn run_episode(env: &mut GaitTransitionEnv, policy: &Policy, seed: u64, mut on_step: impl FnMut(&mut GaitTransitionEnv, &GaitAction)) -> Result<EpisodeSummary, TaskError> {
    let mut runner = PolicyRunner::new(policy, 1);
    env.reset_episode(seed)?;
    let mut s = EpisodeSummary::default();
    for step in 0..env.cfg().episode_steps {
        let act = runner.act_checked(env.obs(), 1, step)?.to_vec();
        let ended = env.step_action(&act);
        on_step(&mut *env, &GaitAction::from_action(&act));
        let last = env.last();
        for k in 0..3 {
            s.terms[k] += last.terms[k];
        }
        s.energy += last.energy;
        s.distance += last.distance;
        s.steps += 1;
        if ended {
            s.fell = true;
            break;
        }
    }
    s.ret = s.terms.iter().sum();
    Ok(s)
}
