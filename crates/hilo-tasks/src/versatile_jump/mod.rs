//! Continuous versatile jumping with a learned residual (thesis chapter 4, §4.2–4.3).
//!
//! An open-loop pronk schedule (1 s cycles: 0.5 s stance, 0.5 s flight) drives a
//! [`LocomotionController`] with the whole-body controller in its acceleration interface
//! ([`WbcBody::Acceleration`], §4.2.2): in stance the jump [`AccelerationController`] computes the
//! 3 linear and the yaw accelerations that reach the lift-off velocity of the commanded jump (or
//! the preparation pose, §4.2.3), the policy adds a residual to them and sets roll and pitch, the
//! closed-form GRF turns the acceleration into reference forces and WBIC into joint commands at
//! 500 Hz; in flight Raibert swing places the feet. A Kalman filter estimates the base.
//!
//! Before each jump the landing target is placed at the base's position plus the jump's
//! displacement in its heading frame ([`VersatileJumpConfig::jumps`]); an episode is the jump list
//! plus the last landing stance. Observation: base height, roll, pitch, heading error, base
//! linear velocity (heading frame) and angular velocity (base frame), feet in the base frame,
//! target offset (heading frame), time left in the cycle, stance flag (26 numbers, the
//! simulator's true state). Reward eq. 4.2 averaged over a policy step's ticks, with a heading
//! term for jump-turns ([`JumpRewards`]). Early termination: base below 8 cm, up-axis z below
//! 0.6, any trunk or limb contact.
//!
//! [`JumpMode::EndToEnd`] is the §4.3.4 baseline in the same environment (joint targets at
//! 50 Hz, same observation, rewards and terminations), [`JumpMode::PolicyOnly`] the ablation
//! without the acceleration controller.

mod config;
pub mod entry;
pub mod eval;
pub mod train;

pub use config::{AccelSettings, JumpMode, JumpRewards, VersatileJumpConfig};

use crate::bridge::robot_state;
use crate::core::{CoreConfig, EnvCore};
use crate::error::TaskError;
use crate::task::{ActionSpec, ObsGroup, ObsSpec, RewardSink, Task};
use hilo_control::controller::{Command, ControllerConfig, WbcBody};
use hilo_control::estimator::EstimatorKind;
use hilo_control::gait::{GaitConvention, GaitParams};
use hilo_control::jump::{AccelInput, AccelerationController};
use hilo_control::legs::LegsState;
use hilo_control::stance::{ComPdGains, StanceSolver};
use hilo_control::swing::SwingConfig;
use hilo_learn::rng::Rng;
use hilo_model::rpy::wrap_angle;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde::Serialize;

/// Observation width.
pub const OBS_DIM: usize = 26;
/// Action width of the residual and policy-only modes.
pub const RESIDUAL_DIM: usize = 6;
/// Reward term names (eq. 4.2 and the heading term).
pub const REWARD_TERMS: [&str; 5] = ["alive", "position", "orientation", "contact", "heading"];

/// One landed jump.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Landing {
    /// Jump index in the episode.
    pub jump: usize,
    /// Commanded displacement (x, y in the heading frame at the jump's start, m; yaw, rad).
    pub command: [f64; 3],
    /// Where the base went: x, y (heading frame at the jump's start, m) and yaw change (rad),
    /// measured at the scheduled touch-down.
    pub achieved: [f64; 3],
    /// Planar distance from the target at touch-down, m.
    pub error: f64,
    /// Heading error at touch-down, rad.
    pub yaw_error: f64,
}

/// One control tick of a recorded trace (eval plots).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceRow {
    /// Time, s.
    pub time: f64,
    /// Base position x, y, z (world), m.
    pub position: [f64; 3],
    /// Roll, pitch, yaw, rad.
    pub rpy: [f64; 3],
    /// Yaw rate (world z), rad/s.
    pub yaw_rate: f64,
    /// Pitch rate (base y), rad/s.
    pub pitch_rate: f64,
    /// Scheduled stance.
    pub stance: bool,
    /// Feet in contact (simulator).
    pub contacts: [bool; 4],
    /// The acceleration controller commanded the preparation pose.
    pub preparing: bool,
}

/// Per-environment state.
#[derive(Debug, Clone, Default)]
pub struct JumpState {
    /// Ignore the policy's action (the controller-only rows of Table 4.1).
    pub zero_action: bool,
    /// Record a [`TraceRow`] per control tick into `trace`.
    pub record_trace: bool,
    /// The trace of the episode (when `record_trace`).
    pub trace: Vec<TraceRow>,
    /// Jumps landed in this episode.
    pub landings: Vec<Landing>,
    /// Current cycle (the jump being prepared or flown; `jumps.len()` = the final stance).
    pub jump: usize,
    /// Landing target: base x, y (world, m) and heading (rad).
    pub target: [f64; 3],
    /// Base x, y and heading at the start of the current jump.
    pub start: [f64; 3],
    /// Why the last step ended the episode.
    pub ended: Option<&'static str>,
    /// Control ticks of the episode in the preparation pose / in stance.
    pub prep_ticks: (usize, usize),
    liftoff: [f64; 4],
    /// Target and distance D of the position/heading terms (`rewards.from_liftoff`).
    reward_ref: ([f64; 3], f64),
    flying: bool,
    preparing: bool,
    pushing: [bool; 2],
    raw: [f64; 5],
    applied: Vec<f64>,
    joint_action: Vec<f32>,
}

/// The versatile-jumping task.
#[derive(Debug, Clone)]
pub struct VersatileJumpTask {
    cfg: VersatileJumpConfig,
    core: CoreConfig,
    ctrl: ControllerConfig,
    accel: AccelerationController,
    q0: Vec<f64>,
}

/// Controller settings of the task: pronk at 1 / cycle Hz, Kalman filter, WBIC in the
/// acceleration interface over closed-form reference forces, CoM PD on roll and pitch only.
pub fn controller_config(cfg: &VersatileJumpConfig) -> ControllerConfig {
    let gait = GaitParams { frequency_hz: 1.0 / cfg.cycle(), swing_ratio: cfg.swing_time / cfg.cycle(), phase_offsets: [0.0; 4], convention: GaitConvention::StartsInStance };
    let mut c = ControllerConfig { gait, estimator: EstimatorKind::Kalman, use_truth: cfg.use_truth, use_wbc: true, wbc_body: WbcBody::Acceleration, ..ControllerConfig::default() };
    c.swing = SwingConfig { clearance: cfg.swing_clearance, kp: cfg.swing_pd[0], kd: cfg.swing_pd[1], foot_z_range: [-0.40, -0.10], ..SwingConfig::default() };
    let [kp, kd] = cfg.orientation_pd;
    let m = cfg.accel.accel_max;
    c.stance.gains = ComPdGains { kp_pos: [0.0; 3], kd_pos: [0.0; 3], kp_ori: [kp, kp, 0.0], kd_ori: [kd, kd, 0.0], lin_min: [-m[0] - 10.0, -m[1] - 10.0, -m[2] - 10.0], lin_max: [m[0] + 10.0, m[1] + 10.0, m[2] + 10.0], ang_max: [m[3] + 20.0; 3] };
    c.stance.solver = StanceSolver::ClosedForm;
    c.stance.velocity_feedback = true;
    (c.stance.kp, c.stance.kd) = (cfg.stance_pd[0], cfg.stance_pd[1]);
    c
}

/// The base rotation R_WB from the simulator's true quaternion.
fn base_rot(s: &hilo_sim::Sensors) -> Matrix3<f64> {
    let [w, x, y, z] = s.base_quaternion;
    *UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z)).to_rotation_matrix().matrix()
}

fn yaw_of(r: &Matrix3<f64>) -> f64 {
    r[(1, 0)].atan2(r[(0, 0)])
}

impl VersatileJumpTask {
    /// Jump `k`'s displacement (the final landing stance stays in place).
    fn displacement(&self, k: usize) -> [f64; 3] {
        self.cfg.jumps.get(k).copied().unwrap_or([0.0; 3])
    }

    /// Base x, y, heading (truth).
    fn pose(core: &EnvCore) -> [f64; 3] {
        let s = core.world().sensors();
        [s.base_position.x, s.base_position.y, yaw_of(&base_rot(s))]
    }

    /// Planar distance of jump `k`, m.
    fn jump_distance(&self, k: usize) -> f64 {
        let d = self.displacement(k);
        (d[0] * d[0] + d[1] * d[1]).sqrt()
    }

    /// Places the target of jump `k` from the current pose.
    fn start_jump(&self, core: &EnvCore, st: &mut JumpState, k: usize) {
        let p = Self::pose(core);
        let d = self.displacement(k);
        let (s, c) = p[2].sin_cos();
        st.jump = k;
        st.start = p;
        st.pushing = [false; 2];
        st.target = [p[0] + c * d[0] - s * d[1], p[1] + s * d[0] + c * d[1], wrap_angle(p[2] + d[2])];
    }

    /// Scheduled phase at time `t`: (cycle index, in stance, stance time left).
    fn schedule(&self, t: f64) -> (usize, bool, f64) {
        let cyc = self.cfg.cycle();
        let k = ((t + 1e-9) / cyc).floor().max(0.0) as usize;
        let u = t - k as f64 * cyc;
        (k, u < self.cfg.stance_time - 1e-9, (self.cfg.stance_time - u).max(0.0))
    }

    /// Before a tick: on a new cycle, record the landing of the last jump and place the next.
    fn advance_schedule(&self, core: &EnvCore, st: &mut JumpState) -> (bool, f64) {
        let (k, stance, left) = self.schedule(core.world().time());
        if k > st.jump {
            let p = Self::pose(core);
            let d = self.displacement(st.jump);
            let (s, c) = st.start[2].sin_cos();
            let (dx, dy) = (p[0] - st.start[0], p[1] - st.start[1]);
            let achieved = [c * dx + s * dy, -s * dx + c * dy, wrap_angle(p[2] - st.start[2])];
            let error = ((p[0] - st.target[0]).powi(2) + (p[1] - st.target[1]).powi(2)).sqrt();
            if st.jump < self.cfg.jumps.len() {
                st.landings.push(Landing { jump: st.jump, command: d, achieved, error, yaw_error: wrap_angle(st.target[2] - p[2]) });
            }
            self.start_jump(core, st, k);
            if !self.cfg.rewards.from_liftoff {
                st.reward_ref = (st.target, self.jump_distance(k));
            }
        }
        if !stance && !st.flying && self.cfg.rewards.from_liftoff {
            st.reward_ref = (st.target, self.jump_distance(st.jump));
        }
        st.flying = !stance;
        (stance, left)
    }

    /// The controller command of one tick in the residual or policy-only mode.
    fn command(&self, core: &EnvCore, st: &mut JumpState, stance: bool, left: f64, res: &[f64; RESIDUAL_DIM]) -> Command {
        let ctrl = core.controller().expect("the residual modes run the controller");
        let s = core.world().sensors();
        let rs = robot_state(s);
        let legs = LegsState::new(&ctrl.robot, &rs);
        let (position, velocity) = if self.cfg.use_truth {
            (Vector3::new(s.base_position.x, s.base_position.y, s.base_position.z), Vector3::new(s.base_linear_velocity_world.x, s.base_linear_velocity_world.y, s.base_linear_velocity_world.z))
        } else {
            let e = ctrl.estimate();
            (e.position, e.velocity)
        };
        let yaw = yaw_of(&legs.rot);
        let yaw_rate = (legs.rot * legs.omega).z;
        st.preparing = false;
        let mut cmd = Command::walk(st.liftoff[0], st.liftoff[1], st.liftoff[3], self.cfg.flight_height);
        cmd.roll_pitch = [res[4], res[5]];
        if stance {
            let feet = legs.feet.iter().fold(Vector3::zeros(), |a, f| a + f) / 4.0;
            let u = AccelInput { position, velocity, yaw, yaw_rate, feet_centroid: position + legs.rot * feet, time_left: left, swing_time: self.cfg.swing_time, target: st.target, displacement: self.displacement(st.jump), committed: st.pushing };
            let (base, preparing) = if self.cfg.mode == JumpMode::Residual {
                let out = self.accel.compute(&u);
                st.liftoff = out.liftoff_velocity;
                st.pushing[0] |= !out.preparing[0];
                st.pushing[1] |= !out.preparing[1];
                (out.accel, out.preparing[0] || out.preparing[1])
            } else {
                ([0.0; 4], false)
            };
            st.prep_ticks.0 += preparing as usize;
            st.prep_ticks.1 += 1;
            st.preparing = preparing;
            cmd.velocity = [st.liftoff[0], st.liftoff[1]];
            cmd.yaw_rate = st.liftoff[3];
            cmd.accel_ff = [base[0] + res[0], base[1] + res[1], base[2] + res[2], 0.0, 0.0, base[3] + res[3]];
        }
        cmd
    }

    /// Adds one tick's raw reward terms; returns the termination reason, if any.
    fn after_tick(&self, core: &EnvCore, st: &mut JumpState, stance: bool) -> Option<&'static str> {
        let s = core.world().sensors();
        let rot = base_rot(s);
        let rpy = hilo_model::rpy::matrix_to_rpy(&rot);
        let p = s.base_position;
        let (tgt, d) = st.reward_ref;
        let dist = self.cfg.rewards.min_distance.max(d);
        let err2 = (p.x - tgt[0]).powi(2) + (p.y - tgt[1]).powi(2);
        let mismatch = (0..4).filter(|&l| s.foot_contact.get(l).copied().unwrap_or(false) != stance).count();
        let n = self.cfg.policy_every as f64;
        let raw = [1.0, -err2 / dist, -(rpy.x * rpy.x + rpy.y * rpy.y), -(mismatch as f64), -wrap_angle(tgt[2] - rpy.z).powi(2)];
        for k in 0..5 {
            st.raw[k] += raw[k] / n;
        }
        if st.record_trace {
            let contacts = std::array::from_fn(|l| s.foot_contact.get(l).copied().unwrap_or(false));
            let w = rot * Vector3::new(s.base_angular_velocity.x, s.base_angular_velocity.y, s.base_angular_velocity.z);
            st.trace.push(TraceRow { time: s.time, position: [p.x, p.y, p.z], rpy: [rpy.x, rpy.y, rpy.z], yaw_rate: w.z, pitch_rate: s.base_angular_velocity.y, stance, contacts, preparing: st.preparing });
        }
        let height = p.z - core.world().terrain().height(p.x, p.y);
        let c = core.last_step_contacts();
        if !p.z.is_finite() {
            Some("non_finite")
        } else if height < self.cfg.min_height {
            Some("base_low")
        } else if rot[(2, 2)] < self.cfg.min_upright {
            Some("tipped")
        } else if c.trunk || c.limbs.iter().any(|x| *x) {
            Some("body_contact")
        } else {
            None
        }
    }
}

impl Task for VersatileJumpTask {
    type Config = VersatileJumpConfig;
    type State = JumpState;

    fn new(cfg: VersatileJumpConfig) -> Result<Self, TaskError> {
        crate::task::TaskConfig::validate(&cfg)?;
        let model = hilo_model::robots::by_name(&cfg.robot)?;
        let core = CoreConfig {
            robot: cfg.robot.clone(),
            sim_dt: cfg.sim_dt,
            control_every: 1,
            policy_every: cfg.policy_every,
            randomization: cfg.randomization.clone(),
            controller: cfg.mode != JumpMode::EndToEnd,
            ..CoreConfig::default()
        };
        let accel = AccelerationController::new(cfg.accel.to_config());
        let ctrl = controller_config(&cfg);
        Ok(VersatileJumpTask { q0: model.standing_configuration()[7..].to_vec(), accel, ctrl, core, cfg })
    }
    fn config(&self) -> &VersatileJumpConfig {
        &self.cfg
    }
    fn core_config(&self) -> &CoreConfig {
        &self.core
    }
    fn controller_config(&self) -> Option<ControllerConfig> {
        (self.cfg.mode != JumpMode::EndToEnd).then_some(self.ctrl)
    }
    fn obs_spec(&self) -> ObsSpec {
        let g = vec![ObsGroup::vector("state", OBS_DIM)];
        ObsSpec { policy: g.clone(), critic: g }
    }
    fn action_spec(&self) -> ActionSpec {
        let names: Vec<String> = match self.cfg.mode {
            JumpMode::EndToEnd => (0..self.q0.len()).map(|j| format!("joint_{j}")).collect(),
            _ => ["a_x", "a_y", "a_z", "a_yaw", "roll", "pitch"].map(String::from).to_vec(),
        };
        let n = names.len();
        ActionSpec { names, low: vec![-1.0; n], high: vec![1.0; n] }
    }
    fn metric_names(&self) -> Vec<&'static str> {
        vec!["jumps_landed", "landing_error", "preparing"]
    }
    fn max_episode_steps(&self) -> usize {
        self.cfg.episode_steps()
    }
    fn new_state(&self, _index: usize) -> JumpState {
        JumpState { landings: Vec::with_capacity(self.cfg.jumps.len()), applied: vec![0.0; self.q0.len()], joint_action: vec![0.0; self.q0.len()], ..JumpState::default() }
    }
    fn reset(&self, core: &mut EnvCore, st: &mut JumpState, rng: &mut Rng, _level: usize) -> Result<(), TaskError> {
        core.reset_standing(rng.next_u64(), [0.0; 3])?;
        st.landings.clear();
        st.trace.clear();
        st.ended = None;
        st.prep_ticks = (0, 0);
        st.liftoff = [0.0; 4];
        st.raw = [0.0; 5];
        self.start_jump(core, st, 0);
        st.flying = false;
        let p = Self::pose(core);
        st.reward_ref = if self.cfg.rewards.from_liftoff { (p, 0.0) } else { (st.target, self.jump_distance(0)) };
        Ok(())
    }
    fn step(&self, core: &mut EnvCore, st: &mut JumpState, action: &[f32], _rng: &mut Rng) -> Result<(), TaskError> {
        let zero = st.zero_action;
        let act = |k: usize| if zero { 0.0 } else { (action[k] as f64).clamp(-1.0, 1.0) };
        let e2e = self.cfg.mode == JumpMode::EndToEnd;
        let mut res = [0.0; RESIDUAL_DIM];
        if e2e {
            let [kp, kd, scale] = self.cfg.e2e_pd;
            let mut a = std::mem::take(&mut st.joint_action);
            for (j, x) in a.iter_mut().enumerate() {
                *x = act(j) as f32;
            }
            core.set_joint_targets(&self.q0, scale, &a, (kp, kd), 1.0, &mut st.applied);
            st.joint_action = a;
        } else {
            for (k, r) in res.iter_mut().enumerate() {
                *r = self.cfg.residual_scale[k] * act(k);
            }
        }
        st.raw = [0.0; 5];
        st.ended = None;
        core.begin_policy_step();
        for _ in 0..self.cfg.policy_every {
            let (stance, left) = self.advance_schedule(core, st);
            if e2e {
                core.command_tick()?;
            } else {
                let cmd = self.command(core, st, stance, left, &res);
                core.control_tick(&cmd)?;
            }
            if let Some(why) = self.after_tick(core, st, stance) {
                st.ended = Some(why);
                break;
            }
        }
        core.end_policy_step();
        Ok(())
    }
    fn observe(&self, core: &EnvCore, st: &JumpState, _rng: &mut Rng, policy: &mut [f32], critic: &mut [f32]) {
        let sn = &core.snap;
        let yaw = sn.rpy.z;
        let (s, c) = yaw.sin_cos();
        let to_h = |x: f64, y: f64| (c * x + s * y, -s * x + c * y);
        let v = sn.lin_vel_world;
        let (vx, vy) = to_h(v.x, v.y);
        let (tx, ty) = to_h(st.target[0] - sn.position.x, st.target[1] - sn.position.y);
        let (_, stance, _) = self.schedule(sn.time);
        let cyc = self.cfg.cycle();
        let left = cyc - (sn.time - (sn.time / cyc).floor() * cyc);
        let mut o = [0.0f64; OBS_DIM];
        o[..10].copy_from_slice(&[sn.height, sn.rpy.x, sn.rpy.y, wrap_angle(st.target[2] - yaw), vx, vy, v.z, sn.ang_vel.x, sn.ang_vel.y, sn.ang_vel.z]);
        for l in 0..4 {
            let f = sn.rot.transpose() * (sn.feet[l] - sn.position);
            o[10 + 3 * l..13 + 3 * l].copy_from_slice(&[f.x, f.y, f.z]);
        }
        o[22..].copy_from_slice(&[tx, ty, left, stance as u8 as f64]);
        for (d, x) in policy.iter_mut().zip(o) {
            *d = x as f32;
        }
        critic.copy_from_slice(policy);
    }
    fn rewards(&self, _core: &EnvCore, st: &JumpState, r: &mut RewardSink) {
        let w = &self.cfg.rewards;
        let weights = [w.alive, w.position, w.orientation, w.contact, w.heading];
        for k in 0..5 {
            r.term(REWARD_TERMS[k], weights[k], st.raw[k]);
        }
    }
    fn terminated(&self, _core: &EnvCore, st: &JumpState) -> Option<&'static str> {
        st.ended
    }
    fn metrics(&self, _core: &EnvCore, st: &JumpState, out: &mut [f32]) {
        let err = st.landings.last().map_or(0.0, |l| l.error);
        let prep = st.prep_ticks.0 as f64 / st.prep_ticks.1.max(1) as f64;
        out.copy_from_slice(&[st.landings.len() as f32, err as f32, prep as f32]);
    }
}
