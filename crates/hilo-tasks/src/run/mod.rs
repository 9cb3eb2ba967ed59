//! Training and loading for any [`Task`]: the run config (`[task]` + `[train]`), PPO through
//! hilo-learn's on-policy runner or SAC through its off-policy runner on a
//! [`crate::vec_env::TaskVecEnv`], or CMA-ES/ARS through its ES runner, one checkpoint format (safetensors + TOML whose `env_config` is the full run
//! config), resume, and the deterministic policy for evaluation.

mod es;
mod policy;
mod ppo;
mod sac;

pub use es::{es_initial_params, TaskObjective};
pub use ppo::init_from_checkpoint;
pub use policy::{checkpoint_stem, load_policy, record, rollout, LoadedPolicy, Policy, PolicyRunner, ES_OBS_CLIP};

use crate::error::TaskError;
use crate::task::{Task, TaskConfig};
use hilo_learn::policy::ActorCriticConfig;
use hilo_learn::ppo::PpoConfig;
use hilo_learn::sac::SacConfig;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Training algorithm of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrainAlgo {
    /// PPO (rsl_rl semantics) on the parallel vector env.
    Ppo,
    /// CMA-ES over the `es` policy, one episode set per candidate.
    Cmaes,
    /// ARS V2-t over the `es` policy.
    Ars,
    /// SAC (Haarnoja et al. 2018, automatic entropy tuning) on the parallel vector env; the
    /// tanh actor's actions in [−1, 1] are the task's nominal action range.
    Sac,
}

/// Settings of the evolution strategies (`[train.es]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EsSettings {
    /// Hidden widths of the tanh MLP policy (empty: linear).
    pub hidden: Vec<usize>,
    /// Output activation of the MLP policy (`identity`, or `tanh` for actions in [−1, 1]).
    pub output: hilo_learn::nn::Activation,
    /// Initialisation of the hidden layers.
    pub hidden_init: HiddenInit,
    /// Episodes per candidate evaluation.
    pub episodes: usize,
    /// CMA-ES settings (`popsize` 0: 4 + 3 ln n).
    pub cmaes: hilo_learn::es::CmaesConfig,
    /// ARS settings.
    pub ars: hilo_learn::es::ArsConfig,
}

impl Default for EsSettings {
    fn default() -> Self {
        EsSettings { hidden: vec![32], output: hilo_learn::nn::Activation::Identity, hidden_init: HiddenInit::FanIn, episodes: 1, cmaes: hilo_learn::es::CmaesConfig { popsize: 16, ..Default::default() }, ars: hilo_learn::es::ArsConfig::default() }
    }
}

/// How the hidden layers of an ES policy are initialised (the output layer starts at zero
/// weights, its bias at the task's [`Task::action_prior`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HiddenInit {
    /// Weights and biases U(±1/√fan_in) (PyTorch's `nn.Linear` default): the hidden units are
    /// nonlinear features of the observation from the start.
    #[default]
    FanIn,
    /// N(0, 0.01²) weights and zero biases (the fast_and_efficient `train_cmaes.py` start,
    /// written for ReLU units: with tanh units the policy starts almost affine).
    Reference,
}

/// How a task is trained (`[train]` of a run config).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainSettings {
    /// Algorithm.
    pub algo: TrainAlgo,
    /// Iterations (PPO updates, ES generations, or SAC iterations of
    /// `sac.steps_per_iteration` vector steps).
    pub iterations: usize,
    /// Parallel environments (PPO, SAC).
    pub num_envs: usize,
    /// Seed of networks, sampling and resets.
    pub seed: u64,
    /// Checkpoint every this many iterations.
    pub save_interval: usize,
    /// PPO hyperparameters.
    pub ppo: PpoConfig,
    /// Actor and critic networks.
    pub policy: ActorCriticConfig,
    /// Start the networks from this checkpoint's (same hidden layers; optimiser and counters
    /// start fresh), e.g. a flat-ground policy for the rough-terrain run. If this run's
    /// observation appends entries to the checkpoint's (a height scan after the proprioception),
    /// their first-layer weights start at zero, so the policy starts as the old one; empty =
    /// random init.
    pub init_from: String,
    /// Evolution-strategy settings (used when `algo` is cmaes or ars).
    pub es: EsSettings,
    /// SAC hyperparameters and networks (used when `algo` is sac).
    pub sac: SacConfig,
}

impl Default for TrainSettings {
    fn default() -> Self {
        TrainSettings { algo: TrainAlgo::Ppo, es: EsSettings::default(), iterations: 500, num_envs: 1024, seed: 1, save_interval: 25, ppo: PpoConfig::default(), policy: ActorCriticConfig::default(), init_from: String::new(), sac: SacConfig::default() }
    }
}

impl TrainSettings {
    /// Checks the values; errors name the key (`train.<field>`).
    pub fn validate(&self) -> Result<(), TaskError> {
        let bad = |k: &str, v: usize, hi: usize| Err(TaskError::Invalid(format!("train.{k} {v} is outside [1, {hi}]")));
        if !(1..=1_000_000).contains(&self.iterations) {
            return bad("iterations", self.iterations, 1_000_000);
        }
        if !(1..=65_536).contains(&self.num_envs) {
            return bad("num_envs", self.num_envs, 65_536);
        }
        if !(1..=10_000).contains(&self.ppo.num_steps_per_env) {
            return bad("ppo.num_steps_per_env", self.ppo.num_steps_per_env, 10_000);
        }
        if self.policy.actor_hidden.iter().chain(&self.policy.critic_hidden).any(|&h| !(1..=4096).contains(&h)) || self.policy.actor_hidden.len() > 8 {
            return Err(TaskError::Invalid("train.policy hidden widths must be in [1, 4096], at most 8 layers".into()));
        }
        if self.es.hidden.iter().any(|&h| !(1..=4096).contains(&h)) || self.es.hidden.len() > 8 || !(1..=1000).contains(&self.es.episodes) {
            return Err(TaskError::Invalid("train.es: hidden widths in [1, 4096] (at most 8 layers), episodes in [1, 1000]".into()));
        }
        if !(self.es.cmaes.sigma0 > 0.0 && self.es.cmaes.sigma0.is_finite()) || self.es.cmaes.popsize > 100_000 {
            return Err(TaskError::Invalid(format!("train.es.cmaes: sigma0 {} must be positive and finite, popsize {} at most 100000", self.es.cmaes.sigma0, self.es.cmaes.popsize)));
        }
        let a = &self.es.ars;
        if !(a.noise > 0.0 && a.noise.is_finite() && a.step_size.is_finite()) || a.top_directions == 0 || a.top_directions > a.num_directions || a.num_directions > 100_000 {
            return Err(TaskError::Invalid("train.es.ars: noise > 0, finite step_size, 1 <= top_directions <= num_directions <= 100000".into()));
        }
        if !(self.policy.init_noise_std > 0.0 && self.policy.init_noise_std.is_finite()) {
            return Err(TaskError::Invalid(format!("train.policy.init_noise_std {} must be positive", self.policy.init_noise_std)));
        }
        if !(self.policy.actor_output_scale > 0.0 && self.policy.actor_output_scale <= 100.0) {
            return Err(TaskError::Invalid(format!("train.policy.actor_output_scale {} is outside (0, 100]", self.policy.actor_output_scale)));
        }
        match self.ppo.validate() {
            Err(hilo_learn::Error::Config { field, msg }) => return Err(TaskError::Invalid(format!("train.ppo.{field} {msg}"))),
            r => r?,
        }
        let s = &self.sac;
        if s.actor_hidden.len() > 8 || s.critic_hidden.len() > 8 || s.actor_hidden.iter().chain(&s.critic_hidden).any(|&h| h > 4096) {
            return Err(TaskError::Invalid("train.sac hidden widths must be in [1, 4096], at most 8 layers".into()));
        }
        match self.sac.validate() {
            Err(hilo_learn::Error::Config { field, msg }) => return Err(TaskError::Invalid(format!("train.sac.{field} {msg}"))),
            r => r?,
        }
        Ok(())
    }
}

/// Docs of the `[train]` keys, printed by `hilo config`.
pub const TRAIN_DOCS: &[(&str, &str)] = &[
    ("train", "training: PPO (rsl_rl semantics) or SAC over the task's parallel vector env, or CMA-ES / ARS"),
    ("train.algo", "ppo, sac, cmaes or ars"),
    ("train.iterations", "PPO iterations, ES generations or SAC iterations (train.sac.steps_per_iteration vector steps each)"),
    ("train.num_envs", "parallel environments (PPO, SAC)"),
    ("train.es", "evolution strategies (algo = cmaes | ars): tanh MLP policy over the task's observation"),
    ("train.es.hidden", "hidden widths of the ES policy ([] = linear)"),
    ("train.es.output", "output activation of the ES policy: identity or tanh"),
    ("train.es.hidden_init", "hidden-layer init: fan-in (U(+-1/sqrt(fan_in))) or reference (N(0, 0.01^2), zero biases); the output layer starts at the task's action prior"),
    ("train.es.episodes", "episodes per candidate"),
    ("train.es.cmaes", "CMA-ES settings (hilo-learn CmaesConfig)"),
    ("train.es.cmaes.sigma0", "initial step size"),
    ("train.es.cmaes.popsize", "population size lambda (0 = 4 + 3 ln n)"),
    ("train.es.cmaes.covariance", "auto, full or separable"),
    ("train.es.cmaes.full_max_dim", "auto: full covariance up to this many parameters"),
    ("train.es.cmaes.mirrored", "mirrored (antithetic) sampling"),
    ("train.es.cmaes.seed", "replaced by train.seed"),
    ("train.es.ars", "ARS settings (hilo-learn ArsConfig)"),
    ("train.es.ars.num_directions", "directions N per iteration (2N evaluations)"),
    ("train.es.ars.top_directions", "best directions b used in the update"),
    ("train.es.ars.step_size", "step size alpha"),
    ("train.es.ars.noise", "exploration noise nu"),
    ("train.es.ars.normalize_obs", "normalise observations by the visited states' statistics (V2)"),
    ("train.es.ars.seed", "replaced by train.seed"),
    ("train.seed", "seed of networks, sampling and resets"),
    ("train.save_interval", "checkpoint every this many iterations"),
    ("train.ppo", "PPO hyperparameters (hilo-learn PpoConfig; defaults thesis Table 5.1 / legged_gym)"),
    ("train.policy", "actor and critic MLPs (hilo-learn ActorCriticConfig)"),
    ("train.init_from", "start the networks from this checkpoint (same hidden layers; added observation entries get zero weights), e.g. the flat policy for a rough run; \"\" = random. With the adaptive schedule start such a run at a low train.ppo.learning_rate (1e-5): a fresh Adam's first step moves every weight by about the rate, and at 1e-3 it left a trained perceptive-jumping policy at KL 9-90 from itself"),
    ("train.sac", "SAC (algo = sac; hilo-learn SacConfig, defaults Haarnoja et al. 2018b): tanh-Gaussian actor, twin Q critics, learned alpha"),
    ("train.sac.actor_hidden", "hidden widths of the actor"),
    ("train.sac.critic_hidden", "hidden widths of each Q critic"),
    ("train.sac.activation", "hidden activation of actor and critics (relu, tanh, elu, ...)"),
    ("train.sac.actor_lr", "Adam learning rate of the actor"),
    ("train.sac.critic_lr", "Adam learning rate of the critics"),
    ("train.sac.alpha_lr", "Adam learning rate of log alpha"),
    ("train.sac.gamma", "discount"),
    ("train.sac.tau", "Polyak factor of the target critics"),
    ("train.sac.batch_size", "transitions per gradient step"),
    ("train.sac.buffer_size", "replay capacity in transitions (preallocated; not checkpointed)"),
    ("train.sac.warmup_steps", "transitions (summed over environments) with uniform random actions before the first update"),
    ("train.sac.updates_per_step", "gradient steps per vector step (with N environments: per N transitions)"),
    ("train.sac.target_update_interval", "update the target critics every this many gradient steps"),
    ("train.sac.autotune", "learn alpha towards the target entropy"),
    ("train.sac.init_alpha", "alpha at the start (throughout without autotune)"),
    ("train.sac.target_entropy", "target entropy (unset: -act_dim)"),
    ("train.sac.steps_per_iteration", "vector steps per iteration (one metrics line, the checkpoint unit)"),
    ("train.sac.final_obs", "next policy observation of time-outs without a hook: critic_obs or drop (task envs give theirs)"),
];

/// A task's full run config: what `hilo config TASK` prints and a checkpoint records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig<C> {
    /// The task's config.
    pub task: C,
    /// Training settings.
    pub train: TrainSettings,
}

impl<C: TaskConfig> RunConfig<C> {
    /// Validates both parts.
    pub fn validate(&self) -> Result<(), TaskError> {
        self.task.validate()?;
        self.train.validate()
    }

    /// As a TOML table.
    pub fn to_table(&self) -> Result<toml::Table, TaskError> {
        toml::Table::try_from(self).map_err(|e| TaskError::Invalid(format!("config cannot be written as TOML: {e}")))
    }
}

/// One iteration as the progress output shows it (PPO, SAC or ES).
#[derive(Debug, Clone, Serialize)]
pub struct Progress {
    /// Iterations completed.
    pub iteration: usize,
    /// Environment steps so far.
    pub total_steps: u64,
    /// Mean return of the episodes (PPO, SAC) or of the population (ES).
    pub mean_return: f64,
    /// Mean episode length (PPO, SAC; NaN for ES).
    pub mean_episode_length: f64,
    /// Environment steps per second of the iteration.
    pub sps: f64,
    /// Seconds of the iteration.
    pub iter_s: f64,
}

/// Result of [`train`].
#[derive(Debug, Clone, Serialize)]
pub struct TrainReport {
    /// Iterations completed in total (including a resumed run's).
    pub iterations: usize,
    /// Environment steps in total.
    pub total_steps: u64,
    /// Environment steps of this call.
    pub run_steps: u64,
    /// Wall clock of this call, s.
    pub wall_seconds: f64,
    /// Mean return of the first and last iteration of this call with finished episodes.
    pub first_return: f64,
    /// See `first_return`.
    pub last_return: f64,
    /// Episodes ended by a simulator divergence.
    pub diverged: u64,
}

/// Trains `cfg` into `out` with `train.algo` (metrics.jsonl, `model_<it>` and `model_latest`
/// checkpoints). With `resume`, continues from `out/model_latest` up to `train.iterations` in
/// total; the resumed checkpoint's config must equal `cfg` but for `train.iterations`.
pub fn train<T: Task>(cfg: &RunConfig<T::Config>, out: &Path, resume: bool, on_iter: &mut dyn FnMut(&Progress)) -> Result<TrainReport, TaskError> {
    cfg.validate()?;
    let run_dir = hilo_learn::runner::RunDir::open(out, resume)?;
    if resume && run_dir.resume_from.is_none() {
        eprintln!("--resume: no complete checkpoint in {} yet, starting from iteration 0", out.display());
    }
    if let Some((stem, _)) = &run_dir.resume_from {
        let path = stem.with_extension("toml");
        let text = std::fs::read_to_string(&path).map_err(|e| TaskError::Invalid(format!("--resume: cannot read {}: {e}", path.display())))?;
        let meta: toml::Table = toml::from_str(&text).map_err(|e| TaskError::Invalid(format!("{}: {e}", path.display())))?;
        // compared as decoded configs, so a key added since (with its default) does not block a
        // resume; train.iterations may differ (it is the new total)
        let mut theirs = policy::decode_config::<T>(meta.get("env_config").and_then(|v| v.as_table()).cloned(), stem)?;
        theirs.train.iterations = cfg.train.iterations;
        let keys = differing_keys(&theirs.to_table()?, &cfg.to_table()?, "");
        if !keys.is_empty() {
            return Err(TaskError::Invalid(format!("--resume: {} was made with another config (differs in {})", path.display(), keys.join(", "))));
        }
    }
    run_dir.truncate_metrics()?;
    let from = run_dir.resume_from.as_ref().map(|(stem, _)| stem.as_path());
    match cfg.train.algo {
        TrainAlgo::Ppo => ppo::train_ppo::<T>(cfg, out, from, on_iter),
        TrainAlgo::Cmaes | TrainAlgo::Ars => es::train_es::<T>(cfg, out, from, on_iter),
        TrainAlgo::Sac => sac::train_sac::<T>(cfg, out, from, on_iter),
    }
}

/// Dotted keys whose values differ between two config tables.
fn differing_keys(a: &toml::Table, b: &toml::Table, prefix: &str) -> Vec<String> {
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    let mut out = Vec::new();
    for k in keys {
        let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match (a.get(k), b.get(k)) {
            (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => out.extend(differing_keys(x, y, &path)),
            (x, y) if x != y => out.push(format!("{path} ({} vs {})", x.map_or("unset".into(), |v| v.to_string()), y.map_or("unset".into(), |v| v.to_string()))),
            _ => {}
        }
    }
    out
}
