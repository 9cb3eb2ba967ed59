//! Perceptive jumping on the task platform: [`PerceptiveJumpTask`] implements [`Task`] over the
//! env core. Per policy step it runs `policy_every` controller ticks; each tick re-clips the
//! command around the measured state (JC `step`), redraws the pitch perturbation when due, and
//! sums the reward terms × stepping frequency; the termination checks run after every tick.

use super::*;
use crate::bridge::robot_state;
use crate::cajun::{jump_reward_inputs, EndReason};
use crate::core::{CoreConfig, EnvCore};
use crate::task::{ActionSpec, EpisodeEnd, ObsGroup, ObsSpec, RewardSink, Task, TaskConfig};
use hilo_control::controller::{Command, ControllerConfig};
use hilo_control::gait::GaitPreset;
use hilo_control::legs::{LegsState, Quadruped};
use hilo_learn::rng::Rng;
use hilo_model::spatial::Vec3;
use hilo_sim::{RandomizationRanges, Terrain};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::{PI, TAU};

/// The perceptive jumping task.
#[derive(Debug, Clone)]
pub struct PerceptiveJumpTask {
    cfg: PerceptiveJumpConfig,
    core: CoreConfig,
    ctrl: ControllerConfig,
    robot: Quadruped,
    course: Option<Terrain>,
}

/// Per-environment state of [`PerceptiveJumpTask`].
#[derive(Debug, Clone)]
pub struct PerceptiveJumpState {
    /// Cumulative gait phase, rad.
    pub phase: f64,
    /// Jumps (gait cycles) completed.
    pub jumps: usize,
    /// Policy steps of the episode.
    pub steps: usize,
    /// Landing goal (x, y, z) in the world, m (z = 0.268 above the terrain there).
    pub goal: [f64; 3],
    /// Heading the goal was placed along, rad.
    pub desired_yaw: f64,
    /// Base position at the episode start, m.
    pub start: [f64; 3],
    /// Terrain type (column of the grid).
    pub column: usize,
    /// Curriculum level of the episode.
    pub level: usize,
    /// Heightmap bias of the episode: x shift of the samples and height offset, m.
    pub bias: [f64; 2],
    /// Current perturbation torque about world y, N·m, and the time it is redrawn, s.
    perturbation: (f64, f64),
    /// Last decoded command.
    pub last_command: Option<PerceptiveCommand>,
    raw: [f64; NUM_TERMS],
    /// Why the last step ended the episode, if it did.
    pub end: Option<EndReason>,
    /// Diagnostics of the last step ([`METRICS`]).
    pub metrics: [f64; 6],
}

impl PerceptiveJumpState {
    /// Distance travelled in the episode: horizontal distance from the start plus the height
    /// gained (JC's curriculum distance), m.
    pub fn travelled(&self, base: [f64; 3]) -> f64 {
        let h = ((base[0] - self.start[0]).powi(2) + (base[1] - self.start[1]).powi(2)).sqrt();
        h + (base[2] - self.start[2]).max(0.0)
    }
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(TAU) - PI
}

/// The base's roll, pitch, yaw, the rotation R_yawᵀ R (base → yaw frame) and the base's linear
/// and angular velocity in the yaw frame.
fn yaw_frame(core: &EnvCore) -> (Vector3<f64>, Matrix3<f64>, Vector3<f64>, Vector3<f64>) {
    let s = core.world().sensors();
    let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy(s.base_quaternion);
    let r = hilo_model::config::base_rotation(&core.world().q()[..7]);
    let r_level = hilo_model::rpy::yaw_matrix(rpy.z).transpose() * r;
    let v = r_level * Vector3::new(s.base_linear_velocity.x, s.base_linear_velocity.y, s.base_linear_velocity.z);
    let w = r_level * Vector3::new(s.base_angular_velocity.x, s.base_angular_velocity.y, s.base_angular_velocity.z);
    (Vector3::new(rpy.x, rpy.y, rpy.z), r_level, v, w)
}

impl PerceptiveJumpTask {
    /// The task on a fixed `course` instead of the grid (evaluation courses: staircases, single
    /// steps and gaps); the start jitter is off.
    pub fn with_course(cfg: PerceptiveJumpConfig, course: Terrain) -> Result<Self, TaskError> {
        course.validate()?;
        Ok(PerceptiveJumpTask { course: Some(course), ..<Self as Task>::new(cfg)? })
    }

    /// The leg controller: CAJun's bound (no position feedback, roll-only orientation feedback,
    /// μ 0.6, no apex clearance) with JC's roll k_d 1 and the stance velocity feedback.
    fn controller(cfg: &PerceptiveJumpConfig) -> ControllerConfig {
        let cj = crate::cajun::CajunConfig { gait: crate::cajun::Gait::Bound, solver: cfg.solver, swing_pd: cfg.swing_pd, grf_mu: cfg.grf_mu, ..Default::default() };
        let mut c = crate::cajun::controller_config(&cj);
        c.gait = GaitPreset::Bound.params();
        c.stance.gains.kd_ori = [1.0, 10.0, 10.0];
        c.stance.velocity_feedback = cfg.velocity_feedback;
        c.stance.kd = cfg.feedback_kd;
        c
    }

    /// The 30 terrain heights relative to the base at the sample points along the heading
    /// (with the episode's bias when `biased`), m.
    pub fn heights(&self, core: &EnvCore, st: &PerceptiveJumpState, biased: bool) -> [f64; NUM_HEIGHTS] {
        let s = core.world().sensors();
        let yaw = hilo_model::rpy::quaternion_wxyz_to_rpy(s.base_quaternion).z;
        let (sn, cs) = yaw.sin_cos();
        let (bx, bz) = if biased { (st.bias[0], st.bias[1]) } else { (0.0, 0.0) };
        let p = s.base_position;
        let t = core.world().terrain();
        std::array::from_fn(|k| {
            let x = height_sample_x(k) + bx;
            t.height(p.x + cs * x, p.y + sn * x) - p.z + bz
        })
    }

    /// Raw observation inputs of the current state.
    pub fn obs_inputs(&self, core: &EnvCore, st: &PerceptiveJumpState) -> ObsInputs {
        let s = core.world().sensors();
        let (rpy, r_level, v, w) = yaw_frame(core);
        let legs = LegsState::new(&self.robot, &robot_state(s));
        let bp = s.base_position;
        let g = hilo_model::rpy::yaw_matrix(rpy.z).transpose() * Vector3::new(st.goal[0] - bp.x, st.goal[1] - bp.y, 0.0);
        let ctrl = core.controller().expect("perceptive jumping runs the leg controller");
        let gait = ctrl.gait();
        ObsInputs {
            goal_local: [g.x, g.y],
            desired_contact: gait.contacts(),
            leg_phase: std::array::from_fn(|l| gait.leg_phase(l).cycle_phase),
            pitch: rpy.y,
            velocity: [v.x, v.y, v.z],
            omega: [w.x, w.y, w.z],
            feet: std::array::from_fn(|l| {
                let f = r_level * legs.feet[l];
                [f.x, f.y, f.z]
            }),
        }
    }

    fn place_goal(&self, core: &EnvCore, st: &mut PerceptiveJumpState) {
        let s = core.world().sensors();
        let yaw = hilo_model::rpy::quaternion_wxyz_to_rpy(s.base_quaternion).z;
        let d = self.cfg.goal_distance;
        let (x, y) = (s.base_position.x + d * yaw.cos(), s.base_position.y + d * yaw.sin());
        st.desired_yaw = yaw;
        st.goal = [x, y, GOAL_HEIGHT + core.world().terrain().height(x, y)];
    }

    /// The controller command of `c` clipped around the measured state (JC `step`): v_x, v_y
    /// within ±1 m/s of the measured yaw-frame velocity, roll within ±0.2 rad, pitch within ±0.6
    /// rad, yaw rate within ±1 rad/s of the measured one; the base height is the one the swing
    /// legs land from (only they read it: the CoM PD has no height stiffness).
    fn controller_command(&self, core: &EnvCore, c: &PerceptiveCommand) -> Command {
        let p = core.world().sensors().base_position;
        let z = if self.cfg.height_above_terrain { p.z - core.world().terrain().height(p.x, p.y) } else { p.z };
        let (rpy, _, v, w) = yaw_frame(core);
        let mut cmd = Command::walk(c.velocity[0].clamp(v.x - 1.0, v.x + 1.0), c.velocity[1].clamp(v.y - 1.0, v.y + 1.0), c.rates[2].clamp(w.z - 1.0, w.z + 1.0), z.clamp(0.05, 1.5));
        cmd.roll_pitch = [c.roll_pitch[0].clamp(rpy.x - 0.2, rpy.x + 0.2), c.roll_pitch[1].clamp(rpy.y - 0.6, rpy.y + 0.6)];
        cmd.swing_residual = c.residuals;
        cmd.vertical_velocity_pitch_rate = [c.velocity[2], c.rates[1]];
        cmd
    }

    fn end_check(&self, core: &EnvCore, st: &PerceptiveJumpState, upright: f64, base: [f64; 3], trunk: bool) -> Option<EndReason> {
        if !base.iter().all(|x| x.is_finite()) {
            return Some(EndReason::Diverged);
        }
        let clearance = base[2] - core.world().terrain().height(base[0], base[1]);
        if upright < self.cfg.min_upright {
            Some(EndReason::Tilted)
        } else if clearance < self.cfg.min_height {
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

impl TaskConfig for PerceptiveJumpConfig {
    fn validate(&self) -> Result<(), TaskError> {
        PerceptiveJumpConfig::validate(self)
    }
    fn docs() -> Vec<(String, String)> {
        let mut d = crate::config_struct::prefixed("", CONFIG_DOCS);
        d.extend(crate::config_struct::prefixed("", grid::GRID_DOCS));
        d
    }
}

impl Task for PerceptiveJumpTask {
    type Config = PerceptiveJumpConfig;
    type State = PerceptiveJumpState;

    fn new(cfg: PerceptiveJumpConfig) -> Result<Self, TaskError> {
        cfg.validate()?;
        let mut model = hilo_model::robots::by_name(&cfg.robot)?;
        crate::joints::scale_dissipation(&mut model, cfg.joint_dissipation);
        let robot = Quadruped::from_model(&model)?;
        let ranges = RandomizationRanges { friction_scale: [cfg.friction_scale; 2], latency_steps: [cfg.delay_steps; 2], ..RandomizationRanges::default() };
        let core = CoreConfig { robot: cfg.robot.clone(), joint_dissipation: cfg.joint_dissipation, sim_dt: cfg.control_dt, control_every: 1, policy_every: cfg.policy_every, randomization: ranges, controller: true, ..CoreConfig::default() };
        Ok(PerceptiveJumpTask { ctrl: Self::controller(&cfg), core, robot, cfg, course: None })
    }
    fn config(&self) -> &PerceptiveJumpConfig {
        &self.cfg
    }
    fn core_config(&self) -> &CoreConfig {
        &self.core
    }
    fn controller_config(&self) -> Option<ControllerConfig> {
        Some(self.ctrl)
    }
    fn obs_spec(&self) -> ObsSpec {
        let groups = vec![ObsGroup::vector("task", TASK_DIM), ObsGroup::vector("robot", ROBOT_DIM), ObsGroup::vector("heights", NUM_HEIGHTS)];
        ObsSpec { policy: groups.clone(), critic: groups }
    }
    fn action_spec(&self) -> ActionSpec {
        let names = ["frequency", "height", "vx", "vy", "vz", "roll", "pitch", "roll_rate", "pitch_rate", "yaw_rate", "front_x", "front_y", "front_z", "rear_x", "rear_y", "rear_z"];
        ActionSpec { names: names.iter().map(|s| s.to_string()).collect(), low: vec![-1.0; ACT_DIM], high: vec![1.0; ACT_DIM] }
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
    fn num_levels(&self) -> usize {
        if self.cfg.terrain.enabled { self.cfg.terrain.levels } else { 1 }
    }
    fn initial_level(&self, _index: usize, rng: &mut Rng) -> usize {
        if self.cfg.terrain.enabled { rng.below(self.cfg.terrain.max_init_level + 1) } else { 0 }
    }
    fn new_state(&self, index: usize) -> PerceptiveJumpState {
        PerceptiveJumpState { phase: 0.0, jumps: 0, steps: 0, goal: [0.0; 3], desired_yaw: 0.0, start: [0.0; 3], column: self.cfg.terrain.column(index), level: 0, bias: [0.0; 2], perturbation: (0.0, 0.0), last_command: None, raw: [0.0; NUM_TERMS], end: None, metrics: [0.0; 6] }
    }

    fn reset(&self, core: &mut EnvCore, st: &mut PerceptiveJumpState, rng: &mut Rng, level: usize) -> Result<(), TaskError> {
        let g = &self.cfg.terrain;
        match &self.course {
            Some(t) => core.set_terrain(t.clone())?,
            None => core.set_terrain(g.terrain(st.column, level, rng))?,
        }
        if let Some(c) = core.controller_mut() {
            c.set_gait(GaitPreset::Bound.params());
        }
        let j = if g.enabled && self.course.is_none() { g.spawn_jitter } else { 0.0 };
        let offset = [rng.uniform_range(-j, j), rng.uniform_range(-j, j), 0.0];
        core.reset_standing(rng.next_u64(), offset)?;
        if self.cfg.com_shift_x != 0.0 {
            let r = hilo_sim::Randomization { com_shift: [self.cfg.com_shift_x, 0.0, 0.0], friction_scale: self.cfg.friction_scale, latency_steps: self.cfg.delay_steps, ..hilo_sim::Randomization::default() };
            core.world_mut().set_randomization(&r)?;
        }
        let [bx, bz] = self.cfg.height_bias;
        let column = st.column;
        *st = PerceptiveJumpState { column, level, bias: [rng.uniform_range(-bx, bx), rng.uniform_range(-bz, bz)], ..self.new_state(0) };
        st.column = column;
        let p = core.world().sensors().base_position;
        st.start = [p.x, p.y, p.z];
        self.place_goal(core, st);
        Ok(())
    }

    fn step(&self, core: &mut EnvCore, st: &mut PerceptiveJumpState, action: &[f32], rng: &mut Rng) -> Result<(), TaskError> {
        let c = decode_action(action);
        st.last_command = Some(c);
        let ctrl = core.controller_mut().expect("perceptive jumping runs the leg controller");
        let mut gp = *ctrl.gait().params();
        gp.frequency_hz = c.frequency;
        ctrl.set_gait(gp);
        let dt = self.cfg.control_dt;
        st.raw = [0.0; NUM_TERMS];
        st.end = None;
        let x0 = core.world().sensors().base_position.x;
        core.begin_policy_step();
        for _ in 0..self.cfg.policy_every {
            let t = core.world().time();
            if t >= st.perturbation.1 {
                let m = self.cfg.pitch_torque;
                st.perturbation = (rng.uniform_range(-m, m), t + 1.0 / self.cfg.perturbation_rate);
                core.world_mut().set_external_wrench(Vec3::zeros(), Vec3::new(0.0, st.perturbation.0, 0.0));
            }
            let cmd = self.controller_command(core, &c);
            core.control_tick(&cmd)?;
            st.phase += TAU * c.frequency * dt;
            let info = core.controller().expect("controller").info();
            let (desired, grf_cost) = (info.contacts, info.stance.grf_cost);
            let goal = [st.goal[0], st.goal[1]];
            let (ri, trunk) = jump_reward_inputs(&self.robot, core, goal, self.cfg.goal_distance, c.out_of_bound, c.frequency, desired);
            st.end = self.end_check(core, st, ri.upright, ri.base, trunk);
            if st.end.is_some() {
                break;
            }
            let cj = ri.raw_terms();
            let yaw = hilo_model::rpy::quaternion_wxyz_to_rpy(core.world().sensors().base_quaternion).z;
            let ground = core.world().terrain().height(ri.base[0], ri.base[1]);
            let raw = [1.0, cj[1], cj[2], cj[3], cj[4], cj[5], cj[6], cj[7], -(ri.base[2] - st.goal[2]).powi(2), -wrap(yaw - st.desired_yaw).powi(2), (ri.base[2] - ground).min(0.6), -grf_cost.max(0.0).sqrt()];
            for k in 0..NUM_TERMS {
                st.raw[k] += raw[k] * c.frequency;
            }
        }
        core.end_policy_step();
        st.steps += 1;
        if st.end.is_none() && st.steps >= self.cfg.max_policy_steps() {
            st.end = Some(EndReason::TimeOut);
        }
        let new_jumps = (st.phase / TAU).floor() as usize;
        if new_jumps > st.jumps && st.end.is_none() {
            self.place_goal(core, st);
        }
        st.jumps = new_jumps;
        let p = core.world().sensors().base_position;
        let vx = (p.x - x0) / (dt * self.cfg.policy_every as f64);
        st.metrics = [c.frequency, vx, p.z, st.jumps as f64, st.level as f64, st.travelled([p.x, p.y, p.z])];
        Ok(())
    }

    fn observe(&self, core: &EnvCore, st: &PerceptiveJumpState, _rng: &mut Rng, policy: &mut [f32], critic: &mut [f32]) {
        observation(&self.obs_inputs(core, st), &self.heights(core, st, true), policy);
        critic.copy_from_slice(policy);
    }

    fn rewards(&self, _core: &EnvCore, st: &PerceptiveJumpState, r: &mut RewardSink) {
        for k in 0..NUM_TERMS {
            let w = if k < NUM_TERMS - 1 { REWARD_WEIGHTS[k] } else { self.cfg.qp_cost_weight };
            r.term(REWARD_TERMS[k], w, st.raw[k]);
        }
    }

    fn terminated(&self, _core: &EnvCore, st: &PerceptiveJumpState) -> Option<&'static str> {
        EndReason::termination(st.end)
    }

    fn truncated(&self, _core: &EnvCore, st: &PerceptiveJumpState) -> bool {
        st.end == Some(EndReason::TimeOut)
    }

    fn metrics(&self, _core: &EnvCore, st: &PerceptiveJumpState, out: &mut [f32]) {
        for (o, m) in out.iter_mut().zip(st.metrics) {
            *o = m as f32;
        }
    }

    fn next_level(&self, core: &EnvCore, st: &PerceptiveJumpState, level: usize, _end: EpisodeEnd, rng: &mut Rng) -> usize {
        let p = core.world().sensors().base_position;
        self.cfg.terrain.next_level(level, st.travelled([p.x, p.y, p.z]), rng)
    }
}

