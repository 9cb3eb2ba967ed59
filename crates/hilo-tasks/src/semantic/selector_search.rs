//! The thesis's procedure for the gait selector's boundary gaits (§7.2.3), run on hilo's
//! controller: for each boundary speed, first the lowest stepping frequency that keeps the base
//! stable with the nominal swing height (0.12 m) and base height (0.26 m); then, at that
//! frequency, the highest swing height, and with it the highest base height, that still walk
//! robustly. "Stable" and "robust" are made measurable: every trial covers the distance on the
//! test class without a failure, and (for stability) the base's RMS roll and pitch stay under a
//! bound.

use super::skill::{GaitSelector, Skill};
use super::sweep::{walk_trial, TrialOutcome};
use super::walker::WalkerConfig;
use crate::error::TaskError;
use hilo_sim::TerrainClass;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What to search.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SelectorSearchConfig {
    /// Boundary speeds (m/s; thesis 0.5 and 1.5).
    pub speeds: [f64; 2],
    /// Stepping frequencies tried (Hz), ascending.
    pub frequencies: Vec<f64>,
    /// Swing heights tried (m), ascending.
    pub swing_heights: Vec<f64>,
    /// Base heights tried (m), ascending.
    pub base_heights: Vec<f64>,
    /// Nominal swing and base height of the frequency search (m; thesis 0.12, 0.26).
    pub nominal: [f64; 2],
    /// Class of the stepping-frequency search (base stability: flat ground, where the tilt is
    /// the gait's own).
    pub stability_class: TerrainClass,
    /// Class of the swing- and base-height search (robustness: uneven ground).
    pub class: TerrainClass,
    /// Trials per candidate.
    pub trials: usize,
    /// Distance of a trial (m).
    pub distance: f64,
    /// Bound on the RMS of roll and pitch for a stable base (rad).
    pub max_tilt_rms: f64,
    /// Low level.
    pub walker: WalkerConfig,
    /// Seed.
    pub seed: u64,
}

impl Default for SelectorSearchConfig {
    fn default() -> Self {
        SelectorSearchConfig {
            speeds: [0.5, 1.5],
            frequencies: (0..11).map(|i| 2.0 + 0.2 * i as f64).collect(),
            swing_heights: (0..7).map(|i| 0.08 + 0.02 * i as f64).collect(),
            base_heights: (0..5).map(|i| 0.25 + 0.01 * i as f64).collect(),
            nominal: [0.12, 0.26],
            stability_class: TerrainClass::Asphalt,
            class: TerrainClass::Pebbles,
            trials: 3,
            distance: 8.0,
            max_tilt_rms: 0.05,
            walker: WalkerConfig::default(),
            seed: 1,
        }
    }
}

/// One candidate gait at one speed.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// The skill tried.
    pub skill: Skill,
    /// Trials without failure.
    pub successes: usize,
    /// Trials.
    pub trials: usize,
    /// Worst RMS of roll and pitch over the trials (rad; over the part walked).
    pub tilt_rms: f64,
}

/// The search's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct SelectorSearch {
    /// The boundary gaits: the search's values, or the thesis's where no candidate passed.
    pub found: GaitSelector,
    /// Per boundary (slow, fast): whether SF, SH and BH were found (false: the thesis's kept).
    pub searched: [[bool; 3]; 2],
    /// Every candidate tried, in order.
    pub candidates: Vec<Candidate>,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
}

fn try_skill(cfg: &SelectorSearchConfig, class: TerrainClass, skill: Skill) -> Result<Candidate, TaskError> {
    let runs: Vec<Result<(bool, f64), TaskError>> = (0..cfg.trials)
        .into_par_iter()
        .map(|k| {
            let (mut sum, mut n) = (0.0f64, 0usize);
            let outcome = walk_trial(&cfg.walker, class, skill, cfg.distance, cfg.seed + 7919 * k as u64, |world| {
                let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy(world.sensors().base_quaternion);
                sum += rpy.x * rpy.x + rpy.y * rpy.y;
                n += 1;
            })?;
            Ok((matches!(outcome, TrialOutcome::Done(_)), (sum / n.max(1) as f64).sqrt()))
        })
        .collect();
    let mut c = Candidate { skill, successes: 0, trials: cfg.trials, tilt_rms: 0.0 };
    for r in runs {
        let (ok, tilt) = r?;
        c.successes += ok as usize;
        c.tilt_rms = c.tilt_rms.max(tilt);
    }
    Ok(c)
}

/// Runs the search; a boundary with no passing candidate keeps the thesis's value for that
/// parameter (and the candidates list shows why).
pub fn search(cfg: &SelectorSearchConfig) -> Result<SelectorSearch, TaskError> {
    if cfg.frequencies.is_empty() || cfg.swing_heights.is_empty() || cfg.base_heights.is_empty() || cfg.trials == 0 {
        return Err(TaskError::Invalid("selector search needs frequencies, swing_heights, base_heights and trials >= 1".into()));
    }
    let t0 = std::time::Instant::now();
    let mut candidates = Vec::new();
    let thesis = GaitSelector::THESIS;
    let mut found = thesis;
    let mut searched = [[false; 3]; 2];
    for (b, &speed) in cfg.speeds.iter().enumerate() {
        let mut boundary = if b == 0 { thesis.slow } else { thesis.fast };
        boundary[0] = speed;
        // the first value of `values` whose skill passes `ok`, every candidate kept
        let mut first = |class: TerrainClass, values: &mut dyn Iterator<Item = f64>, skill: &dyn Fn(f64) -> Skill, ok: &dyn Fn(&Candidate) -> bool| -> Result<Option<f64>, TaskError> {
            for v in values {
                let c = try_skill(cfg, class, skill(v))?;
                let pass = ok(&c);
                candidates.push(c);
                if pass {
                    return Ok(Some(v));
                }
            }
            Ok(None)
        };
        let stable = |c: &Candidate| c.successes == c.trials && c.tilt_rms <= cfg.max_tilt_rms;
        let robust = |c: &Candidate| c.successes == c.trials;
        // 1. lowest stable stepping frequency at the nominal heights
        let nominal = cfg.nominal;
        if let Some(f) = first(cfg.stability_class, &mut cfg.frequencies.iter().copied(), &|f| Skill { speed, frequency: f, swing_height: nominal[0], base_height: nominal[1] }, &stable)? {
            boundary[1] = f;
            searched[b][0] = true;
        }
        // 2. highest robust swing height, then highest robust base height with it
        let sf = boundary[1];
        if let Some(h) = first(cfg.class, &mut cfg.swing_heights.iter().rev().copied(), &|h| Skill { speed, frequency: sf, swing_height: h, base_height: nominal[1] }, &robust)? {
            boundary[2] = h;
            searched[b][1] = true;
        }
        let sh = boundary[2];
        if let Some(z) = first(cfg.class, &mut cfg.base_heights.iter().rev().copied(), &|z| Skill { speed, frequency: sf, swing_height: sh, base_height: z }, &robust)? {
            boundary[3] = z;
            searched[b][2] = true;
        }
        if b == 0 {
            found.slow = boundary;
        } else {
            found.fast = boundary;
        }
    }
    Ok(SelectorSearch { found, searched, candidates, wall_seconds: t0.elapsed().as_secs_f64() })
}

/// The search as text: the boundary gaits found against the thesis's.
pub fn search_text(r: &SelectorSearch) -> String {
    let t = GaitSelector::THESIS;
    let mark = |found: bool| if found { "" } else { " NOT FOUND, thesis kept" };
    let row = |name: &str, g: [f64; 4], th: [f64; 4], f: [bool; 3]| format!("{name:<6} {:.2} m/s: SF {:.2} Hz{} (thesis {:.2}), SH {:.3} m{} (thesis {:.3}), BH {:.3} m{} (thesis {:.3})\n", g[0], g[1], mark(f[0]), th[1], g[2], mark(f[1]), th[2], g[3], mark(f[2]), th[3]);
    let mut s = format!("gait selector by the thesis's procedure (§7.2.3), {} candidates in {:.0} s:\n", r.candidates.len(), r.wall_seconds);
    s += &row("slow", r.found.slow, t.slow, r.searched[0]);
    s += &row("fast", r.found.fast, t.fast, r.searched[1]);
    s
}
