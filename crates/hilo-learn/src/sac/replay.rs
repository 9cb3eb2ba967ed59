//! A ring replay buffer, preallocated at its full capacity: pushing and sampling allocate
//! nothing. When full, the oldest transition is overwritten.

use crate::rng::Rng;

/// Transitions `(o, s, a, r, o', s', terminal)`: policy observation `o`, critic observation `s`,
/// action, reward, the next observations and whether the next state is terminal (its value 0).
#[derive(Debug, Clone)]
pub struct ReplayBuffer {
    capacity: usize,
    len: usize,
    /// Slot the next push writes.
    pos: usize,
    obs_dim: usize,
    critic_obs_dim: usize,
    act_dim: usize,
    obs: Vec<f32>,
    critic_obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    next_obs: Vec<f32>,
    next_critic_obs: Vec<f32>,
    terminal: Vec<bool>,
}

/// One sampled minibatch, row-major with one row per transition (buffers sized once).
#[derive(Debug, Clone)]
pub struct ReplayBatch {
    /// Rows in the batch.
    pub size: usize,
    /// Policy observations, `[size, obs_dim]`.
    pub obs: Vec<f32>,
    /// Critic observations, `[size, critic_obs_dim]`.
    pub critic_obs: Vec<f32>,
    /// Actions, `[size, act_dim]`.
    pub actions: Vec<f32>,
    /// Rewards, `[size]`.
    pub rewards: Vec<f32>,
    /// Next policy observations, `[size, obs_dim]`.
    pub next_obs: Vec<f32>,
    /// Next critic observations, `[size, critic_obs_dim]`.
    pub next_critic_obs: Vec<f32>,
    /// 0 where the next state is terminal, else 1, `[size]`.
    pub not_terminal: Vec<f32>,
}

impl ReplayBatch {
    /// Buffers for `size` rows of the given widths.
    pub fn new(size: usize, obs_dim: usize, critic_obs_dim: usize, act_dim: usize) -> Self {
        ReplayBatch {
            size,
            obs: vec![0.0; size * obs_dim],
            critic_obs: vec![0.0; size * critic_obs_dim],
            actions: vec![0.0; size * act_dim],
            rewards: vec![0.0; size],
            next_obs: vec![0.0; size * obs_dim],
            next_critic_obs: vec![0.0; size * critic_obs_dim],
            not_terminal: vec![0.0; size],
        }
    }
}

impl ReplayBuffer {
    /// An empty buffer of `capacity` transitions (at least 1) with every array allocated now.
    pub fn new(capacity: usize, obs_dim: usize, critic_obs_dim: usize, act_dim: usize) -> Self {
        let c = capacity.max(1);
        ReplayBuffer {
            capacity: c,
            len: 0,
            pos: 0,
            obs_dim,
            critic_obs_dim,
            act_dim,
            obs: vec![0.0; c * obs_dim],
            critic_obs: vec![0.0; c * critic_obs_dim],
            actions: vec![0.0; c * act_dim],
            rewards: vec![0.0; c],
            next_obs: vec![0.0; c * obs_dim],
            next_critic_obs: vec![0.0; c * critic_obs_dim],
            terminal: vec![false; c],
        }
    }

    /// Maximum number of transitions held.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Transitions held (at most the capacity).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no transition is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The slot the next [`ReplayBuffer::push`] writes (the oldest transition once full).
    pub fn position(&self) -> usize {
        self.pos
    }

    /// Forgets every transition (the memory stays allocated).
    pub fn clear(&mut self) {
        self.len = 0;
        self.pos = 0;
    }

    /// Stores one transition in the next slot, overwriting the oldest when full.
    ///
    /// # Panics
    /// If a slice has the wrong length.
    pub fn push(&mut self, obs: &[f32], critic_obs: &[f32], action: &[f32], reward: f32, next_obs: &[f32], next_critic_obs: &[f32], terminal: bool) {
        let (od, cd, ad, k) = (self.obs_dim, self.critic_obs_dim, self.act_dim, self.pos);
        self.obs[k * od..(k + 1) * od].copy_from_slice(obs);
        self.critic_obs[k * cd..(k + 1) * cd].copy_from_slice(critic_obs);
        self.actions[k * ad..(k + 1) * ad].copy_from_slice(action);
        self.rewards[k] = reward;
        self.next_obs[k * od..(k + 1) * od].copy_from_slice(next_obs);
        self.next_critic_obs[k * cd..(k + 1) * cd].copy_from_slice(next_critic_obs);
        self.terminal[k] = terminal;
        self.pos = (k + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// Policy observation of slot `k`.
    pub fn obs(&self, k: usize) -> &[f32] {
        &self.obs[k * self.obs_dim..(k + 1) * self.obs_dim]
    }

    /// Critic observation of slot `k`.
    pub fn critic_obs(&self, k: usize) -> &[f32] {
        &self.critic_obs[k * self.critic_obs_dim..(k + 1) * self.critic_obs_dim]
    }

    /// Action of slot `k`.
    pub fn action(&self, k: usize) -> &[f32] {
        &self.actions[k * self.act_dim..(k + 1) * self.act_dim]
    }

    /// Reward of slot `k`.
    pub fn reward(&self, k: usize) -> f32 {
        self.rewards[k]
    }

    /// Next policy observation of slot `k`.
    pub fn next_obs(&self, k: usize) -> &[f32] {
        &self.next_obs[k * self.obs_dim..(k + 1) * self.obs_dim]
    }

    /// Next critic observation of slot `k`.
    pub fn next_critic_obs(&self, k: usize) -> &[f32] {
        &self.next_critic_obs[k * self.critic_obs_dim..(k + 1) * self.critic_obs_dim]
    }

    /// Whether the next state of slot `k` is terminal.
    pub fn terminal(&self, k: usize) -> bool {
        self.terminal[k]
    }

    /// Copies the transitions of slots `idx` into the first `idx.len()` rows of `batch`.
    ///
    /// # Panics
    /// If `batch` has fewer rows or a slot is not below [`ReplayBuffer::len`].
    pub fn gather(&self, idx: &[usize], batch: &mut ReplayBatch) {
        let (od, cd, ad) = (self.obs_dim, self.critic_obs_dim, self.act_dim);
        assert!(idx.len() <= batch.size, "batch holds {} rows, {} asked", batch.size, idx.len());
        for (r, &k) in idx.iter().enumerate() {
            assert!(k < self.len, "slot {k} is empty (len {})", self.len);
            batch.obs[r * od..(r + 1) * od].copy_from_slice(self.obs(k));
            batch.critic_obs[r * cd..(r + 1) * cd].copy_from_slice(self.critic_obs(k));
            batch.actions[r * ad..(r + 1) * ad].copy_from_slice(self.action(k));
            batch.rewards[r] = self.rewards[k];
            batch.next_obs[r * od..(r + 1) * od].copy_from_slice(self.next_obs(k));
            batch.next_critic_obs[r * cd..(r + 1) * cd].copy_from_slice(self.next_critic_obs(k));
            batch.not_terminal[r] = if self.terminal[k] { 0.0 } else { 1.0 };
        }
    }

    /// Fills every row of `batch` with a transition drawn uniformly with replacement; the drawn
    /// slots are written to `idx` (`batch.size` long).
    ///
    /// # Panics
    /// If the buffer is empty or `idx` is shorter than the batch.
    pub fn sample(&self, rng: &mut Rng, idx: &mut [usize], batch: &mut ReplayBatch) {
        assert!(self.len > 0, "sampling an empty replay buffer");
        let idx = &mut idx[..batch.size];
        for k in idx.iter_mut() {
            *k = rng.below(self.len);
        }
        self.gather(idx, batch);
    }
}
