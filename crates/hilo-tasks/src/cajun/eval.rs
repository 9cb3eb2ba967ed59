//! Evaluation of a trained CAJun policy (thesis §5.5): total CoM displacement after 6 jumps at a
//! 1 m command (Table 5.3), the response to an alternating 1.0 / 0.3 m command (Fig. 5.4: per-jump
//! distance and air time), a gap-width sweep (Table 5.2) and a payload sweep (Fig. 5.8).
//!
//! Every run is one deterministic episode (mean action) of a single [`CajunEnv`] with the GRF
//! solver the policy was trained with unless asked otherwise. The exact QP can be swapped in for
//! a closed-form policy, but that is a different controller: with two stance legs (bound) the
//! QP respects the friction pyramid and lowers f_z to avoid the pitch moment it cannot cancel,
//! where the clipped least squares the policy learned with pushes hard and clips f_xy
//! (docs/cajun.md has the measurement).

use crate::error::TaskError;
use crate::run::{Policy, RunConfig};
use super::{CajunConfig, CajunEnv, CajunTask, EndReason};
use hilo_control::stance::StanceSolver;
use hilo_learn::policy::{ActorCritic, PolicyInference};
use hilo_sim::Terrain;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// A loaded PPO policy with the run config it was trained with.
#[derive(Debug, Clone)]
pub struct LoadedPolicy {
    /// Networks.
    pub ac: ActorCritic,
    /// The run config recorded in the checkpoint.
    pub config: RunConfig<CajunConfig>,
    /// Training iterations of the checkpoint.
    pub iteration: usize,
    /// Environment steps of the checkpoint.
    pub total_steps: u64,
    /// The checkpoint folder or stem it was read from.
    pub source: std::path::PathBuf,
}

impl LoadedPolicy {
    /// From a platform checkpoint of CAJun (PPO only: the evaluation uses the actor's mean).
    pub fn from_loaded(p: crate::run::LoadedPolicy<CajunConfig>) -> Result<Self, TaskError> {
        match p.policy {
            Policy::Ppo(ac) => Ok(LoadedPolicy { ac, config: p.config, iteration: p.iteration, total_steps: p.total_steps, source: p.source }),
            Policy::Es { .. } | Policy::Sac(_) => Err(TaskError::Invalid(format!("{}: the CAJun evaluation needs a PPO checkpoint", p.source.display()))),
        }
    }
}

/// Loads a CAJun checkpoint (a `hilo train cajun` folder or a checkpoint stem).
pub fn load_policy(dir: &Path) -> Result<LoadedPolicy, TaskError> {
    LoadedPolicy::from_loaded(crate::run::load_policy::<CajunTask>(dir)?)
}

/// One jump of an evaluation run.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct JumpRecord {
    /// Commanded distance, m.
    pub command: f64,
    /// Forward CoM displacement over the cycle, m.
    pub distance: f64,
    /// Time with all four feet off the ground in the cycle, s.
    pub air_time: f64,
    /// Mean stepping frequency over the cycle, Hz.
    pub frequency: f64,
}

/// One evaluation episode.
#[derive(Debug, Clone, Serialize)]
pub struct JumpRun {
    /// Forward CoM displacement from the start to the end of the last completed jump, m.
    pub total_distance: f64,
    /// Jumps completed.
    pub jumps: usize,
    /// Per-jump records.
    pub per_jump: Vec<JumpRecord>,
    /// Why the episode ended early (None: all requested jumps done).
    pub ended: Option<EndReason>,
    /// Final base x, m.
    pub final_x: f64,
}

/// Runs `policy` for `jumps` jumps with the command `schedule` (cycled) on `terrain`.
pub fn run_jumps(policy: &ActorCritic, cfg: &CajunConfig, terrain: Terrain, schedule: &[f64], jumps: usize, seed: u64) -> Result<JumpRun, TaskError> {
    let cfg = CajunConfig { distance_schedule: schedule.to_vec(), max_jumps: jumps.max(1) + 1, episode_seconds: 60.0, ..cfg.clone() };
    let mut env = CajunEnv::new(cfg, terrain, seed)?;
    let mut inf = PolicyInference::new(policy, 1);
    let x0 = env.world().sensors().base_position.x;
    let mut per_jump = Vec::new();
    let (mut x_cycle, mut air, mut fsum, mut n) = (x0, 0.0, 0.0, 0usize);
    let dt = env.cfg.control_dt * env.cfg.policy_every as f64;
    let mut ended = None;
    let mut x_last = x0;
    while per_jump.len() < jumps {
        let cmd = env.goal().1;
        let a = inf.act(policy, env.obs(), 1).to_vec();
        if let Some(k) = a.iter().chain(env.obs()).position(|x| !x.is_finite()) {
            return Err(TaskError::Invalid(format!("non-finite {} at policy step {n} of the jump run", if k < a.len() { "action" } else { "observation" })));
        }
        let before = env.jumps();
        let out = *env.step_policy(&a);
        let s = env.world().sensors();
        if s.foot_contact.iter().all(|c| !c) {
            air += dt;
        }
        fsum += env.last_command().map(|c| c.frequency).unwrap_or(0.0);
        n += 1;
        if let Some(e) = out.end {
            ended = Some(e);
            break;
        }
        if env.jumps() > before {
            let x = s.base_position.x;
            per_jump.push(JumpRecord { command: cmd, distance: x - x_cycle, air_time: air, frequency: fsum / n as f64 });
            x_cycle = x;
            x_last = x;
            air = 0.0;
            fsum = 0.0;
            n = 0;
        }
    }
    Ok(JumpRun { total_distance: x_last - x0, jumps: per_jump.len(), per_jump, ended, final_x: env.world().sensors().base_position.x })
}

/// Evaluation settings.
#[derive(Debug, Clone, Serialize)]
pub struct EvalConfig {
    /// GRF solver in the loop (None: the one the policy was trained with).
    pub solver: Option<StanceSolver>,
    /// Gap widths of the sweep, m.
    pub gap_widths: Vec<f64>,
    /// Near edges of the gap tried per width, m ahead of the start. A blind policy's footholds
    /// are fixed by where it starts, so one edge position would test the placement, not the jump;
    /// the default spans one jump (1.5 … 2.4 m), like placing the robot before the gap by hand.
    pub gap_starts: Vec<f64>,
    /// Payloads of the sweep, kg.
    pub payloads: Vec<f64>,
    /// Seed.
    pub seed: u64,
    /// Override of the run's [`CajunConfig::joint_dissipation`] (None: as trained).
    pub joint_dissipation: Option<f64>,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig { solver: None, gap_widths: vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8], gap_starts: (0..10).map(|i| 1.5 + 0.1 * i as f64).collect(), payloads: vec![0.0, 1.0, 2.0, 3.0, 4.0], seed: 1, joint_dissipation: None }
    }
}

/// One gap width, tried at every near-edge position of [`EvalConfig::gap_starts`].
#[derive(Debug, Clone, Serialize)]
pub struct GapResult {
    /// Width, m.
    pub width: f64,
    /// Crossed from at least one start: the base ended 0.5 m or more past the far edge (a fall
    /// into the gap ends short of it) after 10 jumps at a 1 m command.
    pub crossed: bool,
    /// Fraction of the starts from which it was crossed.
    pub crossed_fraction: f64,
    /// Per start: (near edge m, crossed, base x at the end m, how the run ended).
    pub runs: Vec<(f64, bool, f64, Option<EndReason>)>,
}

/// One payload.
#[derive(Debug, Clone, Serialize)]
pub struct PayloadResult {
    /// Payload, kg.
    pub payload: f64,
    /// Total distance after 6 jumps at 1 m, m.
    pub distance: f64,
    /// Jumps completed (of 6).
    pub jumps: usize,
}

/// The full report (`hilo eval cajun --json`).
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// Gait.
    pub gait: String,
    /// Solver in the loop.
    pub solver: StanceSolver,
    /// Joint damping/friction scale of the evaluated robot.
    pub joint_dissipation: f64,
    /// Checkpoint folder.
    pub checkpoint: String,
    /// Training iterations and steps of the checkpoint.
    pub iteration: usize,
    /// See `iteration`.
    pub total_steps: u64,
    /// Thesis Table 5.3: total CoM displacement after 6 jumps at a 1 m command, m.
    pub distance_6x1m: f64,
    /// That run.
    pub run_6x1m: JumpRun,
    /// Fig. 5.4: alternating 1.0 / 0.3 m commands, 6 jumps.
    pub alternating: JumpRun,
    /// Table 5.2: gap sweep.
    pub gaps: Vec<GapResult>,
    /// Widest gap crossed from at least one start, m (0 if none).
    pub widest_gap: f64,
    /// Widest gap crossed from every start, m (0 if none).
    pub widest_gap_all_starts: f64,
    /// Fig. 5.8: payload sweep.
    pub payloads: Vec<PayloadResult>,
    /// Wall clock, s.
    pub wall_seconds: f64,
}

/// Evaluates the checkpoint in `dir`; `progress(done, total)` after each run.
pub fn evaluate(dir: &Path, ec: &EvalConfig, progress: impl FnMut(usize, usize)) -> Result<EvalReport, TaskError> {
    evaluate_policy(&load_policy(dir)?, ec, progress)
}

/// [`evaluate`] of a loaded policy.
pub fn evaluate_policy(p: &LoadedPolicy, ec: &EvalConfig, mut progress: impl FnMut(usize, usize)) -> Result<EvalReport, TaskError> {
    let t0 = std::time::Instant::now();
    let cfg = CajunConfig { solver: ec.solver.unwrap_or(p.config.task.solver), randomization: Default::default(), joint_dissipation: ec.joint_dissipation.unwrap_or(p.config.task.joint_dissipation), ..p.config.task.clone() };
    cfg.validate()?;
    let flat = || Terrain::Flat { height: 0.0 };
    if ec.gap_starts.is_empty() {
        return Err("EvalConfig::gap_starts is empty".into());
    }
    let total = 2 + ec.gap_widths.len() + ec.payloads.len();
    let mut done = 0;
    let run6 = run_jumps(&p.ac, &cfg, flat(), &[1.0], 6, ec.seed)?;
    done += 1;
    progress(done, total);
    let alt = run_jumps(&p.ac, &cfg, flat(), &[1.0, 0.3], 6, ec.seed)?;
    done += 1;
    progress(done, total);
    let mut gaps = Vec::new();
    for &w in &ec.gap_widths {
        let mut runs = Vec::new();
        for &x0 in &ec.gap_starts {
            let terrain = Terrain::Gap { start_x: x0, width: w, depth: 0.4 };
            let r = run_jumps(&p.ac, &cfg, terrain, &[1.0], 10, ec.seed)?;
            runs.push((x0, r.final_x > x0 + w + 0.5, r.final_x, r.ended));
        }
        let n = runs.iter().filter(|r| r.1).count();
        gaps.push(GapResult { width: w, crossed: n > 0, crossed_fraction: n as f64 / runs.len() as f64, runs });
        done += 1;
        progress(done, total);
    }
    let widest_gap = gaps.iter().filter(|g| g.crossed).map(|g| g.width).fold(0.0, f64::max);
    let widest_gap_all_starts = gaps.iter().filter(|g| g.crossed_fraction == 1.0).map(|g| g.width).fold(0.0, f64::max);
    let mut payloads = Vec::new();
    for &kg in &ec.payloads {
        let mut c = cfg.clone();
        c.randomization.payload_mass = [kg, kg];
        let r = run_jumps(&p.ac, &c, flat(), &[1.0], 6, ec.seed)?;
        payloads.push(PayloadResult { payload: kg, distance: r.total_distance, jumps: r.jumps });
        done += 1;
        progress(done, total);
    }
    Ok(EvalReport {
        gait: p.config.task.gait.name().into(),
        solver: cfg.solver,
        joint_dissipation: cfg.joint_dissipation,
        checkpoint: p.source.display().to_string(),
        iteration: p.iteration,
        total_steps: p.total_steps,
        distance_6x1m: run6.total_distance,
        run_6x1m: run6,
        alternating: alt,
        gaps,
        widest_gap,
        widest_gap_all_starts,
        payloads,
        wall_seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Writes `alternating.png` (per-jump distance and air time; skipped when no jump finished),
/// `gaps.png` and `payload.png`; returns the files written.
pub fn write_plots(r: &EvalReport, dir: &Path) -> Result<Vec<PathBuf>, TaskError> {
    use hilo_viz::plot::{LinePlot, Series};
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let idx = |f: &dyn Fn(&JumpRecord) -> f64| -> Vec<(f64, f64)> { r.alternating.per_jump.iter().enumerate().map(|(i, j)| ((i + 1) as f64, f(j))).collect() };
    let mut written = Vec::new();
    // a policy that falls before its first jump has nothing to draw here
    if !r.alternating.per_jump.is_empty() {
        let p1 = dir.join("alternating.png");
        LinePlot::new(&format!("{}: alternating 1.0 / 0.3 m command", r.gait), "jump", "m | s")
            .with(Series::line_markers("command [m]", idx(&|j| j.command)))
            .with(Series::line_markers("distance [m]", idx(&|j| j.distance)))
            .with(Series::line_markers("air time [s]", idx(&|j| j.air_time)))
            .save(&p1)
            .map_err(|e| format!("{}: {e}", p1.display()))?;
        written.push(p1);
    }
    let p2 = dir.join("gaps.png");
    LinePlot::new(&format!("{}: gap sweep, fraction of start positions crossed", r.gait), "gap width [m]", "fraction crossed")
        .with(Series::line_markers("crossed", r.gaps.iter().map(|g| (g.width, g.crossed_fraction)).collect()))
        .save(&p2)
        .map_err(|e| format!("{}: {e}", p2.display()))?;
    let p3 = dir.join("payload.png");
    LinePlot::new(&format!("{}: distance after 6 x 1 m jumps vs payload", r.gait), "payload [kg]", "distance [m]")
        .with(Series::line_markers("distance", r.payloads.iter().map(|p| (p.payload, p.distance)).collect()))
        .save(&p3)
        .map_err(|e| format!("{}: {e}", p3.display()))?;
    written.extend([p2, p3]);
    Ok(written)
}
