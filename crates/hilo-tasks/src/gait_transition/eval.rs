//! Evaluation of a gait policy against the hand-tuned gaits of thesis Table 3.1 (§3.4.2).
//!
//! Each speed bin v runs one episode: v̄ ramps at 1 m/s² to v and holds; the last
//! [`EvalConfig::measure_seconds`] are measured. Per bin: cost of transport (battery energy of
//! eq. 3.20 over m g d, the quantity the energy penalty of eq. 3.3 estimates, with the same m),
//! speed tracking error (the mean speed penalty s² of eq. 3.3 and the mean |v − v̄|), falls, and
//! the gait classified from the commanded parameters as walk / trot / fly-trot / other (from the
//! simulator's foot contacts for the flat baselines, which command none; the measured class is
//! reported beside the commanded one for every policy, [`super::footfall`]). The hand
//! gaits get their stepping frequency per bin by grid search on the reward, as the thesis does.
//! The learned policy also runs the training ramp; its gait along the ramp gives the switching
//! speeds and the gait diagram (thesis Fig. 3.3).

use crate::error::TaskError;
use crate::run::{load_policy, TrainAlgo};
use crate::task::Task;
use super::energy::CotBreakdown;
use super::footfall::{analyse, Footfall};
use super::{run_episode, GaitAction, GaitTransitionConfig, GaitTransitionEnv, GaitTransitionTask, HiddenInit};
use hilo_control::gait::GaitPreset;
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::TAU;
use std::path::Path;

/// Evaluation settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalConfig {
    /// Speed bins, m/s.
    pub bins: Vec<f64>,
    /// Hold before measuring, s (after reaching the bin speed).
    pub settle_seconds: f64,
    /// Measured window, s.
    pub measure_seconds: f64,
    /// Frequency offsets searched around each hand-tuned gait's Table 3.1 frequency, Hz
    /// (kept within [1, 4] Hz): a free search would turn slow and rapid trot into one gait.
    pub freq_grid: Vec<f64>,
    /// Also run the hand-tuned gaits (off: learned policy only, for the algorithm table).
    pub hand: bool,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            bins: (0..12).map(|k| ((0.3 + 0.2 * k as f64) * 10.0).round() / 10.0).collect(),
            settle_seconds: 2.0,
            measure_seconds: 4.0,
            freq_grid: vec![-1.0, -0.5, 0.0, 0.5, 1.0],
            hand: true,
        }
    }
}

/// Gait class of a footfall pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GaitClass {
    /// Four-beat walk: the four legs lift off at four distinct phases, swing ratio < 0.5.
    Walk,
    /// Diagonal pairs in phase, pairs in antiphase, no flight.
    Trot,
    /// Trot with flight phases (swing ratio > 0.5).
    FlyTrot,
    /// Anything else (pace, pronk, bound, three-beat, some legs not stepping, ...).
    Other,
    /// No foot lifts off (measured contacts only, [`super::footfall`]).
    Stand,
}

impl GaitClass {
    /// Name as in the JSON.
    pub fn name(self) -> &'static str {
        match self {
            GaitClass::Walk => "walk",
            GaitClass::Trot => "trot",
            GaitClass::FlyTrot => "fly-trot",
            GaitClass::Other => "other",
            GaitClass::Stand => "stand",
        }
    }
}

fn cyc_dist(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d) / TAU
}

/// Classifies a gait from its (window-averaged) offsets of FL, RR, RL relative to FR and swing
/// ratio; `flight` is the fraction of planned-contact rows with all four feet in swing.
/// Tolerance: 0.1 cycle on the trot phases; walk needs every gap between the four lift-off phases
/// ≥ 0.15 cycle (ideal 0.25).
pub fn classify(offsets: [f64; 3], swing_ratio: f64, flight: f64) -> GaitClass {
    let [fl, rr, rl] = offsets;
    let pi = TAU / 2.0;
    let trot = cyc_dist(fl, pi) < 0.1 && cyc_dist(rr, pi) < 0.1 && cyc_dist(rl, 0.0) < 0.1;
    if trot {
        return if swing_ratio > 0.5 && flight > 0.0 { GaitClass::FlyTrot } else { GaitClass::Trot };
    }
    let mut ph: Vec<f64> = [0.0, fl, rr, rl].iter().map(|x| x.rem_euclid(TAU) / TAU).collect();
    ph.sort_by(f64::total_cmp);
    let gaps = [ph[1] - ph[0], ph[2] - ph[1], ph[3] - ph[2], 1.0 - ph[3] + ph[0]];
    if gaps.iter().all(|&g| g >= 0.15) && swing_ratio < 0.5 {
        return GaitClass::Walk;
    }
    GaitClass::Other
}

/// Running circular means of a window of gait commands.
#[derive(Debug, Clone, Default)]
struct GaitAccum {
    sin: [f64; 3],
    cos: [f64; 3],
    swing: f64,
    freq: f64,
    n: f64,
    rows: usize,
    flight_rows: usize,
}

impl GaitAccum {
    fn push(&mut self, g: &GaitAction, contacts: &[[bool; 4]]) {
        for k in 0..3 {
            self.sin[k] += g.offsets[k].sin();
            self.cos[k] += g.offsets[k].cos();
        }
        self.swing += g.swing_ratio;
        self.freq += g.frequency_hz;
        self.n += 1.0;
        self.rows += contacts.len();
        self.flight_rows += contacts.iter().filter(|c| c.iter().all(|x| !x)).count();
    }
    fn mean(&self) -> (GaitAction, f64) {
        let n = self.n.max(1.0);
        let g = GaitAction { frequency_hz: self.freq / n, swing_ratio: self.swing / n, offsets: std::array::from_fn(|k| self.sin[k].atan2(self.cos[k])) };
        (g, self.flight_rows as f64 / self.rows.max(1) as f64)
    }
}

/// Result of one run at one speed bin.
#[derive(Debug, Clone, Serialize)]
pub struct RunResult {
    /// Bin speed, m/s.
    pub speed: f64,
    /// Cost of transport over the window (NaN if it fell before the window).
    pub cot: f64,
    /// Mean speed penalty s² of eq. 3.3 over the window.
    pub speed_error: f64,
    /// Mean |v − v̄| over the window, m/s.
    pub speed_abs_error: f64,
    /// Mean forward speed in the window, m/s.
    pub mean_speed: f64,
    /// Mean reward per controller step in the window (eq. 3.3).
    pub reward: f64,
    /// Fell.
    pub fell: bool,
    /// Gait class.
    pub pattern: GaitClass,
    /// Mean commanded frequency, Hz.
    pub frequency_hz: f64,
    /// Mean commanded swing ratio.
    pub swing_ratio: f64,
    /// Mean commanded offsets FL, RR, RL, rad.
    pub offsets: [f64; 3],
    /// Fraction of the window with all feet planned in swing.
    pub flight: f64,
    /// Where the window's energy went, as CoT contributions (issue #19 item 1).
    pub breakdown: CotBreakdown,
    /// The gait the simulator's foot contacts show in the window (for the flat baselines the
    /// source of `pattern`, frequency, swing ratio, offsets and flight).
    pub footfall: Footfall,
}

/// A trained gait policy with the run config that made it.
pub type LoadedPolicy = crate::run::LoadedPolicy<GaitTransitionConfig>;

/// The CLI name of a training algorithm.
pub fn algo_name(a: TrainAlgo) -> &'static str {
    match a {
        TrainAlgo::Cmaes => "cmaes",
        TrainAlgo::Ars => "ars",
        TrainAlgo::Ppo => "ppo",
        TrainAlgo::Sac => "sac",
    }
}

/// What drives the gait in a run.
#[derive(Clone, Copy)]
pub enum Driver<'a> {
    /// A learned policy.
    Policy(&'a LoadedPolicy),
    /// A fixed gait.
    Fixed(GaitAction),
}

/// Runs one speed bin.
pub fn run_bin(env_cfg: &GaitTransitionConfig, ecfg: &EvalConfig, driver: Driver<'_>, speed: f64) -> Result<RunResult, TaskError> {
    run_bin_with(env_cfg, ecfg, driver, speed, |t| t)
}

/// Runs one speed bin on the task that `adjust` makes of the bin's (e.g. another controller
/// through [`GaitTransitionTask::with_controller`]; `examples/gait_energy.rs`).
pub fn run_bin_with(env_cfg: &GaitTransitionConfig, ecfg: &EvalConfig, driver: Driver<'_>, speed: f64, adjust: impl FnOnce(GaitTransitionTask) -> GaitTransitionTask) -> Result<RunResult, TaskError> {
    let dt_pol = env_cfg.control_dt * env_cfg.policy_every as f64;
    let total = speed + ecfg.settle_seconds + ecfg.measure_seconds;
    let steps = (total / dt_pol).ceil() as usize;
    let measure_from = steps.saturating_sub((ecfg.measure_seconds / dt_pol).round() as usize);
    let cfg = GaitTransitionConfig { episode_steps: steps, ..env_cfg.clone() };
    let mut env = GaitTransitionEnv::with_task(adjust(GaitTransitionTask::new(cfg)?))?;
    env.state_mut().hold_speed = Some(speed);
    env.state_mut().log_contacts = true;
    let (mut energy, mut dist, mut s2, mut abs, mut v, mut rew, mut nsteps, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0usize, 0usize);
    let mut acc = GaitAccum::default();
    let mut feet = Vec::new();
    let mut k = 0usize;
    let mass = env.weights().mass;
    let per = env_cfg.policy_every as f64;
    let mut measure = |env: &mut GaitTransitionEnv, g: &GaitAction| {
        if k + 1 == measure_from {
            env.state_mut().ledger = Some(Box::default());
        }
        if k >= measure_from {
            let m = env.last();
            let log = &env.state().contact_log;
            energy += m.energy;
            dist += m.distance;
            s2 += -m.terms[1] / env_cfg.w_speed.max(1e-12);
            abs += (m.v - m.v_des).abs() * per;
            v += m.v * per;
            rew += m.terms.iter().sum::<f64>();
            nsteps += log.len();
            n += 1;
            acc.push(g, log);
            feet.extend_from_slice(&env.state().foot_log);
        }
        k += 1;
    };
    let fell = match driver {
        Driver::Policy(p) => run_episode(&mut env, &p.policy, 7, |e, g| measure(e, g))?.fell,
        Driver::Fixed(g) => {
            env.reset_episode(7)?;
            let mut fell = false;
            for _ in 0..steps {
                fell = env.step_gait(&g);
                measure(&mut env, &g);
                if fell {
                    break;
                }
            }
            fell
        }
    };
    let ns = nsteps.max(1) as f64;
    let footfall = analyse(&feet, env_cfg.control_dt);
    let (g, flight) = if env_cfg.architecture.is_flat() {
        (GaitAction { frequency_hz: footfall.frequency_hz, swing_ratio: footfall.swing_ratio, offsets: footfall.offsets }, footfall.flight)
    } else {
        acc.mean()
    };
    let pattern = match (n, env_cfg.architecture.is_flat()) {
        (0, _) => GaitClass::Other,
        (_, true) => footfall.pattern,
        _ => classify(g.offsets, g.swing_ratio, flight),
    };
    Ok(RunResult {
        speed,
        cot: if !fell && dist > 0.05 { energy / (mass * 9.8 * dist) } else { f64::NAN },
        speed_error: if n > 0 { s2 / ns } else { f64::NAN },
        speed_abs_error: if n > 0 { abs / ns } else { f64::NAN },
        mean_speed: if n > 0 { v / ns } else { f64::NAN },
        reward: if n > 0 { rew / ns } else { f64::NAN },
        fell,
        pattern,
        frequency_hz: g.frequency_hz,
        swing_ratio: g.swing_ratio,
        offsets: g.offsets,
        flight,
        breakdown: env.state().ledger.as_deref().map(|l| l.cot_breakdown(mass * 9.8, dist)).unwrap_or_default(),
        footfall,
    })
}

/// A hand-tuned gait's best run in a bin.
#[derive(Debug, Clone, Serialize)]
pub struct HandResult {
    /// Gait name.
    pub gait: String,
    /// Frequency chosen by grid search, Hz.
    pub frequency_hz: f64,
    /// The run.
    pub run: RunResult,
}

/// One speed bin.
#[derive(Debug, Clone, Serialize)]
pub struct BinReport {
    /// Speed, m/s.
    pub speed: f64,
    /// Learned policy.
    pub learned: RunResult,
    /// Hand-tuned gaits (Table 3.1), frequency per bin by grid search.
    pub hand: Vec<HandResult>,
    /// Lowest CoT of a hand-tuned gait that did not fall.
    pub best_hand_cot: f64,
    /// Which gait that was.
    pub best_hand_gait: String,
    /// Learned CoT ≤ best hand-tuned CoT (and no fall).
    pub learned_at_most_best: bool,
}

/// A change of gait class along the ramp.
#[derive(Debug, Clone, Serialize)]
pub struct Switch {
    /// From.
    pub from: GaitClass,
    /// To.
    pub to: GaitClass,
    /// Desired speed at the switch, m/s.
    pub speed: f64,
    /// Time, s.
    pub time: f64,
}

/// The learned policy on the training ramp.
#[derive(Debug, Clone, Serialize)]
pub struct RampReport {
    /// Return of the episode.
    pub ret: f64,
    /// Reward terms (alive, speed, energy).
    pub terms: [f64; 3],
    /// Fell.
    pub fell: bool,
    /// Policy steps.
    pub steps: usize,
    /// Cost of transport of the whole episode: eq. 3.20 energy / (m g × forward distance),
    /// the reward's m; NaN if it fell or barely moved.
    pub cot: f64,
    /// Gait class per 0.5 s window: (time, v̄, class, f, swing ratio).
    pub windows: Vec<(f64, f64, GaitClass, f64, f64)>,
    /// Class changes that persist for at least 1 s.
    pub switches: Vec<Switch>,
    /// Planned contacts every 10 ms (for the gait diagram; the measured ones for a flat
    /// baseline, which plans none).
    #[serde(skip)]
    pub contacts: Vec<Vec<bool>>,
    /// Measured foot contacts every 10 ms.
    #[serde(skip)]
    pub foot_contacts: Vec<Vec<bool>>,
    /// Period of the rows of `contacts` and `foot_contacts`, s.
    pub contact_dt: f64,
    /// Per policy step: (time s, desired speed m/s, mean forward speed m/s).
    pub speed_trace: Vec<(f64, f64, f64)>,
}

/// Full report.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// Checkpoint algorithm.
    pub algo: String,
    /// What the policy commands (the thesis's gait, or a flat baseline's joints).
    pub architecture: super::Architecture,
    /// Robot.
    pub robot: String,
    /// Evaluation settings.
    pub config: EvalConfig,
    /// Per bin.
    pub bins: Vec<BinReport>,
    /// Fraction of bins where the learned policy's CoT ≤ the best hand-tuned CoT.
    pub fraction_at_most_best: f64,
    /// Bins where the learned policy fell.
    pub learned_falls: usize,
    /// Mean learned CoT over the bins it did not fall in (NaN if it fell in all).
    pub learned_mean_cot: f64,
    /// Mean learned speed error s² over the bins (NaN if no bin measured one).
    pub learned_mean_speed_error: f64,
    /// The training ramp.
    pub ramp: RampReport,
    /// Wall-clock seconds of the evaluation.
    pub wall_seconds: f64,
}

impl EvalReport {
    /// The algorithm, with the architecture when it is a flat baseline ("cmaes", "cmaes e2e").
    pub fn label(&self) -> String {
        if self.architecture.is_flat() { format!("{} {}", self.algo, self.architecture.name()) } else { self.algo.clone() }
    }
}

/// The four hand-tuned gaits of thesis Table 3.1.
pub fn hand_gaits() -> Vec<(&'static str, GaitAction)> {
    [("walk", GaitPreset::Walk), ("slow-trot", GaitPreset::SlowTrot), ("rapid-trot", GaitPreset::RapidTrot), ("fly-trot", GaitPreset::FlyTrot)]
        .into_iter()
        .map(|(n, p)| (n, GaitAction::from_params(&p.params())))
        .collect()
}

/// Runs the learned policy over the training ramp.
pub fn run_ramp(p: &LoadedPolicy) -> Result<RampReport, TaskError> {
    let mut env = GaitTransitionEnv::new(p.config.task.clone())?;
    env.state_mut().log_contacts = true;
    let (mut windows, mut contacts, mut foot_contacts, mut speed_trace) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut acc = GaitAccum::default();
    let mut feet = Vec::new();
    let flat = p.config.task.architecture.is_flat();
    let dt = p.config.task.control_dt;
    // 0.5 s windows and a row every 10 ms at the configured rates
    let per_window = ((0.5 / (dt * p.config.task.policy_every as f64)).round() as usize).max(1);
    let every = ((0.01 / dt).round() as usize).max(1);
    let mut k = 0;
    let s = run_episode(&mut env, &p.policy, 7, |e, g| {
        let (log, foot) = (&e.state().contact_log, &e.state().foot_log);
        acc.push(g, log);
        feet.extend_from_slice(foot);
        contacts.extend(log.iter().step_by(every).map(|c| c.to_vec()));
        foot_contacts.extend(foot.iter().step_by(every).map(|c| c.to_vec()));
        speed_trace.push((e.time(), e.last().v_des, e.last().v));
        k += 1;
        if k % per_window == 0 {
            let w = if flat {
                let f = analyse(&feet, dt);
                (e.time(), e.last().v_des, f.pattern, f.frequency_hz, f.swing_ratio)
            } else {
                let (m, flight) = acc.mean();
                (e.time(), e.last().v_des, classify(m.offsets, m.swing_ratio, flight), m.frequency_hz, m.swing_ratio)
            };
            windows.push(w);
            acc = GaitAccum::default();
            feet.clear();
        }
    })?;
    // A switch is a change to a class that then holds for ≥ 2 windows (1 s).
    let mut switches = Vec::new();
    let mut cur: Option<GaitClass> = None;
    for i in 0..windows.len() {
        let c = windows[i].2;
        let holds = windows[i..].iter().take(2).all(|w| w.2 == c) && windows.len() - i >= 2;
        match cur {
            None => cur = Some(c),
            Some(p) if p != c && holds => {
                switches.push(Switch { from: p, to: c, speed: windows[i].1, time: windows[i].0 });
                cur = Some(c);
            }
            _ => {}
        }
    }
    let cot = if !s.fell && s.distance > 0.05 { s.energy / (env.weights().mass * 9.8 * s.distance) } else { f64::NAN };
    Ok(RampReport { ret: s.ret, terms: s.terms, fell: s.fell, steps: s.steps, cot, windows, switches, contacts, foot_contacts, contact_dt: every as f64 * dt, speed_trace })
}

/// Evaluates a loaded policy.
pub fn evaluate(p: &LoadedPolicy, ecfg: &EvalConfig, mut progress: impl FnMut(usize, usize) + Send) -> Result<EvalReport, TaskError> {
    let t0 = std::time::Instant::now();
    let env_cfg = p.config.task.clone();
    // the hand-tuned gaits run on the MPC whatever the policy under test commands
    let hand_cfg = GaitTransitionConfig { architecture: super::Architecture::Hierarchical, extended_obs: false, ..env_cfg.clone() };
    let gaits = hand_gaits();
    // Jobs: (bin index, None = learned | Some((gait index, freq))).
    let mut jobs: Vec<(usize, Option<(usize, f64)>)> = Vec::new();
    for b in 0..ecfg.bins.len() {
        jobs.push((b, None));
        if !ecfg.hand {
            continue;
        }
        for (gi, g) in gaits.iter().enumerate() {
            let mut fs: Vec<f64> = ecfg.freq_grid.iter().map(|d| (g.1.frequency_hz + d).clamp(1.0, 4.0)).collect();
            fs.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
            for f in fs {
                jobs.push((b, Some((gi, f))));
            }
        }
    }
    let total = jobs.len() + 1;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let progress = std::sync::Mutex::new(&mut progress);
    let results: Vec<Result<RunResult, TaskError>> = jobs
        .par_iter()
        .map(|&(b, j)| {
            let r = match j {
                None => run_bin(&env_cfg, ecfg, Driver::Policy(p), ecfg.bins[b]),
                Some((gi, f)) => run_bin(&hand_cfg, ecfg, Driver::Fixed(GaitAction { frequency_hz: f, ..gaits[gi].1 }), ecfg.bins[b]),
            };
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if let Ok(mut pr) = progress.lock() {
                (*pr)(d, total);
            }
            r
        })
        .collect();
    let results: Vec<RunResult> = results.into_iter().collect::<Result<_, _>>()?;
    let mut bins = Vec::new();
    for (b, &speed) in ecfg.bins.iter().enumerate() {
        let mut learned = None;
        let mut hand: Vec<Option<HandResult>> = vec![None; gaits.len()];
        for (r, &(jb, j)) in results.iter().zip(&jobs) {
            if jb != b {
                continue;
            }
            match j {
                None => learned = Some(r.clone()),
                Some((gi, f)) => {
                    let score = |r: &RunResult| if r.fell || !r.reward.is_finite() { f64::NEG_INFINITY } else { r.reward };
                    let better = hand[gi].as_ref().map(|h| score(r) > score(&h.run)).unwrap_or(true);
                    if better {
                        hand[gi] = Some(HandResult { gait: gaits[gi].0.to_string(), frequency_hz: f, run: r.clone() });
                    }
                }
            }
        }
        let hand: Vec<HandResult> = hand.into_iter().flatten().collect();
        let (best_hand_cot, best_hand_gait) = hand
            .iter()
            .filter(|h| !h.run.fell && h.run.cot.is_finite())
            .map(|h| (h.run.cot, h.gait.clone()))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap_or((f64::NAN, "none".into()));
        let learned = learned.ok_or("learned run missing")?;
        let learned_at_most_best = !learned.fell && learned.cot.is_finite() && (!best_hand_cot.is_finite() || learned.cot <= best_hand_cot);
        bins.push(BinReport { speed, learned, hand, best_hand_cot, best_hand_gait, learned_at_most_best });
    }
    let ramp = run_ramp(p)?;
    if let Ok(mut pr) = progress.lock() {
        (*pr)(total, total);
    }
    let nb = bins.len().max(1) as f64;
    let ok: Vec<&BinReport> = bins.iter().filter(|b| !b.learned.fell && b.learned.cot.is_finite()).collect();
    Ok(EvalReport {
        algo: algo_name(p.config.train.algo).into(),
        architecture: env_cfg.architecture,
        robot: env_cfg.robot.clone(),
        config: ecfg.clone(),
        fraction_at_most_best: bins.iter().filter(|b| b.learned_at_most_best).count() as f64 / nb,
        learned_falls: bins.iter().filter(|b| b.learned.fell).count(),
        // NaN, not the -0 of an empty sum, when the policy fell in every bin (an SAC run does)
        learned_mean_cot: if ok.is_empty() { f64::NAN } else { ok.iter().map(|b| b.learned.cot).sum::<f64>() / ok.len() as f64 },
        learned_mean_speed_error: if bins.iter().all(|b| !b.learned.speed_error.is_finite()) { f64::NAN } else { bins.iter().map(|b| b.learned.speed_error).filter(|x| x.is_finite()).sum::<f64>() / nb },
        bins,
        ramp,
        wall_seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Writes `cot_vs_speed.png`, `gait_diagram.png` (planned contacts along the ramp; measured for
/// a flat baseline), `foot_contacts.png` (measured) and `speed_tracking.png` into `dir`.
pub fn write_plots(r: &EvalReport, dir: &Path) -> Result<Vec<std::path::PathBuf>, TaskError> {
    use hilo_viz::gait_diagram::GaitDiagram;
    use hilo_viz::plot::{LinePlot, Series};
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let who = r.label();
    let mut plot = LinePlot::new(&format!("cost of transport, {} ({who})", r.robot), "speed [m/s]", "CoT");
    let pts = |f: &dyn Fn(&BinReport) -> Option<f64>| -> Vec<(f64, f64)> { r.bins.iter().filter_map(|b| f(b).filter(|c| c.is_finite()).map(|c| (b.speed, c))).collect() };
    plot = plot.with(Series::line_markers("learned", pts(&|b| (!b.learned.fell).then_some(b.learned.cot))));
    for (name, _) in hand_gaits() {
        plot = plot.with(Series::line_markers(name, pts(&|b| b.hand.iter().find(|h| h.gait == name).filter(|h| !h.run.fell).map(|h| h.run.cot))));
    }
    let p1 = dir.join("cot_vs_speed.png");
    let mut out = Vec::new();
    // a policy that never moves (the E2E baseline stands) has no CoT to plot without the hand gaits
    if r.bins.iter().any(|b| b.learned.cot.is_finite() || b.hand.iter().any(|h| h.run.cot.is_finite())) {
        plot.save(&p1).map_err(|e| format!("{}: {e}", p1.display()))?;
        out.push(p1);
    }
    let p2 = dir.join("gait_diagram.png");
    // Short enough for the 900 px diagram with two switches.
    let switches: Vec<String> = r.ramp.switches.iter().map(|s| format!("{}->{} {:.2} m/s", s.from.name(), s.to.name(), s.speed)).collect();
    let title = format!("0-2.5 m/s ramp: {}", if switches.is_empty() { "no switch".to_string() } else { switches.join(", ") });
    GaitDiagram { title, legs: ["FR", "FL", "RR", "RL"].map(String::from).to_vec(), dt: r.ramp.contact_dt, contacts: r.ramp.contacts.clone() }.save(&p2).map_err(|e| format!("{}: {e}", p2.display()))?;
    let p3 = dir.join("foot_contacts.png");
    let title = format!("0-2.5 m/s ramp, measured foot contacts ({who})");
    GaitDiagram { title, legs: ["FR", "FL", "RR", "RL"].map(String::from).to_vec(), dt: r.ramp.contact_dt, contacts: r.ramp.foot_contacts.clone() }.save(&p3).map_err(|e| format!("{}: {e}", p3.display()))?;
    let p4 = dir.join("speed_tracking.png");
    speed_plot(&format!("speed tracking on the ramp ({who})"), &[(who.as_str(), &r.ramp)]).save(&p4).map_err(|e| format!("{}: {e}", p4.display()))?;
    out.extend([p2, p3, p4]);
    Ok(out)
}

/// Desired speed (of the first run) and each run's forward speed over the ramp (thesis Fig. 3.7
/// right).
pub fn speed_plot(title: &str, runs: &[(&str, &RampReport)]) -> hilo_viz::plot::LinePlot {
    use hilo_viz::plot::{LinePlot, Series};
    let mut plot = LinePlot::new(title, "time [s]", "forward speed [m/s]");
    if let Some((_, r)) = runs.first() {
        plot = plot.with(Series::line("desired", r.speed_trace.iter().map(|&(t, vd, _)| (t, vd)).collect()));
    }
    for (name, r) in runs {
        plot = plot.with(Series::line(name, r.speed_trace.iter().map(|&(t, _, v)| (t, v)).collect()));
    }
    plot
}

/// Thesis Fig. 3.7 from the algorithm table's runs: `fig37_speed_tracking.png` (every row's
/// ramp speed) and `fig37_gait_<row>.png` (every row's measured foot contacts on the ramp) in
/// `dir`.
pub fn write_table_plots(rows: &[(AlgoRow, EvalReport)], dir: &Path) -> Result<Vec<std::path::PathBuf>, TaskError> {
    use hilo_viz::gait_diagram::GaitDiagram;
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let runs: Vec<(&str, &RampReport)> = rows.iter().map(|(a, r)| (a.label.as_str(), &r.ramp)).collect();
    let p = dir.join("fig37_speed_tracking.png");
    speed_plot("speed tracking on the 0-2.5 m/s ramp", &runs).save(&p).map_err(|e| format!("{}: {e}", p.display()))?;
    let mut out = vec![p];
    for (i, (a, r)) in rows.iter().enumerate() {
        let slug: String = a.label.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' }).collect();
        let p = dir.join(format!("fig37_gait_{i}_{slug}.png"));
        let title = format!("{}: measured foot contacts on the ramp{}", a.label, if r.ramp.fell { " (fell)" } else { "" });
        GaitDiagram { title, legs: ["FR", "FL", "RR", "RL"].map(String::from).to_vec(), dt: r.ramp.contact_dt, contacts: r.ramp.foot_contacts.clone() }.save(&p).map_err(|e| format!("{}: {e}", p.display()))?;
        out.push(p);
    }
    Ok(out)
}

/// One row of the algorithm table (thesis Table 3.2).
#[derive(Debug, Clone, Serialize)]
pub struct AlgoRow {
    /// Label (algorithm, observation).
    pub label: String,
    /// Checkpoint folder.
    pub checkpoint: String,
    /// Training iterations and wall-clock seconds of the checkpoint.
    pub iterations: usize,
    /// Training wall clock, s.
    pub train_seconds: f64,
    /// Success: no fall on the ramp nor in any bin, and mean s² < 0.05.
    pub success: bool,
    /// Mean CoT over the bins.
    pub cot: f64,
    /// Std of the CoT over the bins.
    pub cot_std: f64,
    /// Mean speed penalty s² over the bins.
    pub speed_error: f64,
    /// Std of s² over the bins.
    pub speed_error_std: f64,
    /// Ramp return.
    pub ramp_return: f64,
    /// Bins fallen in.
    pub falls: usize,
    /// Hidden-layer initialisation of an ES policy.
    pub hidden_init: Option<HiddenInit>,
}

/// Evaluates each checkpoint (learned policy only) and returns the table rows.
pub fn algorithm_table(checkpoints: &[std::path::PathBuf], ecfg: &EvalConfig) -> Result<Vec<AlgoRow>, TaskError> {
    Ok(algorithm_table_reports(checkpoints, ecfg)?.into_iter().map(|(row, _)| row).collect())
}

/// [`algorithm_table`] with each checkpoint's evaluation report beside its row.
pub fn algorithm_table_reports(checkpoints: &[std::path::PathBuf], ecfg: &EvalConfig) -> Result<Vec<(AlgoRow, EvalReport)>, TaskError> {
    let ecfg = EvalConfig { hand: false, ..ecfg.clone() };
    let mut rows = Vec::new();
    for c in checkpoints {
        let p = load_policy::<GaitTransitionTask>(c)?;
        let r = evaluate(&p, &ecfg, |_, _| {})?;
        let ms = |xs: &[f64]| {
            if xs.is_empty() {
                return (f64::NAN, f64::NAN);
            }
            let n = xs.len() as f64;
            let m = xs.iter().sum::<f64>() / n;
            (m, (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt())
        };
        let cots: Vec<f64> = r.bins.iter().map(|b| b.learned.cot).filter(|x| x.is_finite()).collect();
        let s2: Vec<f64> = r.bins.iter().map(|b| b.learned.speed_error).filter(|x| x.is_finite()).collect();
        let (cot, cot_std) = ms(&cots);
        let (se, se_std) = ms(&s2);
        let arch = match p.config.task.architecture {
            super::Architecture::Hierarchical => "",
            super::Architecture::E2e => " E2E",
            super::Architecture::Pmtg => " PMTG",
        };
        let label = format!("{}{arch}{}", algo_name(p.config.train.algo).to_uppercase().replace("CMAES", "CMA-ES"), if p.config.task.extended_obs { " (extended obs)" } else { "" });
        rows.push((AlgoRow {
            label,
            checkpoint: c.display().to_string(),
            iterations: p.iteration,
            train_seconds: training_seconds(&p.source, p.iteration),
            success: !r.ramp.fell && r.learned_falls == 0 && se < 0.05,
            cot,
            cot_std,
            speed_error: se,
            speed_error_std: se_std,
            ramp_return: r.ramp.ret,
            falls: r.learned_falls,
            hidden_init: matches!(p.config.train.algo, TrainAlgo::Cmaes | TrainAlgo::Ars).then_some(p.config.train.es.hidden_init),
        }, r));
    }
    Ok(rows)
}

/// Training wall clock up to `iteration`, s: the sum of the per-iteration seconds in the
/// `metrics.jsonl` beside checkpoint `stem` (ES `iter_s`, PPO and SAC `collection_s + learn_s`); NaN
/// without one.
fn training_seconds(stem: &Path, iteration: usize) -> f64 {
    let Some(text) = stem.parent().and_then(|d| std::fs::read_to_string(d.join("metrics.jsonl")).ok()) else { return f64::NAN };
    text.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["iteration"].as_u64().is_some_and(|i| i as usize <= iteration))
        .map(|v| v["iter_s"].as_f64().unwrap_or_else(|| v["collection_s"].as_f64().unwrap_or(0.0) + v["learn_s"].as_f64().unwrap_or(0.0)))
        .sum()
}

/// The rows as a Markdown table.
pub fn table_markdown(rows: &[AlgoRow]) -> String {
    let mut s = String::from("| Algorithm | Success? | CoT | Avg speed tracking error (s², eq. 3.3) | ramp return (max 30 000) | falls (bins) | training |\n|---|---|---|---|---|---|---|\n");
    for r in rows {
        s += &format!(
            "| {} | {} | {:.2} ± {:.2} | {:.4} ± {:.4} | {:.0} | {} | {} iters, {:.0} s{} |\n",
            r.label,
            if r.success { "Yes" } else { "No" },
            r.cot,
            r.cot_std,
            r.speed_error,
            r.speed_error_std,
            r.ramp_return,
            r.falls,
            r.iterations,
            r.train_seconds,
            match r.hidden_init {
                Some(HiddenInit::FanIn) => ", fan-in init",
                Some(HiddenInit::Reference) => ", reference init",
                None => "",
            }
        );
    }
    s
}
