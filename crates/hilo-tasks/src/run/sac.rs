//! SAC training of a task on its parallel vector env (hilo-learn's [`SacRunner`]): the tanh
//! actor's actions in [−1, 1] are the task's nominal action range; the final policy
//! observation of a time-out comes from the env's slots (Gymnasium's `final_obs`).

use super::{Progress, RunConfig, TrainReport};
use crate::error::TaskError;
use crate::task::Task;
use crate::vec_env::TaskVecEnv;
use hilo_learn::runner::RunnerConfig;
use hilo_learn::sac::SacRunner;
use std::path::Path;
use std::sync::Arc;

/// The policy observation that ended environment `i`'s last episode.
fn final_obs<T: Task>(env: &TaskVecEnv<T>, i: usize) -> &[f32] {
    env.slots()[i].final_obs()
}

/// Trains `cfg` with SAC into `out` (metrics.jsonl, `model_<it>` and `model_latest`
/// checkpoints; an iteration is `train.sac.steps_per_iteration` vector steps). With
/// `resume_from` (the newest complete checkpoint, chosen by [`super::train`]), continues from
/// it up to `train.iterations` in total: networks, optimisers, α and the sampling stream are
/// restored, the replay buffer starts empty (it is not checkpointed).
pub(crate) fn train_sac<T: Task>(cfg: &RunConfig<T::Config>, out: &Path, resume_from: Option<&Path>, on_iter: &mut dyn FnMut(&Progress)) -> Result<TrainReport, TaskError> {
    let task = Arc::new(T::new(cfg.task.clone())?);
    let a = task.action_spec();
    if a.low.iter().any(|&x| x != -1.0) || a.high.iter().any(|&x| x != 1.0) {
        return Err(TaskError::Invalid(format!("train.algo = sac: the tanh actor's actions lie in [-1, 1], this task's nominal action bounds are {:?} .. {:?}", a.low, a.high)));
    }
    let env = TaskVecEnv::new(task, cfg.train.num_envs)?;
    let rc = RunnerConfig { seed: cfg.train.seed, save_interval: cfg.train.save_interval, log_dir: Some(out.to_path_buf()), progress: false };
    let mut runner = SacRunner::new(env, cfg.train.sac.clone(), rc)?.with_final_obs(final_obs::<T>);
    runner.env_config = Some(cfg.to_table()?);
    if let Some(stem) = resume_from {
        runner.load(stem)?;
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
