//! The safe-speed sweep of thesis Fig. 7.8b: fixed skills (speed and its selector gait) on
//! each terrain class, a few trials each; a trial succeeds when the robot covers the distance
//! without a failure. The highest speed below which every tested speed succeeded in every trial
//! is the class's safe maximum; the operator of the demonstrations uses it.

use super::skill::{GaitSelector, Skill};
use super::walker::{Failure, SkillWalker, WalkerConfig};
use crate::error::TaskError;
use hilo_sim::{TerrainClass, Trail, TrailSegment};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What to sweep.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SweepConfig {
    /// Speeds (m/s).
    pub speeds: Vec<f64>,
    /// Trials per class and speed (thesis: 5).
    pub trials: usize,
    /// Distance of a trial (m).
    pub distance: f64,
    /// Classes (all by default).
    pub classes: Vec<TerrainClass>,
    /// Gait selector giving each speed its gait.
    pub selector: GaitSelector,
    /// Walk every speed with the gait the selector gives this speed (m/s) instead of its own:
    /// the Speed-Only ablation's sweep (Table 7.1 fixes the gait of 1.0 m/s). `None`: each
    /// speed its own gait (Fig. 7.8b).
    pub gait_of: Option<f64>,
    /// Low-level settings.
    pub walker: WalkerConfig,
    /// Seed of the first trial.
    pub seed: u64,
}

impl Default for SweepConfig {
    fn default() -> Self {
        SweepConfig { speeds: vec![0.5, 0.75, 1.0, 1.25, 1.5], trials: 5, distance: 10.0, classes: TerrainClass::ALL.to_vec(), selector: GaitSelector::THESIS, gait_of: None, walker: WalkerConfig::default(), seed: 1 }
    }
}

impl SweepConfig {
    /// The skill a trial at `speed` walks: the selector's gait of `speed`, or of
    /// [`SweepConfig::gait_of`] when set.
    pub fn skill(&self, speed: f64) -> Skill {
        match self.gait_of {
            Some(g) => self.selector.skill_with_gait_of(speed, g),
            None => self.selector.skill(speed),
        }
    }
}

/// Successes of one class at one speed.
#[derive(Debug, Clone, Serialize)]
pub struct SweepCell {
    /// Class.
    pub class: TerrainClass,
    /// Commanded speed (m/s).
    pub speed: f64,
    /// Trials without failure.
    pub successes: usize,
    /// Trials.
    pub trials: usize,
    /// Mean forward speed actually reached over the trials that succeeded (m/s).
    pub achieved_speed: f64,
    /// Failed trials by kind: falls, stalls (no progress), diverged simulations, too slow.
    pub failures: FailureCounts,
}

/// Failed trials by kind.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct FailureCounts {
    /// Fell (base low, tipped over, or trunk on the ground).
    pub fall: usize,
    /// No progress for the walker's stuck time.
    pub stuck: usize,
    /// The simulation or controller diverged.
    pub diverged: usize,
    /// Did not cover the distance within the time limit.
    pub too_slow: usize,
}

/// How a trial ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrialOutcome {
    /// Covered the distance at this mean forward speed (m/s).
    Done(f64),
    /// Failed.
    Failed(Failure),
    /// Ran out of time.
    TooSlow,
}

/// The sweep's table.
#[derive(Debug, Clone, Serialize)]
pub struct SweepReport {
    /// Cells, class-major.
    pub cells: Vec<SweepCell>,
    /// Per class: the highest swept speed up to which every trial succeeded (0 if none did).
    pub safe_max: Vec<(TerrainClass, f64)>,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
}

/// A trail of one class that extends both ways from the origin.
pub fn uniform_trail(class: TerrainClass, seed: u64) -> Trail {
    Trail { segments: vec![TrailSegment { class, length: 1000.0 }], start_x: -500.0, transition: 0.5, seed }
}

/// One trial: walk `distance` m at the skill of `speed`.
pub fn trial(cfg: &SweepConfig, class: TerrainClass, speed: f64, seed: u64) -> Result<TrialOutcome, TaskError> {
    walk_trial(&cfg.walker, class, cfg.skill(speed), cfg.distance, seed, |_| {})
}

/// Walks `distance` m of a uniform trail of `class` under `skill` from rest; `on_tick` sees the
/// world after each control tick. Too slow = over 3 s + twice the nominal time.
pub fn walk_trial(walker: &WalkerConfig, class: TerrainClass, skill: Skill, distance: f64, seed: u64, mut on_tick: impl FnMut(&hilo_sim::World)) -> Result<TrialOutcome, TaskError> {
    let mut w = SkillWalker::new(walker, &uniform_trail(class, seed), 0.0, seed)?;
    w.set_skill(skill);
    let limit = 3.0 + 2.0 * distance / skill.speed.max(0.1);
    let t0 = w.time();
    while w.position().x < distance {
        if let Some(f) = w.walk(w.decision_dt(), &mut on_tick) {
            return Ok(TrialOutcome::Failed(f));
        }
        if w.time() - t0 > limit {
            return Ok(TrialOutcome::TooSlow);
        }
    }
    Ok(TrialOutcome::Done(w.position().x / (w.time() - t0)))
}

/// Runs the sweep (trials in parallel).
pub fn sweep(cfg: &SweepConfig) -> Result<SweepReport, TaskError> {
    if cfg.speeds.is_empty() || cfg.trials == 0 || cfg.classes.is_empty() || cfg.distance.partial_cmp(&0.5) != Some(std::cmp::Ordering::Greater) {
        return Err(TaskError::Invalid("sweep needs speeds, classes, trials >= 1 and distance > 0.5 m".into()));
    }
    let t0 = std::time::Instant::now();
    let jobs: Vec<(usize, usize, usize)> = (0..cfg.classes.len()).flat_map(|c| (0..cfg.speeds.len()).flat_map(move |s| (0..cfg.trials).map(move |k| (c, s, k)))).collect();
    let results: Vec<Result<TrialOutcome, TaskError>> = jobs.par_iter().map(|&(c, s, k)| trial(cfg, cfg.classes[c], cfg.speeds[s], cfg.seed + (k as u64) * 7919 + (c as u64) * 104_729)).collect();
    let mut cells = Vec::new();
    for (c, &class) in cfg.classes.iter().enumerate() {
        for (s, &speed) in cfg.speeds.iter().enumerate() {
            let (mut ok, mut failures) = (Vec::new(), FailureCounts::default());
            for (j, r) in jobs.iter().zip(&results) {
                if j.0 == c && j.1 == s {
                    match r.as_ref().map_err(|e| TaskError::Invalid(e.to_string()))? {
                        TrialOutcome::Done(v) => ok.push(*v),
                        TrialOutcome::Failed(Failure::Fall) => failures.fall += 1,
                        TrialOutcome::Failed(Failure::Stuck) => failures.stuck += 1,
                        TrialOutcome::Failed(Failure::Diverged) => failures.diverged += 1,
                        TrialOutcome::TooSlow => failures.too_slow += 1,
                    }
                }
            }
            let achieved = if ok.is_empty() { f64::NAN } else { ok.iter().sum::<f64>() / ok.len() as f64 };
            cells.push(SweepCell { class, speed, successes: ok.len(), trials: cfg.trials, achieved_speed: achieved, failures });
        }
    }
    let safe_max = cfg
        .classes
        .iter()
        .map(|&class| {
            let mut best = 0.0;
            for cell in cells.iter().filter(|c| c.class == class) {
                if cell.successes < cell.trials {
                    break;
                }
                best = cell.speed;
            }
            (class, best)
        })
        .collect();
    Ok(SweepReport { cells, safe_max, wall_seconds: t0.elapsed().as_secs_f64() })
}

/// The sweep as a text table (classes × speeds, successes / trials).
pub fn sweep_text(r: &SweepReport, speeds: &[f64]) -> String {
    let mut t = format!("{:<14}", "class");
    for s in speeds {
        t += &format!(" {:>6.2}", s);
    }
    t += "   safe max\n";
    for (class, max) in &r.safe_max {
        t += &format!("{:<14}", class.name());
        for c in r.cells.iter().filter(|c| c.class == *class) {
            t += &format!(" {:>3}/{:<2}", c.successes, c.trials);
        }
        t += &format!("   {max:.2}\n");
    }
    let fails: Vec<String> = r
        .cells
        .iter()
        .filter(|c| c.successes < c.trials)
        .map(|c| {
            let f = c.failures;
            let kinds: Vec<String> = [("fall", f.fall), ("stuck", f.stuck), ("diverged", f.diverged), ("too slow", f.too_slow)].iter().filter(|k| k.1 > 0).map(|k| format!("{} {}", k.1, k.0)).collect();
            format!("{} {:.2}: {}", c.class.name(), c.speed, kinds.join(", "))
        })
        .collect();
    if !fails.is_empty() {
        t += &format!("failures: {}\n", fails.join("; "));
    }
    t
}
