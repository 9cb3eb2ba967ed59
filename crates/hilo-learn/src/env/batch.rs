//! [`Env`], a single environment instance, and [`BatchEnv`], which batches copies of it into a
//! [`VecEnv`] with episode time limits and auto-reset (Brax style: the single instance never sees
//! the batch).

use super::{EnvSpec, StepBuffers, VecEnv};
use crate::rng::Rng;

/// One environment instance. Batching, time limits and auto-reset are done by [`BatchEnv`].
pub trait Env: Send {
    /// Length of the policy observation.
    fn obs_dim(&self) -> usize;
    /// Length of the critic observation (defaults to the policy observation).
    fn critic_obs_dim(&self) -> usize {
        self.obs_dim()
    }
    /// Length of the action.
    fn act_dim(&self) -> usize;
    /// Reward term names, in the order `step` writes them.
    fn reward_terms(&self) -> Vec<String>;
    /// Lower and upper action bounds (actions outside are clipped by the env).
    fn action_bounds(&self) -> (Vec<f32>, Vec<f32>);
    /// Starts a new episode and writes the first observation.
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f32]);
    /// Writes the critic observation of the current state (defaults to a copy of `obs`).
    fn critic_obs(&self, obs: &[f32], out: &mut [f32]) {
        out.copy_from_slice(obs);
    }
    /// Applies `action`, writes the next observation and the weighted reward terms; returns
    /// whether the new state is terminal.
    fn step(&mut self, action: &[f32], obs: &mut [f32], terms: &mut [f32]) -> bool;
}

/// `num_envs` copies of an [`Env`] with a time limit of `max_episode_steps`.
#[derive(Debug)]
pub struct BatchEnv<E> {
    envs: Vec<E>,
    rngs: Vec<Rng>,
    steps: Vec<u32>,
    max_episode_steps: u32,
    spec: EnvSpec,
}

impl<E: Env> BatchEnv<E> {
    /// Builds `num_envs` environments with `make(i)`; episodes are truncated after
    /// `max_episode_steps` steps.
    pub fn new(num_envs: usize, max_episode_steps: u32, mut make: impl FnMut(usize) -> E) -> Self {
        assert!(num_envs > 0, "BatchEnv needs at least one environment");
        let envs: Vec<E> = (0..num_envs).map(&mut make).collect();
        let e = &envs[0];
        let spec = EnvSpec {
            num_envs,
            obs_dim: e.obs_dim(),
            critic_obs_dim: e.critic_obs_dim(),
            act_dim: e.act_dim(),
            reward_terms: e.reward_terms(),
            metrics: Vec::new(),
        };
        BatchEnv {
            envs,
            rngs: (0..num_envs).map(|i| Rng::new(i as u64)).collect(),
            steps: vec![0; num_envs],
            max_episode_steps,
            spec,
        }
    }

    /// The environments.
    pub fn envs(&self) -> &[E] {
        &self.envs
    }
}

impl<E: Env> VecEnv for BatchEnv<E> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64, out: &mut StepBuffers) {
        let (od, cd) = (self.spec.obs_dim, self.spec.critic_obs_dim);
        let root = Rng::new(seed);
        for (i, env) in self.envs.iter_mut().enumerate() {
            self.rngs[i] = root.fork(i as u64);
            let obs = &mut out.obs[i * od..(i + 1) * od];
            env.reset(&mut self.rngs[i], obs);
            env.critic_obs(obs, &mut out.critic_obs[i * cd..(i + 1) * cd]);
            self.steps[i] = 0;
        }
        out.clear_step_outputs();
    }

    fn step(&mut self, actions: &[f32], out: &mut StepBuffers) {
        let (od, cd, ad) = (self.spec.obs_dim, self.spec.critic_obs_dim, self.spec.act_dim);
        let nt = self.spec.reward_terms.len();
        assert_eq!(actions.len(), self.spec.num_envs * ad, "actions: [num_envs, act_dim]");
        for (i, env) in self.envs.iter_mut().enumerate() {
            let obs = &mut out.obs[i * od..(i + 1) * od];
            let terms = &mut out.reward_terms[i * nt..(i + 1) * nt];
            let terminated = env.step(&actions[i * ad..(i + 1) * ad], obs, terms);
            out.reward[i] = terms.iter().sum();
            self.steps[i] += 1;
            let truncated = !terminated && self.steps[i] >= self.max_episode_steps;
            out.terminated[i] = terminated;
            out.truncated[i] = truncated;
            if terminated || truncated {
                env.critic_obs(obs, &mut out.final_critic_obs[i * cd..(i + 1) * cd]);
                env.reset(&mut self.rngs[i], obs);
                self.steps[i] = 0;
            }
            env.critic_obs(obs, &mut out.critic_obs[i * cd..(i + 1) * cd]);
        }
    }
}
