//! Learned energy-efficient gait transitions over convex MPC (thesis chapter 3; facts §4
//! "Ch.3 GaitChangeEnv").
//!
//! A gait policy at 20 Hz chooses stepping frequency, swing ratio and three phase offsets
//! (convention A, facts §3); a [`LocomotionController`] with the convex-MPC stance solver tracks
//! the commanded forward speed at 500 Hz in a hilo-sim [`World`]. The reward is thesis eq. 3.3
//! with the motor power model of eq. 3.17–3.20 ([`power`]).
//!
//! - [`GaitTransitionEnv`] is a hilo-learn [`Env`]: one episode of the speed ramp. Batched with
//!   [`hilo_learn::env::BatchEnv`] it is a `VecEnv` for PPO; [`GaitObjective`] scores ES candidates
//!   with one episode each and records every reward term.
//! - [`train`] runs CMA-ES / ARS / PPO and writes metrics and checkpoints; [`eval`] compares the
//!   learned policy with the hand-tuned gaits of thesis Table 3.1.
//!
//! Choices (see `docs/gait_transition.md`): the desired speed ramps 0 → 2.5 m/s over 15 s and
//! holds for 5 s (the reference code's profile, not the thesis text's 1 m/s², so that every speed
//! bin gets the same training time); the rewards are accumulated per 2 ms controller step and
//! summed over the 25 steps of a policy step, as the reference does (an episode's best return is
//! 400 · 25 · 3 = 30 000).

pub mod eval;
pub mod train;

use crate::error::TaskError;
use crate::bridge::{robot_state, sim_command};
use hilo_control::controller::{Command, ControllerConfig, LocomotionController};
use hilo_control::gait::{GaitConvention, GaitParams, GaitPreset};
use hilo_control::stance::StanceSolver;
use hilo_learn::env::Env;
use hilo_learn::es::{Evaluation, EsPolicy, Objective};
use hilo_learn::rng::Rng;
use hilo_learn::stats::RunningMeanStd;
use hilo_model::Model;
use hilo_sim::{MotorCommand as SimCommand, SensorNoise, SimConfig, Terrain, World};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::sync::Mutex;

/// Action width: f, (sin, cos) of the FL, RR, RL offsets, swing ratio.
pub const ACT_DIM: usize = 8;
/// Observation width of the thesis observation [v̄, v̂_x, v̂_y, v̂_z].
pub const OBS_DIM: usize = 4;
/// Observation width of the extended observation (adds roll, pitch, yaw, gyro, 12 joint angles,
/// sin/cos of the four leg phases).
pub const OBS_DIM_EXTENDED: usize = OBS_DIM + 6 + 12 + 8;
/// Names of the reward terms, in the order they are written.
pub const REWARD_TERMS: [&str; 3] = ["alive", "speed", "energy"];
/// Frequency range of the action, Hz (facts §3: FE [0.001, 4]).
pub const FREQ_RANGE: (f64, f64) = (0.001, 4.0);
/// Swing-ratio range of the action (FE [0.01, 0.99]).
pub const SWING_RANGE: (f64, f64) = (0.01, 0.99);
/// Gear ratio of the A1 motors (thesis §3.7.2).
pub const A1_GEAR_RATIO: f64 = 9.1;
/// r / k² of the A1 motor at the motor side (thesis eq. 3.19), W/(N·m)².
pub const A1_MOTOR_R_OVER_K2: f64 = 25.0;

/// The desired forward speed over an episode: linear ramp from 0 to `max_speed` over
/// `ramp_seconds`, then hold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpeedProfile {
    /// Top speed, m/s.
    pub max_speed: f64,
    /// Ramp duration, s (15 s in the reference code; 2.5 s is the thesis text's 1 m/s²).
    pub ramp_seconds: f64,
}

impl SpeedProfile {
    /// Desired speed at time `t`.
    pub fn at(&self, t: f64) -> f64 {
        if self.ramp_seconds <= 0.0 {
            return self.max_speed;
        }
        self.max_speed * (t / self.ramp_seconds).clamp(0.0, 1.0)
    }
}

/// Environment settings. Defaults: A1, thesis observation, FE timing and reward.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaitTransitionConfig {
    /// Built-in robot ("a1" as in the thesis, or "go1").
    pub robot: String,
    /// Extended observation (IMU, joint angles, gait phases).
    pub extended_obs: bool,
    /// Physics step, s (1 or 2 ms).
    pub sim_dt: f64,
    /// Controller period, s (2 ms, thesis eq. 3.1).
    pub control_dt: f64,
    /// Controller steps per policy step (25 → 20 Hz).
    pub policy_every: usize,
    /// Policy steps per episode (400 × 50 ms = 20 s).
    pub episode_steps: usize,
    /// Desired speed profile.
    pub profile: SpeedProfile,
    /// Survival bonus c per controller step.
    pub alive: f64,
    /// Speed-penalty weight w_v.
    pub w_speed: f64,
    /// Energy-penalty weight w_e.
    pub w_energy: f64,
    /// Heat coefficient α of eq. 3.20 (None: 0.3 for A1, 25 / gear² for other robots).
    pub alpha: Option<f64>,
    /// Mass m in the energy penalty and the CoT, kg (None: 15 kg for A1 as in the thesis, the
    /// model's mass otherwise).
    pub reward_mass: Option<f64>,
    /// Floor of v̄ in the relative-error and CoT denominators, m/s (FE 0.3).
    pub min_speed: f64,
    /// Fall when the base is at most this high, m (FE 0.18).
    pub fall_height: f64,
    /// Fall when R\[2,2\] (cosine of the tilt) is at most this (FE 0.85).
    pub fall_upright: f64,
    /// IMU sensor noise in the simulator.
    pub noise: bool,
    /// Controller uses the simulator's true base velocity (off: Kalman filter, as the thesis).
    pub use_truth: bool,
    /// Scale of the robot's joint damping and dry friction in the simulator (0, the default =
    /// the reference's PyBullet URDF joints, which have neither; 1 = hilo's model as built,
    /// whose damping roughly triples every gait's CoT through the α τ² heat; docs/gait_transition.md).
    pub joint_dissipation: f64,
}

impl Default for GaitTransitionConfig {
    fn default() -> Self {
        GaitTransitionConfig {
            robot: "a1".into(),
            extended_obs: false,
            sim_dt: 0.002,
            control_dt: 0.002,
            policy_every: 25,
            episode_steps: 400,
            profile: SpeedProfile { max_speed: 2.5, ramp_seconds: 15.0 },
            alive: 3.0,
            w_speed: 1.0,
            w_energy: 0.37,
            alpha: None,
            reward_mass: None,
            min_speed: 0.3,
            fall_height: 0.18,
            fall_upright: 0.85,
            noise: false,
            use_truth: false,
            joint_dissipation: 0.0,
        }
    }
}

impl GaitTransitionConfig {
    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        if self.extended_obs { OBS_DIM_EXTENDED } else { OBS_DIM }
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
        heat_coefficient(A1_MOTOR_R_OVER_K2, g)
    }

    /// Mass of the energy penalty for `model`, kg.
    pub fn mass_for(&self, model: &Model) -> f64 {
        self.reward_mass.unwrap_or(if model.name.eq_ignore_ascii_case("a1") { 15.0 } else { model.total_mass() })
    }

    fn validate(&self) -> Result<(), TaskError> {
        if !(self.sim_dt > 0.0 && self.sim_dt <= 0.002) {
            return Err(format!("sim_dt {} is outside (0, 0.002] s", self.sim_dt).into());
        }
        let sub = (self.control_dt / self.sim_dt).round();
        if sub < 1.0 || (sub * self.sim_dt - self.control_dt).abs() > 1e-9 {
            return Err(format!("control_dt {} is not a multiple of sim_dt {}", self.control_dt, self.sim_dt).into());
        }
        if self.policy_every == 0 || self.episode_steps == 0 {
            return Err("policy_every and episode_steps must be positive".into());
        }
        crate::joints::check_dissipation("joint_dissipation", self.joint_dissipation)?;
        Ok(())
    }
}

/// CMA-ES σ0 / ARS noise for the fan-in initialisation ([`HiddenInit::default_sigma`]): of the
/// 0.01 and 0.004 tried, 0.004 kept every candidate of the population standing and reached the
/// better return (docs/gait_transition.md).
pub const SIGMA_FAN_IN: f64 = 0.004;

/// Heat coefficient α = (r/k²) / N² at the joint side of a motor with gear ratio N (eq. 3.20).
pub fn heat_coefficient(r_over_k2: f64, gear_ratio: f64) -> f64 {
    r_over_k2 / (gear_ratio * gear_ratio)
}

/// Electrical power of one motor, eq. 3.18/3.20: max(τ q̇ + α τ², 0), W (no regenerative braking).
pub fn motor_power(tau: f64, qd: f64, alpha: f64) -> f64 {
    (tau * qd + alpha * tau * tau).max(0.0)
}

/// Battery power of all motors (the sum of per-motor clamped powers, eq. 3.3's numerator), W.
pub fn power(tau: &[f64], qd: &[f64], alpha: f64) -> f64 {
    tau.iter().zip(qd).map(|(&t, &w)| motor_power(t, w, alpha)).sum()
}

/// The three reward terms of eq. 3.3 for one controller step (already signed and weighted):
/// (alive, speed, energy). `v_des`, `v` in m/s, `power` in W.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    /// c.
    pub alive: f64,
    /// w_v.
    pub w_speed: f64,
    /// w_e.
    pub w_energy: f64,
    /// m, kg.
    pub mass: f64,
    /// Floor of v̄ in the denominators, m/s.
    pub min_speed: f64,
}

impl RewardWeights {
    /// (c, −w_v s², −w_e P / (m g max(v̄, v_min))) with s = clip((v̄ − v) / max(v̄, v_min), −1, 1).
    pub fn terms(&self, v_des: f64, v: f64, power: f64) -> [f64; 3] {
        let denom = v_des.max(self.min_speed);
        let s = ((v_des - v) / denom).clamp(-1.0, 1.0);
        [self.alive, -self.w_speed * s * s, -self.w_energy * power / (self.mass * 9.8 * denom)]
    }
}

/// A gait command decoded from a policy action.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GaitAction {
    /// Stepping frequency, Hz.
    pub frequency_hz: f64,
    /// Swing ratio.
    pub swing_ratio: f64,
    /// Offsets of FL, RR, RL relative to FR, rad in (−π, π].
    pub offsets: [f64; 3],
}

impl GaitAction {
    /// Decodes an 8-dim action in [−1, 1] (clipped; NaN is read as 0): a[0] → f ∈ [0.001, 4] Hz,
    /// (a[1], a[2]), (a[3], a[4]), (a[5], a[6]) → offsets of FL, RR, RL as atan2(sin, cos),
    /// a[7] → swing ratio ∈ [0.01, 0.99] (FE gait_change_env.py).
    pub fn from_action(a: &[f32]) -> Self {
        let c = |i: usize| {
            let x = a[i] as f64;
            if x.is_finite() { x.clamp(-1.0, 1.0) } else { 0.0 }
        };
        let lerp = |(lo, hi): (f64, f64), x: f64| lo + (hi - lo) * 0.5 * (x + 1.0);
        GaitAction {
            frequency_hz: lerp(FREQ_RANGE, c(0)),
            swing_ratio: lerp(SWING_RANGE, c(7)),
            offsets: [c(1).atan2(c(2)), c(3).atan2(c(4)), c(5).atan2(c(6))],
        }
    }

    /// The action (in [−1, 1]) that decodes to these parameters (sin/cos of unit length).
    pub fn to_action(&self) -> [f32; ACT_DIM] {
        let inv = |(lo, hi): (f64, f64), x: f64| (2.0 * (x - lo) / (hi - lo) - 1.0).clamp(-1.0, 1.0) as f32;
        let mut a = [0.0f32; ACT_DIM];
        a[0] = inv(FREQ_RANGE, self.frequency_hz);
        for k in 0..3 {
            a[1 + 2 * k] = self.offsets[k].sin() as f32;
            a[2 + 2 * k] = self.offsets[k].cos() as f32;
        }
        a[7] = inv(SWING_RANGE, self.swing_ratio);
        a
    }

    /// Controller gait parameters (convention A, FR offset 0).
    pub fn params(&self) -> GaitParams {
        GaitParams {
            frequency_hz: self.frequency_hz,
            swing_ratio: self.swing_ratio,
            phase_offsets: [0.0, self.offsets[0], self.offsets[1], self.offsets[2]],
            convention: GaitConvention::StartsInSwing,
        }
    }

    /// From a preset's parameters (offsets taken relative to FR).
    pub fn from_params(p: &GaitParams) -> Self {
        let w = |x: f64| (x - p.phase_offsets[0]).sin().atan2((x - p.phase_offsets[0]).cos());
        GaitAction { frequency_hz: p.frequency_hz, swing_ratio: p.swing_ratio, offsets: [w(p.phase_offsets[1]), w(p.phase_offsets[2]), w(p.phase_offsets[3])] }
    }
}

/// What one policy step measured (sums over its controller steps).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StepMetrics {
    /// Simulated time at the end of the step, s.
    pub time: f64,
    /// Desired speed at the end of the step, m/s.
    pub v_des: f64,
    /// Mean forward speed over the step (truth, yaw frame), m/s.
    pub v: f64,
    /// Battery energy of the step (eq. 3.20 power × dt), J.
    pub energy: f64,
    /// Forward distance covered in the step, m.
    pub distance: f64,
    /// The reward terms (alive, speed, energy) summed over the step.
    pub terms: [f64; 3],
    /// Planned contacts at every controller step of the step (FR, FL, RR, RL).
    pub fell: bool,
}

/// The gait-transition environment (one robot).
pub struct GaitTransitionEnv {
    /// Settings.
    pub cfg: GaitTransitionConfig,
    model: Model,
    world: World,
    ctrl: LocomotionController,
    sim_cmd: SimCommand,
    substeps: usize,
    alpha: f64,
    weights: RewardWeights,
    height: f64,
    step_count: usize,
    /// Metrics of the last policy step.
    pub last: StepMetrics,
    /// Planned contacts of the last policy step, one row per controller step.
    pub contact_log: Vec<[bool; 4]>,
    /// Record planned contacts into [`GaitTransitionEnv::contact_log`].
    pub log_contacts: bool,
    /// Desired-speed override: `Some(v)` holds v̄ = v after a 1 m/s² ramp (evaluation bins).
    pub hold_speed: Option<f64>,
    /// Record a [`PlayFrame`] every this many seconds of simulated time into
    /// [`GaitTransitionEnv::frames`] (for `hilo play`; `None` in training).
    pub frame_every: Option<f64>,
    /// Frames recorded during the last policy step (see `frame_every`).
    pub frames: Vec<PlayFrame>,
    next_frame: f64,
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

impl std::fmt::Debug for GaitTransitionEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GaitTransitionEnv").field("cfg", &self.cfg).field("time", &self.world.time()).finish()
    }
}

impl GaitTransitionEnv {
    /// A new environment (call [`Env::reset`] before stepping).
    pub fn new(cfg: GaitTransitionConfig) -> Result<Self, TaskError> {
        cfg.validate()?;
        let mut model = hilo_model::robots::by_name(&cfg.robot)?;
        crate::joints::scale_dissipation(&mut model, cfg.joint_dissipation);
        let mut ccfg = ControllerConfig { gait: GaitPreset::SlowTrot.params(), use_truth: cfg.use_truth, ..ControllerConfig::default() };
        ccfg.stance.solver = StanceSolver::Mpc;
        let ctrl = LocomotionController::new(&model, ccfg)?;
        let world = World::new(model.clone(), Terrain::Flat { height: 0.0 }, SimConfig { dt: cfg.sim_dt, ..SimConfig::default() })?;
        let substeps = (cfg.control_dt / cfg.sim_dt).round() as usize;
        let alpha = cfg.alpha_for(&model);
        let weights = RewardWeights { alive: cfg.alive, w_speed: cfg.w_speed, w_energy: cfg.w_energy, mass: cfg.mass_for(&model), min_speed: cfg.min_speed };
        let height = model.standing_height - 0.02;
        let nj = model.nj();
        Ok(GaitTransitionEnv {
            cfg,
            model,
            world,
            ctrl,
            sim_cmd: SimCommand::zeros(nj),
            substeps,
            alpha,
            weights,
            height,
            step_count: 0,
            last: StepMetrics::default(),
            contact_log: Vec::new(),
            log_contacts: false,
            hold_speed: None,
            frame_every: None,
            frames: Vec::new(),
            next_frame: 0.0,
        })
    }

    /// The robot model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// α in use.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Reward weights in use.
    pub fn weights(&self) -> RewardWeights {
        self.weights
    }

    /// The controller (gait generator, estimate).
    pub fn controller(&self) -> &LocomotionController {
        &self.ctrl
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.world.time()
    }

    /// Desired speed at time `t`.
    pub fn desired_speed(&self, t: f64) -> f64 {
        match self.hold_speed {
            Some(v) => v.min(t * 1.0),
            None => self.cfg.profile.at(t),
        }
    }

    /// Resets the robot standing at rest (the episode is deterministic without noise; `rng`
    /// seeds the sensor noise).
    pub fn reset_episode(&mut self, seed: u64, obs: &mut [f32]) {
        self.world.seed(seed);
        if self.cfg.noise {
            self.world.set_sensor_noise(SensorNoise { gyro: 0.005, accel: 0.005, orientation: 0.003, ..SensorNoise::default() });
        }
        self.world.reset_standing(self.model.standing_height).expect("standing reset of a valid model");
        let p0 = self.world.sensors().base_position;
        self.ctrl.set_gait(GaitPreset::SlowTrot.params());
        self.ctrl.reset(nalgebra::Vector3::new(p0.x, p0.y, p0.z), nalgebra::Vector3::zeros());
        self.step_count = 0;
        self.last = StepMetrics::default();
        self.contact_log.clear();
        self.frames.clear();
        self.next_frame = 0.0;
        self.observe(obs);
    }

    /// Applies a decoded gait and runs one policy step; returns whether the robot fell.
    pub fn step_gait(&mut self, g: &GaitAction) -> bool {
        self.ctrl.set_gait(g.params());
        self.contact_log.clear();
        self.frames.clear();
        let (dt, sub) = (self.cfg.control_dt, self.substeps);
        let mut m = StepMetrics::default();
        let x0 = self.world.sensors().base_position.x;
        let nj = self.model.nj();
        let mut fell = false;
        let mut vsum = 0.0;
        let mut n = 0usize;
        for _ in 0..self.cfg.policy_every {
            let t = self.world.time();
            let v_des = self.desired_speed(t + dt);
            let state = robot_state(self.world.sensors());
            let cmd = self.ctrl.step(&state, &Command::walk(v_des, 0.0, 0.0, self.height), dt);
            if self.log_contacts {
                self.contact_log.push(self.ctrl.info().contacts);
            }
            sim_command(&cmd, &mut self.sim_cmd);
            let mut p_mean = 0.0;
            let mut ok = self.world.set_command(&self.sim_cmd).is_ok();
            for _ in 0..sub {
                if !ok {
                    break;
                }
                ok = self.world.step().is_ok();
                let s = self.world.sensors();
                p_mean += power(&s.joint_torque[..nj], &s.joint_vel[..nj], self.alpha) / sub as f64;
            }
            let s = self.world.sensors();
            if let Some(every) = self.frame_every.filter(|_| s.time + 1e-9 >= self.next_frame) {
                self.next_frame += every;
                let contacts = std::array::from_fn(|l| s.foot_contact.get(l).copied().unwrap_or(false));
                self.frames.push(PlayFrame { time: s.time, q: self.world.q().to_vec(), contacts, v_des });
            }
            let r = hilo_model::config::base_rotation(&self.world.q()[..7]);
            let yaw = r[(1, 0)].atan2(r[(0, 0)]);
            let vw = s.base_linear_velocity_world;
            let v = yaw.cos() * vw.x + yaw.sin() * vw.y;
            let terms = self.weights.terms(v_des, v, p_mean);
            for k in 0..3 {
                m.terms[k] += terms[k];
            }
            m.energy += p_mean * dt;
            vsum += v;
            n += 1;
            m.v_des = v_des;
            if !ok || !s.base_position.z.is_finite() || s.base_position.z <= self.cfg.fall_height || r[(2, 2)] <= self.cfg.fall_upright {
                fell = true;
                break;
            }
        }
        m.time = self.world.time();
        m.v = vsum / n.max(1) as f64;
        m.distance = self.world.sensors().base_position.x - x0;
        m.fell = fell;
        self.last = m;
        self.step_count += 1;
        fell
    }

    /// Writes the observation of the current state.
    pub fn observe(&self, obs: &mut [f32]) {
        let t = self.world.time();
        let est = if self.cfg.use_truth { self.world.sensors().base_linear_velocity_world } else { self.ctrl.estimate().velocity };
        obs[0] = self.desired_speed(t) as f32;
        for k in 0..3 {
            obs[1 + k] = est[k] as f32;
        }
        if self.cfg.extended_obs {
            let s = self.world.sensors();
            let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy(s.imu.quaternion);
            for k in 0..3 {
                obs[4 + k] = rpy[k] as f32;
                obs[7 + k] = s.imu.angular_velocity[k] as f32;
            }
            for j in 0..12 {
                obs[10 + j] = s.joint_pos_measured.get(j).copied().unwrap_or(0.0) as f32;
            }
            for l in 0..4 {
                let ph = self.ctrl.gait().leg_phase(l).cycle_phase;
                obs[22 + 2 * l] = ph.sin() as f32;
                obs[23 + 2 * l] = ph.cos() as f32;
            }
        }
    }

    /// Policy steps taken in this episode.
    pub fn steps_taken(&self) -> usize {
        self.step_count
    }
}

impl Env for GaitTransitionEnv {
    fn obs_dim(&self) -> usize {
        self.cfg.obs_dim()
    }
    fn act_dim(&self) -> usize {
        ACT_DIM
    }
    fn reward_terms(&self) -> Vec<String> {
        REWARD_TERMS.iter().map(|s| s.to_string()).collect()
    }
    fn action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        (vec![-1.0; ACT_DIM], vec![1.0; ACT_DIM])
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f32]) {
        let seed = rng.next_u64();
        self.reset_episode(seed, obs);
    }
    fn step(&mut self, action: &[f32], obs: &mut [f32], terms: &mut [f32]) -> bool {
        let fell = self.step_gait(&GaitAction::from_action(action));
        for k in 0..3 {
            terms[k] = self.last.terms[k] as f32;
        }
        self.observe(obs);
        fell
    }
}

/// The thesis policy: one hidden layer of 256 tanh units, tanh output (actions in [−1, 1]).
pub fn thesis_policy(obs_dim: usize) -> EsPolicy {
    let mut spec = hilo_learn::nn::MlpSpec::new(obs_dim, &[256], ACT_DIM, hilo_learn::nn::Activation::Tanh);
    spec.output = hilo_learn::nn::Activation::Tanh;
    EsPolicy::Mlp(spec)
}

/// How the hidden layer of the thesis policy is initialised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HiddenInit {
    /// The reference's N(0, 0.01²) weights and zero biases (FE train_cmaes.py, written for ReLU
    /// units). With tanh units and speeds ≤ 2.5 m/s the pre-activations stay below ≈ 0.05, so
    /// the policy starts almost affine in the observation.
    Reference,
    /// Weights and biases U(±1/√fan_in) (PyTorch's `nn.Linear` default): with 4 inputs the
    /// pre-activations span ≈ ±2 over the speed range, so the 256 tanh units are nonlinear
    /// features of the speed and the output layer can shape gait parameters per speed band
    /// (the default: measured in docs/gait_transition.md).
    #[default]
    FanIn,
}

impl HiddenInit {
    /// The ES step size (CMA-ES σ0, ARS noise) that goes with this initialisation: FE's 0.03
    /// for the reference; smaller for fan-in, where each output sums 256 order-one features
    /// (docs/gait_transition.md: σ 0.01 let up to 44 % of a population fall).
    pub fn default_sigma(self) -> f64 {
        match self {
            HiddenInit::Reference => 0.03,
            HiddenInit::FanIn => SIGMA_FAN_IN,
        }
    }
}

/// Initial parameters of the thesis policy: hidden layer per `init`, output weights 0 and
/// output bias set so that the initial policy commands `prior` (a slow trot by default), the
/// action prior that lets a small ES budget start from a gait that walks. Pass `None` for the
/// reference's all-zero output (f = 2 Hz, swing 0.5, all offsets 0: a pronk).
pub fn initial_params(policy: &EsPolicy, prior: Option<GaitAction>, init: HiddenInit, seed: u64) -> Vec<f32> {
    let mut p = vec![0.0f32; policy.num_params()];
    let EsPolicy::Mlp(spec) = policy else { return p };
    let mut rng = Rng::new(seed);
    let (w0, b0) = spec.offsets(0);
    let fan_in = spec.sizes[0] as f64;
    match init {
        HiddenInit::Reference => {
            for x in &mut p[w0..b0] {
                *x = 0.01 * rng.normal() as f32;
            }
        }
        HiddenInit::FanIn => {
            let bound = 1.0 / fan_in.sqrt();
            for x in &mut p[w0..b0 + spec.sizes[1]] {
                *x = (bound * (2.0 * rng.uniform() - 1.0)) as f32;
            }
        }
    }
    if let Some(g) = prior {
        let (_, b1) = spec.offsets(spec.num_layers() - 1);
        let a = g.to_action();
        for k in 0..ACT_DIM {
            // Unit-length sin/cos pairs saturate tanh; scale them into its range.
            let x = if (1..7).contains(&k) { 0.8 * a[k] } else { a[k].clamp(-0.95, 0.95) };
            p[b1 + k] = x.atanh();
        }
    }
    p
}

/// The default action prior: slow trot (2 Hz, swing 0.5, offsets π, π, 0).
pub fn trot_prior() -> GaitAction {
    GaitAction { frequency_hz: 2.0, swing_ratio: 0.5, offsets: [PI, PI, 0.0] }
}

/// Sums of one episode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct EpisodeSummary {
    /// Total return.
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

/// Runs one episode of `policy` with `params` (observations normalised by `norm` if given).
pub fn run_episode(env: &mut GaitTransitionEnv, policy: &EsPolicy, params: &[f32], norm: Option<&RunningMeanStd>, seed: u64, mut on_step: impl FnMut(&GaitTransitionEnv, &GaitAction, &[f32])) -> (EpisodeSummary, RunningMeanStd) {
    let od = env.cfg.obs_dim();
    let (mut obs, mut nobs, mut act) = (vec![0.0f32; od], vec![0.0f32; od], vec![0.0f32; ACT_DIM]);
    let mut scratch = policy.scratch();
    let mut stats = RunningMeanStd::new(od);
    env.reset_episode(seed, &mut obs);
    let mut s = EpisodeSummary::default();
    for _ in 0..env.cfg.episode_steps {
        stats.push(&obs);
        nobs.copy_from_slice(&obs);
        if let Some(n) = norm {
            n.normalize(&mut nobs, 10.0, 1e-8);
        }
        policy.act(params, &nobs, &mut act, &mut scratch);
        let g = GaitAction::from_action(&act);
        let fell = env.step_gait(&g);
        on_step(env, &g, &act);
        for k in 0..3 {
            s.terms[k] += env.last.terms[k];
        }
        s.energy += env.last.energy;
        s.distance += env.last.distance;
        s.steps += 1;
        env.observe(&mut obs);
        if fell {
            s.fell = true;
            break;
        }
    }
    s.ret = s.terms.iter().sum();
    (s, stats)
}

/// ES objective: one episode per candidate; every episode's summary is recorded so the training
/// log can report each reward term.
#[derive(Debug)]
pub struct GaitObjective {
    /// Environment settings.
    pub cfg: GaitTransitionConfig,
    /// Policy shape.
    pub policy: EsPolicy,
    /// Summaries of the episodes run since the last [`GaitObjective::drain`].
    pub log: Mutex<Vec<EpisodeSummary>>,
}

impl GaitObjective {
    /// An objective for `cfg` with `policy`.
    pub fn new(cfg: GaitTransitionConfig, policy: EsPolicy) -> Result<Self, TaskError> {
        GaitTransitionEnv::new(cfg.clone())?;
        Ok(GaitObjective { cfg, policy, log: Mutex::new(Vec::new()) })
    }

    /// Takes the recorded summaries.
    pub fn drain(&self) -> Vec<EpisodeSummary> {
        std::mem::take(&mut *self.log.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

impl Objective for GaitObjective {
    fn evaluate(&self, params: &[f32], seed: u64, obs_norm: Option<&RunningMeanStd>) -> Evaluation {
        let mut env = GaitTransitionEnv::new(self.cfg.clone()).expect("validated in GaitObjective::new");
        let (s, stats) = run_episode(&mut env, &self.policy, params, obs_norm, seed, |_, _, _| {});
        self.log.lock().unwrap_or_else(|e| e.into_inner()).push(s);
        Evaluation { ret: s.ret, steps: s.steps as u64, obs_stats: stats }
    }
}
