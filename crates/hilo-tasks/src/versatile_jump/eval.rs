//! Versatile-jumping evaluation (thesis §4.3): Table 4.1 (success per jump type, controller +
//! policy vs controller only, nominal and randomised trials), landing errors, the pitch of a
//! backward jump (Fig. 4.6), jump-turn rates (Fig. 4.3b), omni-directional jumps in untrained
//! directions (Fig. 4.3a) and the learning curves of residual vs end-to-end (Fig. 4.5).
//!
//! A jump succeeds when no early termination (§4.2.4) fires from its start to the end of its
//! landing stance; a jump never reached (an earlier one failed) counts as failed.

use super::{JumpState, Landing, TraceRow, VersatileJumpConfig, VersatileJumpTask};
use crate::error::TaskError;
use crate::run::{LoadedPolicy, Policy, PolicyRunner};
use crate::task::Task;
use crate::vec_env::Slot;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One episode's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct Trial {
    /// Landed jumps (touch-down errors).
    pub landings: Vec<Landing>,
    /// Index of the jump during which the episode terminated, and why.
    pub failed_at: Option<(usize, &'static str)>,
    /// Episode return (sum of the weighted terms).
    pub ret: f64,
    /// Per-term returns (alive, position, orientation, contact, heading; weighted).
    pub terms: [f64; 5],
    /// Share of stance ticks in the preparation pose.
    pub preparing: f64,
    /// The simulator's error when the episode diverged.
    pub divergence: Option<String>,
    /// Per-tick trace (when asked for).
    #[serde(skip)]
    pub trace: Vec<TraceRow>,
}

impl Trial {
    /// Jump `k` succeeded: the episode went past its landing stance without a termination.
    pub fn succeeded(&self, k: usize) -> bool {
        self.failed_at.is_none_or(|(j, _)| j > k)
    }
}

/// Runs one episode of `task` with `policy` (deterministic actions) or, with `None`, the
/// acceleration controller alone (zero residual).
pub fn run_trial(task: &Arc<VersatileJumpTask>, policy: Option<&Policy>, seed: u64, trace: bool) -> Result<Trial, TaskError> {
    let mut slot = Slot::new(&**task, 0, seed)?;
    slot.state = JumpState { zero_action: policy.is_none(), record_trace: trace, ..task.new_state(0) };
    slot.reset_with(&**task, seed)?;
    let ad = task.action_spec().dim();
    let mut runner = policy.map(|p| PolicyRunner::new(p, 1));
    let mut act = vec![0.0f32; ad];
    let mut ret = 0.0;
    let mut terms = [0.0; 5];
    for step in 0..task.max_episode_steps() {
        if let Some(r) = runner.as_mut() {
            act.copy_from_slice(r.act_checked(slot.obs(), 1, step)?);
        }
        slot.step(&**task, &act);
        ret += slot.terms().iter().map(|&x| x as f64).sum::<f64>();
        for (t, &x) in terms.iter_mut().zip(slot.terms()) {
            *t += x as f64;
        }
        if let Some(end) = slot.end {
            if let crate::task::EpisodeEnd::Terminated(why) = end {
                let why = if why == "diverged" { "diverged" } else { slot.state.ended.unwrap_or(why) };
                let at = slot.state.jump.min(task.config().jumps.len());
                let mut t = finish(&mut slot.state, Some((at, why)), ret, terms);
                t.divergence = slot.last_divergence.as_ref().map(|d| d.2.clone());
                return Ok(t);
            }
            break;
        }
    }
    Ok(finish(&mut slot.state, None, ret, terms))
}

fn finish(st: &mut JumpState, failed_at: Option<(usize, &'static str)>, ret: f64, terms: [f64; 5]) -> Trial {
    Trial { landings: st.landings.clone(), failed_at, ret, terms, preparing: st.prep_ticks.0 as f64 / st.prep_ticks.1.max(1) as f64, divergence: None, trace: std::mem::take(&mut st.trace) }
}

/// The jump types of Table 4.1 and the jump indices of the default sequence they cover.
pub const JUMP_TYPES: [(&str, [f64; 3]); 5] = [("forward", [1.0, 0.0, 0.0]), ("backward", [-0.5, 0.0, 0.0]), ("left", [0.0, 0.2, 0.0]), ("right", [0.0, -0.2, 0.0]), ("jump-turn", [0.0, 0.0, std::f64::consts::FRAC_PI_2])];

/// One row of Table 4.1.
#[derive(Debug, Clone, Serialize)]
pub struct SuccessRow {
    /// Jump type.
    pub jump: String,
    /// Success with the policy, nominal (deterministic) episode (0 or 1).
    pub policy_nominal: f64,
    /// Success with the policy over the first 5 randomised trials.
    pub policy_5: f64,
    /// ... over all randomised trials.
    pub policy_all: f64,
    /// Controller alone, nominal.
    pub controller_nominal: f64,
    /// Controller alone, first 5 randomised trials.
    pub controller_5: f64,
    /// Controller alone, all randomised trials.
    pub controller_all: f64,
    /// Mean landing error with the policy (nominal), m.
    pub policy_landing_error: f64,
    /// Mean landing error of the controller alone (nominal), m.
    pub controller_landing_error: f64,
}

/// Evaluation settings.
#[derive(Debug, Clone)]
pub struct EvalConfig {
    /// Randomised trials (the first 5 give the 5-trial rates).
    pub trials: usize,
    /// Randomisation of those trials.
    pub randomization: hilo_sim::RandomizationRanges,
    /// Seed of the first trial.
    pub seed: u64,
}

/// Payload 0–1 kg, CoM shift ±1 cm, friction ×0.8–1.2, motor strength ×0.9–1.1, 0–1 physics
/// steps of latency (the training default and the randomised trials).
pub fn mild_randomization() -> hilo_sim::RandomizationRanges {
    hilo_sim::RandomizationRanges { payload_mass: [0.0, 1.0], com_shift: [-0.01, 0.01], friction_scale: [0.8, 1.2], motor_strength: [0.9, 1.1], latency_steps: [0, 1] }
}

impl Default for EvalConfig {
    /// 100 trials of [`mild_randomization`].
    fn default() -> Self {
        EvalConfig { trials: 100, randomization: mild_randomization(), seed: 1 }
    }
}

/// Success rate of the jumps of `kind` over `trials` (each trial: the episode's jumps of that
/// displacement).
fn rate(task: &VersatileJumpTask, trials: &[Trial], kind: [f64; 3]) -> f64 {
    let idx: Vec<usize> = task.config().jumps.iter().enumerate().filter(|(_, j)| kind_of(j) == kind_of(&kind)).map(|(i, _)| i).collect();
    let (mut ok, mut n) = (0usize, 0usize);
    for t in trials {
        for &k in &idx {
            ok += t.succeeded(k) as usize;
            n += 1;
        }
    }
    ok as f64 / n.max(1) as f64
}

/// A jump's type: turns of either sign are one type, as in Table 4.1.
fn kind_of(j: &[f64; 3]) -> [i64; 3] {
    [(j[0] * 100.0).round() as i64, (j[1] * 100.0).round() as i64, (j[2].abs() * 100.0).round() as i64]
}

fn mean_error(task: &VersatileJumpTask, t: &Trial, kind: [f64; 3]) -> f64 {
    let e: Vec<f64> = t.landings.iter().filter(|l| kind_of(&task.config().jumps[l.jump]) == kind_of(&kind)).map(|l| l.error).collect();
    if e.is_empty() { f64::NAN } else { e.iter().sum::<f64>() / e.len() as f64 }
}

/// The full report of `hilo eval versatile-jumping`.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// Checkpoint iteration.
    pub iteration: usize,
    /// Table 4.1.
    pub table: Vec<SuccessRow>,
    /// Nominal episode with the policy.
    pub policy_nominal: Trial,
    /// Nominal episode of the controller alone.
    pub controller_nominal: Trial,
    /// Continuous jump-turns (5 × +90°): mean yaw change per jump with the policy, rad.
    pub turn_per_jump: f64,
    /// ... mean |yaw rate| during the flights, rad/s.
    pub turn_rate_flight: f64,
    /// ... jumps completed of 5.
    pub turn_jumps_completed: usize,
    /// ... the per-tick trace (Fig. 4.3b).
    #[serde(skip)]
    pub turn_trace: Vec<TraceRow>,
    /// Omni-directional jumps (0.3 m in 8 directions, untrained ones included): direction (deg),
    /// landed, error (m).
    pub omni: Vec<(f64, bool, f64)>,
    /// Evaluation wall-clock, s.
    pub wall_seconds: f64,
}

/// Evaluates `p` (and the controller alone) per [`EvalConfig`]; `progress(done, total)`.
pub fn evaluate(p: &LoadedPolicy<VersatileJumpConfig>, ec: &EvalConfig, mut progress: impl FnMut(usize, usize)) -> Result<EvalReport, TaskError> {
    let t0 = std::time::Instant::now();
    let base = p.config.task.clone();
    let nominal = Arc::new(VersatileJumpTask::new(VersatileJumpConfig { randomization: Default::default(), ..base.clone() })?);
    let random = Arc::new(VersatileJumpTask::new(VersatileJumpConfig { randomization: ec.randomization.clone(), ..base.clone() })?);
    let total = 2 * ec.trials + 4 + 8;
    let policy_nominal = run_trial(&nominal, Some(&p.policy), ec.seed, true)?;
    let controller_nominal = run_trial(&nominal, None, ec.seed, true)?;
    progress(2, total);
    let seeds: Vec<u64> = (0..ec.trials as u64).map(|i| ec.seed + 1 + i).collect();
    use rayon::prelude::*;
    let run_all = |pol: Option<&Policy>| -> Result<Vec<Trial>, TaskError> { seeds.par_iter().map(|&s| run_trial(&random, pol, s, false)).collect() };
    let pol_trials = run_all(Some(&p.policy))?;
    progress(2 + ec.trials, total);
    let ctl_trials = run_all(None)?;
    progress(2 + 2 * ec.trials, total);
    let first5 = |t: &[Trial]| t[..t.len().min(5)].to_vec();
    let table = JUMP_TYPES
        .iter()
        .map(|(name, kind)| SuccessRow {
            jump: name.to_string(),
            policy_nominal: rate(&nominal, std::slice::from_ref(&policy_nominal), *kind),
            policy_5: rate(&nominal, &first5(&pol_trials), *kind),
            policy_all: rate(&nominal, &pol_trials, *kind),
            controller_nominal: rate(&nominal, std::slice::from_ref(&controller_nominal), *kind),
            controller_5: rate(&nominal, &first5(&ctl_trials), *kind),
            controller_all: rate(&nominal, &ctl_trials, *kind),
            policy_landing_error: mean_error(&nominal, &policy_nominal, *kind),
            controller_landing_error: mean_error(&nominal, &controller_nominal, *kind),
        })
        .collect();
    // continuous jump-turns
    let q = std::f64::consts::FRAC_PI_2;
    let turns = Arc::new(VersatileJumpTask::new(VersatileJumpConfig { jumps: vec![[0.0, 0.0, q]; 5], randomization: Default::default(), ..base.clone() })?);
    let tt = run_trial(&turns, Some(&p.policy), ec.seed, true)?;
    let turn_per_jump = tt.landings.iter().map(|l| l.achieved[2]).sum::<f64>() / tt.landings.len().max(1) as f64;
    let flight: Vec<f64> = tt.trace.iter().filter(|r| !r.stance).map(|r| r.yaw_rate.abs()).collect();
    let turn_rate_flight = flight.iter().sum::<f64>() / flight.len().max(1) as f64;
    progress(2 + 2 * ec.trials + 4, total);
    // omni-directional jumps
    let mut omni = Vec::new();
    for k in 0..8 {
        let th = k as f64 * std::f64::consts::FRAC_PI_4;
        let d = [0.3 * th.cos(), 0.3 * th.sin(), 0.0];
        let t = Arc::new(VersatileJumpTask::new(VersatileJumpConfig { jumps: vec![[0.0; 3], d], randomization: Default::default(), ..base.clone() })?);
        let r = run_trial(&t, Some(&p.policy), ec.seed, false)?;
        omni.push((th.to_degrees(), r.succeeded(1), r.landings.get(1).map_or(f64::NAN, |l| l.error)));
    }
    progress(total, total);
    Ok(EvalReport { iteration: p.iteration, table, policy_nominal, controller_nominal, turn_per_jump, turn_rate_flight, turn_jumps_completed: tt.landings.len(), turn_trace: tt.trace.clone(), omni, wall_seconds: t0.elapsed().as_secs_f64() })
}

/// Saves `plot` as `dir/name` (the error names the file).
fn save(plot: hilo_viz::plot::LinePlot, dir: &Path, name: &str) -> Result<PathBuf, TaskError> {
    let path = dir.join(name);
    plot.save(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

/// Plots: the pitch of the backward jump with and without the policy (Fig. 4.6), the CoM paths
/// and base height of the nominal episodes, the yaw rate of the continuous jump-turn (Fig. 4.3b).
pub fn write_plots(r: &EvalReport, cfg: &VersatileJumpConfig, dir: &Path) -> Result<Vec<PathBuf>, TaskError> {
    use hilo_viz::plot::{LinePlot, Series};
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let (cyc, back) = (cfg.cycle(), cfg.jumps.iter().position(|j| j[0] < 0.0).unwrap_or(0) as f64);
    let window = |t: &Trial| -> Vec<(f64, f64)> { t.trace.iter().filter(|row| row.time >= back * cyc && row.time <= (back + 1.0) * cyc + cfg.stance_time).map(|row| (row.time - back * cyc, row.rpy[1].to_degrees())).collect() };
    let path = |t: &Trial| -> Vec<(f64, f64)> { t.trace.iter().step_by(5).map(|row| (row.position[0], row.position[1])).collect() };
    let height = |t: &Trial| -> Vec<(f64, f64)> { t.trace.iter().step_by(2).map(|row| (row.time, row.position[2])).collect() };
    let both = |title: &str, x: &str, y: &str, f: &dyn Fn(&Trial) -> Vec<(f64, f64)>| LinePlot::new(title, x, y).with(Series::line("controller + policy", f(&r.policy_nominal))).with(Series::line("controller only", f(&r.controller_nominal)));
    let turn = |f: &dyn Fn(&TraceRow) -> f64| -> Vec<(f64, f64)> { r.turn_trace.iter().step_by(2).map(|row| (row.time, f(row))).collect() };
    Ok(vec![
        save(both("backward jump: base pitch (Fig. 4.6)", "time in jump [s]: stance 0-0.5, flight 0.5-1, landing stance", "pitch [deg]", &window), dir, "backward_pitch.png")?,
        save(both("CoM path of the nominal episode (bird's-eye)", "x [m]", "y [m]", &path), dir, "com_paths.png")?,
        save(both("base height of the nominal episode", "time [s]", "z [m]", &height), dir, "height.png")?,
        save(
            LinePlot::new("continuous jump-turn, 5 x 90 deg (Fig. 4.3b)", "time [s]", "yaw rate [rad/s]").with(Series::line("yaw rate", turn(&|row| row.yaw_rate))).with(Series::line("scheduled stance (1)", turn(&|row| row.stance as u8 as f64))),
            dir,
            "jump_turn_yaw_rate.png",
        )?,
    ])
}

/// One run's learning curve: ARS iterations as episodes (2 × directions × episodes per
/// candidate each) against the mean return of the population.
#[derive(Debug, Clone, Serialize)]
pub struct Curve {
    /// Run folder.
    pub run: String,
    /// Action mode of the run.
    pub mode: String,
    /// (episodes, mean return) per iteration.
    pub points: Vec<(f64, f64)>,
}

/// Reads the learning curves of ARS runs of this task (their `metrics.jsonl` and the run config
/// of their newest checkpoint).
pub fn learning_curves(dirs: &[PathBuf]) -> Result<Vec<Curve>, TaskError> {
    dirs.iter()
        .map(|d| {
            let p = crate::run::load_policy::<VersatileJumpTask>(d)?;
            let per_iter = (2 * p.config.train.es.ars.num_directions * p.config.train.es.episodes.max(1)) as f64;
            let path = d.join("metrics.jsonl");
            let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            let mut points = Vec::new();
            for (i, line) in text.lines().enumerate() {
                let v: serde_json::Value = serde_json::from_str(line).map_err(|e| format!("{}:{}: {e}", path.display(), i + 1))?;
                if let (Some(it), Some(r)) = (v["iteration"].as_f64(), v["mean_return"].as_f64()) {
                    points.push((it * per_iter, r));
                }
            }
            Ok(Curve { run: d.display().to_string(), mode: format!("{:?}", p.config.task.mode), points })
        })
        .collect()
}

/// Fig. 4.5: the curves on one plot (`learning_curves.png` in `dir`).
pub fn plot_curves(curves: &[Curve], dir: &Path) -> Result<PathBuf, TaskError> {
    use hilo_viz::plot::{LinePlot, Series};
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut plot = LinePlot::new("ARS learning curves (Fig. 4.5)", "episodes", "mean return of the population");
    for c in curves {
        plot = plot.with(Series::line(&c.mode, c.points.clone()));
    }
    save(plot, dir, "learning_curves.png")
}
