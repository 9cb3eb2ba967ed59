//! Velocity tracking: the standard end-to-end locomotion task (Rudin et al. 2021, legged_gym;
//! MuJoCo Playground's Go1 joystick) on the hilo platform. A policy at 50 Hz outputs joint-angle
//! offsets around the standing pose, tracked by a joint PD; it is rewarded for following a
//! commanded (v_x, v_y, yaw rate) that is resampled during the episode.
//!
//! Numbers are legged_gym's (`legged_robot_config.py`, A1 overrides in `a1_config.py`; facts §4
//! "Reference tasks" and §5) unless a field doc says otherwise: observation 48 = base linear
//! velocity ×2, angular velocity ×0.25, projected gravity, command ×(2, 2, 0.25), joint angle
//! offsets, joint rates ×0.05, previous action; uniform noise of the reference's magnitudes;
//! reward terms × policy dt. Termination on trunk contact or a tipped base.

mod config;
pub mod eval;
mod entry;

pub use entry::{registry_eval, registry_play, train_settings};

pub use crate::core::{CommandRanges, VelocityCommand};
pub use config::{ObsNoise, RewardWeights, VelocityConfig};

use crate::core::terms::{diff_sq, exp_kernel, limit_violation, soft_limits, sum_sq, AirTime};
use crate::core::{add_uniform_noise, CoreConfig, EnvCore, HeightScan, ObsWriter};
use crate::error::TaskError;
use crate::task::{ActionSpec, EpisodeEnd, ObsGroup, ObsSpec, RewardSink, Task, TaskConfig};
use hilo_learn::rng::Rng;
use hilo_model::spatial::Vec3;

/// Proprioceptive observation width.
pub const OBS_DIM: usize = 48;
/// Observation scales of linear velocity, angular velocity, joint rates (legged_gym `obs_scales`).
const SCALE_LIN: f64 = 2.0;
const SCALE_ANG: f64 = 0.25;
const SCALE_QD: f64 = 0.05;
/// Largest |observation| and |action| passed on (legged_gym `clip_observations`, `clip_actions`).
const CLIP: f64 = 100.0;
/// legged_gym's height scan with the offset at the Go1's 0.3 m base height instead of 0.5 m, so
/// that flat ground reads 0: a flat-ground policy widened to see the scan (`train.init_from`)
/// then starts unchanged, and its first updates do not meet 187 inputs stuck at −1 (measured:
/// with the 0.5 m offset the first PPO iterations of such a run dropped the episodes to 20
/// steps).
const SCAN: HeightScan = HeightScan { offset: 0.3, ..HeightScan::LEGGED_GYM };

/// The velocity-tracking task.
#[derive(Debug, Clone)]
pub struct VelocityTracking {
    cfg: VelocityConfig,
    nj: usize,
    q0: Vec<f64>,
    soft_lower: Vec<f64>,
    soft_upper: Vec<f64>,
    /// Noise half-width of every observation entry, in observation units.
    noise: Vec<f64>,
}

/// Per-environment state.
#[derive(Debug, Clone)]
pub struct VelocityState {
    /// The commanded velocity (fixed by evaluation and play).
    pub cmd: VelocityCommand,
    /// Action of this step and of the previous one (clipped, unscaled).
    pub action: Vec<f64>,
    prev_action: Vec<f64>,
    prev_joint_vel: Vec<f64>,
    air: AirTime,
    /// Base (x, y) at the episode start, m (curriculum distance).
    pub start: [f64; 2],
    /// Terrain type (curriculum column).
    pub column: usize,
    /// Curriculum level of the episode.
    pub level: usize,
}

impl VelocityTracking {
    fn write_obs(&self, core: &EnvCore, st: &VelocityState, out: &mut [f32]) {
        let s = &core.snap;
        let mut w = ObsWriter::new(out, CLIP);
        w.push_all(s.lin_vel.iter().copied(), SCALE_LIN);
        w.push_all(s.ang_vel.iter().copied(), SCALE_ANG);
        w.push_all(s.gravity_base.iter().copied(), 1.0);
        w.push_all([st.cmd.command[0], st.cmd.command[1]], SCALE_LIN);
        w.push(st.cmd.command[2], SCALE_ANG);
        w.push_all(s.joint_pos.iter().zip(&self.q0).map(|(q, q0)| q - q0), 1.0);
        w.push_all(s.joint_vel.iter().copied(), SCALE_QD);
        w.push_all(st.action.iter().copied(), 1.0);
        if self.cfg.height_scan {
            SCAN.write(core, &mut w);
        }
    }

    /// Planar velocity error |v_cmd − v| (base axes, m/s) and yaw-rate error (rad/s) now.
    pub fn tracking_error(core: &EnvCore, st: &VelocityState) -> (f64, f64) {
        let (v, c) = (core.snap.lin_vel, st.cmd.command);
        ((c[0] - v.x).hypot(c[1] - v.y), c[2] - core.snap.ang_vel.z)
    }
}

impl Task for VelocityTracking {
    type Config = VelocityConfig;
    type State = VelocityState;

    fn new(cfg: VelocityConfig) -> Result<Self, TaskError> {
        cfg.validate()?;
        let model = hilo_model::robots::by_name(&cfg.core.robot)?;
        let nj = model.nj();
        if nj != 12 || model.legs.len() != 4 {
            return Err(TaskError::Invalid(format!("core.robot {}: velocity tracking needs a quadruped with 12 joints (has {nj})", cfg.core.robot)));
        }
        let n = &cfg.noise;
        let mut noise: Vec<f64> = [[n.lin_vel * SCALE_LIN; 3], [n.ang_vel * SCALE_ANG; 3], [n.gravity; 3], [0.0; 3]].concat();
        noise.extend([n.joint_pos; 12].iter().chain(&[n.joint_vel * SCALE_QD; 12]).chain(&[0.0; 12]));
        if cfg.height_scan {
            noise.extend(std::iter::repeat_n(cfg.height_noise * SCAN.scale, SCAN.len()));
        }
        let (soft_lower, soft_upper) = soft_limits(&model, cfg.soft_joint_limit);
        let q0 = if cfg.default_pose.is_empty() { model.default_joint_pos.clone() } else { cfg.default_pose.clone() };
        Ok(VelocityTracking { noise, q0, soft_lower, soft_upper, nj, cfg })
    }
    fn config(&self) -> &VelocityConfig {
        &self.cfg
    }
    fn core_config(&self) -> &CoreConfig {
        &self.cfg.core
    }
    fn obs_spec(&self) -> ObsSpec {
        let (mut policy, mut critic) = (vec![ObsGroup::vector("proprio", OBS_DIM)], vec![ObsGroup::vector("proprio_clean", OBS_DIM)]);
        if self.cfg.height_scan {
            policy.push(ObsGroup { name: "height_scan", shape: SCAN.shape().to_vec() });
            critic.push(ObsGroup { name: "height_scan_clean", shape: SCAN.shape().to_vec() });
        }
        ObsSpec { policy, critic }
    }
    fn num_levels(&self) -> usize {
        if self.cfg.terrain.enabled { self.cfg.terrain.levels } else { 1 }
    }
    fn initial_level(&self, _index: usize, rng: &mut Rng) -> usize {
        if self.cfg.terrain.enabled { rng.below(self.cfg.terrain.max_init_level + 1) } else { 0 }
    }
    fn action_spec(&self) -> ActionSpec {
        let m = hilo_model::robots::by_name(&self.cfg.core.robot).expect("validated robot");
        ActionSpec { names: m.joints.iter().map(|j| j.name.clone()).collect(), low: vec![-1.0; self.nj], high: vec![1.0; self.nj] }
    }
    fn metric_names(&self) -> Vec<&'static str> {
        vec!["lin_vel_error", "yaw_rate_error", "forward_velocity", "base_height", "terrain_level"]
    }
    fn max_episode_steps(&self) -> usize {
        (self.cfg.episode_s / self.cfg.core.policy_dt()).round() as usize
    }
    fn reward_scale(&self) -> f64 {
        self.cfg.core.policy_dt()
    }

    fn new_state(&self, index: usize) -> VelocityState {
        let z = vec![0.0; self.nj];
        VelocityState { cmd: VelocityCommand::default(), action: z.clone(), prev_action: z, prev_joint_vel: vec![0.0; self.nj], air: AirTime::default(), start: [0.0; 2], column: self.cfg.terrain.column(index), level: 0 }
    }

    fn reset(&self, core: &mut EnvCore, st: &mut VelocityState, rng: &mut Rng, level: usize) -> Result<(), TaskError> {
        if self.cfg.terrain.enabled {
            core.set_terrain(self.cfg.terrain.terrain(st.column, level, rng.next_u64()))?;
        }
        st.level = level;
        core.reset_standing(rng.next_u64(), [0.0; 3])?;
        st.cmd.reset(&self.cfg.commands, self.cfg.core.policy_dt(), core.snap.rpy.z, rng);
        st.action.fill(0.0);
        st.prev_action.fill(0.0);
        st.prev_joint_vel.fill(0.0);
        st.air = AirTime::default();
        st.start = [core.snap.position.x, core.snap.position.y];
        Ok(())
    }

    fn step(&self, core: &mut EnvCore, st: &mut VelocityState, action: &[f32], rng: &mut Rng) -> Result<(), TaskError> {
        std::mem::swap(&mut st.prev_action, &mut st.action);
        st.prev_joint_vel.copy_from_slice(&core.snap.joint_vel);
        core.set_joint_targets(&self.q0, self.cfg.action_scale, action, (self.cfg.kp, self.cfg.kd), CLIP, &mut st.action);
        core.step_policy()?;
        let dt = self.cfg.core.policy_dt();
        st.air.update(&core.contacts.feet_now, dt);
        st.cmd.step(&self.cfg.commands, dt, core.snap.rpy.z, rng);
        Ok(())
    }

    fn observe(&self, core: &EnvCore, st: &VelocityState, rng: &mut Rng, policy: &mut [f32], critic: &mut [f32]) {
        // the clean observation once (the height scan is most of the cost), the policy's is it
        // plus uniform noise of each entry's half-width
        self.write_obs(core, st, critic);
        add_uniform_noise(critic, &self.noise, self.cfg.noise.enabled, CLIP, rng, policy);
    }

    fn rewards(&self, core: &EnvCore, st: &VelocityState, r: &mut RewardSink) {
        let (w, s, sigma) = (&self.cfg.rewards, &core.snap, self.cfg.tracking_sigma);
        let (ev, ew) = Self::tracking_error(core, st);
        let dt = self.cfg.core.policy_dt();
        let acc: f64 = s.joint_vel.iter().zip(&st.prev_joint_vel).map(|(v, p)| ((v - p) / dt).powi(2)).sum();
        let moving = st.cmd.command[0].hypot(st.cmd.command[1]) > 0.1;
        r.term("tracking_lin_vel", w.tracking_lin_vel, exp_kernel(ev * ev, sigma));
        r.term("tracking_ang_vel", w.tracking_ang_vel, exp_kernel(ew * ew, sigma));
        r.term("lin_vel_z", w.lin_vel_z, s.lin_vel.z * s.lin_vel.z);
        r.term("ang_vel_xy", w.ang_vel_xy, s.ang_vel.x * s.ang_vel.x + s.ang_vel.y * s.ang_vel.y);
        r.term("orientation", w.orientation, s.gravity_base.x * s.gravity_base.x + s.gravity_base.y * s.gravity_base.y);
        r.term("torques", w.torques, sum_sq(&s.joint_torque));
        r.term("dof_acc", w.dof_acc, acc);
        r.term("action_rate", w.action_rate, diff_sq(&st.action, &st.prev_action));
        r.term("dof_pos_limits", w.dof_pos_limits, limit_violation(&s.joint_pos, &self.soft_lower, &self.soft_upper));
        r.term("collision", w.collision, core.contacts.limbs.iter().filter(|c| **c).count() as f64);
        r.term("feet_air_time", w.feet_air_time, if moving { st.air.touchdown_reward(0.5) } else { 0.0 });
        if self.cfg.only_positive_rewards {
            r.clip_total_at_zero("clip_to_positive");
        }
    }

    fn terminated(&self, core: &EnvCore, _st: &VelocityState) -> Option<&'static str> {
        core.fallen(self.cfg.terminate_on_limb_contact, self.cfg.min_upright)
    }

    fn metrics(&self, core: &EnvCore, st: &VelocityState, out: &mut [f32]) {
        let (ev, ew) = Self::tracking_error(core, st);
        out[0] = ev as f32;
        out[1] = ew.abs() as f32;
        out[2] = core.snap.lin_vel.x as f32;
        out[3] = core.snap.height as f32;
        out[4] = st.level as f32;
    }

    /// legged_gym's rule: up a level after walking more than 4 m, down one after less than
    /// half the commanded distance; past the top, a random level.
    fn next_level(&self, core: &EnvCore, st: &VelocityState, level: usize, _end: EpisodeEnd, rng: &mut Rng) -> usize {
        let commanded = st.cmd.command[0].hypot(st.cmd.command[1]) * self.cfg.episode_s * 0.5;
        self.cfg.terrain.next_level_by_distance(level, distance_walked(core, st), 4.0, commanded, rng)
    }
}

/// The base (x, y) displacement since the episode start, m.
pub fn distance_walked(core: &EnvCore, st: &VelocityState) -> f64 {
    let p: Vec3 = core.snap.position;
    (p.x - st.start[0]).hypot(p.y - st.start[1])
}
