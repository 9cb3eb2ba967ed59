//! PPO training of a task on its parallel vector env.

use super::{Progress, RunConfig, TrainReport};
use crate::error::TaskError;
use crate::run::policy::checkpoint_stem;
use crate::task::Task;
use crate::vec_env::TaskVecEnv;
use hilo_learn::checkpoint::{load_checkpoint, take_f32, TensorMap};
use hilo_learn::policy::ActorCritic;
use hilo_learn::runner::{CheckpointMeta, OnPolicyRunner, RunnerConfig};
use std::path::Path;
use std::sync::Arc;

/// Trains `cfg` with PPO into `out` (metrics.jsonl, `model_<it>` and `model_latest`
/// checkpoints). With `resume_from` (the newest complete checkpoint, chosen by
/// [`super::train`]), continues from it up to `train.iterations` in total.
pub(crate) fn train_ppo<T: Task>(cfg: &RunConfig<T::Config>, out: &Path, resume_from: Option<&Path>, on_iter: &mut dyn FnMut(&Progress)) -> Result<TrainReport, TaskError> {
    let task = Arc::new(T::new(cfg.task.clone())?);
    let env = TaskVecEnv::new(task, cfg.train.num_envs)?;
    let rc = RunnerConfig { seed: cfg.train.seed, save_interval: cfg.train.save_interval, log_dir: Some(out.to_path_buf()), progress: false };
    let mut runner = OnPolicyRunner::new(env, cfg.train.policy.clone(), cfg.train.ppo.clone(), rc)?;
    runner.env_config = Some(cfg.to_table()?);
    if let Some(stem) = resume_from {
        runner.load(stem)?;
    } else if !cfg.train.init_from.is_empty() {
        init_from_checkpoint(&mut runner.ppo.ac, Path::new(&cfg.train.init_from))?;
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


/// Loads the networks of the PPO checkpoint at `path` into `ac` (same hidden layers and action
/// width). When `ac` sees more observation entries than the checkpoint's networks did, the
/// checkpoint's are taken as its first ones and the added ones start with zero weights
/// (`train.init_from`).
pub fn init_from_checkpoint(ac: &mut ActorCritic, path: &Path) -> Result<(), TaskError> {
    let stem = checkpoint_stem(path);
    let (t, meta): (TensorMap, CheckpointMeta) = load_checkpoint(&stem)?;
    let err = |e: String| TaskError::Invalid(format!("train.init_from: {}: {e}", stem.display()));
    if meta.actor_critic.actor_hidden != ac.actor.spec.sizes[1..ac.actor.spec.sizes.len() - 1] || meta.actor_critic.critic_hidden != ac.critic.spec.sizes[1..ac.critic.spec.sizes.len() - 1] {
        return Err(err(format!("hidden layers {:?} / {:?} differ from this run's", meta.actor_critic.actor_hidden, meta.actor_critic.critic_hidden)));
    }
    ac.actor.params = widened_inputs(&t, "ppo.actor.params", ac.actor.spec.sizes[0], ac.actor.spec.sizes[1], ac.actor.params.len()).map_err(err)?;
    ac.critic.params = widened_inputs(&t, "ppo.critic.params", ac.critic.spec.sizes[0], ac.critic.spec.sizes[1], ac.critic.params.len()).map_err(err)?;
    ac.log_std = take_f32(&t, "ppo.actor.log_std", ac.log_std.len()).map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// The parameters of tensor `name` for a network `[in_new, h0, ...]` (`len` parameters) whose
/// first layer has at least as many inputs as the checkpoint's: the checkpoint's inputs are
/// taken as the first ones and the added inputs get zero weights, so the widened network
/// computes what the old one did (a flat policy starting a run that also sees a height scan).
/// hilo-learn's MLP layout puts `W_0` first, row-major `[in, h0]`.
fn widened_inputs(t: &TensorMap, name: &str, in_new: usize, h0: usize, len: usize) -> Result<Vec<f32>, String> {
    let old = t.get(name).ok_or_else(|| format!("missing tensor {name}"))?.to_f32();
    // everything after W_0 (b_0, W_1, …) has the same length in both networks
    let tail = len - in_new * h0;
    if old.len() > len || old.len() < tail || !(old.len() - tail).is_multiple_of(h0) {
        return Err(format!("{name} has {} parameters: no widening of the inputs of this network ({len}) explains them", old.len()));
    }
    let w0_old = old.len() - tail;
    let mut out = Vec::with_capacity(len);
    out.extend_from_slice(&old[..w0_old]);
    out.resize(in_new * h0, 0.0);
    out.extend_from_slice(&old[w0_old..]);
    Ok(out)
}
