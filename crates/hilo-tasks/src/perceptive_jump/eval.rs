//! Evaluation of a perceptive jumping policy (thesis §6.5): the curriculum completion rate per
//! terrain type with the original dynamics and with the CoM shifted 4.6 cm backwards (Table 6.6),
//! the highest single step and widest single gap (Table 6.4), the 14-step staircases and the
//! stepping-stone course (§6.5.2) and Table 6.5's staircases rebuilt in simulation.
//!
//! **Completion rate** of a type: the policy runs `episodes` episodes at each level (its own
//! grid sub-terrain, random start within the jitter); a level is passed when at least half of
//! them travel beyond the promotion distance (4.5 m, the rule that moves a training environment
//! up); the rate is the number of levels passed in a row from level 0, over the number of levels
//! (1.0 = every level passed).

use super::predictor::{with_heights, HeightmapPredictor, Perception, StudentKind};
use super::*;
use crate::cajun::EndReason;
use crate::run::{LoadedPolicy, PolicyRunner};
use crate::task::Task;
use crate::vec_env::Slot;
use hilo_control::stance::StanceSolver;
use hilo_sim::Terrain;
use serde::Serialize;
use std::f64::consts::TAU;

/// Evaluation settings.
#[derive(Debug, Clone)]
pub struct EvalConfig {
    /// The heightmap predictor in the loop (the deployed system), or the IL student acting in
    /// the policy's place; `None`: ground-truth heights.
    pub predictor: Option<std::sync::Arc<HeightmapPredictor>>,
    /// Episodes per level and terrain type.
    pub episodes: usize,
    /// First RNG stream.
    pub seed: u64,
    /// Stance solver (the thesis deploys the exact QP).
    pub solver: StanceSolver,
    /// CoM shift of the shifted dynamics, m (thesis −0.046).
    pub com_shift: f64,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig { predictor: None, episodes: 4, seed: 1000, solver: StanceSolver::Qp, com_shift: -0.046 }
    }
}

/// Completion of one terrain type.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TypeCompletion {
    /// Terrain type.
    pub terrain: &'static str,
    /// Share of episodes per level that travelled beyond the promotion distance.
    pub success_per_level: Vec<f64>,
    /// Mean distance travelled per level, m.
    pub travelled_per_level: Vec<f64>,
    /// Share of episodes per level that ended by a termination (fall, trunk contact) before
    /// their jumps or time ran out: what separates a fall from jumps too short to pass.
    pub ended_early_per_level: Vec<f64>,
    /// Terminations over all levels by name (`too_low`, `tilted`, `body_contact`, `diverged`).
    pub end_reasons: std::collections::BTreeMap<&'static str, usize>,
    /// Levels passed in a row from level 0 over the number of levels.
    pub completion: f64,
}

/// One run over a fixed course.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CourseRun {
    /// Course name.
    pub name: String,
    /// Obstacles of the course (steps, stones) traversed.
    pub traversed: usize,
    /// Obstacles of the course.
    pub total: usize,
    /// Time from the first obstacle to the last, s (if all were traversed).
    pub seconds: Option<f64>,
    /// Jumps over the same interval.
    pub jumps: Option<f64>,
    /// How the run ended early, if it did.
    pub ended: Option<String>,
    /// Lowest world z of the base before the last obstacle was passed, m (below 0.1 m: it
    /// dropped into a gap or slot).
    pub min_base_z: f64,
}

impl CourseRun {
    /// Traversed share.
    pub fn completion(&self) -> f64 {
        self.traversed as f64 / self.total.max(1) as f64
    }
}

/// A staircase of Table 6.5 over its runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaircaseResult {
    /// Name and geometry.
    pub name: String,
    /// Mean completion over the runs.
    pub mean_completion: f64,
    /// Thesis mean completion on the real robot.
    pub thesis: f64,
    /// The runs.
    pub runs: Vec<CourseRun>,
}

/// Single-obstacle trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SingleTrial {
    /// Step height or gap width, m.
    pub size: f64,
    /// Crossed from every start tried.
    pub crossed: bool,
}

/// Everything `hilo eval perceptive-jumping` measures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PerceptiveEval {
    /// Checkpoint iteration and environment steps.
    pub iteration: usize,
    /// Environment steps of training.
    pub total_steps: u64,
    /// Stance solver used.
    pub solver: String,
    /// Where the policy's heights came from: `ground truth`, `predictor`, or the IL student
    /// acting from depth images.
    pub heights: String,
    /// RMSE of the predicted heights by sample position (x ahead of the base, m; RMSE, m) over
    /// the original-dynamics completion runs (empty with ground truth).
    pub height_rmse_by_x: Vec<[f64; 2]>,
    /// Table 6.6, original dynamics.
    pub original: Vec<TypeCompletion>,
    /// Table 6.6, CoM shifted.
    pub shifted: Vec<TypeCompletion>,
    /// Single steps tried (Table 6.4).
    pub single_steps: Vec<SingleTrial>,
    /// Highest step crossed, m.
    pub highest_step: f64,
    /// Single gaps tried.
    pub single_gaps: Vec<SingleTrial>,
    /// Widest gap crossed, m.
    pub widest_gap: f64,
    /// The 14-step staircases (0.15 × 0.33 m and 0.2 m risers) and the 4-stone course.
    pub courses: Vec<CourseRun>,
    /// Table 6.5's staircases, 5 runs each.
    pub staircases: Vec<StaircaseResult>,
    /// Wall clock of the evaluation, s.
    pub wall_seconds: f64,
}

/// Summary of one episode.
struct Episode {
    travelled: f64,
    end: Option<EndReason>,
    /// (time, x, base z, phase) per policy step.
    trace: Vec<(f64, f64, f64, f64)>,
}

/// Squared height-prediction errors per sample (sum, count).
#[derive(Debug, Clone, Default)]
struct HeightErrors {
    sum: Vec<f64>,
    count: usize,
}

impl HeightErrors {
    fn add(&mut self, truth: &[f64; NUM_HEIGHTS], pred: &[f64; NUM_HEIGHTS]) {
        if self.sum.is_empty() {
            self.sum = vec![0.0; NUM_HEIGHTS];
        }
        for k in 0..NUM_HEIGHTS {
            self.sum[k] += (truth[k] - pred[k]).powi(2);
        }
        self.count += 1;
    }
    fn merge(&mut self, o: &HeightErrors) {
        if o.count == 0 {
            return;
        }
        if self.sum.is_empty() {
            self.sum = vec![0.0; NUM_HEIGHTS];
        }
        for k in 0..NUM_HEIGHTS {
            self.sum[k] += o.sum[k];
        }
        self.count += o.count;
    }
}

fn run_episode(task: &PerceptiveJumpTask, runner: &mut PolicyRunner, column: usize, level: usize, seed: u64, predictor: Option<&HeightmapPredictor>, errors: &mut HeightErrors) -> Result<Episode, TaskError> {
    let mut slot = Slot::new(task, 0, seed)?;
    slot.state.column = column;
    slot.level = level;
    slot.reset_with(task, seed)?;
    let mut perception = predictor.map(|p| {
        let mut per = Perception::new(p, p.camera, seed);
        per.reset(&mut hilo_learn::rng::Rng::new(seed ^ 0xde1a));
        per
    });
    let mut obs = vec![0.0f32; OBS_DIM];
    let mut trace = Vec::new();
    let mut end = None;
    for step in 0..task.config().max_policy_steps() {
        let act = match (&mut perception, predictor) {
            (Some(per), Some(p)) if p.kind == StudentKind::Actions => {
                per.sense(task, &slot, step);
                per.output(p).to_vec()
            }
            (Some(per), Some(p)) => {
                per.sense(task, &slot, step);
                let pred = per.predict(p);
                errors.add(&task.heights(&slot.core, &slot.state, false), &pred);
                with_heights(slot.obs(), &pred, &mut obs);
                runner.act_checked(&obs, 1, step)?.to_vec()
            }
            _ => runner.act_checked(slot.obs(), 1, step)?.to_vec(),
        };
        slot.step(task, &act);
        let w = slot.core.world();
        let p = w.sensors().base_position;
        trace.push((w.time(), p.x, p.z, slot.state.phase));
        if slot.end.is_some() {
            end = slot.state.end;
            break;
        }
    }
    let p = slot.core.world().sensors().base_position;
    Ok(Episode { travelled: slot.state.travelled([p.x, p.y, p.z]), end: end.or(Some(EndReason::TimeOut)).filter(|e| e.terminal()), trace })
}

fn eval_task_config(p: &LoadedPolicy<PerceptiveJumpConfig>, ec: &EvalConfig, com_shift: f64) -> PerceptiveJumpConfig {
    PerceptiveJumpConfig { solver: ec.solver, com_shift_x: com_shift, pitch_torque: 0.0, height_bias: [0.0; 2], ..p.config.task.clone() }
}

/// Table 6.6: completion per terrain type, one thread per type.
pub fn completion(p: &LoadedPolicy<PerceptiveJumpConfig>, ec: &EvalConfig, com_shift: f64) -> Result<Vec<TypeCompletion>, TaskError> {
    Ok(completion_with_errors(p, ec, com_shift)?.0)
}

fn completion_with_errors(p: &LoadedPolicy<PerceptiveJumpConfig>, ec: &EvalConfig, com_shift: f64) -> Result<(Vec<TypeCompletion>, HeightErrors), TaskError> {
    let cfg = PerceptiveJumpConfig { terrain: TerrainGrid { enabled: true, ..p.config.task.terrain.clone() }, ..eval_task_config(p, ec, com_shift) };
    let task = PerceptiveJumpTask::new(cfg)?;
    let levels = task.config().terrain.levels;
    let promote = task.config().terrain.promote_above;
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..grid::TYPES.len())
            .map(|column| {
                let task = &task;
                s.spawn(move || -> Result<(TypeCompletion, HeightErrors), TaskError> {
                    let mut runner = PolicyRunner::new(&p.policy, 1);
                    let (mut success, mut travelled, mut early, mut errors) = (Vec::new(), Vec::new(), Vec::new(), HeightErrors::default());
                    let mut end_reasons = std::collections::BTreeMap::new();
                    for level in 0..levels {
                        let eps: Vec<Episode> = (0..ec.episodes).map(|e| run_episode(task, &mut runner, column, level, ec.seed + (column * 1000 + level * 10 + e) as u64, ec.predictor.as_deref(), &mut errors)).collect::<Result<_, _>>()?;
                        success.push(eps.iter().filter(|e| e.travelled > promote).count() as f64 / eps.len() as f64);
                        travelled.push(eps.iter().map(|e| e.travelled).sum::<f64>() / eps.len() as f64);
                        early.push(eps.iter().filter(|e| e.end.is_some()).count() as f64 / eps.len() as f64);
                        for name in eps.iter().filter_map(|e| EndReason::termination(e.end)) {
                            *end_reasons.entry(name).or_insert(0) += 1;
                        }
                    }
                    let passed = success.iter().take_while(|s| **s >= 0.5).count();
                    Ok((TypeCompletion { terrain: grid::TYPES[column], success_per_level: success, travelled_per_level: travelled, ended_early_per_level: early, end_reasons, completion: passed as f64 / levels as f64 }, errors))
                })
            })
            .collect();
        let mut rows = Vec::new();
        let mut errors = HeightErrors::default();
        for h in handles {
            let (row, e) = h.join().map_err(|_| TaskError::Invalid("an evaluation thread panicked".into()))??;
            rows.push(row);
            errors.merge(&e);
        }
        Ok((rows, errors))
    })
}

/// A course run: the base starts at the origin heading +x; `obstacles` are crossed when the
/// base passes each x in `marks` (ascending), the run counts the marks passed before it ended.
fn course_run(p: &LoadedPolicy<PerceptiveJumpConfig>, ec: &EvalConfig, name: &str, terrain: Terrain, friction: f64, marks: &[f64], seed: u64) -> Result<CourseRun, TaskError> {
    let cfg = PerceptiveJumpConfig { friction_scale: friction, max_jumps: 40, episode_seconds: 20.0, ..eval_task_config(p, ec, 0.0) };
    let task = PerceptiveJumpTask::with_course(cfg, terrain)?;
    let mut runner = PolicyRunner::new(&p.policy, 1);
    let ep = run_episode(&task, &mut runner, 0, 0, seed, ec.predictor.as_deref(), &mut HeightErrors::default())?;
    let mut traversed = 0;
    let (mut t0, mut t1) = (None, None);
    let mut min_base_z = f64::INFINITY;
    for &(t, x, z, phase) in &ep.trace {
        if traversed < marks.len() {
            min_base_z = min_base_z.min(z);
        }
        while traversed < marks.len() && x > marks[traversed] {
            traversed += 1;
        }
        if t0.is_none() && x > marks[0] - 0.3 {
            t0 = Some((t, phase));
        }
        if t1.is_none() && traversed == marks.len() {
            t1 = Some((t, phase));
        }
    }
    let (seconds, jumps) = match (t0, t1) {
        (Some(a), Some(b)) => (Some(b.0 - a.0), Some((b.1 - a.1) / TAU)),
        _ => (None, None),
    };
    Ok(CourseRun { name: name.to_string(), traversed, total: marks.len(), seconds, jumps, ended: ep.end.map(|e| format!("{e:?}")), min_base_z })
}

fn stairs(n: usize, rise: f64, run: f64) -> (Terrain, Vec<f64>) {
    let start = 1.0;
    // a step is traversed when the base is over its tread centre
    let marks = (0..n).map(|k| start + (k as f64 + 0.5) * run).collect();
    (Terrain::Stairs { step_height: rise, step_depth: run, start_x: start, num_steps: n }, marks)
}

/// Runs every measurement of the module; `progress` gets a line per finished part.
pub fn evaluate(p: &LoadedPolicy<PerceptiveJumpConfig>, ec: &EvalConfig, mut progress: impl FnMut(&str)) -> Result<PerceptiveEval, TaskError> {
    let t = std::time::Instant::now();
    let (original, errors) = completion_with_errors(p, ec, 0.0)?;
    let height_rmse_by_x: Vec<[f64; 2]> = if errors.count == 0 { Vec::new() } else { (0..NUM_HEIGHTS).map(|k| [height_sample_x(k), (errors.sum[k] / errors.count as f64).sqrt()]).collect() };
    progress("completion, original dynamics");
    let shifted = completion(p, ec, ec.com_shift)?;
    progress("completion, CoM shifted");
    // a single obstacle is crossed from a start when the base gets 0.6 m past it (past the far
    // edge of a gap) before the episode ends, without dropping into the gap (base z >= 0.1 m);
    // the gap is 0.4 m deep, as in training
    let starts = [0.0, 0.1, 0.2];
    let single = |make: &dyn Fn(f64, f64) -> Terrain, sizes: &[f64], far: &dyn Fn(f64) -> f64| -> Result<Vec<SingleTrial>, TaskError> {
        sizes
            .iter()
            .map(|&s| {
                let crossed = starts.iter().enumerate().try_fold(true, |ok, (k, &dx)| -> Result<bool, TaskError> {
                    let r = course_run(p, ec, "single", make(s, 1.0 + dx), 1.0, &[1.0 + dx + far(s)], ec.seed + k as u64)?;
                    Ok(ok && r.traversed == 1 && r.min_base_z >= 0.1)
                })?;
                Ok(SingleTrial { size: s, crossed })
            })
            .collect()
    };
    let step_sizes: Vec<f64> = (2..=16).map(|k| 0.05 * k as f64).collect();
    let single_steps = single(&|h, x| Terrain::StepUp { start_x: x, height: h }, &step_sizes, &|_| 0.6)?;
    let gap_sizes: Vec<f64> = (2..=12).map(|k| 0.1 * k as f64).collect();
    let single_gaps = single(&|w, x| Terrain::Gap { start_x: x, width: w, depth: 0.4 }, &gap_sizes, &|w| w + 0.6)?;
    progress("single steps and gaps");
    // the largest size crossed with every smaller one crossed too
    let best = |v: &[SingleTrial]| v.iter().take_while(|t| t.crossed).last().map_or(0.0, |t| t.size);
    let mut courses = Vec::new();
    for (name, rise, run) in [("14 steps 0.15 x 0.33 m", 0.15, 0.33), ("14 steps 0.20 x 0.25 m", 0.2, 0.25)] {
        let (terrain, marks) = stairs(14, rise, run);
        courses.push(course_run(p, ec, name, terrain, 1.0, &marks, ec.seed)?);
    }
    // 4 stones 0.4 m wide, 0.35 m apart (Fig. 6.5b), then ground again
    let stones = Terrain::SteppingStones { stone_size: 0.4, gap: 0.35, start_x: 1.35, length: 4.0 * 0.75 - 0.35, depth: 1.0 };
    let marks: Vec<f64> = (0..4).map(|k| 1.35 + 0.75 * k as f64 + 0.2).collect();
    courses.push(course_run(p, ec, "4 stepping stones 0.4 m, 0.35 m apart", stones, 1.0, &marks, ec.seed)?);
    progress("staircases and stones");
    // (name, steps, rise, run, slot between planks, friction scale, thesis mean completion)
    let table_6_5 = [
        ("stair 1: 13 x (0.15, 0.33) m concrete", 13, 0.15, 0.33, 0.0, 1.0, 1.0),
        ("stair 2: 6 x (0.10, 0.42) m concrete", 6, 0.10, 0.42, 0.0, 1.0, 1.0),
        ("stair 3: 14 x (0.20, 0.25) m carpet (treads modelled flush)", 14, 0.20, 0.25, 0.0, 1.0, 0.75),
        ("stair 4: 15 x (0.15, 0.33) m marble, friction x0.5", 15, 0.15, 0.33, 0.0, 0.5, 0.613),
        ("stair 5: 10 x (0.15, 0.33) m planks with 5 cm slots", 10, 0.15, 0.33, 0.05, 1.0, 0.48),
    ];
    let mut staircases = Vec::new();
    for (name, n, rise, run, slot, friction, thesis) in table_6_5 {
        let (mut terrain, marks) = stairs(n, rise, run);
        if slot > 0.0 {
            terrain = Terrain::PlankStairs { step_height: rise, step_depth: run, gap: slot, start_x: 1.0, num_steps: n };
        }
        let runs: Vec<CourseRun> = (0..5).map(|k| course_run(p, ec, name, terrain.clone(), friction, &marks, ec.seed + 100 + k)).collect::<Result<_, _>>()?;
        let mean = runs.iter().map(CourseRun::completion).sum::<f64>() / runs.len() as f64;
        staircases.push(StaircaseResult { name: name.to_string(), mean_completion: mean, thesis, runs });
    }
    progress("Table 6.5 staircases");
    let heights = match ec.predictor.as_deref().map(|p| p.kind) {
        None => "ground truth",
        Some(StudentKind::Heights) => "predictor",
        Some(StudentKind::Actions) => "IL student (no heights: depth to actions)",
    };
    Ok(PerceptiveEval { heights: heights.into(), height_rmse_by_x, iteration: p.iteration, total_steps: p.total_steps, solver: ec.solver.name().to_string(), highest_step: best(&single_steps), widest_gap: best(&single_gaps), original, shifted, single_steps, single_gaps, courses, staircases, wall_seconds: t.elapsed().as_secs_f64() })
}

/// Writes `completion.png` (share of episodes past the promotion distance per level, each type,
/// original and shifted dynamics) and, with a predictor, `height_rmse.png` (RMSE by distance
/// ahead) into `dir`.
pub fn write_plots(r: &PerceptiveEval, dir: &std::path::Path) -> Result<Vec<std::path::PathBuf>, TaskError> {
    use hilo_viz::plot::{LinePlot, Series};
    std::fs::create_dir_all(dir).map_err(|e| TaskError::Invalid(format!("cannot create {}: {e}", dir.display())))?;
    let mut plot = LinePlot::new("episodes past 4.5 m per curriculum level", "level", "share of episodes");
    for (label, rows) in [("", &r.original), (" shifted", &r.shifted)] {
        for t in rows.iter() {
            plot = plot.with(Series::line_markers(&format!("{}{label}", t.terrain), t.success_per_level.iter().enumerate().map(|(k, s)| (k as f64, *s)).collect()));
        }
    }
    let p1 = dir.join("completion.png");
    plot.save(&p1).map_err(|e| TaskError::Invalid(format!("{}: {e}", p1.display())))?;
    let mut written = vec![p1];
    if !r.height_rmse_by_x.is_empty() {
        let p2 = dir.join("height_rmse.png");
        LinePlot::new("heightmap predictor: RMSE by distance ahead of the base", "x ahead [m]", "RMSE [m]")
            .with(Series::line_markers("RMSE", r.height_rmse_by_x.iter().map(|[x, e]| (*x, *e)).collect()))
            .save(&p2)
            .map_err(|e| TaskError::Invalid(format!("{}: {e}", p2.display())))?;
        written.push(p2);
    }
    Ok(written)
}
