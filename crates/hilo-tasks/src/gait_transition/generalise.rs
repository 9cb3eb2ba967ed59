//! Generalisation tests of a gait policy (thesis §3.4.3, Fig. 3.6): situations the training ramp
//! never showed, each run as nominal and randomised trials.
//!
//! This module owns the three cases (their nominal settings, randomisation ranges, terrains and
//! success criteria), the trial runner, the report of `hilo eval gait-transition --set
//! generalise=true` and its speed-step plot. The env gets only a desired-speed schedule
//! ([`GaitState::speed_schedule`](super::GaitState)) and a terrain.
//!
//! Cases (positions are world x of the base, m; the robot starts standing at the origin facing +x;
//! speeds are the true forward speed in the yaw frame, mean over a policy step, m/s):
//! - [`Case::SpeedSteps`], abrupt speed changes (Fig. 3.6a) on flat ground: v̄ = 0 for `stand_s`,
//!   linear to `top_speed` over `accel_s` ≤ 1 s, held `hold_s`, linear to 0 over `brake_s` ≤ 1 s,
//!   held 0 for `rest_s`. Success: no fall, the mean speed over the last 1 s of the hold is
//!   ≥ 80 % of `top_speed`, and |mean speed| over the last 0.5 s of the episode is < 0.25 m/s.
//! - [`Case::Step`], a single riser (Fig. 3.6b): `Terrain::Stairs` with one step of
//!   `height` at `riser_x` (the top stays flat for ever), v̄ held at `speed` after a 1 m/s² ramp.
//!   Success: no fall and the base reaches `riser_x + 1 m` within the time limit.
//! - [`Case::Grass`], a vegetation patch (Fig. 3.6c): a hilo-sim [`Trail`] of asphalt, then
//!   `length` m of shallow (or deep) grass from `start_x` (drag layer, roughness and friction of
//!   [`TerrainClass::material`]), then asphalt; v̄ held at `speed` after a 1 m/s² ramp. Success:
//!   no fall and the base reaches the patch end + 0.5 m within the time limit.
//!
//! The time limit of the two terrain cases is `speed / (1 m/s²) + 1.5 · target / speed + 1 s`
//! (the ramp, the distance at two thirds of the commanded speed, one second).
//!
//! Every trial runs with the env's IMU noise on (`noise = true`, [`GaitTransitionConfig::noise`]):
//! without it the env is deterministic and the nominal trials would be copies. Nominal trial k
//! resets with seed k (only the noise differs); randomised trial k draws its settings from
//! `Rng::new(k).fork(case stream)` and its reset seed from the same stream, so every trial is
//! reproducible from (case, k).

use super::eval::{algo_name, Driver, LoadedPolicy};
use super::{GaitAction, GaitTransitionConfig, GaitTransitionEnv};
use crate::error::TaskError;
use crate::run::PolicyRunner;
use hilo_learn::rng::Rng;
use hilo_sim::material::{TerrainClass, Trail, TrailSegment};
use hilo_sim::Terrain;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Desired speed of a piecewise-linear schedule at time `t` (s): linear between consecutive
/// points `(t_i, v_i)` (s, m/s), the first value before the first point and the last after the
/// last; 0 for an empty schedule. Points with equal times make a jump. Allocation-free.
pub fn schedule_speed(points: &[(f64, f64)], t: f64) -> f64 {
    let Some(&(t0, v0)) = points.first() else { return 0.0 };
    if t <= t0 {
        return v0;
    }
    for w in points.windows(2) {
        let ((ta, va), (tb, vb)) = (w[0], w[1]);
        if t <= tb {
            return if tb > ta { va + (vb - va) * (t - ta) / (tb - ta) } else { vb };
        }
    }
    points[points.len() - 1].1
}

/// Checks a schedule: at least one point, finite, times non-decreasing, speeds in [0, 5] m/s.
pub fn validate_schedule(points: &[(f64, f64)]) -> Result<(), TaskError> {
    if points.is_empty() {
        return Err(TaskError::Invalid("speed_schedule needs at least one (t, v) point".into()));
    }
    for (i, &(t, v)) in points.iter().enumerate() {
        if !(t.is_finite() && v.is_finite() && (0.0..=5.0).contains(&v)) {
            return Err(TaskError::Invalid(format!("speed_schedule[{i}] = ({t}, {v}): t must be finite and v in [0, 5] m/s")));
        }
        if i > 0 && t < points[i - 1].0 {
            return Err(TaskError::Invalid(format!("speed_schedule[{i}] time {t} s is before the previous point's {} s", points[i - 1].0)));
        }
    }
    Ok(())
}

/// One of the three generalisation cases of thesis Fig. 3.6.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Case {
    /// Sharp acceleration to a top speed and braking to a stop (Fig. 3.6a).
    SpeedSteps,
    /// Walking up a single step (8 cm nominal, Fig. 3.6b).
    Step,
    /// Walking across a grass patch (Fig. 3.6c).
    Grass,
}

impl Case {
    /// The cases in report order.
    pub const ALL: [Case; 3] = [Case::SpeedSteps, Case::Step, Case::Grass];

    /// Name as in the JSON and the table.
    pub fn name(self) -> &'static str {
        match self {
            Case::SpeedSteps => "speed-steps",
            Case::Step => "step",
            Case::Grass => "grass",
        }
    }

    /// Nominal successes the issue asks for, of 5 (thesis Fig. 3.6: 5/5, 4/5, 4/5).
    pub fn nominal_target_of_5(self) -> usize {
        match self {
            Case::SpeedSteps => 5,
            Case::Step | Case::Grass => 4,
        }
    }

    fn stream(self) -> u64 {
        match self {
            Case::SpeedSteps => 0x5EED_0001,
            Case::Step => 0x5EED_0002,
            Case::Grass => 0x5EED_0003,
        }
    }
}

/// Settings of a speed-steps trial (durations s, speed m/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpeedSteps {
    /// Standing at v̄ = 0 before the acceleration, s.
    pub stand_s: f64,
    /// Speed held between the acceleration and the braking, m/s.
    pub top_speed: f64,
    /// Duration of the linear acceleration 0 → `top_speed`, s.
    pub accel_s: f64,
    /// Hold at `top_speed`, s.
    pub hold_s: f64,
    /// Duration of the linear braking `top_speed` → 0, s.
    pub brake_s: f64,
    /// Hold at v̄ = 0 after the braking, s.
    pub rest_s: f64,
}

/// Fraction of the top speed the mean speed over the last second of the hold must reach.
pub const TOP_SPEED_FRACTION: f64 = 0.8;
/// Window at the end of the hold over which the top speed is measured, s.
pub const TOP_WINDOW_S: f64 = 1.0;
/// Largest |mean speed| over the last [`STOP_WINDOW_S`] of a speed-steps trial, m/s.
pub const STOP_SPEED: f64 = 0.25;
/// Window at the end of a speed-steps trial over which the stop is measured, s.
pub const STOP_WINDOW_S: f64 = 0.5;
/// Distance beyond the riser the base must reach in the step case, m.
pub const STEP_BEYOND: f64 = 1.0;
/// Distance beyond the end of the grass patch the base must reach, m.
pub const GRASS_BEYOND: f64 = 0.5;

impl SpeedSteps {
    /// Nominal: stand 0.5 s, 0 → 2.0 m/s over 1 s, hold 3 s, 2.0 → 0 over 1 s, hold 2 s.
    pub fn nominal() -> Self {
        SpeedSteps { stand_s: 0.5, top_speed: 2.0, accel_s: 1.0, hold_s: 3.0, brake_s: 1.0, rest_s: 2.0 }
    }

    /// Randomised: stand U[0.2, 1] s, top speed U[1.5, 2.5] m/s, acceleration and braking over
    /// U[0.5, 1] s each (up to 5 m/s²), hold 3 s and rest 2 s as nominal.
    pub fn sample(rng: &mut Rng) -> Self {
        SpeedSteps { stand_s: rng.uniform_range(0.2, 1.0), top_speed: rng.uniform_range(1.5, 2.5), accel_s: rng.uniform_range(0.5, 1.0), hold_s: 3.0, brake_s: rng.uniform_range(0.5, 1.0), rest_s: 2.0 }
    }

    /// The v̄ schedule: (t s, v̄ m/s) corners.
    pub fn schedule(&self) -> Vec<(f64, f64)> {
        let t1 = self.stand_s;
        let t2 = t1 + self.accel_s;
        let t3 = t2 + self.hold_s;
        let t4 = t3 + self.brake_s;
        vec![(0.0, 0.0), (t1, 0.0), (t2, self.top_speed), (t3, self.top_speed), (t4, 0.0), (t4 + self.rest_s, 0.0)]
    }

    /// End of the hold at the top speed, s.
    pub fn hold_end(&self) -> f64 {
        self.stand_s + self.accel_s + self.hold_s
    }

    /// Episode length, s.
    pub fn duration(&self) -> f64 {
        self.hold_end() + self.brake_s + self.rest_s
    }
}

/// Settings of a step trial (m, m/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepCourse {
    /// Desired speed held after a 1 m/s² ramp, m/s.
    pub speed: f64,
    /// World x of the riser, m.
    pub riser_x: f64,
    /// Height of the step, m.
    pub height: f64,
}

impl StepCourse {
    /// Nominal: 0.8 m/s, riser at 1.25 m, 0.08 m high (the thesis's 8 cm step).
    pub fn nominal() -> Self {
        StepCourse { speed: 0.8, riser_x: 1.25, height: 0.08 }
    }

    /// Randomised: speed U[0.5, 1.2] m/s, riser at U[1.0, 1.5] m, height U[0.06, 0.10] m.
    pub fn sample(rng: &mut Rng) -> Self {
        StepCourse { speed: rng.uniform_range(0.5, 1.2), riser_x: rng.uniform_range(1.0, 1.5), height: rng.uniform_range(0.06, 0.10) }
    }

    /// One stair of `height` at `riser_x`; its top is flat for ever (`num_steps` 1 caps the
    /// height, `step_depth` does not matter then).
    pub fn terrain(&self) -> Terrain {
        Terrain::Stairs { step_height: self.height, step_depth: 1.0, start_x: self.riser_x, num_steps: 1 }
    }

    /// World x the base must reach, m.
    pub fn target_x(&self) -> f64 {
        self.riser_x + STEP_BEYOND
    }
}

/// Settings of a grass trial (m, m/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GrassPatch {
    /// Desired speed held after a 1 m/s² ramp, m/s.
    pub speed: f64,
    /// World x where the patch starts (centre of the 0.5 m blend from asphalt), m.
    pub start_x: f64,
    /// Length of the patch, m.
    pub length: f64,
    /// Vegetation class of the patch.
    pub class: TerrainClass,
    /// Seed of the patch's roughness.
    pub seed: u64,
}

impl GrassPatch {
    /// Nominal: 0.8 m/s, 3 m of shallow grass from 1.5 m, roughness seeded with `seed`.
    pub fn nominal(seed: u64) -> Self {
        GrassPatch { speed: 0.8, start_x: 1.5, length: 3.0, class: TerrainClass::ShallowGrass, seed }
    }

    /// Randomised: speed U[0.5, 1.5] m/s, start U[1, 2] m, length U[2, 4] m, shallow or deep
    /// grass with probability ½ each, a drawn roughness seed.
    pub fn sample(rng: &mut Rng) -> Self {
        let speed = rng.uniform_range(0.5, 1.5);
        let start_x = rng.uniform_range(1.0, 2.0);
        let length = rng.uniform_range(2.0, 4.0);
        let class = if rng.below(2) == 0 { TerrainClass::ShallowGrass } else { TerrainClass::DeepGrass };
        GrassPatch { speed, start_x, length, class, seed: rng.next_u64() }
    }

    /// Asphalt (also before x = 0), the patch, 10 m of asphalt.
    pub fn terrain(&self) -> Terrain {
        let seg = |class, length| TrailSegment { class, length };
        Terrain::Trail(Trail { segments: vec![seg(TerrainClass::Asphalt, self.start_x), seg(self.class, self.length), seg(TerrainClass::Asphalt, 10.0)], start_x: 0.0, transition: 0.5, seed: self.seed })
    }

    /// World x the base must reach, m.
    pub fn target_x(&self) -> f64 {
        self.start_x + self.length + GRASS_BEYOND
    }
}

/// The settings of one trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "case", rename_all = "kebab-case")]
pub enum Setup {
    /// Abrupt speed changes.
    SpeedSteps(SpeedSteps),
    /// A single step.
    Step(StepCourse),
    /// A grass patch.
    Grass(GrassPatch),
}

/// Time limit of a course walked at `speed` to `target` m: ramp, 1.5 × the time at the speed, 1 s.
fn course_limit(speed: f64, target: f64) -> f64 {
    speed + 1.5 * target / speed.max(0.1) + 1.0
}

impl Setup {
    /// The settings of trial `k` of `case` and its reset seed: nominal (seed k) or randomised.
    pub fn draw(case: Case, k: u64, randomised: bool) -> (Setup, u64) {
        if !randomised {
            let s = match case {
                Case::SpeedSteps => Setup::SpeedSteps(SpeedSteps::nominal()),
                Case::Step => Setup::Step(StepCourse::nominal()),
                Case::Grass => Setup::Grass(GrassPatch::nominal(k)),
            };
            return (s, k);
        }
        let mut rng = Rng::new(k).fork(case.stream());
        let s = match case {
            Case::SpeedSteps => Setup::SpeedSteps(SpeedSteps::sample(&mut rng)),
            Case::Step => Setup::Step(StepCourse::sample(&mut rng)),
            Case::Grass => Setup::Grass(GrassPatch::sample(&mut rng)),
        };
        (s, rng.next_u64())
    }

    /// The case.
    pub fn case(&self) -> Case {
        match self {
            Setup::SpeedSteps(_) => Case::SpeedSteps,
            Setup::Step(_) => Case::Step,
            Setup::Grass(_) => Case::Grass,
        }
    }

    /// Episode length (speed steps) or time limit (courses), s.
    pub fn duration(&self) -> f64 {
        match self {
            Setup::SpeedSteps(s) => s.duration(),
            Setup::Step(c) => course_limit(c.speed, c.target_x()),
            Setup::Grass(g) => course_limit(g.speed, g.target_x()),
        }
    }

    /// The terrain (`None`: the env's flat ground).
    pub fn terrain(&self) -> Option<Terrain> {
        match self {
            Setup::SpeedSteps(_) => None,
            Setup::Step(c) => Some(c.terrain()),
            Setup::Grass(g) => Some(g.terrain()),
        }
    }

    /// World x the base must reach (courses), m.
    pub fn target_x(&self) -> Option<f64> {
        match self {
            Setup::SpeedSteps(_) => None,
            Setup::Step(c) => Some(c.target_x()),
            Setup::Grass(g) => Some(g.target_x()),
        }
    }
}

/// Why a trial failed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Failure {
    /// The env's fall test (base height or tilt) fired at `time` s with the base at `x` m.
    Fell {
        /// Simulated time, s.
        time: f64,
        /// Base x, m.
        x: f64,
    },
    /// The simulation failed (diverged) at `time` s, the base last seen at `x` m.
    Diverged {
        /// Simulated time, s.
        time: f64,
        /// Base x at the end of the last step that completed, m.
        x: f64,
    },
    /// Speed steps: the mean speed over the last second of the hold was below 80 % of the top.
    SlowAtTop {
        /// Measured mean speed, m/s.
        mean_speed: f64,
        /// 80 % of the top speed, m/s.
        needed: f64,
    },
    /// Speed steps: still moving at the end (|mean speed| over the last 0.5 s ≥ 0.25 m/s).
    DidNotStop {
        /// Measured mean speed, m/s.
        speed: f64,
    },
    /// Course: the base did not reach the target within the time limit.
    ShortOfTarget {
        /// Base x at the time limit, m.
        x: f64,
        /// Target x, m.
        target: f64,
    },
}

impl Failure {
    /// Short label for the table.
    pub fn label(&self) -> &'static str {
        match self {
            Failure::Fell { .. } => "fell",
            Failure::Diverged { .. } => "diverged",
            Failure::SlowAtTop { .. } => "slow at top speed",
            Failure::DidNotStop { .. } => "did not stop",
            Failure::ShortOfTarget { .. } => "short of target",
        }
    }
}

/// A policy-step record of a trial (for the plot).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceRow {
    /// Time at the end of the step, s.
    pub time: f64,
    /// Desired speed at the end of the step, m/s.
    pub v_des: f64,
    /// Mean forward speed over the step, m/s.
    pub v: f64,
    /// Commanded stepping frequency, Hz.
    pub frequency_hz: f64,
    /// Commanded swing ratio.
    pub swing_ratio: f64,
}

/// The recorded course of a trial: one row per policy step, planned contacts every 10 ms.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Per policy step.
    pub rows: Vec<TraceRow>,
    /// Planned contacts (FR, FL, RR, RL) every 10 ms.
    pub contacts: Vec<Vec<bool>>,
}

/// Result of one trial.
#[derive(Debug, Clone, Serialize)]
pub struct TrialResult {
    /// The case.
    pub case: Case,
    /// Randomised (true) or nominal.
    pub randomised: bool,
    /// Trial index k.
    pub trial: u64,
    /// Reset seed (sensor noise).
    pub reset_seed: u64,
    /// Settings.
    pub setup: Setup,
    /// Met the case's criteria.
    pub success: bool,
    /// Why not.
    pub failure: Option<Failure>,
    /// Simulated time at the end, s.
    pub time: f64,
    /// Base x at the end, m.
    pub final_x: f64,
    /// Speed steps: mean speed over the last second of the hold, m/s.
    pub top_mean_speed: Option<f64>,
    /// Speed steps: mean speed over the last 0.5 s, m/s.
    pub final_speed: Option<f64>,
    /// Mean |v − v̄| over the trial, m/s.
    pub mean_abs_speed_error: f64,
    /// Recorded course (plots only).
    #[serde(skip)]
    pub trace: Option<Trace>,
}

/// Running measurements of a trial (allocation-free apart from the optional trace).
#[derive(Debug, Default)]
struct Monitor {
    x: f64,
    top: (f64, usize),
    stop: (f64, usize),
    abs_err: f64,
    steps: usize,
}

/// Runs trial `k` of `case` (nominal or randomised, [`Setup::draw`]); `record` keeps a [`Trace`].
pub fn run_trial(env_cfg: &GaitTransitionConfig, driver: Driver<'_>, case: Case, k: u64, randomised: bool, record: bool) -> Result<TrialResult, TaskError> {
    let (setup, reset_seed) = Setup::draw(case, k, randomised);
    let r = run_setup(env_cfg, driver, &setup, reset_seed, record)?;
    Ok(TrialResult { randomised, trial: k, ..r })
}

/// Runs `setup` once from a reset with `reset_seed`, driven by `driver`, on the task config
/// `env_cfg` with its IMU noise turned on; `record` keeps a [`Trace`]. The result has
/// `randomised` false and `trial` 0 ([`run_trial`] fills them in).
pub fn run_setup(env_cfg: &GaitTransitionConfig, driver: Driver<'_>, setup: &Setup, reset_seed: u64, record: bool) -> Result<TrialResult, TaskError> {
    let dt = env_cfg.control_dt * env_cfg.policy_every as f64;
    let steps = (setup.duration() / dt - 1e-9).ceil().max(1.0) as usize;
    let t_end = steps as f64 * dt;
    let cfg = GaitTransitionConfig { episode_steps: steps, noise: true, ..env_cfg.clone() };
    let mut env = GaitTransitionEnv::new(cfg)?;
    if let Some(t) = setup.terrain() {
        env.set_terrain(t)?;
    }
    match setup {
        Setup::SpeedSteps(s) => env.state_mut().speed_schedule = Some(s.schedule()),
        Setup::Step(StepCourse { speed, .. }) | Setup::Grass(GrassPatch { speed, .. }) => env.state_mut().hold_speed = Some(*speed),
    }
    env.state_mut().log_contacts = record;
    env.reset_episode(reset_seed)?;
    let mut m = Monitor { x: env.model().standing_configuration()[0], ..Monitor::default() };
    let mut trace = record.then(|| Trace { rows: Vec::with_capacity(steps), contacts: Vec::with_capacity(5 * steps) });
    let mut runner = match driver {
        Driver::Policy(p) => Ok(PolicyRunner::new(&p.policy, 1)),
        Driver::Fixed(g) => Err(g),
    };
    let target = setup.target_x();
    let (mut failure, mut reached) = (None, false);
    for step in 0..steps {
        let (ended, g) = match &mut runner {
            Ok(r) => {
                let act = r.act_checked(env.obs(), 1, step)?;
                let g = GaitAction::from_action(act);
                (env.step_action(act), g)
            }
            Err(g) => (env.step_gait(g), *g),
        };
        let last = *env.last();
        if ended && !last.fell {
            failure = Some(Failure::Diverged { time: env.time(), x: m.x });
            break;
        }
        m.x += last.distance;
        if ended {
            failure = Some(Failure::Fell { time: env.time(), x: m.x });
            break;
        }
        m.abs_err += (last.v - last.v_des).abs();
        m.steps += 1;
        if let Setup::SpeedSteps(s) = setup {
            let t = last.time + 1e-9;
            if t > s.hold_end() - TOP_WINDOW_S && t <= s.hold_end() + 2e-9 {
                m.top = (m.top.0 + last.v, m.top.1 + 1);
            }
            if t > t_end - STOP_WINDOW_S {
                m.stop = (m.stop.0 + last.v, m.stop.1 + 1);
            }
        }
        if let Some(tr) = trace.as_mut() {
            tr.rows.push(TraceRow { time: last.time, v_des: last.v_des, v: last.v, frequency_hz: g.frequency_hz, swing_ratio: g.swing_ratio });
            tr.contacts.extend(env.state().contact_log.iter().step_by(5).map(|c| c.to_vec()));
        }
        if target.is_some_and(|x| m.x >= x) {
            reached = true;
            break;
        }
    }
    let mean = |(s, n): (f64, usize)| (n > 0).then(|| s / n as f64);
    let (top, stop) = (mean(m.top), mean(m.stop));
    let failure = failure.or(match setup {
        Setup::SpeedSteps(s) => {
            let needed = TOP_SPEED_FRACTION * s.top_speed;
            match (top, stop) {
                (Some(v), _) if v < needed => Some(Failure::SlowAtTop { mean_speed: v, needed }),
                (None, _) => Some(Failure::SlowAtTop { mean_speed: f64::NAN, needed }),
                (_, Some(v)) if v.abs() >= STOP_SPEED => Some(Failure::DidNotStop { speed: v }),
                (_, None) => Some(Failure::DidNotStop { speed: f64::NAN }),
                _ => None,
            }
        }
        _ => (!reached).then(|| Failure::ShortOfTarget { x: m.x, target: target.unwrap_or(f64::NAN) }),
    });
    let is_steps = matches!(setup, Setup::SpeedSteps(_));
    Ok(TrialResult {
        case: setup.case(),
        randomised: false,
        trial: 0,
        reset_seed,
        setup: *setup,
        success: failure.is_none(),
        failure,
        time: env.time(),
        final_x: m.x,
        top_mean_speed: if is_steps { top } else { None },
        final_speed: if is_steps { stop } else { None },
        mean_abs_speed_error: m.abs_err / m.steps.max(1) as f64,
        trace,
    })
}

/// Settings of the generalisation run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GeneraliseConfig {
    /// Nominal trials per case (seeds 0..n; the 5).
    pub nominal_trials: usize,
    /// Randomised trials per case (`generalise.trials`, 50 by default).
    pub randomised_trials: usize,
    /// Record the trace of nominal speed-steps trial 0 (for the plot).
    pub record: bool,
}

impl Default for GeneraliseConfig {
    fn default() -> Self {
        GeneraliseConfig { nominal_trials: 5, randomised_trials: 50, record: false }
    }
}

/// Largest number of randomised trials per case `generalise.trials` accepts.
pub const MAX_TRIALS: usize = 10_000;
/// Randomised success rate the issue asks for per case.
pub const RANDOMISED_TARGET: f64 = 0.9;

/// How often one failure reason occurred in a case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailureCount {
    /// [`Failure::label`].
    pub reason: String,
    /// Among the nominal trials.
    pub nominal: usize,
    /// Among the randomised trials.
    pub randomised: usize,
}

/// Successes of one case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseSummary {
    /// The case.
    pub case: Case,
    /// Nominal successes.
    pub nominal_successes: usize,
    /// Nominal trials.
    pub nominal_trials: usize,
    /// Nominal successes asked for (thesis Fig. 3.6's 5/5, 4/5, 4/5, scaled to the trials).
    pub nominal_target: usize,
    /// Randomised successes.
    pub randomised_successes: usize,
    /// Randomised trials.
    pub randomised_trials: usize,
    /// Randomised success fraction (NaN without randomised trials).
    pub randomised_rate: f64,
    /// Failure reasons with their counts.
    pub failures: Vec<FailureCount>,
    /// Nominal target met and randomised rate ≥ 90 %.
    pub met: bool,
}

/// The generalisation report.
#[derive(Debug, Clone, Serialize)]
pub struct GeneraliseReport {
    /// Checkpoint algorithm.
    pub algo: String,
    /// Robot.
    pub robot: String,
    /// Sensor noise was on in every trial (always: see the module doc).
    pub noise: bool,
    /// Settings.
    pub config: GeneraliseConfig,
    /// Per case.
    pub cases: Vec<CaseSummary>,
    /// Randomised success fraction over all cases.
    pub randomised_rate: f64,
    /// Every trial.
    pub trials: Vec<TrialResult>,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
}

/// Summarises the trials of `case`.
pub fn summarise(case: Case, trials: &[TrialResult]) -> CaseSummary {
    let of = |rand: bool| trials.iter().filter(move |t| t.case == case && t.randomised == rand);
    let count = |rand: bool| (of(rand).filter(|t| t.success).count(), of(rand).count());
    let (ns, nt) = count(false);
    let (rs, rt) = count(true);
    let mut failures: Vec<FailureCount> = Vec::new();
    for t in trials.iter().filter(|t| t.case == case) {
        let Some(f) = &t.failure else { continue };
        let i = match failures.iter().position(|c| c.reason == f.label()) {
            Some(i) => i,
            None => {
                failures.push(FailureCount { reason: f.label().into(), nominal: 0, randomised: 0 });
                failures.len() - 1
            }
        };
        if t.randomised { failures[i].randomised += 1 } else { failures[i].nominal += 1 }
    }
    let nominal_target = (case.nominal_target_of_5() * nt).div_ceil(5);
    let randomised_rate = if rt > 0 { rs as f64 / rt as f64 } else { f64::NAN };
    let met = ns >= nominal_target && (rt == 0 || randomised_rate >= RANDOMISED_TARGET);
    CaseSummary { case, nominal_successes: ns, nominal_trials: nt, nominal_target, randomised_successes: rs, randomised_trials: rt, randomised_rate, failures, met }
}

/// Runs every case's nominal and randomised trials of `driver` in parallel (rayon) on `env_cfg`.
pub fn run_cases(env_cfg: &GaitTransitionConfig, driver: Driver<'_>, cfg: &GeneraliseConfig) -> Result<(Vec<CaseSummary>, Vec<TrialResult>), TaskError> {
    let mut jobs: Vec<(Case, bool, u64)> = Vec::new();
    for case in Case::ALL {
        jobs.extend((0..cfg.nominal_trials as u64).map(|k| (case, false, k)));
        jobs.extend((0..cfg.randomised_trials as u64).map(|k| (case, true, k)));
    }
    let trials: Vec<TrialResult> = jobs
        .par_iter()
        .map(|&(case, rand, k)| run_trial(env_cfg, driver, case, k, rand, cfg.record && case == Case::SpeedSteps && !rand && k == 0))
        .collect::<Result<_, _>>()?;
    let cases = Case::ALL.iter().map(|&c| summarise(c, &trials)).collect();
    Ok((cases, trials))
}

/// Runs the generalisation tests of a loaded policy.
pub fn evaluate_generalisation(p: &LoadedPolicy, cfg: &GeneraliseConfig) -> Result<GeneraliseReport, TaskError> {
    let t0 = std::time::Instant::now();
    let (cases, trials) = run_cases(&p.config.task, Driver::Policy(p), cfg)?;
    let rand: Vec<&TrialResult> = trials.iter().filter(|t| t.randomised).collect();
    let randomised_rate = if rand.is_empty() { f64::NAN } else { rand.iter().filter(|t| t.success).count() as f64 / rand.len() as f64 };
    Ok(GeneraliseReport { algo: algo_name(p.config.train.algo).into(), robot: p.config.task.robot.clone(), noise: true, config: *cfg, cases, randomised_rate, trials, wall_seconds: t0.elapsed().as_secs_f64() })
}

/// The report as a text table: per case nominal x/n, randomised x/N (%), failure reasons.
pub fn report_text(r: &GeneraliseReport) -> String {
    let mut s = format!("generalisation (thesis Fig. 3.6), {} policy ({}), IMU noise on, {:.1} s\n", r.algo, r.robot, r.wall_seconds);
    s += &format!("{:<12} | {:>9} {:>6} | {:>16} | {:<4} | failures (nominal / randomised)\n", "case", "nominal", "target", "randomised", "met");
    for c in &r.cases {
        let fails: Vec<String> = c.failures.iter().map(|f| format!("{} {}/{}", f.reason, f.nominal, f.randomised)).collect();
        let rand = format!("{}/{} ({:.0} %)", c.randomised_successes, c.randomised_trials, 100.0 * c.randomised_rate);
        let nom = format!("{}/{}", c.nominal_successes, c.nominal_trials);
        s += &format!("{:<12} | {:>9} {:>6} | {:>16} | {:<4} | {}\n", c.case.name(), nom, format!(">={}", c.nominal_target), rand, if c.met { "yes" } else { "no" }, if fails.is_empty() { "none".into() } else { fails.join(", ") });
    }
    s += &format!("randomised overall: {:.1} % (target >= {:.0} % per case)\n", 100.0 * r.randomised_rate, 100.0 * RANDOMISED_TARGET);
    for case in Case::ALL {
        let failed: Vec<&TrialResult> = r.trials.iter().filter(|t| t.case == case && !t.success).collect();
        for t in failed.iter().take(FAILURES_LISTED) {
            s += &format!("  failed: {} {} {}: {}\n", t.case.name(), if t.randomised { "randomised" } else { "nominal" }, t.trial, failure_detail(t));
        }
        if failed.len() > FAILURES_LISTED {
            s += &format!("  ... {} more failed {} trials (all in --json)\n", failed.len() - FAILURES_LISTED, case.name());
        }
    }
    s
}

/// Failed trials listed per case in the text report.
const FAILURES_LISTED: usize = 8;

/// One line on a failed trial: the reason with its numbers and the trial's settings.
fn failure_detail(t: &TrialResult) -> String {
    let why = match t.failure {
        Some(Failure::Fell { time, x }) => format!("fell at t {time:.2} s, x {x:.2} m"),
        Some(Failure::Diverged { time, x }) => format!("simulation diverged at t {time:.2} s, x {x:.2} m"),
        Some(Failure::SlowAtTop { mean_speed, needed }) => format!("top mean speed {mean_speed:.2} < {needed:.2} m/s"),
        Some(Failure::DidNotStop { speed }) => format!("final speed {speed:.2} m/s"),
        Some(Failure::ShortOfTarget { x, target }) => format!("x {x:.2} of {target:.2} m"),
        None => "ok".into(),
    };
    let set = match t.setup {
        Setup::SpeedSteps(s) => format!("top {:.2} m/s, accel {:.2} s, brake {:.2} s", s.top_speed, s.accel_s, s.brake_s),
        Setup::Step(c) => format!("{:.3} m step at {:.2} m, {:.2} m/s", c.height, c.riser_x, c.speed),
        Setup::Grass(g) => format!("{} {:.2}-{:.2} m, {:.2} m/s", g.class.name(), g.start_x, g.start_x + g.length, g.speed),
    };
    format!("{why} ({set})")
}

/// Writes `speed_steps_speed.png` (v̄, v and the commanded frequency over time) and
/// `speed_steps_gait.png` (planned contacts) of the recorded nominal speed-steps trial into `dir`.
pub fn write_generalise_plots(r: &GeneraliseReport, dir: &Path) -> Result<Vec<PathBuf>, TaskError> {
    use hilo_viz::gait_diagram::GaitDiagram;
    use hilo_viz::plot::{LinePlot, Series};
    let Some((t, tr)) = r.trials.iter().find_map(|t| t.trace.as_ref().map(|tr| (t, tr))) else { return Err("no recorded speed-steps trial (run with record)".into()) };
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let pts = |f: &dyn Fn(&TraceRow) -> f64| tr.rows.iter().map(|w| (w.time, f(w))).collect::<Vec<_>>();
    let top = match t.setup {
        Setup::SpeedSteps(s) => s.top_speed,
        _ => f64::NAN,
    };
    let title = format!("speed steps 0 -> {top:.1} -> 0 m/s ({}, {})", r.algo, if t.success { "success" } else { "failed" });
    let plot = LinePlot::new(&title, "time [s]", "speed [m/s], frequency [Hz]")
        .with(Series::line("desired speed", pts(&|w| w.v_des)))
        .with(Series::line("speed", pts(&|w| w.v)))
        .with(Series::line("frequency [Hz]", pts(&|w| w.frequency_hz)))
        .with(Series::line("swing ratio", pts(&|w| w.swing_ratio)));
    let p1 = dir.join("speed_steps_speed.png");
    plot.save(&p1).map_err(|e| format!("{}: {e}", p1.display()))?;
    let p2 = dir.join("speed_steps_gait.png");
    let diagram = GaitDiagram { title: format!("speed steps 0 -> {top:.1} -> 0 m/s: planned contacts"), legs: ["FR", "FL", "RR", "RL"].map(String::from).to_vec(), dt: 0.01, contacts: tr.contacts.clone() };
    diagram.save(&p2).map_err(|e| format!("{}: {e}", p2.display()))?;
    Ok(vec![p1, p2])
}
