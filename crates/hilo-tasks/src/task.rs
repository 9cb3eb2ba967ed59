//! The [`Task`] trait: what a chapter implements on top of the [`EnvCore`] to become a trainable,
//! evaluable environment — its typed config, observation groups with shapes, action spec, named
//! reward terms, termination vs truncation, episode metrics and an optional curriculum.
//! [`crate::vec_env::TaskVecEnv`] turns any `Task` into a parallel hilo-learn `VecEnv`.

use crate::core::{CoreConfig, EnvCore};
use crate::error::TaskError;
use hilo_control::controller::ControllerConfig;
use hilo_learn::rng::Rng;
use hilo_sim::Terrain;
use serde::de::DeserializeOwned;
use serde::Serialize;

/// A named block of the observation vector with its shape (e.g. `[48]`, `[11, 17]` height
/// samples, `[1, 16, 48]` a depth image); blocks are concatenated row-major in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObsGroup {
    /// Name (`proprio`, `heights`, `depth`, ...).
    pub name: &'static str,
    /// Shape; the block has `shape.iter().product()` numbers.
    pub shape: Vec<usize>,
}

impl ObsGroup {
    /// A flat vector block of `n` numbers.
    pub fn vector(name: &'static str, n: usize) -> Self {
        ObsGroup { name, shape: vec![n] }
    }
    /// Numbers in the block.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }
    /// True if the block holds no numbers.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The policy's and the critic's observation layouts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObsSpec {
    /// Groups the policy sees.
    pub policy: Vec<ObsGroup>,
    /// Groups the critic sees (privileged information allowed).
    pub critic: Vec<ObsGroup>,
}

impl ObsSpec {
    /// Policy observation width.
    pub fn policy_dim(&self) -> usize {
        self.policy.iter().map(ObsGroup::len).sum()
    }
    /// Critic observation width.
    pub fn critic_dim(&self) -> usize {
        self.critic.iter().map(ObsGroup::len).sum()
    }
}

/// The action vector: names and the nominal range of each entry (what the policy is expected
/// to output; the task decodes and clips).
#[derive(Debug, Clone, PartialEq)]
pub struct ActionSpec {
    /// Entry names (`FR_hip`, `frequency`, ...).
    pub names: Vec<String>,
    /// Lower nominal bounds.
    pub low: Vec<f32>,
    /// Upper nominal bounds.
    pub high: Vec<f32>,
}

impl ActionSpec {
    /// Width.
    pub fn dim(&self) -> usize {
        self.names.len()
    }
}

/// Where reward terms are written: each call of [`RewardSink::term`] carries the term's name,
/// weight and unweighted value together, so names cannot drift from values. The first pass
/// (at construction) records the names; later passes check them.
#[derive(Debug)]
pub struct RewardSink<'a> {
    names: &'a mut Vec<&'static str>,
    values: &'a mut [f32],
    scale: f64,
    k: usize,
    recording: bool,
}

impl<'a> RewardSink<'a> {
    /// A sink that records the term names into `names` (values are discarded).
    pub fn recording(names: &'a mut Vec<&'static str>) -> Self {
        names.clear();
        RewardSink { names, values: &mut [], scale: 0.0, k: 0, recording: true }
    }

    /// A sink writing `weight × value × scale` per term into `values` (one per recorded name);
    /// `scale` is typically the policy dt (legged_gym) or 1.
    pub fn writing(names: &'a mut Vec<&'static str>, values: &'a mut [f32], scale: f64) -> Self {
        RewardSink { names, values, scale, k: 0, recording: false }
    }

    /// Adds term `name` = `weight × value`. Panics if the order of names differs from the
    /// recorded one (a task bug, not an input error).
    pub fn term(&mut self, name: &'static str, weight: f64, value: f64) {
        if self.recording {
            self.names.push(name);
        } else {
            assert!(self.k < self.names.len() && self.names[self.k] == name, "reward term {name} out of the recorded order");
            self.values[self.k] = (weight * value * self.scale) as f32;
        }
        self.k += 1;
    }

    /// Adds term `name` = max(0, −(sum of the terms so far)), so that the step's total reward
    /// is never negative while every term stays logged (legged_gym `only_positive_rewards`:
    /// early in training a negative total makes ending the episode look good).
    pub fn clip_total_at_zero(&mut self, name: &'static str) {
        if self.recording {
            self.names.push(name);
        } else {
            assert!(self.k < self.names.len() && self.names[self.k] == name, "reward term {name} out of the recorded order");
            let total: f32 = self.values[..self.k].iter().sum();
            self.values[self.k] = (-total).max(0.0);
        }
        self.k += 1;
    }

    /// Terms written so far.
    pub fn len(&self) -> usize {
        self.k
    }

    /// True if no term was written.
    pub fn is_empty(&self) -> bool {
        self.k == 0
    }
}

/// A task's config: serde with defaults for every field (`#[serde(default, deny_unknown_fields)]`),
/// field docs for `hilo config`, and a `validate()` whose errors name the key.
pub trait TaskConfig: Clone + Default + Serialize + DeserializeOwned + Send + Sync + std::fmt::Debug + 'static {
    /// Checks the values; the message names the key at fault and its allowed range.
    fn validate(&self) -> Result<(), TaskError>;
    /// `(dotted key, doc)` for every key of the default config, sub-tables included (printed
    /// by `hilo config`; a test fails on a key without one).
    fn docs() -> Vec<(String, String)>;
}

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EpisodeEnd {
    /// A true end (fall, body contact, divergence): the value after it is 0.
    Terminated(&'static str),
    /// A time limit or other cut: the value after it is bootstrapped.
    Truncated,
}

/// A chapter's environment on the [`EnvCore`]. One `Task` value is shared (read-only) by all
/// environments; per-environment mutable data lives in [`Task::State`].
pub trait Task: Send + Sync + Sized + 'static {
    /// Typed config.
    type Config: TaskConfig;
    /// Per-environment state (commands, timers, previous action, ...).
    type State: Send + Clone + std::fmt::Debug;

    /// Builds the task from a validated config.
    fn new(cfg: Self::Config) -> Result<Self, TaskError>;
    /// The task's config.
    fn config(&self) -> &Self::Config;
    /// The env-core settings.
    fn core_config(&self) -> &CoreConfig;
    /// Controller settings when `core.controller` is on.
    fn controller_config(&self) -> Option<ControllerConfig> {
        None
    }
    /// Terrain of environment `index` (flat by default).
    fn terrain(&self, _index: usize) -> Result<Terrain, TaskError> {
        Ok(Terrain::Flat { height: 0.0 })
    }
    /// Observation layout.
    fn obs_spec(&self) -> ObsSpec;
    /// Action layout.
    fn action_spec(&self) -> ActionSpec;
    /// Names of per-step metrics written by [`Task::metrics`].
    fn metric_names(&self) -> Vec<&'static str> {
        Vec::new()
    }
    /// Policy steps after which an episode is truncated.
    fn max_episode_steps(&self) -> usize;
    /// Reward scale applied to every term (legged_gym multiplies by the policy dt).
    fn reward_scale(&self) -> f64 {
        1.0
    }
    /// The action an ES policy starts from (its output bias; through atanh for a tanh output),
    /// e.g. a gait that walks, so that a small budget starts from a policy that does not fall.
    /// `None`: the zero action.
    fn action_prior(&self) -> Option<Vec<f32>> {
        None
    }
    /// Whether the task reads [`EnvCore::snap`] (true by default); tasks that read only the
    /// world and the controller return false and skip its per-step update.
    fn uses_snapshot(&self) -> bool {
        true
    }
    /// Curriculum levels (1 = no curriculum).
    fn num_levels(&self) -> usize {
        1
    }

    /// Fresh state of environment `index`.
    fn new_state(&self, index: usize) -> Self::State;
    /// Curriculum level of environment `index`'s first episode.
    fn initial_level(&self, _index: usize, _rng: &mut Rng) -> usize {
        0
    }
    /// Starts an episode at curriculum `level`: reset the core (pose, randomisation) and the state.
    fn reset(&self, core: &mut EnvCore, st: &mut Self::State, rng: &mut Rng, level: usize) -> Result<(), TaskError>;
    /// Applies a policy action and advances the core by one policy step.
    fn step(&self, core: &mut EnvCore, st: &mut Self::State, action: &[f32], rng: &mut Rng) -> Result<(), TaskError>;
    /// Writes the policy and critic observations of the current state.
    fn observe(&self, core: &EnvCore, st: &Self::State, rng: &mut Rng, policy: &mut [f32], critic: &mut [f32]);
    /// Writes the reward terms of the last step.
    fn rewards(&self, core: &EnvCore, st: &Self::State, sink: &mut RewardSink);
    /// `Some(reason)` if the current state ends the episode as terminal.
    fn terminated(&self, core: &EnvCore, st: &Self::State) -> Option<&'static str>;
    /// True if the current state ends the episode as a time-out (besides the step limit).
    fn truncated(&self, _core: &EnvCore, _st: &Self::State) -> bool {
        false
    }
    /// Per-step metrics (same order as [`Task::metric_names`]).
    fn metrics(&self, _core: &EnvCore, _st: &Self::State, _out: &mut [f32]) {}
    /// The level of the next episode after one at `level` ended (promote / demote on outcome).
    fn next_level(&self, _core: &EnvCore, _st: &Self::State, level: usize, _end: EpisodeEnd, _rng: &mut Rng) -> usize {
        level
    }
}
