//! The task registry: every task the platform can train, evaluate and play, by name, with its
//! default run config, key docs and pretrained checkpoints (paths relative to the repository).
//! The CLI and the Python package reach tasks only through here.

use crate::config;
use crate::dyn_env::DynTaskEnv;
use crate::vec_env::TaskVecEnv;
use crate::error::TaskError;
use crate::run::{self, Progress, RunConfig, TrainReport, TrainSettings};
use crate::task::{ActionSpec, ObsGroup, Task, TaskConfig};
use hilo_model::Model;
use std::path::{Path, PathBuf};

/// Options of [`TaskEntry::eval`] and [`TaskEntry::play`] that every task understands.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Seconds to simulate (task default when `None`).
    pub seconds: Option<f64>,
    /// Seed.
    pub seed: u64,
    /// Task-specific `key=value` options (e.g. `command=[1.0, 0, 0]`).
    pub sets: Vec<String>,
}

impl RunOptions {
    /// The `key=value` options, each key one of `allowed` (the error names `task` and them).
    pub fn values(&self, task: &str, allowed: &[&str]) -> Result<Vec<(String, toml::Value)>, TaskError> {
        self.sets
            .iter()
            .map(|s| {
                let (k, v) = config::parse_set(s)?;
                if allowed.contains(&k.as_str()) {
                    Ok((k, v))
                } else {
                    Err(TaskError::Invalid(format!("unknown option `{k}` ({task} takes {})", allowed.join(", "))))
                }
            })
            .collect()
    }
}

/// A TOML number as f64, or an error naming `key`.
pub fn as_number(key: &str, v: &toml::Value) -> Result<f64, TaskError> {
    v.as_float().or(v.as_integer().map(|i| i as f64)).ok_or_else(|| TaskError::Invalid(format!("{key} must be a number, got {v}")))
}

/// A TOML boolean, or an error naming `key`.
pub fn as_bool(key: &str, v: &toml::Value) -> Result<bool, TaskError> {
    v.as_bool().ok_or_else(|| TaskError::Invalid(format!("{key} must be true or false, got {v}")))
}

/// A TOML string, or an error naming `key`.
pub fn as_string(key: &str, v: &toml::Value) -> Result<String, TaskError> {
    v.as_str().map(str::to_string).ok_or_else(|| TaskError::Invalid(format!("{key} must be a string, got {v}")))
}

/// A TOML array of numbers as a fixed-size array, or an error naming `key`.
pub fn as_numbers<const N: usize>(key: &str, v: &toml::Value) -> Result<[f64; N], TaskError> {
    let a: Vec<f64> = v.as_array().map(|a| a.iter().filter_map(|x| as_number(key, x).ok()).collect()).unwrap_or_default();
    <[f64; N]>::try_from(a).map_err(|_| TaskError::Invalid(format!("{key} must be an array of {N} numbers, got {v}")))
}

/// A small picture drawn into the corner of a frame of `hilo play`'s GIF: a grayscale image
/// (values in [0, 1], row-major) and curves of the heights the policy reads (true and, if a
/// predictor runs, predicted; m relative to the base, evenly spaced ahead).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameInset {
    /// Image rows, columns and values in [0, 1] (near = dark).
    pub image: (usize, usize, Vec<f32>),
    /// True heights.
    pub heights_true: Vec<f64>,
    /// Predicted heights (empty without a predictor).
    pub heights_pred: Vec<f64>,
}

/// A recorded run for rendering.
#[derive(Debug, Clone)]
pub struct Recording {
    /// The robot as simulated.
    pub model: Model,
    /// Frames per second of `frames`.
    pub fps: f64,
    /// (configuration, foot contacts, commanded world velocity) per frame.
    pub frames: Vec<(Vec<f64>, [bool; 4], [f64; 3])>,
    /// What the run measured (JSON).
    pub summary: serde_json::Value,
    /// Terrain to draw (`None`: flat ground).
    pub terrain: Option<hilo_sim::Terrain>,
    /// Per-frame insets (the perceptive task's depth image and heightmap), empty or one per
    /// frame.
    pub insets: Vec<FrameInset>,
}

/// A checkpoint's deterministic policy with its task's observation and action layout
/// ([`TaskEntry::load_policy`]; what `hilo export onnx` writes).
#[derive(Debug, Clone)]
pub struct TaskPolicy {
    /// The networks (and the ES observation normaliser, if any).
    pub policy: run::Policy,
    /// The policy's observation groups, concatenated in this order.
    pub obs: Vec<ObsGroup>,
    /// The action layout.
    pub actions: ActionSpec,
    /// Iterations it was trained for.
    pub iteration: usize,
    /// The checkpoint stem it was read from.
    pub source: PathBuf,
}

/// One registered task.
pub trait TaskEntry: Sync {
    /// Name on the command line (`velocity-tracking`).
    fn name(&self) -> &'static str;
    /// One line on what it is.
    fn summary(&self) -> &'static str;
    /// Pretrained checkpoints (folders relative to the repository root).
    fn pretrained(&self) -> &'static [&'static str];
    /// The default run config (`[task]` + `[train]`).
    fn default_config(&self) -> Result<toml::Table, TaskError>;
    /// `(dotted key, doc)` for the run config's keys.
    fn docs(&self) -> Vec<(String, String)>;
    /// Decodes and validates a layered run config.
    fn check(&self, t: &toml::Table) -> Result<(), TaskError>;
    /// Trains into `out` (see [`run::train`]).
    fn train(&self, t: toml::Table, out: &Path, resume: bool, on_iter: &mut dyn FnMut(&Progress)) -> Result<TrainReport, TaskError>;
    /// Evaluates a checkpoint; the report as JSON and as text.
    fn eval(&self, checkpoint: &Path, o: &RunOptions) -> Result<(serde_json::Value, String), TaskError>;
    /// Runs a checkpoint once for rendering.
    fn play(&self, checkpoint: &Path, o: &RunOptions) -> Result<Recording, TaskError>;
    /// `num_envs` environments of this task from a run config made by [`resolve`] (its
    /// `[task]` table; `[train]` is not read), environment `i` seeded with `first + i`: the
    /// shard `first .. first + num_envs` of a larger set ([`TaskVecEnv::shard`]).
    fn make_env(&self, t: toml::Table, num_envs: usize, first: usize) -> Result<Box<dyn DynTaskEnv>, TaskError>;
    /// Loads a checkpoint's policy with the observation and action layout of the task built
    /// from the config the checkpoint records (an error if that config is not this task's).
    fn load_policy(&self, checkpoint: &Path) -> Result<TaskPolicy, TaskError>;
}

/// A [`Task`] trained by [`run::train`] (PPO, CMA-ES or ARS), with its eval and play functions.
pub struct PpoTask<T: Task> {
    /// Name.
    pub name: &'static str,
    /// Summary.
    pub summary: &'static str,
    /// Pretrained checkpoints.
    pub pretrained: &'static [&'static str],
    /// Default training settings of this task.
    pub train: fn() -> TrainSettings,
    /// Evaluation.
    pub eval: fn(&run::LoadedPolicy<T::Config>, &RunOptions) -> Result<(serde_json::Value, String), TaskError>,
    /// Play.
    pub play: fn(&run::LoadedPolicy<T::Config>, &RunOptions) -> Result<Recording, TaskError>,
}

impl<T: Task> TaskEntry for PpoTask<T> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn summary(&self) -> &'static str {
        self.summary
    }
    fn pretrained(&self) -> &'static [&'static str] {
        self.pretrained
    }
    fn default_config(&self) -> Result<toml::Table, TaskError> {
        RunConfig { task: T::Config::default(), train: (self.train)() }.to_table()
    }
    fn docs(&self) -> Vec<(String, String)> {
        let task = T::Config::docs().into_iter().map(|(k, d)| (format!("task.{k}"), d));
        std::iter::once(("task".to_string(), format!("{}: {}", self.name, self.summary))).chain(task).chain(run::TRAIN_DOCS.iter().map(|(k, d)| (k.to_string(), d.to_string()))).collect()
    }
    fn check(&self, t: &toml::Table) -> Result<(), TaskError> {
        config::decode::<RunConfig<T::Config>>(t.clone())?.validate()
    }
    fn train(&self, t: toml::Table, out: &Path, resume: bool, on_iter: &mut dyn FnMut(&Progress)) -> Result<TrainReport, TaskError> {
        let cfg: RunConfig<T::Config> = config::decode(t)?;
        run::train::<T>(&cfg, out, resume, on_iter)
    }
    fn eval(&self, checkpoint: &Path, o: &RunOptions) -> Result<(serde_json::Value, String), TaskError> {
        (self.eval)(&run::load_policy::<T>(checkpoint)?, o)
    }
    fn play(&self, checkpoint: &Path, o: &RunOptions) -> Result<Recording, TaskError> {
        (self.play)(&run::load_policy::<T>(checkpoint)?, o)
    }
    fn make_env(&self, t: toml::Table, num_envs: usize, first: usize) -> Result<Box<dyn DynTaskEnv>, TaskError> {
        let cfg: RunConfig<T::Config> = config::decode(t)?;
        cfg.task.validate()?;
        Ok(Box::new(TaskVecEnv::shard(std::sync::Arc::new(T::new(cfg.task)?), num_envs, first)?))
    }
    fn load_policy(&self, checkpoint: &Path) -> Result<TaskPolicy, TaskError> {
        let p = run::load_policy::<T>(checkpoint)?;
        let task = T::new(p.config.task.clone())?;
        Ok(TaskPolicy { policy: p.policy, obs: task.obs_spec().policy, actions: task.action_spec(), iteration: p.iteration, source: p.source })
    }
}

/// Every registered task.
pub fn tasks() -> &'static [&'static dyn TaskEntry] {
    static VELOCITY: PpoTask<crate::velocity::VelocityTracking> = PpoTask {
        name: "velocity-tracking",
        summary: "end-to-end PPO joint-target policy (50 Hz) tracking commanded v_x, v_y, yaw rate (legged_gym)",
        pretrained: &["checkpoints/velocity_tracking/flat", "checkpoints/velocity_tracking/rough"],
        train: crate::velocity::train_settings,
        eval: crate::velocity::registry_eval,
        play: crate::velocity::registry_play,
    };
    static CAJUN: PpoTask<crate::cajun::CajunTask> = PpoTask {
        name: "cajun",
        summary: "CAJun continuous jumping (thesis ch. 5): PPO centroidal policy (100 Hz) over the closed-form GRF leg controller, Go1 pronk/bound",
        pretrained: &["checkpoints/cajun/pronk", "checkpoints/cajun/bound", "checkpoints/cajun/bound_randomized", "checkpoints/cajun/e2e_pronk", "checkpoints/cajun/e2e_bound"],
        train: crate::cajun::train::train_settings,
        eval: crate::cajun::entry::registry_eval,
        play: crate::cajun::entry::registry_play,
    };
    static GAIT: PpoTask<crate::gait_transition::GaitTransitionTask> = PpoTask {
        name: "gait-transition",
        summary: "energy-efficient gait transitions (thesis ch. 3): CMA-ES gait policy (20 Hz) over convex MPC, A1 on a 0-2.5 m/s ramp",
        pretrained: &["checkpoints/gait_transition", "checkpoints/gait_transition_levers", "checkpoints/gait_transition_baselines/e2e", "checkpoints/gait_transition_baselines/pmtg"],
        train: crate::gait_transition::train::train_settings,
        eval: crate::gait_transition::entry::registry_eval,
        play: crate::gait_transition::entry::registry_play,
    };
    static JUMP: PpoTask<crate::versatile_jump::VersatileJumpTask> = PpoTask {
        name: "versatile-jumping",
        summary: "continuous versatile jumping (thesis ch. 4): ARS residual policy (50 Hz) over a jump acceleration controller and WBIC, Go1 pronk forward/back/sideways/turns",
        pretrained: &["checkpoints/versatile_jumping/residual"],
        train: crate::versatile_jump::train::train_settings,
        eval: crate::versatile_jump::entry::registry_eval,
        play: crate::versatile_jump::entry::registry_play,
    };
    static PERCEPTIVE: PpoTask<crate::perceptive_jump::PerceptiveJumpTask> = PpoTask {
        name: "perceptive-jumping",
        summary: "perceptive continuous jumping (thesis ch. 6): PPO motion policy (100 Hz) with a 30-sample heightmap over the GRF leg controller with velocity feedback, Go1 bound on stairs, stones, gaps, pits",
        pretrained: &["checkpoints/perceptive_jumping/motion_terrain_height", "checkpoints/perceptive_jumping/motion_continued", "checkpoints/perceptive_jumping/motion"],
        train: crate::perceptive_jump::train::train_settings,
        eval: crate::perceptive_jump::entry::registry_eval,
        play: crate::perceptive_jump::entry::registry_play,
    };
    static TASKS: [&dyn TaskEntry; 5] = [&VELOCITY, &CAJUN, &GAIT, &JUMP, &PERCEPTIVE];
    &TASKS
}

/// The task called `name`.
pub fn find(name: &str) -> Result<&'static dyn TaskEntry, TaskError> {
    tasks().iter().copied().find(|t| t.name() == name).ok_or_else(|| TaskError::Invalid(format!("unknown task `{name}` (registered: {})", tasks().iter().map(|t| t.name()).collect::<Vec<_>>().join(", "))))
}

/// The task whose config a checkpoint records, with its policy: every registered task's
/// config is decoded strictly (unknown keys are errors), so exactly one task reads a task
/// checkpoint. The error lists why each task refused it.
pub fn detect(checkpoint: &Path) -> Result<(&'static dyn TaskEntry, TaskPolicy), TaskError> {
    let toml = run::checkpoint_stem(checkpoint).with_extension("toml");
    if !toml.is_file() {
        return Err(TaskError::Invalid(format!("no checkpoint at {} (no {})", checkpoint.display(), toml.display())));
    }
    let mut found = Vec::new();
    let mut refused: Vec<(&str, TaskError)> = Vec::new();
    for t in tasks() {
        match t.load_policy(checkpoint) {
            Ok(p) => found.push((*t, p)),
            Err(e) => refused.push((t.name(), e)),
        }
    }
    match found.len() {
        1 => Ok(found.remove(0)),
        // the same error from every task (an unreadable file) is about the file, not the task
        0 if refused.windows(2).all(|w| w[0].1.to_string() == w[1].1.to_string()) && !refused.is_empty() => Err(refused.remove(0).1),
        0 => Err(TaskError::Invalid(format!("no registered task reads the checkpoint {} ({})", toml.display(), refused.iter().map(|(t, e)| format!("{t}: {e}")).collect::<Vec<_>>().join("; ")))),
        _ => Err(TaskError::Invalid(format!("the checkpoint {} fits several tasks ({}): name one (--task)", toml.display(), found.iter().map(|(t, _)| t.name()).collect::<Vec<_>>().join(", ")))),
    }
}

/// The run config of `entry` from defaults, an optional file and `--set` overrides, validated.
pub fn resolve(entry: &dyn TaskEntry, file: Option<&Path>, sets: &[String]) -> Result<toml::Table, TaskError> {
    let defaults = entry.default_config()?;
    let text = match file {
        Some(p) => Some(std::fs::read_to_string(p).map_err(|e| TaskError::Invalid(format!("cannot read {}: {e}", p.display())))?),
        None => None,
    };
    let source = file.map(|p| p.display().to_string()).unwrap_or_default();
    let t = config::layered(&defaults, &entry.docs(), text.as_deref().map(|s| (s, source.as_str())), sets)?;
    entry.check(&t)?;
    Ok(t)
}
