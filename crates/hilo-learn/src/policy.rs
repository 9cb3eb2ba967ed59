//! Actor-critic: an MLP actor giving the mean of a diagonal Gaussian with a learned,
//! state-independent log standard deviation, and an MLP critic (rsl_rl `ActorCritic`).

use crate::checkpoint::{take_f32, Tensor, TensorMap};
use crate::error::Result;
use crate::nn::{Activation, Mlp, MlpSpec, MlpWorkspace};
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// Network shapes of the actor-critic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActorCriticConfig {
    /// Hidden widths of the actor.
    pub actor_hidden: Vec<usize>,
    /// Hidden widths of the critic.
    pub critic_hidden: Vec<usize>,
    /// Hidden activation of both.
    pub activation: Activation,
    /// Initial action standard deviation (rsl_rl `init_noise_std`; CAJun 0.5, legged_gym 1.0).
    pub init_noise_std: f32,
    /// Factor on the initial actor output layer (1 = PyTorch default init).
    pub actor_output_scale: f32,
}

impl Default for ActorCriticConfig {
    fn default() -> Self {
        ActorCriticConfig {
            actor_hidden: vec![512, 256, 128],
            critic_hidden: vec![512, 256, 128],
            activation: Activation::Elu,
            init_noise_std: 1.0,
            actor_output_scale: 1.0,
        }
    }
}

/// Actor MLP, log-std vector and critic MLP.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorCritic {
    /// Maps policy observations to action means.
    pub actor: Mlp,
    /// Critic: maps critic observations to one value.
    pub critic: Mlp,
    /// Log standard deviation per action component.
    pub log_std: Vec<f32>,
}

impl ActorCritic {
    /// Fresh networks for the given observation and action sizes.
    pub fn new(cfg: &ActorCriticConfig, obs_dim: usize, critic_obs_dim: usize, act_dim: usize, rng: &mut Rng) -> Self {
        let mut actor = Mlp::new(MlpSpec::new(obs_dim, &cfg.actor_hidden, act_dim, cfg.activation), rng);
        actor.scale_output_layer(cfg.actor_output_scale);
        let critic = Mlp::new(MlpSpec::new(critic_obs_dim, &cfg.critic_hidden, 1, cfg.activation), rng);
        ActorCritic { actor, critic, log_std: vec![cfg.init_noise_std.ln(); act_dim] }
    }

    /// Action dimension.
    pub fn act_dim(&self) -> usize {
        self.log_std.len()
    }

    /// Writes `actor.params`, `actor.log_std`, `critic.params` under `prefix`.
    pub fn to_tensors(&self, prefix: &str, out: &mut TensorMap) {
        out.insert(format!("{prefix}actor.params"), Tensor::f32(vec![self.actor.params.len()], self.actor.params.clone()));
        out.insert(format!("{prefix}actor.log_std"), Tensor::f32(vec![self.log_std.len()], self.log_std.clone()));
        out.insert(format!("{prefix}critic.params"), Tensor::f32(vec![self.critic.params.len()], self.critic.params.clone()));
    }

    /// Reads tensors written by [`ActorCritic::to_tensors`] into networks of the same shape.
    pub fn load_tensors(&mut self, prefix: &str, t: &TensorMap) -> Result<()> {
        self.actor.params = take_f32(t, &format!("{prefix}actor.params"), self.actor.params.len())?;
        self.log_std = take_f32(t, &format!("{prefix}actor.log_std"), self.log_std.len())?;
        self.critic.params = take_f32(t, &format!("{prefix}critic.params"), self.critic.params.len())?;
        Ok(())
    }
}

/// Batched deterministic inference (action means) without any training bookkeeping.
///
/// Made by [`PolicyInference::new`] it runs on the calling thread and **allocates nothing** per
/// call (all buffers, the gemm packing buffer included, are sized here; tested with a counting
/// allocator in `tests/alloc.rs`). To run one batch over cores, either give each thread its own
/// `PolicyInference` over a slice of the environments, or use [`PolicyInference::parallel`]
/// (rayon's scheduler may then allocate internally).
#[derive(Debug, Clone)]
pub struct PolicyInference {
    ws: MlpWorkspace,
}

impl PolicyInference {
    /// Buffers for up to `capacity` observation rows; single-threaded and allocation-free.
    pub fn new(ac: &ActorCritic, capacity: usize) -> Self {
        PolicyInference { ws: ac.actor.workspace(capacity).sequential() }
    }

    /// Like [`PolicyInference::new`], but large batches are split over rayon's threads.
    pub fn parallel(ac: &ActorCritic, capacity: usize) -> Self {
        PolicyInference { ws: ac.actor.workspace(capacity) }
    }

    /// Action means for `batch` rows of `obs` (`[batch, obs_dim]`), `[batch, act_dim]`.
    pub fn act<'a>(&'a mut self, ac: &ActorCritic, obs: &[f32], batch: usize) -> &'a [f32] {
        ac.actor.forward(obs, batch, &mut self.ws)
    }
}
