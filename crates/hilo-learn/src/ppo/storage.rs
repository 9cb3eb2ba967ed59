//! Rollout storage, step-major `[T, N, …]`, preallocated once.

/// One rollout of `T` steps of `N` environments.
#[derive(Debug, Clone)]
pub struct RolloutStorage {
    /// Steps T.
    pub num_steps: usize,
    /// Environments N.
    pub num_envs: usize,
    /// Policy observation width.
    pub obs_dim: usize,
    /// Critic observation width.
    pub critic_obs_dim: usize,
    /// Action width.
    pub act_dim: usize,
    /// Policy observations `[T, N, obs_dim]`.
    pub obs: Vec<f32>,
    /// Critic observations `[T, N, critic_obs_dim]`.
    pub critic_obs: Vec<f32>,
    /// Sampled actions `[T, N, act_dim]`.
    pub actions: Vec<f32>,
    /// Action means `[T, N, act_dim]`.
    pub mu: Vec<f32>,
    /// Log-probabilities of the actions `[T, N]`.
    pub logp: Vec<f32>,
    /// Values `[T, N]`.
    pub values: Vec<f32>,
    /// Rewards, time-outs bootstrapped `[T, N]`.
    pub rewards: Vec<f32>,
    /// Episode ended after this step `[T, N]`.
    pub dones: Vec<bool>,
    /// Advantages `[T, N]` (after `compute_returns`).
    pub advantages: Vec<f32>,
    /// Return targets `[T, N]` (after `compute_returns`).
    pub returns: Vec<f32>,
    /// The log-std of the rollout policy `[act_dim]`.
    pub log_std: Vec<f32>,
    /// Steps stored so far.
    pub step: usize,
}

impl RolloutStorage {
    /// Zeroed storage.
    pub fn new(num_steps: usize, num_envs: usize, obs_dim: usize, critic_obs_dim: usize, act_dim: usize) -> Self {
        let b = num_steps * num_envs;
        RolloutStorage {
            num_steps,
            num_envs,
            obs_dim,
            critic_obs_dim,
            act_dim,
            obs: vec![0.0; b * obs_dim],
            critic_obs: vec![0.0; b * critic_obs_dim],
            actions: vec![0.0; b * act_dim],
            mu: vec![0.0; b * act_dim],
            logp: vec![0.0; b],
            values: vec![0.0; b],
            rewards: vec![0.0; b],
            dones: vec![false; b],
            advantages: vec![0.0; b],
            returns: vec![0.0; b],
            log_std: vec![0.0; act_dim],
            step: 0,
        }
    }

    /// Transitions per rollout, T·N.
    pub fn batch_size(&self) -> usize {
        self.num_steps * self.num_envs
    }
}
