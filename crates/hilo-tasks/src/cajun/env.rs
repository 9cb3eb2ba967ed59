//! CAJun on the task platform: [`CajunTask`] implements [`Task`] over the env core (world,
//! leg controller, bridge, resets, contact classes), [`CajunVecEnv`] is the generic
//! [`TaskVecEnv`] of it, and [`CajunEnv`] is one environment with the step-level access that
//! evaluation and play use.
//!
//! Per policy step the task runs `policy_every` controller ticks; the reward terms are summed
//! over the ticks and the termination checks run after every tick (as CJ's jump_env does), so
//! the per-tick state lives in [`CajunState`].

use super::*;
use crate::bridge::robot_state;
use crate::core::{CoreConfig, EnvCore};
use crate::task::{ActionSpec, EpisodeEnd, ObsGroup, ObsSpec, RewardSink, Task, TaskConfig};
use crate::vec_env::{Slot, TaskVecEnv};
use std::sync::Arc;

/// The CAJun task (centroidal policy or the end-to-end baseline).
#[derive(Debug, Clone)]
pub struct CajunTask {
    cfg: CajunConfig,
    core: CoreConfig,
    ctrl: ControllerConfig,
    map: ActionMap,
    model: Model,
    robot: Quadruped,
    terrain: Terrain,
}

/// Per-environment state of [`CajunTask`].
#[derive(Debug, Clone)]
pub struct CajunState {
    /// Cumulative gait phase, rad.
    pub phase: f64,
    /// Jumps (gait cycles) completed.
    pub jumps: usize,
    /// Policy steps of the episode.
    pub steps: usize,
    /// Landing goal (x, y), m.
    pub goal: [f64; 2],
    /// Distance of the current jump, m.
    pub distance: f64,
    schedule_pos: usize,
    /// Last decoded command.
    pub last_command: Option<JumpCommand>,
    /// Unweighted terms × stepping frequency, summed over the ticks of the last step.
    raw: [f64; NUM_TERMS],
    /// Why the last step ended the episode, if it did.
    pub end: Option<EndReason>,
    /// Diagnostics of the last step ([`METRICS`]).
    pub metrics: [f64; 4],
}

impl CajunTask {
    /// The task on `terrain` (every environment on the same).
    pub fn with_terrain(cfg: CajunConfig, terrain: Terrain) -> Result<Self, TaskError> {
        cfg.validate()?;
        let mut model = hilo_model::robots::by_name(&cfg.robot)?;
        crate::joints::scale_dissipation(&mut model, cfg.joint_dissipation);
        let robot = Quadruped::from_model(&model)?;
        let ranges = RandomizationRanges { payload_mass: cfg.randomization.payload_mass, com_shift: cfg.randomization.com_shift, friction_scale: cfg.randomization.friction_scale, motor_strength: cfg.randomization.motor_strength, latency_steps: [cfg.delay_steps; 2] };
        let core = CoreConfig { robot: cfg.robot.clone(), joint_dissipation: cfg.joint_dissipation, sim_dt: cfg.control_dt, control_every: 1, policy_every: cfg.policy_every, randomization: ranges, controller: true, ..CoreConfig::default() };
        Ok(CajunTask { ctrl: controller_config(&cfg), map: ActionMap::new(cfg.gait), core, model, robot, terrain, cfg })
    }

    fn resample_goal(&self, core: &EnvCore, st: &mut CajunState, rng: &mut Rng) {
        let d = if self.cfg.distance_schedule.is_empty() {
            let [lo, hi] = self.cfg.distance_range;
            rng.uniform_range(lo, hi)
        } else {
            let d = self.cfg.distance_schedule[st.schedule_pos % self.cfg.distance_schedule.len()];
            st.schedule_pos += 1;
            d
        };
        let s = core.world().sensors();
        let yaw = hilo_model::rpy::quaternion_wxyz_to_rpy(s.base_quaternion).z;
        st.distance = d;
        st.goal = [s.base_position.x + d * yaw.cos(), s.base_position.y + d * yaw.sin()];
    }

    /// Raw observation inputs of the current state.
    pub fn obs_inputs(&self, core: &EnvCore, st: &CajunState) -> ObsInputs {
        let s = core.world().sensors();
        let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy(s.base_quaternion);
        let legs = LegsState::new(&self.robot, &robot_state(s));
        let bp = s.base_position;
        ObsInputs {
            goal_offset_world: [st.goal[0] - bp.x, st.goal[1] - bp.y, GOAL_HEIGHT - bp.z],
            yaw: rpy.z,
            phase: st.phase,
            height: bp.z,
            pitch: rpy.y,
            velocity: [s.base_linear_velocity.x, s.base_linear_velocity.y, s.base_linear_velocity.z],
            omega: [s.base_angular_velocity.x, s.base_angular_velocity.y, s.base_angular_velocity.z],
            feet: std::array::from_fn(|l| [legs.feet[l].x, legs.feet[l].y, legs.feet[l].z]),
        }
    }

    fn reward_inputs(&self, core: &EnvCore, st: &CajunState, cmd: &JumpCommand, desired: [bool; 4]) -> (RewardInputs, bool) {
        jump_reward_inputs(&self.robot, core, st.goal, st.distance, cmd.out_of_bound, cmd.frequency, desired)
    }

    /// The controller command of a decoded action at the current state.
    fn controller_command(&self, core: &EnvCore, jc: &JumpCommand) -> Command {
        let g = &self.ctrl.stance.gains;
        let z = core.world().sensors().base_position.z;
        let mut c = Command::walk(jc.vx, 0.0, 0.0, z.clamp(0.12, 0.4));
        if !self.cfg.no_swing_residual {
            c.swing_residual = [jc.front, jc.front, jc.rear, jc.rear];
        }
        // v_z and the pitch rate through the CoM PD: k_d (v_des − v) = k_d v_des + k_d (0 − v)
        c.accel_ff[2] = g.kd_pos[2] * jc.vz;
        c.accel_ff[4] = g.kd_ori[1] * jc.pitch_rate;
        c
    }

    fn end_check(&self, core: &EnvCore, st: &CajunState, ri: &RewardInputs, trunk: bool) -> Option<EndReason> {
        let bz = ri.base[2] - core.world().terrain().height(ri.base[0], ri.base[1]).max(-0.5);
        if !ri.base.iter().all(|x| x.is_finite()) {
            Some(EndReason::Diverged)
        } else if ri.upright < self.cfg.min_upright {
            Some(EndReason::Tilted)
        } else if ri.base[2] < self.cfg.min_height || bz < self.cfg.min_height {
            Some(EndReason::TooLow)
        } else if trunk {
            Some(EndReason::BodyContact)
        } else if st.phase / TAU > self.cfg.max_jumps as f64 {
            Some(EndReason::TimeOut)
        } else {
            None
        }
    }
}

/// The reward inputs of a jumping task at the current controller tick (CAJun and perceptive
/// jumping): contacts, foot slip and clearance over the terrain, motor power, base and goal;
/// also whether the trunk touches the ground.
pub(crate) fn jump_reward_inputs(robot: &Quadruped, core: &EnvCore, goal: [f64; 2], distance: f64, out_of_bound: f64, frequency: f64, desired: [bool; 4]) -> (RewardInputs, bool) {
    let world = core.world();
    let s = world.sensors();
    let r: Matrix3<f64> = hilo_model::config::base_rotation(&world.q()[..7]);
    let legs = LegsState::new(robot, &robot_state(s));
    let contacts = core.last_step_contacts();
    let (knees, trunk) = (contacts.limbs, contacts.trunk);
    let bp = s.base_position;
    let vb = Vector3::new(s.base_linear_velocity.x, s.base_linear_velocity.y, s.base_linear_velocity.z);
    let w = Vector3::new(s.base_angular_velocity.x, s.base_angular_velocity.y, s.base_angular_velocity.z);
    let terrain = world.terrain();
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
    let inputs = RewardInputs { motor_power, upright: r[(2, 2)], desired_contact: desired, actual_contact: actual, knee_contact: knees, foot_vel_xy, foot_height, out_of_bound, frequency, base: [bp.x, bp.y, bp.z], goal, distance };
    (inputs, trunk)
}

/// [`CajunConfig`] as a platform config.
impl TaskConfig for CajunConfig {
    fn validate(&self) -> Result<(), TaskError> {
        CajunConfig::validate(self)
    }
    fn docs() -> Vec<(String, String)> {
        crate::config_struct::prefixed("", CAJUN_DOCS)
    }
}

impl Task for CajunTask {
    type Config = CajunConfig;
    type State = CajunState;

    fn new(cfg: CajunConfig) -> Result<Self, TaskError> {
        Self::with_terrain(cfg, Terrain::Flat { height: 0.0 })
    }
    fn config(&self) -> &CajunConfig {
        &self.cfg
    }
    fn core_config(&self) -> &CoreConfig {
        &self.core
    }
    fn controller_config(&self) -> Option<ControllerConfig> {
        Some(self.ctrl)
    }
    fn terrain(&self, _index: usize) -> Result<Terrain, TaskError> {
        Ok(self.terrain.clone())
    }
    fn obs_spec(&self) -> ObsSpec {
        ObsSpec { policy: vec![ObsGroup::vector("jump", OBS_DIM)], critic: vec![ObsGroup::vector("jump", OBS_DIM)] }
    }
    fn action_spec(&self) -> ActionSpec {
        let n = self.cfg.act_dim();
        ActionSpec { names: (0..n).map(|k| format!("a{k}")).collect(), low: vec![-1.0; n], high: vec![1.0; n] }
    }
    fn metric_names(&self) -> Vec<&'static str> {
        METRICS.to_vec()
    }
    fn uses_snapshot(&self) -> bool {
        false
    }
    fn max_episode_steps(&self) -> usize {
        self.cfg.max_policy_steps()
    }
    fn new_state(&self, _index: usize) -> CajunState {
        CajunState { phase: 0.0, jumps: 0, steps: 0, goal: [0.0; 2], distance: 1.0, schedule_pos: 0, last_command: None, raw: [0.0; NUM_TERMS], end: None, metrics: [0.0; 4] }
    }

    fn reset(&self, core: &mut EnvCore, st: &mut CajunState, rng: &mut Rng, _level: usize) -> Result<(), TaskError> {
        // the gait is set before the controller restarts, so its clock starts on it
        if let Some(c) = core.controller_mut() {
            c.set_gait(self.cfg.gait.preset().params());
        }
        core.reset_standing(rng.next_u64(), [0.0; 3])?;
        *st = CajunState { schedule_pos: 0, ..self.new_state(0) };
        self.resample_goal(core, st, rng);
        Ok(())
    }

    fn step(&self, core: &mut EnvCore, st: &mut CajunState, action: &[f32], rng: &mut Rng) -> Result<(), TaskError> {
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
        st.last_command = Some(jc);
        let ctrl = core.controller_mut().expect("CAJun runs the leg controller");
        let mut gp = *ctrl.gait().params();
        gp.frequency_hz = jc.frequency;
        ctrl.set_gait(gp);
        let dt = self.cfg.control_dt;
        st.raw = [0.0; NUM_TERMS];
        st.end = None;
        let x0 = core.world().sensors().base_position.x;
        core.begin_policy_step();
        for _ in 0..self.cfg.policy_every {
            let desired = if let Some(t) = &targets {
                core.controller_mut().expect("controller").advance_gait(dt);
                let (cmd, sensors) = core.command_with_sensors();
                e2e_motor_command(&self.model, t, &sensors.joint_pos, cmd);
                let desired = core.controller().expect("controller").gait().contacts();
                st.phase += TAU * jc.frequency * dt;
                core.command_tick()?;
                desired
            } else {
                let cmd = self.controller_command(core, &jc);
                core.control_tick(&cmd)?;
                st.phase += TAU * jc.frequency * dt;
                core.controller().expect("controller").info().contacts
            };
            let (ri, trunk) = self.reward_inputs(core, st, &jc, desired);
            st.end = self.end_check(core, st, &ri, trunk);
            if st.end.is_some() {
                break;
            }
            let raw = ri.raw_terms();
            for k in 0..NUM_TERMS {
                st.raw[k] += raw[k] * ri.frequency;
            }
        }
        core.end_policy_step();
        st.steps += 1;
        if st.end.is_none() && st.steps >= self.cfg.max_policy_steps() {
            st.end = Some(EndReason::TimeOut);
        }
        let new_jumps = (st.phase / TAU).floor() as usize;
        if new_jumps > st.jumps && st.end.is_none() {
            self.resample_goal(core, st, rng);
        }
        st.jumps = new_jumps;
        let s = core.world().sensors();
        let vx = (s.base_position.x - x0) / (dt * self.cfg.policy_every as f64);
        st.metrics = [jc.frequency, vx, s.base_position.z, st.jumps as f64];
        Ok(())
    }

    fn observe(&self, core: &EnvCore, st: &CajunState, _rng: &mut Rng, policy: &mut [f32], critic: &mut [f32]) {
        observation(&self.obs_inputs(core, st), policy);
        critic.copy_from_slice(policy);
    }

    fn rewards(&self, _core: &EnvCore, st: &CajunState, r: &mut RewardSink) {
        let w = self.cfg.reward_weights();
        for k in 0..NUM_TERMS {
            r.term(REWARD_TERMS[k], w[k], st.raw[k]);
        }
    }

    fn terminated(&self, _core: &EnvCore, st: &CajunState) -> Option<&'static str> {
        EndReason::termination(st.end)
    }

    fn truncated(&self, _core: &EnvCore, st: &CajunState) -> bool {
        st.end == Some(EndReason::TimeOut)
    }

    fn metrics(&self, _core: &EnvCore, st: &CajunState, out: &mut [f32]) {
        for (o, m) in out.iter_mut().zip(st.metrics) {
            *o = m as f32;
        }
    }

}

/// Keys of `[task]` for `hilo config cajun`.
const CAJUN_DOCS: &[(&str, &str)] = &[
    ("robot", "built-in robot (CJ: go1)"),
    ("gait", "pronk or bound"),
    ("policy", "centroidal (CAJun) or end-to-end (the thesis's baseline)"),
    ("solver", "stance GRF solver: closed-form (training) or qp (evaluation, CAJun-QP ablation)"),
    ("control_dt", "physics and controller step, s (CJ 0.002)"),
    ("policy_every", "controller steps per policy step (CJ 5 = 100 Hz)"),
    ("max_jumps", "jumps per episode (CJ 10)"),
    ("episode_seconds", "episode time limit, s"),
    ("distance_range", "jump distance range, m (CJ [0.3, 1.0])"),
    ("distance_schedule", "fixed jump distances, cycled (evaluation); [] = sample distance_range"),
    ("delay_steps", "command delay, controller steps (CJ 5 = 10 ms)"),
    ("randomization", "domain randomisation ranges, per episode (CJ: none)"),
    ("randomization.payload_mass", "payload on the trunk, kg"),
    ("randomization.com_shift", "per-axis trunk CoM shift, m"),
    ("randomization.friction_scale", "friction scale"),
    ("randomization.motor_strength", "motor strength factor"),
    ("swing_pd", "swing joint PD (kp, kd) (CJ 30, 1)"),
    ("grf_mu", "friction coefficient of the GRF solver (CJ 0.6)"),
    ("fixed_frequency", "ablation: fixed stepping frequency, Hz (thesis 1.66); unset = the policy's"),
    ("no_swing_residual", "ablation: ignore the swing residual channels"),
    ("min_height", "terminate below this base height, m"),
    ("min_upright", "terminate when the z of the base's up axis falls below this"),
    ("joint_dissipation", "scale of the joints' damping and dry friction (0 = the reference's Isaac Gym joints)"),
];

/// Many CAJun environments stepped in parallel: the generic platform vector env.
pub type CajunVecEnv = TaskVecEnv<CajunTask>;

impl TaskVecEnv<CajunTask> {
    /// `num_envs` environments of `cfg` on flat ground.
    pub fn for_config(cfg: &CajunConfig, num_envs: usize) -> Result<Self, TaskError> {
        Self::with_terrain(cfg, num_envs, Terrain::Flat { height: 0.0 })
    }

    /// `num_envs` environments on `terrain`.
    pub fn with_terrain(cfg: &CajunConfig, num_envs: usize, terrain: Terrain) -> Result<Self, TaskError> {
        TaskVecEnv::new(Arc::new(CajunTask::with_terrain(cfg.clone(), terrain)?), num_envs)
    }
}

/// Outputs of one CAJun policy step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOut {
    /// Observation after the step.
    pub obs: [f32; OBS_DIM],
    /// Reward terms (weighted, summed over the controller steps).
    pub terms: [f64; NUM_TERMS],
    /// The episode ended, and why.
    pub end: Option<EndReason>,
    /// Diagnostics ([`METRICS`]).
    pub metrics: [f64; 4],
}

/// One CAJun environment with step-level access (evaluation, play, tests): a platform
/// [`Slot`] of [`CajunTask`].
pub struct CajunEnv {
    /// Settings.
    pub cfg: CajunConfig,
    task: Arc<CajunTask>,
    slot: Slot<CajunTask>,
    /// Outputs of the last step.
    pub out: StepOut,
}

impl std::fmt::Debug for CajunEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CajunEnv").field("gait", &self.cfg.gait).field("time", &self.world().time()).field("jumps", &self.jumps()).finish()
    }
}

impl CajunEnv {
    /// A new environment on `terrain`, seeded with `seed` (already reset).
    pub fn new(cfg: CajunConfig, terrain: Terrain, seed: u64) -> Result<Self, TaskError> {
        let task = Arc::new(CajunTask::with_terrain(cfg.clone(), terrain)?);
        let slot = Slot::new(&*task, 0, seed)?;
        Ok(CajunEnv { cfg, task, slot, out: StepOut { obs: [0.0; OBS_DIM], terms: [0.0; NUM_TERMS], end: None, metrics: [0.0; 4] } })
    }
    /// The robot model.
    pub fn model(&self) -> &Model {
        self.slot.core.model()
    }
    /// The simulated world.
    pub fn world(&self) -> &World {
        self.slot.core.world()
    }
    /// The controller.
    pub fn controller(&self) -> &LocomotionController {
        self.slot.core.controller().expect("CAJun runs the leg controller")
    }
    /// Mutable world (e.g. for pushes in evaluation).
    pub fn world_mut(&mut self) -> &mut World {
        self.slot.core.world_mut()
    }
    /// Jumps (gait cycles) completed in this episode.
    pub fn jumps(&self) -> usize {
        self.slot.state.jumps
    }
    /// Cumulative gait phase, rad.
    pub fn phase(&self) -> f64 {
        self.slot.state.phase
    }
    /// Landing goal (x, y) of the current jump and its distance.
    pub fn goal(&self) -> ([f64; 2], f64) {
        (self.slot.state.goal, self.slot.state.distance)
    }
    /// Current observation.
    pub fn obs(&self) -> &[f32] {
        self.slot.obs()
    }
    /// Policy steps taken in this episode.
    pub fn steps(&self) -> usize {
        self.slot.state.steps
    }
    /// Last decoded command.
    pub fn last_command(&self) -> Option<JumpCommand> {
        self.slot.state.last_command
    }
    /// Raw observation inputs of the current state.
    pub fn obs_inputs(&self) -> ObsInputs {
        self.task.obs_inputs(&self.slot.core, &self.slot.state)
    }
    /// Starts a new episode with a fresh RNG stream `seed`.
    pub fn reset_with(&mut self, seed: u64) {
        self.slot.reset_with(&*self.task, seed).expect("reset of a valid CAJun world");
    }
    /// One policy step with a normalised action (width [`CajunConfig::act_dim`]); fills
    /// [`CajunEnv::out`]. Does not reset.
    pub fn step_policy(&mut self, action: &[f32]) -> &StepOut {
        self.slot.step(&*self.task, action);
        let end = match self.slot.end {
            Some(EpisodeEnd::Terminated("diverged")) => Some(EndReason::Diverged),
            _ => self.slot.state.end,
        };
        let mut terms = [0.0; NUM_TERMS];
        for (t, v) in terms.iter_mut().zip(self.slot.terms()) {
            *t = *v as f64;
        }
        let mut obs = [0.0; OBS_DIM];
        obs.copy_from_slice(self.slot.obs());
        self.out = StepOut { obs, terms, end, metrics: self.slot.state.metrics };
        &self.out
    }
}
