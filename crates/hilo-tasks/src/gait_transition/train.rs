//! Training the gait policy: CMA-ES and ARS over [`super::GaitObjective`] (one episode per
//! candidate, population in parallel), PPO over a [`BatchEnv`] of [`GaitTransitionEnv`]s.
//!
//! Every algorithm writes `metrics.jsonl` (one line per iteration with every reward term) and a
//! checkpoint `policy.safetensors` + `policy.toml` ([`PolicyCheckpoint`]) that
//! [`super::eval`] loads, whatever the algorithm.

use crate::error::TaskError;
use super::{initial_params, run_episode, HiddenInit, thesis_policy, trot_prior, EpisodeSummary, GaitObjective, GaitTransitionConfig, GaitTransitionEnv, REWARD_TERMS};
use hilo_learn::checkpoint::{load_checkpoint, save_checkpoint, take_f32, Tensor, TensorMap};
use hilo_learn::env::BatchEnv;
use hilo_learn::es::{Ars, ArsConfig, Cmaes, CmaesConfig, EsPolicy};
use hilo_learn::nn::Activation;
use hilo_learn::policy::ActorCriticConfig;
use hilo_learn::ppo::PpoConfig;
use hilo_learn::runner::{OnPolicyRunner, RunnerConfig};
use hilo_learn::stats::RunningMeanStd;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Training algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Algo {
    /// CMA-ES (thesis).
    Cmaes,
    /// Augmented random search V2-t.
    Ars,
    /// PPO.
    Ppo,
}

impl Algo {
    /// The hidden-layer initialisation this algorithm trains best from (measured,
    /// docs/gait_transition.md): fan-in for CMA-ES; the reference's for ARS, which from fan-in
    /// fell in every evaluation of 20 iterations (likely through its observation normaliser,
    /// which scales the nearly constant lateral and vertical velocities up to unit variance).
    /// PPO builds its own actor and ignores it.
    pub fn default_hidden_init(self) -> HiddenInit {
        match self {
            Algo::Cmaes | Algo::Ppo => HiddenInit::FanIn,
            Algo::Ars => HiddenInit::Reference,
        }
    }

    /// CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Cmaes => "cmaes",
            Algo::Ars => "ars",
            Algo::Ppo => "ppo",
        }
    }
}

/// A training run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Algorithm.
    pub algo: Algo,
    /// Environment.
    pub env: GaitTransitionConfig,
    /// Iterations (ES generations or PPO updates).
    pub iterations: usize,
    /// ES population (CMA-ES λ; ARS uses popsize / 2 directions). PPO: number of environments.
    pub popsize: usize,
    /// CMA-ES σ0 / ARS noise ([`HiddenInit::default_sigma`] goes with each initialisation).
    pub sigma0: f64,
    /// Seed.
    pub seed: u64,
    /// Start from the trot action prior ([`initial_params`]); off: the reference's zero output.
    pub trot_prior: bool,
    /// Initialisation of the policy's hidden layer.
    #[serde(default)]
    pub hidden_init: HiddenInit,
    /// Evaluate the search mean every this many iterations (and at the end).
    pub eval_every: usize,
    /// Output folder.
    pub out: PathBuf,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig { algo: Algo::Cmaes, env: GaitTransitionConfig::default(), iterations: 40, popsize: 16, sigma0: HiddenInit::default().default_sigma(), seed: 1000, trot_prior: true, hidden_init: HiddenInit::default(), eval_every: 5, out: PathBuf::from("runs/gait_transition") }
    }
}

/// What `policy.toml` holds next to the parameters in `policy.safetensors`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyCheckpoint {
    /// Algorithm that trained it.
    pub algo: Algo,
    /// Environment it was trained in.
    pub env: GaitTransitionConfig,
    /// Network shape (its output is clipped to [−1, 1] and decoded by [`super::GaitAction`]).
    pub policy: EsPolicy,
    /// Observation normaliser stored in the tensors (`obs_norm.*`).
    pub obs_norm: bool,
    /// Iterations run.
    pub iterations: usize,
    /// Wall-clock seconds of training up to this checkpoint.
    pub wall_seconds: f64,
    /// Deterministic evaluation return of these parameters.
    pub eval_return: f64,
    /// Hidden-layer initialisation the ES started from (None: PPO's own actor initialisation,
    /// or a checkpoint written before this field existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hidden_init: Option<HiddenInit>,
}

/// A loaded checkpoint.
#[derive(Debug, Clone)]
pub struct LoadedPolicy {
    /// Metadata.
    pub meta: PolicyCheckpoint,
    /// Flat parameters.
    pub params: Vec<f32>,
    /// Observation normaliser.
    pub norm: Option<RunningMeanStd>,
}

/// Saves `params` (and `norm`) as `<stem>.safetensors` + `<stem>.toml`.
pub fn save_policy(stem: &Path, meta: &PolicyCheckpoint, params: &[f32], norm: Option<&RunningMeanStd>) -> Result<(), TaskError> {
    let mut t = TensorMap::new();
    t.insert("params".into(), Tensor::f32(vec![params.len()], params.to_vec()));
    if let Some(n) = norm {
        n.to_tensors("obs_norm", &mut t);
    }
    let meta = PolicyCheckpoint { obs_norm: norm.is_some(), ..meta.clone() };
    Ok(save_checkpoint(stem, &t, &meta)?)
}

/// Loads a policy from a checkpoint folder (`DIR/policy.*`) or stem.
pub fn load_policy(path: &Path) -> Result<LoadedPolicy, TaskError> {
    let stem = if path.is_dir() { path.join("policy") } else { path.with_extension("") };
    if !stem.with_extension("toml").exists() {
        return Err(format!(
            "no checkpoint at {} (looked for {} and {})",
            path.display(),
            path.join("policy.toml").display(),
            path.with_extension("toml").display()
        ).into());
    }
    let (t, meta): (TensorMap, PolicyCheckpoint) = load_checkpoint(&stem).map_err(|e| format!("{}: {e}", stem.display()))?;
    let params = take_f32(&t, "params", meta.policy.num_params()).map_err(|e| format!("{}: {e}", stem.display()))?;
    let norm = if meta.obs_norm {
        let mut n = RunningMeanStd::new(meta.policy.obs_dim());
        n.load_tensors("obs_norm", &t).map_err(|e| format!("{}: {e}", stem.display()))?;
        Some(n)
    } else {
        None
    };
    if meta.policy.obs_dim() != meta.env.obs_dim() {
        return Err(format!("{}: policy input {} does not match the env observation {}", stem.display(), meta.policy.obs_dim(), meta.env.obs_dim()).into());
    }
    Ok(LoadedPolicy { meta, params, norm })
}

/// One line of `metrics.jsonl`.
#[derive(Debug, Clone, Serialize)]
pub struct IterLog {
    /// Iteration (1-based).
    pub iteration: usize,
    /// Wall-clock seconds since the start.
    pub wall_s: f64,
    /// Seconds of this iteration.
    pub iter_s: f64,
    /// Policy steps so far.
    pub total_steps: u64,
    /// Mean return of the population (PPO: of finished episodes).
    pub mean_return: f64,
    /// Best return of the population.
    pub max_return: f64,
    /// Population mean of each reward term (alive, speed, energy) per episode
    /// (PPO: per environment step), as keys `reward/<term>`.
    #[serde(flatten)]
    pub terms: serde_json::Map<String, serde_json::Value>,
    /// Return of the deterministic evaluation, when run.
    pub eval_return: Option<f64>,
    /// Fraction of population episodes that fell.
    pub fall_rate: f64,
    /// Deterministic evaluation of the search mean (when run this iteration).
    pub eval: Option<EpisodeSummary>,
    /// ES step size (σ for CMA-ES).
    pub sigma: Option<f64>,
}

fn terms_map(terms: [f64; 3]) -> serde_json::Map<String, serde_json::Value> {
    REWARD_TERMS.iter().zip(terms).map(|(k, v)| (format!("reward/{k}"), serde_json::json!(v))).collect()
}

/// Result of a training run.
#[derive(Debug, Clone)]
pub struct TrainResult {
    /// Per-iteration logs.
    pub logs: Vec<IterLog>,
    /// Best evaluation.
    pub best: EpisodeSummary,
    /// Total wall-clock, s.
    pub wall_seconds: f64,
}

/// Evaluates `params` on the deterministic ramp episode.
pub fn evaluate_params(cfg: &GaitTransitionConfig, policy: &EsPolicy, params: &[f32], norm: Option<&RunningMeanStd>) -> Result<EpisodeSummary, TaskError> {
    let mut env = GaitTransitionEnv::new(cfg.clone())?;
    Ok(run_episode(&mut env, policy, params, norm, 7, |_, _, _| {}).0)
}

/// Trains per `cfg`; `on_iter` sees every log line (progress bars).
pub fn train(cfg: &TrainConfig, mut on_iter: impl FnMut(&IterLog)) -> Result<TrainResult, TaskError> {
    if cfg.iterations == 0 || cfg.popsize < 2 {
        return Err(format!("iterations must be positive and popsize at least 2 (got {} and {})", cfg.iterations, cfg.popsize).into());
    }
    std::fs::create_dir_all(&cfg.out).map_err(|e| format!("cannot create {}: {e}", cfg.out.display()))?;
    let mpath = cfg.out.join("metrics.jsonl");
    let mut metrics = std::fs::File::create(&mpath).map_err(|e| format!("cannot create {}: {e}", mpath.display()))?;
    std::fs::write(cfg.out.join("train.toml"), toml_string(cfg)).map_err(|e| format!("cannot write train.toml: {e}"))?;
    let mut write = |l: &IterLog| -> Result<(), TaskError> {
        let line = serde_json::to_string(l).map_err(|e| e.to_string())?;
        writeln!(metrics, "{line}").map_err(|e| format!("{}: {e}", mpath.display()).into())
    };
    match cfg.algo {
        Algo::Cmaes | Algo::Ars => train_es(cfg, &mut |l| {
            on_iter(l);
            write(l)
        }),
        Algo::Ppo => train_ppo(cfg, &mut |l| {
            on_iter(l);
            write(l)
        }),
    }
}

fn toml_string(cfg: &TrainConfig) -> String {
    #[derive(Serialize)]
    struct W<'a> {
        train: &'a TrainConfig,
    }
    toml::to_string(&W { train: cfg }).unwrap_or_default()
}

fn train_es(cfg: &TrainConfig, emit: &mut dyn FnMut(&IterLog) -> Result<(), TaskError>) -> Result<TrainResult, TaskError> {
    let policy = thesis_policy(cfg.env.obs_dim());
    let x0 = initial_params(&policy, cfg.trot_prior.then(trot_prior), cfg.hidden_init, cfg.seed);
    let obj = GaitObjective::new(cfg.env.clone(), policy.clone())?;
    let t0 = std::time::Instant::now();
    let mut cmaes = (cfg.algo == Algo::Cmaes).then(|| {
        let x: Vec<f64> = x0.iter().map(|&v| v as f64).collect();
        Cmaes::new(CmaesConfig { sigma0: cfg.sigma0, popsize: cfg.popsize, seed: cfg.seed, ..CmaesConfig::default() }, &x)
    });
    let mut ars = (cfg.algo == Algo::Ars).then(|| {
        let n = (cfg.popsize / 2).max(1);
        Ars::new(ArsConfig { num_directions: n, top_directions: (n / 2).max(1), noise: cfg.sigma0 as f32, step_size: 0.02, normalize_obs: true, seed: cfg.seed }, x0.clone(), cfg.env.obs_dim())
    });
    let mut best = EpisodeSummary { ret: f64::NEG_INFINITY, ..EpisodeSummary::default() };
    let mut logs = Vec::new();
    let mut total_steps = 0u64;
    let mut last = std::time::Instant::now();
    for it in 1..=cfg.iterations {
        let (stats, sigma) = if let Some(c) = cmaes.as_mut() {
            let s = c.step_policy(&obj);
            (s, Some(c.sigma))
        } else {
            let a = ars.as_mut().expect("ARS");
            (a.step(&obj), Some(a.cfg.noise as f64))
        };
        total_steps += stats.steps;
        let eps = obj.drain();
        let n = eps.len().max(1) as f64;
        let mut terms = [0.0; 3];
        for e in &eps {
            for k in 0..3 {
                terms[k] += e.terms[k] / n;
            }
        }
        let fall_rate = eps.iter().filter(|e| e.fell).count() as f64 / n;
        let mut eval = None;
        if it % cfg.eval_every.max(1) == 0 || it == cfg.iterations {
            let (params, norm): (Vec<f32>, Option<RunningMeanStd>) = match (&cmaes, &ars) {
                (Some(c), _) => (c.mean.iter().map(|&v| v as f32).collect(), None),
                (_, Some(a)) => (a.params.clone(), a.normalizer().cloned()),
                _ => unreachable!(),
            };
            let e = evaluate_params(&cfg.env, &policy, &params, norm.as_ref())?;
            let meta = PolicyCheckpoint { algo: cfg.algo, env: cfg.env.clone(), policy: policy.clone(), obs_norm: false, iterations: it, wall_seconds: t0.elapsed().as_secs_f64(), eval_return: e.ret, hidden_init: Some(cfg.hidden_init) };
            save_policy(&cfg.out.join("latest"), &meta, &params, norm.as_ref())?;
            if e.ret > best.ret {
                best = e;
                save_policy(&cfg.out.join("policy"), &meta, &params, norm.as_ref())?;
            }
            eval = Some(e);
        }
        let now = std::time::Instant::now();
        let log = IterLog {
            iteration: it,
            wall_s: t0.elapsed().as_secs_f64(),
            iter_s: (now - last).as_secs_f64(),
            total_steps,
            mean_return: stats.mean_return,
            max_return: stats.max_return,
            terms: terms_map(terms),
            eval_return: eval.map(|e| e.ret),
            fall_rate,
            eval,
            sigma,
        };
        last = now;
        emit(&log)?;
        logs.push(log);
    }
    Ok(TrainResult { logs, best, wall_seconds: t0.elapsed().as_secs_f64() })
}

fn train_ppo(cfg: &TrainConfig, emit: &mut dyn FnMut(&IterLog) -> Result<(), TaskError>) -> Result<TrainResult, TaskError> {
    let env_cfg = cfg.env.clone();
    GaitTransitionEnv::new(env_cfg.clone())?;
    let n_envs = cfg.popsize;
    let env = BatchEnv::new(n_envs, env_cfg.episode_steps as u32, |_| GaitTransitionEnv::new(env_cfg.clone()).expect("validated"));
    // Rewards of a policy step are sums over 25 controller steps (~75); scale them to O(1).
    let env = hilo_learn::wrappers::ScaleReward::new(env, 1.0 / 75.0);
    let ac = ActorCriticConfig { actor_hidden: vec![256], critic_hidden: vec![256], activation: Activation::Tanh, init_noise_std: 0.3, actor_output_scale: 0.01 };
    let ppo = PpoConfig { num_steps_per_env: 50, gamma: 0.99, entropy_coef: 0.0, ..PpoConfig::default() };
    let rcfg = RunnerConfig { seed: cfg.seed, save_interval: 0, log_dir: None, progress: false };
    let mut runner = OnPolicyRunner::new(env, ac, ppo, rcfg)?;
    let t0 = std::time::Instant::now();
    let mut best = EpisodeSummary { ret: f64::NEG_INFINITY, ..EpisodeSummary::default() };
    let mut logs = Vec::new();
    for it in 1..=cfg.iterations {
        let l = runner.learn(1)?.pop().ok_or("no PPO iteration ran")?;
        let mut terms = [0.0; 3];
        for (k, name) in REWARD_TERMS.iter().enumerate() {
            // the runner keys the per-term means `reward/<term>` (hilo-learn IterationLog)
            terms[k] = l.reward_terms.get(&format!("reward/{name}")).and_then(|v| v.as_f64()).unwrap_or(f64::NAN) * 75.0;
        }
        let actor = &runner.ppo.ac.actor;
        let policy = EsPolicy::Mlp(actor.spec.clone());
        let mut eval = None;
        if it % cfg.eval_every.max(1) == 0 || it == cfg.iterations {
            let e = evaluate_params(&cfg.env, &policy, &actor.params, None)?;
            let meta = PolicyCheckpoint { algo: Algo::Ppo, env: cfg.env.clone(), policy: policy.clone(), obs_norm: false, iterations: it, wall_seconds: t0.elapsed().as_secs_f64(), eval_return: e.ret, hidden_init: None };
            save_policy(&cfg.out.join("latest"), &meta, &actor.params, None)?;
            if e.ret > best.ret {
                best = e;
                save_policy(&cfg.out.join("policy"), &meta, &actor.params, None)?;
            }
            eval = Some(e);
        }
        let log = IterLog {
            iteration: it,
            wall_s: t0.elapsed().as_secs_f64(),
            iter_s: l.collection_s + l.learn_s,
            total_steps: l.total_steps,
            mean_return: l.mean_return * 75.0,
            max_return: f64::NAN,
            terms: terms_map(terms),
            eval_return: eval.map(|e| e.ret),
            fall_rate: f64::NAN,
            eval,
            sigma: None,
        };
        emit(&log)?;
        logs.push(log);
    }
    Ok(TrainResult { logs, best, wall_seconds: t0.elapsed().as_secs_f64() })
}
