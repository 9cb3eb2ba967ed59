//! PPO training of a task on its parallel vector env.

use super::{truncate_metrics, Progress, RunConfig, TrainReport};
use crate::error::TaskError;
use crate::run::policy::checkpoint_stem;
use crate::task::Task;
use crate::vec_env::TaskVecEnv;
use hilo_learn::checkpoint::load_checkpoint;
use hilo_learn::runner::{CheckpointMeta, OnPolicyRunner, RunnerConfig};
use std::path::Path;
use std::sync::Arc;

/// Trains `cfg` with PPO into `out` (metrics.jsonl, `model_<it>` and `model_latest`
/// checkpoints). With `resume`, continues from `out/model_latest` up to `train.iterations`
/// in total; the resumed checkpoint's config must equal `cfg`.
pub(crate) fn train_ppo<T: Task>(cfg: &RunConfig<T::Config>, out: &Path, resume: bool, on_iter: &mut dyn FnMut(&Progress)) -> Result<TrainReport, TaskError> {
    let task = Arc::new(T::new(cfg.task.clone())?);
    let env = TaskVecEnv::new(task, cfg.train.num_envs)?;
    let rc = RunnerConfig { seed: cfg.train.seed, save_interval: cfg.train.save_interval, log_dir: Some(out.to_path_buf()), progress: false };
    let mut runner = OnPolicyRunner::new(env, cfg.train.policy.clone(), cfg.train.ppo.clone(), rc)?;
    runner.env_config = Some(cfg.to_table()?);
    let latest = out.join("model_latest");
    if resume {
        runner.load(&latest)?;
        truncate_metrics(&out.join("metrics.jsonl"), runner.iteration)?;
    } else if !cfg.train.init_from.is_empty() {
        let stem = checkpoint_stem(Path::new(&cfg.train.init_from));
        let (t, meta): (hilo_learn::checkpoint::TensorMap, CheckpointMeta) = load_checkpoint(&stem)?;
        if meta.actor_critic != cfg.train.policy {
            return Err(TaskError::Invalid(format!("train.init_from: {} has networks {:?}, this run {:?}", stem.display(), meta.actor_critic, cfg.train.policy)));
        }
        runner.ppo.ac.load_tensors("ppo.", &t).map_err(|e| TaskError::Invalid(format!("train.init_from: {}: {e}", stem.display())))?;
    }
    let t0 = std::time::Instant::now();
    let steps0 = runner.total_steps;
    let (mut first, mut last) = (f64::NAN, f64::NAN);
    let n = cfg.train.iterations.saturating_sub(runner.iteration);
    runner.learn_with(n, |l| {
        if l.mean_return.is_finite() {
            first = if first.is_nan() { l.mean_return } else { first };
            last = l.mean_return;
        }
        on_iter(&Progress { iteration: l.iteration, total_steps: l.total_steps, mean_return: l.mean_return, mean_episode_length: l.mean_episode_length, sps: l.sps, iter_s: l.collection_s + l.learn_s });
    })?;
    Ok(TrainReport { iterations: runner.iteration, total_steps: runner.total_steps, run_steps: runner.total_steps - steps0, wall_seconds: t0.elapsed().as_secs_f64(), first_return: first, last_return: last, diverged: runner.env.diverged() })
}

