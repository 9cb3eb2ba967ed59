//! Soft actor-critic (Haarnoja et al. 2018a, "Soft Actor-Critic: Off-Policy Maximum Entropy
//! Deep RL with a Stochastic Actor"; automatic entropy tuning from 2018b, "Soft Actor-Critic
//! Algorithms and Applications").
//!
//! - a tanh-squashed diagonal Gaussian actor ([`squash`]): one MLP with head `[μ, ℓ]`, actions
//!   in [−1, 1] (wrap the env in [`RescaleAction`](crate::wrappers::RescaleAction) for other
//!   bounds);
//! - twin Q critics on `[critic_obs, action]` with Polyak-averaged targets ([`polyak_update`]);
//!   the target is `y = r + γ (1 − terminal) (min Q'ᵢ(s', a') − α log π(a'|o'))`, a' ~ π(·|o'):
//!   terminations stop the bootstrap, time-outs do not (see [`FinalObs`]);
//! - the actor minimises `E[α log π(a|o) − min Qᵢ(s, a)]` with a = tanh(μ + σε) (the gradient of
//!   Q with respect to its action input comes from [`Mlp::backward`]'s `d_input`);
//! - α = exp(log α) minimises `E[−log α (log π + H̄)]`, H̄ = −act_dim by default;
//! - a preallocated ring [`ReplayBuffer`]; an update and an environment step allocate nothing.
//!
//! One [`Sac::update`] is: critics (from the targets), actor (through the updated critics), α
//! (from the actor step's samples), then the targets every `target_update_interval` updates.
//! [`SacRunner`] drives it on a [`VecEnv`](crate::env::VecEnv): random warm-up, one vector step,
//! `updates_per_step` updates, JSONL metrics and checkpoints.
//!
//! ```
//! use hilo_learn::env::{BatchEnv, Pendulum};
//! use hilo_learn::runner::RunnerConfig;
//! use hilo_learn::sac::{SacConfig, SacRunner};
//! use hilo_learn::wrappers::RescaleAction;
//!
//! let env = RescaleAction::new(BatchEnv::new(2, 200, |_| Pendulum::new()), vec![-2.0], vec![2.0]);
//! let cfg = SacConfig { actor_hidden: vec![16], critic_hidden: vec![16], batch_size: 32, buffer_size: 1000, warmup_steps: 64, steps_per_iteration: 50, ..Default::default() };
//! let mut runner = SacRunner::new(env, cfg, RunnerConfig { progress: false, ..Default::default() })?;
//! let logs = runner.learn(2)?;
//! assert_eq!((logs[1].iteration, logs[1].total_steps, logs[1].updates), (2, 200, 50));
//! # Ok::<(), hilo_learn::Error>(())
//! ```

mod config;
mod replay;
mod runner;
pub mod squash;

pub use config::{FinalObs, SacConfig};
pub use replay::{ReplayBatch, ReplayBuffer};
pub use runner::{FinalObsHook, SacCheckpointMeta, SacIterationLog, SacRunner};

use crate::checkpoint::{take_f32, Tensor, TensorMap};
use crate::env::{EnvSpec, StepBuffers};
use crate::error::{Error, Result};
use crate::nn::{Adam, Mlp, MlpSpec, MlpWorkspace};
use crate::rng::Rng;
use serde::Serialize;

/// Diagnostics of gradient steps (means over the steps they cover).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SacStats {
    /// Mean squared TD error of the two critics (their mean).
    pub critic_loss: f32,
    /// Actor loss `E[α log π − min Q]`.
    pub actor_loss: f32,
    /// α after the step.
    pub alpha: f32,
    /// Entropy estimate `−E[log π]` of the actor step's samples.
    pub entropy: f32,
    /// Mean Q₁ of the replayed transitions.
    pub q_mean: f32,
}

impl SacStats {
    fn add(&mut self, o: &SacStats) {
        self.critic_loss += o.critic_loss;
        self.actor_loss += o.actor_loss;
        self.alpha += o.alpha;
        self.entropy += o.entropy;
        self.q_mean += o.q_mean;
    }

    fn scale(&mut self, s: f32) {
        for x in [&mut self.critic_loss, &mut self.actor_loss, &mut self.alpha, &mut self.entropy, &mut self.q_mean] {
            *x *= s;
        }
    }
}

/// `target ← (1 − τ) target + τ source`, element-wise.
///
/// # Panics
/// If the lengths differ.
pub fn polyak_update(target: &mut [f32], source: &[f32], tau: f32) {
    assert_eq!(target.len(), source.len(), "polyak_update: equal lengths");
    for (t, &s) in target.iter_mut().zip(source) {
        *t += tau * (s - *t);
    }
}

/// Deterministic actions `tanh μ(o)` of `actor` (an SAC actor, head `[μ, ℓ]`) for `n` rows of
/// `obs`, written to `out` (`[n, act_dim]`); `ws` must hold `n` rows.
pub fn deterministic_actions(actor: &Mlp, obs: &[f32], n: usize, ws: &mut MlpWorkspace, out: &mut [f32]) {
    let hw = actor.spec.output_dim();
    let ad = hw / 2;
    let head = actor.forward(obs, n, ws);
    for r in 0..n {
        squash::mean_action_row(&head[r * hw..r * hw + ad], &mut out[r * ad..(r + 1) * ad]);
    }
}

/// SAC state: actor, twin critics and their targets, log α, optimisers, replay buffer and all
/// workspaces.
#[derive(Debug, Clone)]
pub struct Sac {
    /// Hyperparameters.
    pub cfg: SacConfig,
    /// Actor: policy observation → `[μ, ℓ]` (2·act_dim).
    pub actor: Mlp,
    /// First critic: `[critic_obs, action]` → Q.
    pub q1: Mlp,
    /// Second critic.
    pub q2: Mlp,
    /// Polyak-averaged copy of `q1`.
    pub q1_target: Mlp,
    /// Polyak-averaged copy of `q2`.
    pub q2_target: Mlp,
    /// log α (α = exp of it).
    pub log_alpha: f32,
    /// Target entropy H̄ of the α update.
    pub target_entropy: f32,
    /// Transitions.
    pub replay: ReplayBuffer,
    /// Sampling RNG (action noise, warm-up actions, minibatches).
    pub rng: Rng,
    /// Gradient steps taken.
    pub updates: u64,
    num_envs: usize,
    obs_dim: usize,
    critic_obs_dim: usize,
    act_dim: usize,
    adam_actor: Adam,
    adam_q1: Adam,
    adam_q2: Adam,
    adam_alpha: Adam,
    ws_act: MlpWorkspace,
    ws_actor: MlpWorkspace,
    ws_q1: MlpWorkspace,
    ws_q2: MlpWorkspace,
    ws_target: MlpWorkspace,
    batch: ReplayBatch,
    idx: Vec<usize>,
    /// `[rows, critic_obs_dim + act_dim]` critic input.
    q_in: Vec<f32>,
    /// Noise, `[max(batch, num_envs), act_dim]`.
    eps: Vec<f32>,
    head: Vec<f32>,
    act_b: Vec<f32>,
    logp: Vec<f32>,
    y: Vec<f32>,
    q1v: Vec<f32>,
    q2v: Vec<f32>,
    d_q1: Vec<f32>,
    d_q2: Vec<f32>,
    d_qin1: Vec<f32>,
    d_qin2: Vec<f32>,
    d_action: Vec<f32>,
    d_head: Vec<f32>,
    grad_actor: Vec<f32>,
    grad_q1: Vec<f32>,
    grad_q2: Vec<f32>,
    grad_scratch: Vec<f32>,
}

impl Sac {
    /// SAC for environments of `spec` with fresh networks seeded by `seed`.
    pub fn new(spec: &EnvSpec, cfg: SacConfig, seed: u64) -> Result<Self> {
        cfg.validate()?;
        if spec.num_envs == 0 || spec.obs_dim == 0 || spec.critic_obs_dim == 0 || spec.act_dim == 0 {
            return Err(Error::Config { field: "env spec", msg: format!("SAC needs nonzero sizes, got {spec:?}") });
        }
        let (n, od, cd, ad) = (spec.num_envs, spec.obs_dim, spec.critic_obs_dim, spec.act_dim);
        let mut rng = Rng::new(seed);
        let actor = Mlp::new(MlpSpec::new(od, &cfg.actor_hidden, 2 * ad, cfg.activation), &mut rng);
        let qspec = MlpSpec::new(cd + ad, &cfg.critic_hidden, 1, cfg.activation);
        let q1 = Mlp::new(qspec.clone(), &mut rng);
        let q2 = Mlp::new(qspec, &mut rng);
        let b = cfg.batch_size;
        let w = cd + ad;
        let rows = b.max(n);
        Ok(Sac {
            log_alpha: cfg.init_alpha.ln(),
            target_entropy: cfg.target_entropy_for(ad),
            replay: ReplayBuffer::new(cfg.buffer_size, od, cd, ad),
            rng,
            updates: 0,
            num_envs: n,
            obs_dim: od,
            critic_obs_dim: cd,
            act_dim: ad,
            adam_actor: Adam::new(actor.params.len()),
            adam_q1: Adam::new(q1.params.len()),
            adam_q2: Adam::new(q2.params.len()),
            adam_alpha: Adam::new(1),
            ws_act: actor.workspace(n),
            ws_actor: actor.workspace(b),
            ws_q1: q1.workspace(b),
            ws_q2: q2.workspace(b),
            ws_target: q1.workspace(b),
            batch: ReplayBatch::new(b, od, cd, ad),
            idx: vec![0; b],
            q_in: vec![0.0; b * w],
            eps: vec![0.0; rows * ad],
            head: vec![0.0; b * 2 * ad],
            act_b: vec![0.0; b * ad],
            logp: vec![0.0; rows],
            y: vec![0.0; b],
            q1v: vec![0.0; b],
            q2v: vec![0.0; b],
            d_q1: vec![0.0; b],
            d_q2: vec![0.0; b],
            d_qin1: vec![0.0; b * w],
            d_qin2: vec![0.0; b * w],
            d_action: vec![0.0; b * ad],
            d_head: vec![0.0; b * 2 * ad],
            grad_actor: vec![0.0; actor.params.len()],
            grad_q1: vec![0.0; q1.params.len()],
            grad_q2: vec![0.0; q2.params.len()],
            grad_scratch: vec![0.0; q1.params.len()],
            q1_target: q1.clone(),
            q2_target: q2.clone(),
            actor,
            q1,
            q2,
            cfg,
        })
    }

    /// α = exp(log α).
    pub fn alpha(&self) -> f32 {
        self.log_alpha.exp()
    }

    /// Action width.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// Policy observation width.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Critic observation width.
    pub fn critic_obs_dim(&self) -> usize {
        self.critic_obs_dim
    }

    /// Environments per step (rows of [`Sac::act`]).
    pub fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// Samples actions a ~ π(·|o) for the `num_envs` rows of `obs`, written to `actions`
    /// (`[num_envs, act_dim]`, in [−1, 1]).
    pub fn act(&mut self, obs: &[f32], actions: &mut [f32]) {
        let (n, ad) = (self.num_envs, self.act_dim);
        let head = self.actor.forward(obs, n, &mut self.ws_act);
        self.rng.fill_normal_f32(&mut self.eps[..n * ad]);
        for r in 0..n {
            self.logp[r] = squash::sample_row(&head[r * 2 * ad..(r + 1) * 2 * ad], &self.eps[r * ad..(r + 1) * ad], &mut actions[r * ad..(r + 1) * ad]);
        }
    }

    /// Deterministic actions `tanh μ(o)` for the `num_envs` rows of `obs`.
    pub fn act_deterministic(&mut self, obs: &[f32], actions: &mut [f32]) {
        deterministic_actions(&self.actor, obs, self.num_envs, &mut self.ws_act, actions);
    }

    /// Uniform random actions in [−1, 1] (the warm-up policy), `[num_envs, act_dim]`.
    pub fn random_actions(&mut self, actions: &mut [f32]) {
        for a in &mut actions[..self.num_envs * self.act_dim] {
            *a = self.rng.uniform_range(-1.0, 1.0) as f32;
        }
    }

    /// Stores the transitions of one vector step: `obs`, `critic_obs` and `actions` from before
    /// it, `out` as the step left it (auto-reset semantics of [`crate::env`]).
    ///
    /// The next observation of an environment whose episode went on is its row of `out`; of
    /// one that ended, the final state's: `final_critic_obs` for the critic and, for the policy,
    /// the row of `final_obs` (`[num_envs, obs_dim]`, only rows of ended episodes are read) when
    /// given, else as [`SacConfig::final_obs`] says. A termination is stored as terminal (no
    /// bootstrap), a time-out is not.
    ///
    /// # Errors
    /// [`Error::Shape`] on a slice of the wrong length; [`Error::Config`] when a time-out must
    /// take its policy observation from `final_critic_obs` but the widths differ.
    pub fn store_step(&mut self, obs: &[f32], critic_obs: &[f32], actions: &[f32], out: &StepBuffers, final_obs: Option<&[f32]>) -> Result<()> {
        let (n, od, cd, ad) = (self.num_envs, self.obs_dim, self.critic_obs_dim, self.act_dim);
        let shape = |what: &str, expected: usize, got: usize| if expected == got { Ok(()) } else { Err(Error::Shape { what: what.into(), expected, got }) };
        shape("obs", n * od, obs.len())?;
        shape("critic_obs", n * cd, critic_obs.len())?;
        shape("actions", n * ad, actions.len())?;
        shape("out.obs", n * od, out.obs.len())?;
        shape("out.critic_obs", n * cd, out.critic_obs.len())?;
        shape("out.final_critic_obs", n * cd, out.final_critic_obs.len())?;
        if let Some(f) = final_obs {
            shape("final_obs", n * od, f.len())?;
        }
        for i in 0..n {
            let (term, done) = (out.terminated[i], out.done(i));
            let row = |w: usize| i * w..(i + 1) * w;
            let (next_obs, next_cobs) = if !done {
                (&out.obs[row(od)], &out.critic_obs[row(cd)])
            } else {
                let fc = &out.final_critic_obs[row(cd)];
                let fo: &[f32] = match (final_obs, self.cfg.final_obs) {
                    (Some(f), _) => &f[row(od)],
                    // The value after a termination is never used: any finite row will do.
                    (None, _) if term => &out.obs[row(od)],
                    (None, FinalObs::Drop) => continue,
                    (None, FinalObs::CriticObs) if od == cd => fc,
                    (None, FinalObs::CriticObs) => {
                        return Err(Error::Config {
                            field: "final_obs",
                            msg: format!("critic_obs stands for the final policy observation of a time-out, but obs_dim {od} != critic_obs_dim {cd}: pass the final observations or use drop"),
                        })
                    }
                };
                (fo, fc)
            };
            self.replay.push(&obs[row(od)], &critic_obs[row(cd)], &actions[row(ad)], out.reward[i], next_obs, next_cobs, term);
        }
        Ok(())
    }

    /// Writes `[critic_obs, actions]` rows into `q_in`.
    fn fill_q_in(q_in: &mut [f32], critic_obs: &[f32], actions: &[f32], rows: usize, cd: usize, ad: usize) {
        let w = cd + ad;
        for r in 0..rows {
            q_in[r * w..r * w + cd].copy_from_slice(&critic_obs[r * cd..(r + 1) * cd]);
            q_in[r * w + cd..(r + 1) * w].copy_from_slice(&actions[r * ad..(r + 1) * ad]);
        }
    }

    /// TD targets `y` of the first `rows` rows of the gathered batch with next-action noise
    /// `self.eps`.
    fn targets(&mut self, rows: usize) {
        let (cd, ad) = (self.critic_obs_dim, self.act_dim);
        let (alpha, gamma) = (self.alpha(), self.cfg.gamma);
        let head = self.actor.forward(&self.batch.next_obs, rows, &mut self.ws_actor);
        for r in 0..rows {
            self.logp[r] = squash::sample_row(&head[r * 2 * ad..(r + 1) * 2 * ad], &self.eps[r * ad..(r + 1) * ad], &mut self.act_b[r * ad..(r + 1) * ad]);
        }
        Self::fill_q_in(&mut self.q_in, &self.batch.next_critic_obs, &self.act_b, rows, cd, ad);
        let q = self.q1_target.forward(&self.q_in, rows, &mut self.ws_target);
        self.y[..rows].copy_from_slice(&q[..rows]);
        let q = self.q2_target.forward(&self.q_in, rows, &mut self.ws_target);
        let b = &self.batch;
        for r in 0..rows {
            let soft = self.y[r].min(q[r]) - alpha * self.logp[r];
            self.y[r] = if b.not_terminal[r] > 0.0 { b.rewards[r] + gamma * soft } else { b.rewards[r] };
        }
    }

    /// One Adam step of a critic towards `y` on `q_in`; returns the loss before the step and
    /// the mean prediction.
    fn critic_step(q: &mut Mlp, ws: &mut MlpWorkspace, adam: &mut Adam, grad: &mut [f32], d: &mut [f32], q_in: &[f32], y: &[f32], rows: usize, lr: f32) -> (f32, f32) {
        let pred = q.forward(q_in, rows, ws);
        let (mut loss, mut mean) = (0.0f64, 0.0f64);
        let inv = 1.0 / rows as f32;
        for r in 0..rows {
            let e = pred[r] - y[r];
            loss += (e * e) as f64;
            mean += pred[r] as f64;
            d[r] = 2.0 * e * inv;
        }
        q.backward(q_in, rows, ws, &d[..rows], grad, None);
        adam.step(&mut q.params, grad, lr);
        ((loss / rows as f64) as f32, (mean / rows as f64) as f32)
    }

    /// Actor loss `mean(α log π − min(Q₁, Q₂))` over the first `rows` rows of the gathered
    /// batch with noise `self.eps`, its gradient in `self.grad_actor`; returns (loss, mean log π).
    fn actor_loss_grad(&mut self, rows: usize) -> (f32, f32) {
        let (cd, ad) = (self.critic_obs_dim, self.act_dim);
        let (w, hw) = (cd + ad, 2 * ad);
        let alpha = self.alpha();
        let head = self.actor.forward(&self.batch.obs, rows, &mut self.ws_actor);
        self.head[..rows * hw].copy_from_slice(&head[..rows * hw]);
        for r in 0..rows {
            self.logp[r] = squash::sample_row(&self.head[r * hw..(r + 1) * hw], &self.eps[r * ad..(r + 1) * ad], &mut self.act_b[r * ad..(r + 1) * ad]);
        }
        Self::fill_q_in(&mut self.q_in, &self.batch.critic_obs, &self.act_b, rows, cd, ad);
        let q = self.q1.forward(&self.q_in, rows, &mut self.ws_q1);
        self.q1v[..rows].copy_from_slice(&q[..rows]);
        let q = self.q2.forward(&self.q_in, rows, &mut self.ws_q2);
        self.q2v[..rows].copy_from_slice(&q[..rows]);
        let inv = 1.0 / rows as f32;
        let (mut loss, mut mean_logp) = (0.0f64, 0.0f64);
        for r in 0..rows {
            let first = self.q1v[r] <= self.q2v[r];
            let qmin = if first { self.q1v[r] } else { self.q2v[r] };
            loss += (alpha * self.logp[r] - qmin) as f64;
            mean_logp += self.logp[r] as f64;
            // ∂L/∂Q of the critic that gives the minimum; the other gets no gradient.
            self.d_q1[r] = if first { -inv } else { 0.0 };
            self.d_q2[r] = if first { 0.0 } else { -inv };
        }
        self.q1.backward(&self.q_in, rows, &mut self.ws_q1, &self.d_q1[..rows], &mut self.grad_scratch, Some(&mut self.d_qin1));
        self.q2.backward(&self.q_in, rows, &mut self.ws_q2, &self.d_q2[..rows], &mut self.grad_scratch, Some(&mut self.d_qin2));
        for r in 0..rows {
            for j in 0..ad {
                self.d_action[r * ad + j] = self.d_qin1[r * w + cd + j] + self.d_qin2[r * w + cd + j];
            }
            squash::backward_row(&self.head[r * hw..(r + 1) * hw], &self.eps[r * ad..(r + 1) * ad], &self.d_action[r * ad..(r + 1) * ad], alpha * inv, &mut self.d_head[r * hw..(r + 1) * hw]);
        }
        self.actor.backward(&self.batch.obs, rows, &mut self.ws_actor, &self.d_head[..rows * hw], &mut self.grad_actor, None);
        ((loss / rows as f64) as f32, (mean_logp / rows as f64) as f32)
    }

    /// One α step from the mean log π of fresh samples: the gradient of
    /// `−log α · (mean_logp + H̄)` with respect to log α is `−(mean_logp + H̄)`, so α falls when
    /// the entropy `−mean_logp` is above the target H̄ and rises when it is below. No-op unless
    /// `autotune`.
    pub fn update_alpha(&mut self, mean_logp: f32) {
        if self.cfg.autotune && mean_logp.is_finite() {
            let g = -(mean_logp + self.target_entropy);
            self.adam_alpha.step(std::slice::from_mut(&mut self.log_alpha), &[g], self.cfg.alpha_lr);
        }
    }

    /// One gradient step on a minibatch drawn from the replay buffer: critics, actor, α, and
    /// (every `target_update_interval` steps) the targets.
    ///
    /// # Panics
    /// If the replay buffer is empty.
    pub fn update(&mut self) -> SacStats {
        let b = self.cfg.batch_size;
        let (cd, ad) = (self.critic_obs_dim, self.act_dim);
        self.replay.sample(&mut self.rng, &mut self.idx, &mut self.batch);
        self.rng.fill_normal_f32(&mut self.eps[..b * ad]);
        self.targets(b);
        Self::fill_q_in(&mut self.q_in, &self.batch.critic_obs, &self.batch.actions, b, cd, ad);
        let lr = self.cfg.critic_lr;
        let (l1, q_mean) = Self::critic_step(&mut self.q1, &mut self.ws_q1, &mut self.adam_q1, &mut self.grad_q1, &mut self.d_q1, &self.q_in, &self.y, b, lr);
        let (l2, _) = Self::critic_step(&mut self.q2, &mut self.ws_q2, &mut self.adam_q2, &mut self.grad_q2, &mut self.d_q2, &self.q_in, &self.y, b, lr);
        self.rng.fill_normal_f32(&mut self.eps[..b * ad]);
        let (actor_loss, mean_logp) = self.actor_loss_grad(b);
        self.adam_actor.step(&mut self.actor.params, &self.grad_actor, self.cfg.actor_lr);
        self.update_alpha(mean_logp);
        self.updates += 1;
        if self.updates.is_multiple_of(self.cfg.target_update_interval as u64) {
            polyak_update(&mut self.q1_target.params, &self.q1.params, self.cfg.tau);
            polyak_update(&mut self.q2_target.params, &self.q2.params, self.cfg.tau);
        }
        SacStats { critic_loss: 0.5 * (l1 + l2), actor_loss, alpha: self.alpha(), entropy: -mean_logp, q_mean }
    }

    /// `n` updates; their mean diagnostics (all zero for `n` = 0).
    pub fn update_n(&mut self, n: usize) -> SacStats {
        let mut s = SacStats::default();
        for _ in 0..n {
            s.add(&self.update());
        }
        if n > 0 {
            s.scale(1.0 / n as f32);
        }
        s
    }

    /// Copies `rows` rows of inputs into the minibatch buffers after checking their lengths.
    fn load_batch(&mut self, obs: &[f32], critic_obs: &[f32], eps: &[f32], rows: usize) -> Result<()> {
        let (od, cd, ad) = (self.obs_dim, self.critic_obs_dim, self.act_dim);
        if rows == 0 || rows > self.cfg.batch_size {
            return Err(Error::Shape { what: "rows (at most batch_size)".into(), expected: self.cfg.batch_size, got: rows });
        }
        for (what, len, w) in [("obs", obs.len(), od), ("critic_obs", critic_obs.len(), cd), ("eps", eps.len(), ad)] {
            if len != rows * w {
                return Err(Error::Shape { what: what.into(), expected: rows * w, got: len });
            }
        }
        self.batch.obs[..rows * od].copy_from_slice(obs);
        self.batch.critic_obs[..rows * cd].copy_from_slice(critic_obs);
        self.eps[..rows * ad].copy_from_slice(eps);
        Ok(())
    }

    /// The actor loss `mean(α log π(a|o) − min(Q₁, Q₂)(s, a))`, a = tanh(μ + σ ε), for given
    /// rows of `obs`, `critic_obs` and noise `eps` (`rows` ≤ batch_size), and its gradient with
    /// respect to `actor.params` (what [`Sac::update`] steps along). Nothing is updated; for
    /// checks and diagnostics.
    ///
    /// # Errors
    /// [`Error::Shape`] if a slice does not hold `rows` rows or `rows` exceeds the batch size.
    pub fn actor_loss(&mut self, obs: &[f32], critic_obs: &[f32], eps: &[f32], rows: usize) -> Result<(f32, &[f32])> {
        self.load_batch(obs, critic_obs, eps, rows)?;
        let (loss, _) = self.actor_loss_grad(rows);
        Ok((loss, &self.grad_actor))
    }

    /// TD targets `r + γ (1 − terminal) (min Q'ᵢ(s', a') − α log π(a'|o'))` of replay slots
    /// `idx` (at most batch_size) with next-action noise `eps` (`[idx.len(), act_dim]`).
    ///
    /// # Errors
    /// [`Error::Shape`] on sizes that do not fit.
    pub fn td_targets(&mut self, idx: &[usize], eps: &[f32]) -> Result<Vec<f32>> {
        let (rows, ad) = (idx.len(), self.act_dim);
        if rows == 0 || rows > self.cfg.batch_size || idx.iter().any(|&k| k >= self.replay.len()) {
            return Err(Error::Shape { what: "replay slots (at most batch_size, each below len)".into(), expected: self.replay.len(), got: rows });
        }
        if eps.len() != rows * ad {
            return Err(Error::Shape { what: "eps".into(), expected: rows * ad, got: eps.len() });
        }
        self.replay.gather(idx, &mut self.batch);
        self.eps[..rows * ad].copy_from_slice(eps);
        self.targets(rows);
        Ok(self.y[..rows].to_vec())
    }

    /// Writes networks, targets, log α, optimiser state and the update count under `prefix`
    /// (the replay buffer is not saved).
    pub fn to_tensors(&self, prefix: &str, out: &mut TensorMap) {
        for (name, m) in self.nets() {
            out.insert(format!("{prefix}{name}.params"), Tensor::f32(vec![m.params.len()], m.params.clone()));
        }
        out.insert(format!("{prefix}log_alpha"), Tensor::f32(vec![1], vec![self.log_alpha]));
        out.insert(format!("{prefix}updates"), Tensor::f64(vec![1], vec![self.updates as f64]));
        for (name, a) in [("adam.actor", &self.adam_actor), ("adam.q1", &self.adam_q1), ("adam.q2", &self.adam_q2), ("adam.alpha", &self.adam_alpha)] {
            out.insert(format!("{prefix}{name}.m"), Tensor::f32(vec![a.m.len()], a.m.clone()));
            out.insert(format!("{prefix}{name}.v"), Tensor::f32(vec![a.v.len()], a.v.clone()));
            out.insert(format!("{prefix}{name}.t"), Tensor::f64(vec![1], vec![a.t as f64]));
        }
    }

    fn nets(&self) -> [(&'static str, &Mlp); 5] {
        [("actor", &self.actor), ("q1", &self.q1), ("q2", &self.q2), ("q1_target", &self.q1_target), ("q2_target", &self.q2_target)]
    }

    /// Restores what [`Sac::to_tensors`] wrote into networks of the same shapes.
    ///
    /// # Errors
    /// [`Error::Tensor`] or [`Error::Shape`] naming a missing, misshapen or non-finite tensor.
    pub fn load_tensors(&mut self, prefix: &str, t: &TensorMap) -> Result<()> {
        for (name, m) in [("actor", &mut self.actor), ("q1", &mut self.q1), ("q2", &mut self.q2), ("q1_target", &mut self.q1_target), ("q2_target", &mut self.q2_target)] {
            m.params = take_f32(t, &format!("{prefix}{name}.params"), m.params.len())?;
        }
        self.log_alpha = take_f32(t, &format!("{prefix}log_alpha"), 1)?[0];
        self.updates = crate::checkpoint::take_f64(t, &format!("{prefix}updates"), 1)?[0] as u64;
        for (name, a) in [("adam.actor", &mut self.adam_actor), ("adam.q1", &mut self.adam_q1), ("adam.q2", &mut self.adam_q2), ("adam.alpha", &mut self.adam_alpha)] {
            a.m = take_f32(t, &format!("{prefix}{name}.m"), a.m.len())?;
            a.v = take_f32(t, &format!("{prefix}{name}.v"), a.v.len())?;
            a.t = crate::checkpoint::take_f64(t, &format!("{prefix}{name}.t"), 1)?[0] as u64;
        }
        Ok(())
    }
}
