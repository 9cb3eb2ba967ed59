//! Loading a task checkpoint (PPO, SAC or ES) and running its deterministic policy.

use super::RunConfig;
use crate::error::TaskError;
use crate::task::Task;
use crate::vec_env::TaskVecEnv;
use hilo_learn::env::{StepBuffers, VecEnv};
use hilo_learn::checkpoint::{load_checkpoint, take_f32};
use hilo_learn::es::{load_es_policy, EsPolicy, PolicyScratch};
use hilo_learn::nn::{Mlp, MlpSpec, MlpWorkspace};
use hilo_learn::sac::SacCheckpointMeta;
use hilo_learn::policy::{ActorCritic, PolicyInference};
use hilo_learn::runner::CheckpointMeta;
use std::path::{Path, PathBuf};

/// Bound of an ES policy's normalised observation entries, `((x - mean) * inv_std)` clamped to
/// `±ES_OBS_CLIP` (the value training normalises with).
pub const ES_OBS_CLIP: f32 = 10.0;

/// The networks of a checkpoint.
#[derive(Debug, Clone)]
pub enum Policy {
    /// A PPO actor-critic (the actor's mean is the action).
    Ppo(ActorCritic),
    /// An SAC actor (head `[μ, ℓ]`, 2 · act_dim outputs): the action is `tanh μ`
    /// ([`hilo_learn::sac::deterministic_actions`]).
    Sac(Mlp),
    /// An evolution-strategy policy with its observation normaliser (mean, 1/std), if any.
    Es {
        /// Shape.
        shape: EsPolicy,
        /// Parameters.
        params: Vec<f32>,
        /// Normaliser: per-entry mean and inverse standard deviation.
        norm: Option<(Vec<f32>, Vec<f32>)>,
    },
}

/// A trained policy with the run config that made it.
#[derive(Debug, Clone)]
pub struct LoadedPolicy<C> {
    /// The run config recorded in the checkpoint.
    pub config: RunConfig<C>,
    /// The networks.
    pub policy: Policy,
    /// Iterations it was trained for.
    pub iteration: usize,
    /// Environment steps it was trained on.
    pub total_steps: u64,
    /// The checkpoint stem it was read from.
    pub source: PathBuf,
}

/// Resolves a checkpoint argument: a folder means its `model_latest`; a path with or without
/// `.toml`/`.safetensors` means that stem.
pub fn checkpoint_stem(path: &Path) -> PathBuf {
    if path.is_dir() {
        return path.join("model_latest");
    }
    match path.extension().and_then(|e| e.to_str()) {
        Some("toml" | "safetensors") => path.with_extension(""),
        _ => path.to_path_buf(),
    }
}

pub(crate) fn decode_config<T: Task>(table: Option<toml::Table>, stem: &Path) -> Result<RunConfig<T::Config>, TaskError> {
    let toml_path = stem.with_extension("toml");
    let table = table.ok_or_else(|| TaskError::Invalid(format!("{}: no [env_config] (not a task checkpoint)", toml_path.display())))?;
    let config: RunConfig<T::Config> = table.try_into().map_err(|e| TaskError::Invalid(format!("{}: [env_config]: {e}", toml_path.display())))?;
    config.validate()?;
    Ok(config)
}

/// Loads a checkpoint written by [`super::train`] for task `T` (PPO, SAC or ES, told apart by
/// its TOML: `[actor_critic]`, `[sac]`, else ES).
pub fn load_policy<T: Task>(path: &Path) -> Result<LoadedPolicy<T::Config>, TaskError> {
    let stem = checkpoint_stem(path);
    let toml_path = stem.with_extension("toml");
    if !path.exists() && !toml_path.exists() {
        return Err(TaskError::Invalid(format!("no checkpoint at {} (looked for {} and {})", path.display(), path.join("model_latest.toml").display(), toml_path.display())));
    }
    let text = std::fs::read_to_string(&toml_path).map_err(|e| TaskError::Invalid(format!("cannot read checkpoint {}: {e}", toml_path.display())))?;
    let raw: toml::Table = toml::from_str(&text).map_err(|e| TaskError::Invalid(format!("{}: {e}", toml_path.display())))?;
    if raw.contains_key("actor_critic") {
        let (tensors, meta): (_, CheckpointMeta) = load_checkpoint(&stem)?;
        let ac = &meta.actor_critic;
        check_widths(&toml_path, "actor_critic.actor_hidden", &ac.actor_hidden)?;
        check_widths(&toml_path, "actor_critic.critic_hidden", &ac.critic_hidden)?;
        let config = decode_config::<T>(meta.env_config, &stem)?;
        let task = T::new(config.task.clone())?;
        let (os, ad) = (task.obs_spec(), task.action_spec().dim());
        let mut rng = hilo_learn::rng::Rng::new(0);
        let mut ac = ActorCritic::new(&meta.actor_critic, os.policy_dim(), os.critic_dim(), ad, &mut rng);
        ac.load_tensors("ppo.", &tensors).map_err(|e| TaskError::Invalid(format!("{}: {e}", stem.with_extension("safetensors").display())))?;
        Ok(LoadedPolicy { config, policy: Policy::Ppo(ac), iteration: meta.iteration, total_steps: meta.total_steps, source: stem })
    } else if raw.contains_key("sac") {
        let (tensors, meta): (_, SacCheckpointMeta) = load_checkpoint(&stem)?;
        check_widths(&toml_path, "sac.actor_hidden", &meta.sac.actor_hidden)?;
        let config = decode_config::<T>(meta.env_config, &stem)?;
        let task = T::new(config.task.clone())?;
        let (od, ad) = (task.obs_spec().policy_dim(), task.action_spec().dim());
        let mut actor = Mlp::new(MlpSpec::new(od, &meta.sac.actor_hidden, 2 * ad, meta.sac.activation), &mut hilo_learn::rng::Rng::new(0));
        actor.params = take_f32(&tensors, "sac.actor.params", actor.params.len()).map_err(|e| TaskError::Invalid(format!("{}: {e}", stem.with_extension("safetensors").display())))?;
        Ok(LoadedPolicy { config, policy: Policy::Sac(actor), iteration: meta.iteration, total_steps: meta.total_steps, source: stem })
    } else {
        // sizes its parameters only after `EsPolicy::check_size`
        let (meta, params, norm) = load_es_policy(&stem)?;
        let config = decode_config::<T>(meta.env_config.clone(), &stem)?;
        let task = T::new(config.task.clone())?;
        if meta.policy.obs_dim() != task.obs_spec().policy_dim() || meta.policy.act_dim() != task.action_spec().dim() {
            return Err(TaskError::Invalid(format!("{}: policy shape does not fit the task's observation/action", toml_path.display())));
        }
        let norm = norm.map(|(m, v)| (m.iter().map(|&x| x as f32).collect(), v.iter().map(|&x| (1.0 / (x + 1e-8).sqrt()) as f32).collect()));
        Ok(LoadedPolicy { config, policy: Policy::Es { shape: meta.policy, params, norm }, iteration: meta.iteration, total_steps: meta.total_steps, source: stem })
    }
}

/// PPO / SAC network widths read from a checkpoint must be in [1, 4096], at most 10 layers
/// (what `train.policy` / `train.sac` accept), before the networks are allocated from them.
fn check_widths(path: &Path, key: &str, widths: &[usize]) -> Result<(), TaskError> {
    if widths.len() > 10 || widths.iter().any(|w| !(1..=4096).contains(w)) {
        return Err(TaskError::Invalid(format!("{}: {key} {widths:?} must be at most 10 widths in [1, 4096]", path.display())));
    }
    Ok(())
}

/// Deterministic actions of a loaded policy for a batch of observations.
#[derive(Debug)]
pub struct PolicyRunner {
    policy: Policy,
    inf: Option<PolicyInference>,
    scratch: Option<PolicyScratch>,
    ws: Option<MlpWorkspace>,
    obs: Vec<f32>,
    act: Vec<f32>,
    batch: usize,
}

impl PolicyRunner {
    /// For up to `batch` observation rows.
    pub fn new(policy: &Policy, batch: usize) -> Self {
        match policy {
            Policy::Ppo(ac) => PolicyRunner { inf: Some(PolicyInference::new(ac, batch)), scratch: None, ws: None, obs: Vec::new(), act: Vec::new(), batch, policy: policy.clone() },
            Policy::Sac(actor) => PolicyRunner { inf: None, scratch: None, ws: Some(actor.workspace(batch)), obs: Vec::new(), act: vec![0.0; batch * actor.spec.output_dim() / 2], batch, policy: policy.clone() },
            Policy::Es { shape, .. } => PolicyRunner { inf: None, scratch: Some(shape.scratch()), ws: None, obs: vec![0.0; shape.obs_dim()], act: vec![0.0; batch * shape.act_dim()], batch, policy: policy.clone() },
        }
    }

    /// [`PolicyRunner::act`], with an error naming `step` and the row when an observation or
    /// an action is not finite (instead of a NaN that a task would read as 0).
    pub fn act_checked(&mut self, obs: &[f32], rows: usize, step: usize) -> Result<&[f32], TaskError> {
        let (od, ad) = (obs.len() / rows.max(1), self.act_dim());
        if let Some(i) = obs[..rows * od].iter().position(|x| !x.is_finite()) {
            return Err(TaskError::Invalid(format!("non-finite observation entry {} of environment {} at policy step {step}", i % od.max(1), i / od.max(1))));
        }
        let a = self.act(obs, rows);
        if let Some(i) = a.iter().position(|x| !x.is_finite()) {
            return Err(TaskError::Invalid(format!("the policy gave a non-finite action (entry {} of environment {}) at policy step {step}", i % ad.max(1), i / ad.max(1))));
        }
        Ok(a)
    }

    /// Action width.
    pub fn act_dim(&self) -> usize {
        match &self.policy {
            Policy::Ppo(ac) => ac.act_dim(),
            Policy::Sac(actor) => actor.spec.output_dim() / 2,
            Policy::Es { shape, .. } => shape.act_dim(),
        }
    }

    /// Mean actions for `obs` (`rows × obs_dim`).
    pub fn act(&mut self, obs: &[f32], rows: usize) -> &[f32] {
        assert!(rows <= self.batch, "more rows than the runner was sized for");
        match &self.policy {
            Policy::Ppo(ac) => self.inf.as_mut().expect("PPO inference").act(ac, obs, rows),
            Policy::Sac(actor) => {
                let ad = actor.spec.output_dim() / 2;
                hilo_learn::sac::deterministic_actions(actor, &obs[..rows * actor.spec.input()], rows, self.ws.as_mut().expect("SAC workspace"), &mut self.act[..rows * ad]);
                &self.act[..rows * ad]
            }
            Policy::Es { shape, params, norm } => {
                let (od, ad) = (shape.obs_dim(), shape.act_dim());
                let scratch = self.scratch.as_mut().expect("ES scratch");
                for r in 0..rows {
                    self.obs.copy_from_slice(&obs[r * od..(r + 1) * od]);
                    if let Some((m, inv)) = norm {
                        for k in 0..od {
                            self.obs[k] = ((self.obs[k] - m[k]) * inv[k]).clamp(-ES_OBS_CLIP, ES_OBS_CLIP);
                        }
                    }
                    shape.act(params, &self.obs, &mut self.act[r * ad..(r + 1) * ad], scratch);
                }
                &self.act[..rows * ad]
            }
        }
    }
}

/// Resets `env` with `seed` and steps it with `policy`'s mean actions for up to `steps` policy
/// steps, calling `visit(step, env, out)` after each; stops early when `visit` returns false
/// (evaluation and play loops). A non-finite observation or action is an error naming the step
/// and the environment.
pub fn rollout<T: Task>(env: &mut TaskVecEnv<T>, policy: &Policy, steps: usize, seed: u64, mut visit: impl FnMut(usize, &TaskVecEnv<T>, &StepBuffers) -> bool) -> Result<(), TaskError> {
    let n = env.spec().num_envs;
    let mut out = StepBuffers::new(env.spec());
    env.reset(seed, &mut out);
    let mut runner = PolicyRunner::new(policy, n);
    let mut act = vec![0.0; n * env.spec().act_dim];
    for step in 0..steps {
        act.copy_from_slice(runner.act_checked(&out.obs, n, step)?);
        env.step(&act, &mut out);
        if !visit(step, env, &out) {
            break;
        }
    }
    Ok(())
}

/// Runs `policy` in one environment of `task` for up to `steps` policy steps from a reset with
/// `seed`, after `setup` adjusts the environment (e.g. fixes its command); one frame per policy
/// step — configuration, foot contacts (first four legs), and `arrow(slot)` (world axes, e.g.
/// the commanded velocity) — until the episode ends (`hilo play`).
pub fn record<T: Task>(task: std::sync::Arc<T>, policy: &Policy, steps: usize, seed: u64, setup: impl FnOnce(&mut crate::vec_env::Slot<T>), arrow: impl Fn(&crate::vec_env::Slot<T>) -> [f64; 3]) -> Result<Vec<(Vec<f64>, [bool; 4], [f64; 3])>, TaskError> {
    let mut env = TaskVecEnv::new(task, 1)?;
    setup(&mut env.slots_mut()[0]);
    let mut frames = Vec::with_capacity(steps);
    rollout(&mut env, policy, steps, seed, |_, env, out| {
        let s = &env.slots()[0];
        let feet = std::array::from_fn(|l| s.core.contacts.feet_now.get(l).copied().unwrap_or(false));
        frames.push((s.core.world().q().to_vec(), feet, arrow(s)));
        !out.done(0)
    })?;
    Ok(frames)
}
