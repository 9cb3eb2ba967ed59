//! Evaluation of a velocity-tracking policy: for each of a fixed set of commands, `episodes`
//! robots (training randomisation and noise on) walk for `seconds` with the command held; after a
//! `settle` window the planar velocity error (base axes) and the yaw-rate error are sampled at
//! every policy step. Reports RMSE per command, falls and the mean speed.

use super::{VelocityConfig, VelocityTracking};
use crate::error::TaskError;
use crate::run::{record, rollout, LoadedPolicy};
use crate::task::{EpisodeEnd, Task};
use crate::vec_env::TaskVecEnv;
use serde::Serialize;
use hilo_sim::Terrain;
use std::sync::Arc;

/// The commands evaluated by default: (v_x, v_y, yaw rate).
pub const EVAL_COMMANDS: [[f64; 3]; 6] = [[1.0, 0.0, 0.0], [0.5, 0.0, 0.0], [-0.5, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 0.0, 0.5], [0.0, 0.0, 0.0]];

/// Evaluation settings.
#[derive(Debug, Clone, Serialize)]
pub struct EvalOptions {
    /// Robots per command.
    pub episodes: usize,
    /// Seconds per episode.
    pub seconds: f64,
    /// Seconds before tracking is scored.
    pub settle: f64,
    /// Seed of resets and noise.
    pub seed: u64,
    /// Commands (v_x, v_y, yaw rate).
    pub commands: Vec<[f64; 3]>,
    /// Named terrains; every command is run on each (the curriculum is switched off).
    pub terrains: Vec<(String, Terrain)>,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions { episodes: 16, seconds: 10.0, settle: 2.0, seed: 1000, commands: EVAL_COMMANDS.to_vec(), terrains: vec![("flat".into(), Terrain::Flat { height: 0.0 })] }
    }
}

/// The rough-terrain suite of the target: 10 cm stairs up and down (pyramid, 0.3 m
/// run), 15° slopes up and down, rough ground of 5 cm, and flat for reference.
pub fn rough_suite() -> Vec<(String, Terrain)> {
    let slope = 15f64.to_radians();
    let stairs = |h: f64| Terrain::PyramidStairs { step_height: h, step_depth: 0.3, platform: 0.6, num_steps: 12 };
    vec![
        ("flat".into(), Terrain::Flat { height: 0.0 }),
        ("rough_5cm".into(), Terrain::Rough { amplitude: 0.05, cell_size: 0.2, seed: 3 }),
        ("slope_up_15deg".into(), Terrain::Incline { angle: slope }),
        ("slope_down_15deg".into(), Terrain::Incline { angle: -slope }),
        ("stairs_up_10cm".into(), stairs(0.10)),
        ("stairs_down_10cm".into(), stairs(-0.10)),
    ]
}

/// Tracking of one command.
#[derive(Debug, Clone, Serialize)]
pub struct CommandReport {
    /// Terrain name.
    pub terrain: String,
    /// The command (v_x, v_y m/s, yaw rate rad/s).
    pub command: [f64; 3],
    /// RMS of |v_cmd − v| (planar, base axes) over robots and scored steps until a robot
    /// falls, m/s (NaN, `null` in JSON, when every robot fell before scoring began).
    pub speed_rmse: f64,
    /// RMS of the yaw-rate error, rad/s.
    pub yaw_rate_rmse: f64,
    /// Mean forward velocity (base x) over scored steps, m/s.
    pub mean_vx: f64,
    /// Robots that fell (terminated) before the end.
    pub falls: usize,
    /// Each fall: robot index, simulated time (s) and the termination reason (`trunk_contact`,
    /// `limb_contact`, `tipped`, `non_finite`, `diverged`).
    pub fall_details: Vec<(usize, f64, &'static str)>,
    /// Robots.
    pub episodes: usize,
}

/// The whole evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// Robot.
    pub robot: String,
    /// Training iterations and steps of the policy.
    pub iterations: usize,
    /// See `iterations`.
    pub total_steps: u64,
    /// Settings.
    pub options: EvalOptions,
    /// Per command.
    pub commands: Vec<CommandReport>,
}

/// Runs the evaluation of `policy` (its recorded task config, with `options`).
pub fn evaluate(policy: &LoadedPolicy<VelocityConfig>, options: &EvalOptions) -> Result<EvalReport, TaskError> {
    if options.episodes == 0 || options.episodes > 4096 || !(options.seconds > options.settle && options.settle >= 0.0 && options.seconds <= 600.0) {
        return Err(TaskError::Invalid(format!("eval: episodes {} must be in [1, 4096] and 0 <= settle {} < seconds {} <= 600", options.episodes, options.settle, options.seconds)));
    }
    let mut cfg = policy.config.task.clone();
    cfg.episode_s = cfg.episode_s.max(options.seconds + 1.0);
    cfg.terrain.enabled = false;
    let task = Arc::new(VelocityTracking::new(cfg)?);
    let dt = task.core_config().policy_dt();
    let (steps, settle) = ((options.seconds / dt).round() as usize, (options.settle / dt).round() as usize);
    let mut commands = Vec::new();
    let cases = options.terrains.iter().flat_map(|t| options.commands.iter().map(move |c| (t, *c)));
    for (k, ((name, terrain), command)) in cases.enumerate() {
        let mut env = TaskVecEnv::new(task.clone(), options.episodes)?;
        for s in env.slots_mut() {
            (s.state.cmd.fixed, s.state.cmd.command) = (true, command);
            s.core.set_terrain(terrain.clone())?;
        }
        let (mut se, mut sw, mut vx, mut n) = (0.0, 0.0, 0.0, 0usize);
        let mut fell = vec![false; options.episodes];
        let mut fall_details = Vec::new();
        rollout(&mut env, &policy.policy, steps, options.seed + k as u64, |step, env, _| {
            for (i, s) in env.slots().iter().enumerate() {
                if let (false, Some(EpisodeEnd::Terminated(reason))) = (fell[i], s.end) {
                    fell[i] = true;
                    fall_details.push((i, (step + 1) as f64 * dt, reason));
                }
                if step >= settle && !fell[i] {
                    let (ev, ew) = VelocityTracking::tracking_error(&s.core, &s.state);
                    (se, sw, vx, n) = (se + ev * ev, sw + ew * ew, vx + s.core.snap.lin_vel.x, n + 1);
                }
            }
            true
        })?;
        // no scored sample (every robot fell during the settle window): NaN, not a perfect 0
        let n = if n == 0 { f64::NAN } else { n as f64 };
        commands.push(CommandReport { terrain: name.clone(), command, speed_rmse: (se / n).sqrt(), yaw_rate_rmse: (sw / n).sqrt(), mean_vx: vx / n, falls: fell.iter().filter(|f| **f).count(), fall_details, episodes: options.episodes });
    }
    Ok(EvalReport { robot: task.core_config().robot.clone(), iterations: policy.iteration, total_steps: policy.total_steps, options: options.clone(), commands })
}

/// Walks one robot for `seconds` under `command` (no resampling, no pushes), one frame per
/// policy step with the commanded velocity in the world as the arrow.
pub fn play(policy: &LoadedPolicy<VelocityConfig>, command: [f64; 3], seconds: f64, seed: u64) -> Result<Vec<(Vec<f64>, [bool; 4], [f64; 3])>, TaskError> {
    let mut cfg = policy.config.task.clone();
    cfg.episode_s = cfg.episode_s.max(seconds + 1.0);
    cfg.core.push.interval_s = 0.0;
    let steps = (seconds / cfg.core.policy_dt()).round() as usize;
    let fix = |s: &mut crate::vec_env::Slot<VelocityTracking>| (s.state.cmd.fixed, s.state.cmd.command) = (true, command);
    record(Arc::new(VelocityTracking::new(cfg)?), &policy.policy, steps, seed, fix, |s| {
        let (c, (sy, cy)) = (s.state.cmd.command, s.core.snap.rpy.z.sin_cos());
        [c[0] * cy - c[1] * sy, c[0] * sy + c[1] * cy, 0.0]
    })
}
