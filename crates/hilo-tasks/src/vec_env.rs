//! [`TaskVecEnv`]: any [`Task`] as a parallel hilo-learn [`VecEnv`] (rayon over environments,
//! allocation-free step).
//!
//! Auto-reset follows hilo-learn's contract: after `step`, an environment whose episode ended
//! holds the first observation of its next episode in `obs`/`critic_obs`, its last critic
//! observation in `final_critic_obs`, and the rewards, terms and metrics of the step that ended
//! it. A step whose simulation diverged ends the episode as terminated with zero reward terms
//! and is counted in [`TaskVecEnv::diverged`]. Curriculum levels move on every episode end
//! through [`Task::next_level`].

use crate::core::EnvCore;
use crate::error::TaskError;
use crate::task::{EpisodeEnd, RewardSink, Task};
use hilo_learn::checkpoint::TensorMap;
use hilo_learn::env::{EnvSpec, StepBuffers, VecEnv};
use hilo_learn::rng::Rng;
use rayon::prelude::*;
use std::sync::Arc;

/// One environment: its core, task state and output rows.
#[derive(Debug, Clone)]
pub struct Slot<T: Task> {
    /// Robot, world and controller.
    pub core: EnvCore,
    /// Task state.
    pub state: T::State,
    /// Curriculum level of the running episode.
    pub level: usize,
    /// Policy steps of the running episode.
    pub steps: usize,
    /// Episodes ended by a divergence.
    pub diverged: u64,
    /// The last divergence: curriculum level, policy step of its episode, and the error.
    pub last_divergence: Option<(usize, usize, String)>,
    /// How the last step ended the episode, if it did.
    pub end: Option<EpisodeEnd>,
    rng: Rng,
    names: Vec<&'static str>,
    obs: Vec<f32>,
    critic: Vec<f32>,
    final_critic: Vec<f32>,
    final_obs: Vec<f32>,
    terms: Vec<f32>,
    metrics: Vec<f32>,
}

impl<T: Task> Slot<T> {
    /// Environment `index` of `task` with RNG stream `seed`, reset at its initial level.
    pub fn new(task: &T, index: usize, seed: u64) -> Result<Self, TaskError> {
        let mut core = EnvCore::new(task.core_config(), task.terrain(index)?, task.controller_config())?;
        core.set_snapshot(task.uses_snapshot());
        let os = task.obs_spec();
        let mut rng = Rng::new(seed);
        let level = task.initial_level(index, &mut rng).min(task.num_levels().saturating_sub(1));
        let mut s = Slot {
            core,
            state: task.new_state(index),
            level,
            steps: 0,
            diverged: 0,
            last_divergence: None,
            end: None,
            rng,
            names: Vec::new(),
            obs: vec![0.0; os.policy_dim()],
            critic: vec![0.0; os.critic_dim()],
            final_critic: vec![0.0; os.critic_dim()],
            final_obs: vec![0.0; os.policy_dim()],
            terms: Vec::new(),
            metrics: vec![0.0; task.metric_names().len()],
        };
        s.reset(task)?;
        task.rewards(&s.core, &s.state, &mut RewardSink::recording(&mut s.names));
        s.terms = vec![0.0; s.names.len()];
        Ok(s)
    }

    /// Policy observation of the current state.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }

    /// Policy observation that ended the last episode (set when a step of
    /// [`Slot::step_auto_reset`] ends one, before the reset).
    pub fn final_obs(&self) -> &[f32] {
        &self.final_obs
    }

    /// Reward terms of the last step (weighted, scaled).
    pub fn terms(&self) -> &[f32] {
        &self.terms
    }

    /// Metrics of the last step.
    pub fn metrics(&self) -> &[f32] {
        &self.metrics
    }

    /// Starts a new episode at the slot's level, drawing from its RNG stream.
    pub fn reset(&mut self, task: &T) -> Result<(), TaskError> {
        task.reset(&mut self.core, &mut self.state, &mut self.rng, self.level)?;
        self.steps = 0;
        task.observe(&self.core, &self.state, &mut self.rng, &mut self.obs, &mut self.critic);
        Ok(())
    }

    /// Restarts the RNG stream with `seed` and resets.
    pub fn reset_with(&mut self, task: &T, seed: u64) -> Result<(), TaskError> {
        self.rng = Rng::new(seed);
        self.reset(task)
    }

    /// One policy step without auto-reset; sets [`Slot::end`].
    pub fn step(&mut self, task: &T, action: &[f32]) {
        self.steps += 1;
        self.end = match task.step(&mut self.core, &mut self.state, action, &mut self.rng) {
            Err(e) => {
                self.diverged += 1;
                self.last_divergence = Some((self.level, self.steps, e.to_string()));
                self.terms.fill(0.0);
                self.metrics.fill(0.0);
                Some(EpisodeEnd::Terminated("diverged"))
            }
            Ok(()) => {
                task.rewards(&self.core, &self.state, &mut RewardSink::writing(&mut self.names, &mut self.terms, task.reward_scale()));
                task.metrics(&self.core, &self.state, &mut self.metrics);
                if let Some(r) = task.terminated(&self.core, &self.state) {
                    Some(EpisodeEnd::Terminated(r))
                } else if task.truncated(&self.core, &self.state) || self.steps >= task.max_episode_steps() {
                    Some(EpisodeEnd::Truncated)
                } else {
                    None
                }
            }
        };
        if self.end != Some(EpisodeEnd::Terminated("diverged")) {
            task.observe(&self.core, &self.state, &mut self.rng, &mut self.obs, &mut self.critic);
        }
    }

    /// [`Slot::step`], then on an episode end: keep the final critic observation, move the
    /// curriculum level, reset. A reset that fails (a broken world) is retried from the
    /// standing pose at level 0.
    pub fn step_auto_reset(&mut self, task: &T, action: &[f32]) {
        self.step(task, action);
        if let Some(end) = self.end {
            self.final_critic.copy_from_slice(&self.critic);
            self.final_obs.copy_from_slice(&self.obs);
            self.level = task.next_level(&self.core, &self.state, self.level, end, &mut self.rng).min(task.num_levels().saturating_sub(1));
            if self.reset(task).is_err() {
                self.level = 0;
                let _ = self.reset(task);
            }
        }
    }
}

/// `num_envs` environments of one task, stepped in parallel.
#[derive(Debug)]
pub struct TaskVecEnv<T: Task> {
    task: Arc<T>,
    slots: Vec<Slot<T>>,
    spec: EnvSpec,
    /// Index of the first environment (a shard of a larger set: [`TaskVecEnv::shard`]).
    first: usize,
}

impl<T: Task> TaskVecEnv<T> {
    /// Builds `num_envs` environments (in parallel), environment `i` seeded with `i`.
    pub fn new(task: Arc<T>, num_envs: usize) -> Result<Self, TaskError> {
        Self::shard(task, num_envs, 0)
    }

    /// Environments `first .. first + num_envs` of a larger set: each has the index (terrain
    /// column, seed, reset stream) it has in `TaskVecEnv::new(task, first + num_envs)`, so shards
    /// stepped on different machines reproduce the whole set exactly.
    pub fn shard(task: Arc<T>, num_envs: usize, first: usize) -> Result<Self, TaskError> {
        if num_envs == 0 || num_envs > 1 << 20 || first > 1 << 30 {
            return Err(TaskError::Invalid(format!("num_envs {num_envs} is outside [1, 1048576] (or first index {first} above 2^30)")));
        }
        let slots = (first..first + num_envs).into_par_iter().map(|i| Slot::new(&*task, i, i as u64)).collect::<Result<Vec<_>, _>>()?;
        let os = task.obs_spec();
        let spec = EnvSpec {
            num_envs,
            obs_dim: os.policy_dim(),
            critic_obs_dim: os.critic_dim(),
            act_dim: task.action_spec().dim(),
            reward_terms: slots[0].names.iter().map(|s| s.to_string()).collect(),
            metrics: task.metric_names().iter().map(|s| s.to_string()).collect(),
        };
        Ok(TaskVecEnv { task, slots, spec, first })
    }

    /// The task.
    pub fn task(&self) -> &T {
        &self.task
    }

    /// The environments.
    pub fn slots(&self) -> &[Slot<T>] {
        &self.slots
    }

    /// Mutable environments (evaluation: pushes, fixed commands).
    pub fn slots_mut(&mut self) -> &mut [Slot<T>] {
        &mut self.slots
    }

    /// Episodes ended by a divergence, over all environments.
    pub fn diverged(&self) -> u64 {
        self.slots.iter().map(|s| s.diverged).sum()
    }

    /// Mean curriculum level of the running episodes.
    pub fn mean_level(&self) -> f64 {
        self.slots.iter().map(|s| s.level as f64).sum::<f64>() / self.slots.len() as f64
    }

    fn write_rows(&self, out: &mut StepBuffers) {
        let (od, cd) = (self.spec.obs_dim, self.spec.critic_obs_dim);
        let (nt, nm) = (self.spec.reward_terms.len(), self.spec.metrics.len());
        for (i, s) in self.slots.iter().enumerate() {
            out.obs[i * od..(i + 1) * od].copy_from_slice(&s.obs);
            out.critic_obs[i * cd..(i + 1) * cd].copy_from_slice(&s.critic);
            out.reward_terms[i * nt..(i + 1) * nt].copy_from_slice(&s.terms);
            out.reward[i] = s.terms.iter().sum();
            out.metrics[i * nm..(i + 1) * nm].copy_from_slice(&s.metrics);
            out.terminated[i] = matches!(s.end, Some(EpisodeEnd::Terminated(_)));
            out.truncated[i] = s.end == Some(EpisodeEnd::Truncated);
            if s.end.is_some() {
                out.final_critic_obs[i * cd..(i + 1) * cd].copy_from_slice(&s.final_critic);
            }
        }
    }
}

impl<T: Task> VecEnv for TaskVecEnv<T> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64, out: &mut StepBuffers) {
        let root = Rng::new(seed);
        let task = &*self.task;
        let first = self.first;
        self.slots.par_iter_mut().enumerate().for_each(|(i, s)| {
            s.end = None;
            let seed = root.fork((first + i) as u64).next_u64();
            if s.reset_with(task, seed).is_err() {
                s.level = 0;
                let _ = s.reset_with(task, seed);
            }
        });
        self.write_rows(out);
        out.clear_step_outputs();
    }

    fn step(&mut self, actions: &[f32], out: &mut StepBuffers) {
        let ad = self.spec.act_dim;
        assert_eq!(actions.len(), self.slots.len() * ad, "actions: [num_envs, act_dim]");
        let task = &*self.task;
        self.slots.par_iter_mut().zip(actions.par_chunks(ad)).for_each(|(s, a)| s.step_auto_reset(task, a));
        self.write_rows(out);
    }

    fn state_tensors(&self, _prefix: &str, _out: &mut TensorMap) {}
}
