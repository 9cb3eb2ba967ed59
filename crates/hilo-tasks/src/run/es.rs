//! CMA-ES and ARS training of a task: each candidate runs `train.es.episodes` episodes of one
//! environment of the task (its own [`Slot`], so candidates evaluate in parallel), scored by
//! the summed reward terms.

use super::{EsSettings, HiddenInit, Progress, RunConfig, TrainAlgo, TrainReport};
use crate::error::TaskError;
use crate::task::Task;
use crate::vec_env::Slot;
use hilo_learn::es::{EsAlgo, EsPolicy, EsRunner, EsRunnerConfig, Evaluation, Objective};
use hilo_learn::nn::Activation;
use hilo_learn::stats::RunningMeanStd;
use std::path::Path;
use std::sync::Arc;

/// A task as an ES objective: the mean episode return of a parameter vector.
#[derive(Debug)]
pub struct TaskObjective<T: Task> {
    task: Arc<T>,
    policy: EsPolicy,
    episodes: usize,
}

impl<T: Task> TaskObjective<T> {
    /// Episodes of `task` under `policy` (its observation and action widths must be the task's).
    pub fn new(task: Arc<T>, policy: EsPolicy, episodes: usize) -> Result<Self, TaskError> {
        let (od, ad) = (task.obs_spec().policy_dim(), task.action_spec().dim());
        if policy.obs_dim() != od || policy.act_dim() != ad {
            return Err(TaskError::Invalid(format!("ES policy {}→{} does not fit the task's {od}→{ad}", policy.obs_dim(), policy.act_dim())));
        }
        // build one environment now, so that a broken task fails here rather than as NaN later
        Slot::new(&*task, 0, 0)?;
        Ok(TaskObjective { task, policy, episodes: episodes.max(1) })
    }
}

impl<T: Task> Objective for TaskObjective<T> {
    fn evaluate(&self, params: &[f32], seed: u64, obs_norm: Option<&RunningMeanStd>) -> Evaluation {
        let od = self.policy.obs_dim();
        let mut stats = RunningMeanStd::new(od);
        let Ok(mut slot) = Slot::new(&*self.task, 0, seed) else {
            return Evaluation { ret: f64::NAN, steps: 0, obs_stats: stats };
        };
        let mut scratch = self.policy.scratch();
        let (mut obs, mut act) = (vec![0.0f32; od], vec![0.0f32; self.policy.act_dim()]);
        let (mut total, mut steps) = (0.0f64, 0u64);
        for e in 0..self.episodes {
            if slot.reset_with(&*self.task, seed.wrapping_add(e as u64)).is_err() {
                return Evaluation { ret: f64::NAN, steps, obs_stats: stats };
            }
            loop {
                obs.copy_from_slice(slot.obs());
                stats.push(&obs);
                if let Some(n) = obs_norm {
                    n.normalize(&mut obs, 10.0, 1e-8);
                }
                self.policy.act(params, &obs, &mut act, &mut scratch);
                slot.step(&*self.task, &act);
                total += slot.terms().iter().map(|&t| t as f64).sum::<f64>();
                steps += 1;
                if slot.end.is_some() {
                    break;
                }
            }
        }
        Evaluation { ret: total / self.episodes as f64, steps, obs_stats: stats }
    }
}

/// The ES policy of `es` for an `od → ad` task: linear without hidden layers, else a tanh MLP
/// with the configured output activation.
fn es_policy(es: &EsSettings, od: usize, ad: usize) -> EsPolicy {
    if es.hidden.is_empty() {
        return EsPolicy::Linear { obs_dim: od, act_dim: ad };
    }
    let mut spec = hilo_learn::nn::MlpSpec::new(od, &es.hidden, ad, Activation::Tanh);
    spec.output = es.output;
    EsPolicy::Mlp(spec)
}

/// Initial parameters of `policy`: hidden layers per `init` (drawn from `seed`), output weights
/// zero and output bias such that the policy commands `prior` (`None`: the zero action) at
/// every observation. With a tanh output the bias is atanh of the prior, so the prior must lie
/// inside (−1, 1) (clamped to ±0.999).
pub fn es_initial_params(policy: &EsPolicy, init: HiddenInit, prior: Option<&[f32]>, seed: u64) -> Result<Vec<f32>, TaskError> {
    let mut x0 = vec![0.0f32; policy.num_params()];
    if let Some(p) = prior.filter(|p| p.len() != policy.act_dim()) {
        return Err(TaskError::Invalid(format!("action prior has {} entries, the policy {} outputs", p.len(), policy.act_dim())));
    }
    let EsPolicy::Mlp(spec) = policy else {
        if let Some(p) = prior {
            let n = x0.len();
            x0[n - p.len()..].copy_from_slice(p);
        }
        return Ok(x0);
    };
    let mut rng = hilo_learn::rng::Rng::new(seed);
    for l in 0..spec.num_layers() - 1 {
        let (w, b) = spec.offsets(l);
        let fan_in = spec.sizes[l] as f64;
        match init {
            HiddenInit::FanIn => {
                let bound = 1.0 / fan_in.sqrt();
                for x in &mut x0[w..b + spec.sizes[l + 1]] {
                    *x = (bound * (2.0 * rng.uniform() - 1.0)) as f32;
                }
            }
            HiddenInit::Reference => {
                for x in &mut x0[w..b] {
                    *x = 0.01 * rng.normal() as f32;
                }
            }
        }
    }
    if let Some(p) = prior {
        let (_, b) = spec.offsets(spec.num_layers() - 1);
        for (x, &a) in x0[b..].iter_mut().zip(p) {
            *x = if spec.output == Activation::Tanh { a.clamp(-0.999, 0.999).atanh() } else { a };
        }
    }
    Ok(x0)
}

/// Trains with CMA-ES or ARS from [`es_initial_params`] (see [`super::train`]).
pub(crate) fn train_es<T: Task>(cfg: &RunConfig<T::Config>, out: &Path, resume_from: Option<&Path>, on_iter: &mut dyn FnMut(&Progress)) -> Result<TrainReport, TaskError> {
    let task = Arc::new(T::new(cfg.task.clone())?);
    let (od, ad) = (task.obs_spec().policy_dim(), task.action_spec().dim());
    let es = &cfg.train.es;
    let policy = es_policy(es, od, ad);
    let x0 = es_initial_params(&policy, es.hidden_init, task.action_prior().as_deref(), cfg.train.seed)?;
    let algo = match cfg.train.algo {
        TrainAlgo::Ars => EsAlgo::Ars(hilo_learn::es::ArsConfig { seed: cfg.train.seed, ..es.ars.clone() }),
        _ => EsAlgo::Cmaes(hilo_learn::es::CmaesConfig { seed: cfg.train.seed, ..es.cmaes.clone() }),
    };
    let obj = TaskObjective::new(task, policy.clone(), es.episodes)?;
    let rc = EsRunnerConfig { save_interval: cfg.train.save_interval, log_dir: Some(out.to_path_buf()) };
    let mut runner = EsRunner::new(obj, policy, &x0, algo, rc)?;
    runner.env_config = Some(cfg.to_table()?);
    if let Some(stem) = resume_from {
        runner.load(stem)?;
    }
    let t0 = std::time::Instant::now();
    let steps0 = runner.total_steps;
    let (mut first, mut last) = (f64::NAN, f64::NAN);
    let n = cfg.train.iterations.saturating_sub(runner.iteration);
    let mut prev = runner.total_steps;
    runner.learn_with(n, |l| {
        first = if first.is_nan() { l.mean_return } else { first };
        last = l.mean_return;
        let steps = l.total_steps - prev;
        prev = l.total_steps;
        on_iter(&Progress { iteration: l.iteration, total_steps: l.total_steps, mean_return: l.mean_return, mean_episode_length: f64::NAN, sps: steps as f64 / l.iter_s.max(1e-9), iter_s: l.iter_s });
    })?;
    Ok(TrainReport { iterations: runner.iteration, total_steps: runner.total_steps, run_steps: runner.total_steps - steps0, wall_seconds: t0.elapsed().as_secs_f64(), first_return: first, last_return: last, diverged: 0 })
}
