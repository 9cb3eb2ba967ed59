//! Proximal policy optimisation (Schulman et al. 2017) with rsl_rl's semantics: GAE with
//! time-out bootstrapping, clipped surrogate, clipped value loss, entropy bonus, KL-adaptive
//! learning rate, global gradient-norm clipping, epochs × minibatches.
//!
//! The runner drives it as rsl_rl's does: [`Ppo::act`] → env step → [`Ppo::process_env_step`]
//! (T times) → [`Ppo::compute_returns`] → [`Ppo::update`].

mod config;
mod gae;
mod loss;
mod storage;

pub use config::{LrSchedule, PpoConfig, StdParam};
pub use gae::compute_gae;
pub use loss::{gaussian_log_prob, mean_kl, ppo_loss, LossCoefs, LossInputs, LossTerms};
pub use storage::RolloutStorage;

use crate::checkpoint::{take_f32, Tensor, TensorMap};
use crate::env::{EnvSpec, StepBuffers};
use crate::error::{Error, Result};
use crate::nn::{clip_global_norm, Adam, MlpWorkspace};
use crate::policy::{ActorCritic, ActorCriticConfig};
use crate::rng::Rng;
use serde::Serialize;

/// Diagnostics of one [`Ppo::update`], averaged over its minibatch steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PpoStats {
    /// Value loss.
    pub value_loss: f32,
    /// Clipped surrogate loss.
    pub surrogate_loss: f32,
    /// Mean policy entropy.
    pub entropy: f32,
    /// Mean KL(old ‖ new) measured before each step (rsl_rl's `kl_mean`).
    pub approx_kl: f32,
    /// Fraction of clipped ratios.
    pub clip_frac: f32,
    /// Gradient norm before clipping.
    pub grad_norm: f32,
    /// Learning rate after the update.
    pub learning_rate: f32,
    /// 1 − Var(R − V) / Var(R) over the rollout.
    pub explained_variance: f32,
    /// Mean action standard deviation.
    pub action_std: f32,
}

/// Buffers of one minibatch.
#[derive(Debug, Clone)]
struct Minibatch {
    obs: Vec<f32>,
    critic_obs: Vec<f32>,
    actions: Vec<f32>,
    mu_old: Vec<f32>,
    logp: Vec<f32>,
    values: Vec<f32>,
    advantages: Vec<f32>,
    returns: Vec<f32>,
    d_mu: Vec<f32>,
    d_values: Vec<f32>,
}

/// PPO state: networks, optimiser, rollout storage and all workspaces.
#[derive(Debug, Clone)]
pub struct Ppo {
    /// Hyperparameters.
    pub cfg: PpoConfig,
    /// Networks.
    pub ac: ActorCritic,
    /// Current learning rate.
    pub lr: f32,
    /// Rollout storage.
    pub storage: RolloutStorage,
    /// Sampling RNG.
    pub rng: Rng,
    adam_actor: Adam,
    adam_log_std: Adam,
    adam_critic: Adam,
    ws_actor_roll: MlpWorkspace,
    ws_critic_roll: MlpWorkspace,
    scratch_obs: Vec<f32>,
    scratch_idx: Vec<usize>,
    ws_actor_mb: MlpWorkspace,
    ws_critic_mb: MlpWorkspace,
    mb: Minibatch,
    perm: Vec<usize>,
    grad_actor: Vec<f32>,
    grad_log_std: Vec<f32>,
    grad_critic: Vec<f32>,
    /// σ per action component: sampling in `act`, Adam's parameters under `StdParam::Scalar`.
    std_buf: Vec<f32>,
}

impl Ppo {
    /// PPO for environments of `spec`, networks from `ac_cfg`, seeded by `seed`.
    pub fn new(spec: &EnvSpec, ac_cfg: &ActorCriticConfig, cfg: PpoConfig, seed: u64) -> Result<Self> {
        cfg.validate()?;
        let batch = cfg.num_steps_per_env * spec.num_envs;
        if batch < cfg.num_mini_batches {
            return Err(Error::Config { field: "num_mini_batches", msg: format!("more minibatches than samples ({batch})") });
        }
        let mut rng = Rng::new(seed);
        let ac = ActorCritic::new(ac_cfg, spec.obs_dim, spec.critic_obs_dim, spec.act_dim, &mut rng);
        Ok(Self::with_networks(spec, ac, cfg, rng))
    }

    /// PPO around existing networks.
    pub fn with_networks(spec: &EnvSpec, ac: ActorCritic, cfg: PpoConfig, rng: Rng) -> Self {
        let n = spec.num_envs;
        let storage = RolloutStorage::new(cfg.num_steps_per_env, n, spec.obs_dim, spec.critic_obs_dim, spec.act_dim);
        let m = storage.batch_size() / cfg.num_mini_batches;
        let ad = spec.act_dim;
        let mb = Minibatch {
            obs: vec![0.0; m * spec.obs_dim],
            critic_obs: vec![0.0; m * spec.critic_obs_dim],
            actions: vec![0.0; m * ad],
            mu_old: vec![0.0; m * ad],
            logp: vec![0.0; m],
            values: vec![0.0; m],
            advantages: vec![0.0; m],
            returns: vec![0.0; m],
            d_mu: vec![0.0; m * ad],
            d_values: vec![0.0; m],
        };
        Ppo {
            lr: cfg.learning_rate,
            adam_actor: Adam::new(ac.actor.params.len()),
            adam_log_std: Adam::new(ad),
            adam_critic: Adam::new(ac.critic.params.len()),
            ws_actor_roll: ac.actor.workspace(n),
            ws_critic_roll: ac.critic.workspace(n),
            scratch_obs: vec![0.0; n * spec.critic_obs_dim],
            scratch_idx: Vec::with_capacity(n),
            ws_actor_mb: ac.actor.workspace(m),
            ws_critic_mb: ac.critic.workspace(m),
            perm: (0..storage.batch_size()).collect(),
            grad_actor: vec![0.0; ac.actor.params.len()],
            grad_log_std: vec![0.0; ad],
            grad_critic: vec![0.0; ac.critic.params.len()],
            std_buf: vec![0.0; ad],
            mb,
            storage,
            ac,
            cfg,
            rng,
        }
    }

    /// Minibatch size (T·N / minibatches).
    pub fn minibatch_size(&self) -> usize {
        self.storage.batch_size() / self.cfg.num_mini_batches
    }

    /// Samples actions for the current observations, stores the transition's first half and
    /// writes the actions (`[N, act_dim]`).
    pub fn act(&mut self, obs: &[f32], critic_obs: &[f32], actions: &mut [f32]) {
        let s = &mut self.storage;
        let (n, od, cd, ad) = (s.num_envs, s.obs_dim, s.critic_obs_dim, s.act_dim);
        assert!(s.step < s.num_steps, "rollout storage full: call compute_returns and update");
        let t = s.step;
        if t == 0 {
            s.log_std.copy_from_slice(&self.ac.log_std);
        }
        let mu = self.ac.actor.forward(obs, n, &mut self.ws_actor_roll);
        let std = &mut self.std_buf;
        std.iter_mut().zip(&self.ac.log_std).for_each(|(s, l)| *s = l.exp());
        let base = t * n;
        for i in 0..n {
            for j in 0..ad {
                let m = mu[i * ad + j];
                let a = m + std[j] * self.rng.normal() as f32;
                actions[i * ad + j] = a;
                s.mu[(base + i) * ad + j] = m;
                s.actions[(base + i) * ad + j] = a;
            }
            let r = (base + i) * ad..(base + i + 1) * ad;
            s.logp[base + i] = gaussian_log_prob(&s.actions[r.clone()], &s.mu[r], &self.ac.log_std);
        }
        let v = self.ac.critic.forward(critic_obs, n, &mut self.ws_critic_roll);
        s.values[base..base + n].copy_from_slice(&v[..n]);
        s.obs[base * od..(base + n) * od].copy_from_slice(&obs[..n * od]);
        s.critic_obs[base * cd..(base + n) * cd].copy_from_slice(&critic_obs[..n * cd]);
    }

    /// Stores rewards and dones of the step that followed [`Ppo::act`], bootstrapping time-outs
    /// with `r += γ V(final_critic_obs)`.
    pub fn process_env_step(&mut self, out: &StepBuffers) {
        let s = &mut self.storage;
        let (n, cd) = (s.num_envs, s.critic_obs_dim);
        let base = s.step * n;
        self.scratch_idx.clear();
        for i in 0..n {
            s.rewards[base + i] = out.reward[i];
            s.dones[base + i] = out.done(i);
            if out.truncated[i] && !out.terminated[i] {
                let k = self.scratch_idx.len();
                self.scratch_obs[k * cd..(k + 1) * cd].copy_from_slice(&out.final_critic_obs[i * cd..(i + 1) * cd]);
                self.scratch_idx.push(i);
            }
        }
        let k = self.scratch_idx.len();
        if k > 0 {
            let v = self.ac.critic.forward(&self.scratch_obs, k, &mut self.ws_critic_roll);
            for (r, &i) in self.scratch_idx.iter().enumerate() {
                s.rewards[base + i] += self.cfg.gamma * v[r];
            }
        }
        s.step += 1;
    }

    /// Computes GAE advantages and returns, bootstrapping from `last_critic_obs` (`[N, cd]`).
    pub fn compute_returns(&mut self, last_critic_obs: &[f32]) {
        let n = self.storage.num_envs;
        let last = self.ac.critic.forward(last_critic_obs, n, &mut self.ws_critic_roll).to_vec();
        let s = &mut self.storage;
        compute_gae(&s.rewards, &s.values, &s.dones, &last, self.cfg.gamma, self.cfg.lambda, &mut s.advantages, &mut s.returns);
        if self.cfg.normalize_advantage {
            let b = s.advantages.len() as f64;
            let mean = s.advantages.iter().map(|&a| a as f64).sum::<f64>() / b;
            let var = s.advantages.iter().map(|&a| (a as f64 - mean).powi(2)).sum::<f64>() / (b - 1.0).max(1.0);
            let inv = 1.0 / (var.sqrt() + 1e-8);
            s.advantages.iter_mut().for_each(|a| *a = ((*a as f64 - mean) * inv) as f32);
        }
    }

    fn gather(&mut self, idx: std::ops::Range<usize>) {
        let s = &self.storage;
        let (od, cd, ad) = (s.obs_dim, s.critic_obs_dim, s.act_dim);
        let mb = &mut self.mb;
        for (r, &k) in self.perm[idx].iter().enumerate() {
            mb.obs[r * od..(r + 1) * od].copy_from_slice(&s.obs[k * od..(k + 1) * od]);
            mb.critic_obs[r * cd..(r + 1) * cd].copy_from_slice(&s.critic_obs[k * cd..(k + 1) * cd]);
            mb.actions[r * ad..(r + 1) * ad].copy_from_slice(&s.actions[k * ad..(k + 1) * ad]);
            mb.mu_old[r * ad..(r + 1) * ad].copy_from_slice(&s.mu[k * ad..(k + 1) * ad]);
            mb.logp[r] = s.logp[k];
            mb.values[r] = s.values[k];
            mb.advantages[r] = s.advantages[k];
            mb.returns[r] = s.returns[k];
        }
    }

    /// One gradient step on the minibatch currently gathered; returns its loss terms and KL.
    fn minibatch_step(&mut self) -> (LossTerms, f32, f32) {
        let m = self.minibatch_size();
        let mu = self.ac.actor.forward(&self.mb.obs, m, &mut self.ws_actor_mb);
        let kl = mean_kl(&self.mb.mu_old, &self.storage.log_std, mu, &self.ac.log_std);
        if self.cfg.schedule == LrSchedule::Adaptive && kl.is_finite() {
            if kl > 2.0 * self.cfg.desired_kl {
                self.lr = (self.lr / 1.5).max(1e-5);
            } else if kl < 0.5 * self.cfg.desired_kl && kl > 0.0 {
                self.lr = (self.lr * 1.5).min(1e-2);
            }
        }
        let values = self.ac.critic.forward(&self.mb.critic_obs, m, &mut self.ws_critic_mb);
        let coefs = LossCoefs {
            clip: self.cfg.clip_param,
            value_coef: self.cfg.value_loss_coef,
            entropy_coef: self.cfg.entropy_coef,
            clipped_value_loss: self.cfg.use_clipped_value_loss,
        };
        let inputs = LossInputs {
            mu,
            log_std: &self.ac.log_std,
            values,
            actions: &self.mb.actions,
            old_logp: &self.mb.logp,
            old_values: &self.mb.values,
            advantages: &self.mb.advantages,
            returns: &self.mb.returns,
        };
        let terms = ppo_loss(&inputs, coefs, &mut self.mb.d_mu, &mut self.grad_log_std, &mut self.mb.d_values);
        // before clipping, so that the clipped norm is that of the parameters Adam moves
        std_grad_to_param_space(self.cfg.std_param, &self.ac.log_std, &mut self.grad_log_std);
        self.ac.actor.backward(&self.mb.obs, m, &mut self.ws_actor_mb, &self.mb.d_mu, &mut self.grad_actor, None);
        self.ac.critic.backward(&self.mb.critic_obs, m, &mut self.ws_critic_mb, &self.mb.d_values, &mut self.grad_critic, None);
        let norm = clip_gradients(self.cfg.clip_per_network, &mut self.grad_actor, &mut self.grad_log_std, &mut self.grad_critic, self.cfg.max_grad_norm);
        if norm.is_finite() {
            self.adam_actor.step(&mut self.ac.actor.params, &self.grad_actor, self.lr);
            std_adam_step(self.cfg.std_param, &mut self.adam_log_std, &mut self.ac.log_std, &self.grad_log_std, &mut self.std_buf, self.lr);
            self.adam_critic.step(&mut self.ac.critic.params, &self.grad_critic, self.lr);
        }
        (terms, kl, norm)
    }

    /// Runs epochs × minibatches of gradient steps on the stored rollout and clears it.
    pub fn update(&mut self) -> PpoStats {
        let b = self.storage.batch_size();
        let m = self.minibatch_size();
        let mut st = PpoStats::default();
        let mut count = 0.0f32;
        for _ in 0..self.cfg.num_learning_epochs {
            self.rng.shuffle(&mut self.perm);
            for k in 0..self.cfg.num_mini_batches {
                self.gather(k * m..(k + 1) * m);
                let (t, kl, norm) = self.minibatch_step();
                st.value_loss += t.value;
                st.surrogate_loss += t.surrogate;
                st.entropy += t.entropy;
                st.clip_frac += t.clip_frac;
                st.approx_kl += kl;
                st.grad_norm += norm;
                count += 1.0;
            }
        }
        debug_assert!(m * self.cfg.num_mini_batches <= b);
        for x in [&mut st.value_loss, &mut st.surrogate_loss, &mut st.entropy, &mut st.clip_frac, &mut st.approx_kl, &mut st.grad_norm] {
            *x /= count;
        }
        st.learning_rate = self.lr;
        st.explained_variance = explained_variance(&self.storage.values, &self.storage.returns);
        st.action_std = self.ac.log_std.iter().map(|l| l.exp()).sum::<f32>() / self.ac.act_dim() as f32;
        self.storage.step = 0;
        st
    }

    /// Writes networks and optimiser state under `prefix`.
    pub fn to_tensors(&self, prefix: &str, out: &mut TensorMap) {
        self.ac.to_tensors(prefix, out);
        for (name, a) in [("adam.actor", &self.adam_actor), ("adam.log_std", &self.adam_log_std), ("adam.critic", &self.adam_critic)] {
            out.insert(format!("{prefix}{name}.m"), Tensor::f32(vec![a.m.len()], a.m.clone()));
            out.insert(format!("{prefix}{name}.v"), Tensor::f32(vec![a.v.len()], a.v.clone()));
            out.insert(format!("{prefix}{name}.t"), Tensor::f64(vec![1], vec![a.t as f64]));
        }
        out.insert(format!("{prefix}lr"), Tensor::f32(vec![1], vec![self.lr]));
    }

    /// Restores what [`Ppo::to_tensors`] wrote.
    pub fn load_tensors(&mut self, prefix: &str, t: &TensorMap) -> Result<()> {
        self.ac.load_tensors(prefix, t)?;
        for (name, a) in [("adam.actor", &mut self.adam_actor), ("adam.log_std", &mut self.adam_log_std), ("adam.critic", &mut self.adam_critic)] {
            a.m = take_f32(t, &format!("{prefix}{name}.m"), a.m.len())?;
            a.v = take_f32(t, &format!("{prefix}{name}.v"), a.v.len())?;
            a.t = take_f32(t, &format!("{prefix}{name}.t"), 1)?[0] as u64;
        }
        self.lr = take_f32(t, &format!("{prefix}lr"), 1)?[0];
        Ok(())
    }
}

/// 1 − Var(y − ŷ) / Var(y) (CleanRL's diagnostic); NaN when Var(y) = 0.
pub fn explained_variance(pred: &[f32], target: &[f32]) -> f32 {
    let n = target.len() as f64;
    let mean = |v: &mut dyn Iterator<Item = f64>| v.sum::<f64>() / n;
    let my = mean(&mut target.iter().map(|&x| x as f64));
    let vy = mean(&mut target.iter().map(|&x| (x as f64 - my).powi(2)));
    let md = mean(&mut target.iter().zip(pred).map(|(&y, &p)| (y - p) as f64));
    let vd = mean(&mut target.iter().zip(pred).map(|(&y, &p)| ((y - p) as f64 - md).powi(2)));
    (1.0 - vd / vy) as f32
}

/// Clips the gradients to `max_norm`: the actor's (with σ's) and the critic's separately when
/// `per_network`, else their joint norm. Returns the joint norm before clipping.
pub fn clip_gradients(per_network: bool, actor: &mut [f32], std: &mut [f32], critic: &mut [f32], max_norm: f32) -> f32 {
    if per_network {
        let a = clip_global_norm(&mut [&mut *actor, &mut *std], max_norm);
        let c = clip_global_norm(&mut [critic], max_norm);
        a.hypot(c)
    } else {
        clip_global_norm(&mut [actor, std, critic], max_norm)
    }
}

/// Turns ∂L/∂log σ into the gradient in the space `param` names: unchanged for `Log`,
/// ∂L/∂σ = (∂L/∂log σ) / σ for `Scalar`.
pub fn std_grad_to_param_space(param: StdParam, log_std: &[f32], grad: &mut [f32]) {
    if param == StdParam::Scalar {
        grad.iter_mut().zip(log_std).for_each(|(g, l)| *g /= l.exp());
    }
}

/// One Adam step of the standard deviation in the space `param` names, with `grad` from
/// [`std_grad_to_param_space`]; `buf` (length of `log_std`) holds σ for `Scalar`. log σ is
/// written back either way.
pub fn std_adam_step(param: StdParam, adam: &mut Adam, log_std: &mut [f32], grad: &[f32], buf: &mut [f32], lr: f32) {
    match param {
        StdParam::Log => adam.step(log_std, grad, lr),
        StdParam::Scalar => {
            buf.iter_mut().zip(log_std.iter()).for_each(|(s, l)| *s = l.exp());
            adam.step(buf, grad, lr);
            log_std.iter_mut().zip(buf.iter()).for_each(|(l, s)| *l = s.max(1e-6).ln());
        }
    }
}
