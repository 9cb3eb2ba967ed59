//! Type-erased task environments: a [`TaskVecEnv`] of any registered task behind one object
//! type, for callers that pick the task by name at run time (the Python package, tools).
//! It adds what those callers need beside hilo-learn's [`VecEnv`] contract: the observation and
//! action layouts, the last policy observation of an ended episode (Gymnasium's `final_obs`),
//! how each episode ended, and the robot configuration for rendering.

use crate::task::{ActionSpec, EpisodeEnd, ObsSpec, Task};
use crate::vec_env::TaskVecEnv;
use hilo_learn::env::VecEnv;
use hilo_model::Model;
use hilo_sim::Terrain;

/// A vector environment of some task, chosen at run time.
pub trait DynTaskEnv: VecEnv {
    /// Observation layout (policy and critic groups with shapes).
    fn obs_spec(&self) -> ObsSpec;
    /// Action layout with nominal bounds.
    fn action_spec(&self) -> ActionSpec;
    /// Policy period (s).
    fn policy_dt(&self) -> f64;
    /// Policy steps after which an episode is truncated.
    fn max_episode_steps(&self) -> usize;
    /// The robot (nominal model) of environment 0.
    fn model(&self) -> &Model;
    /// Terrain of environment `env`.
    fn terrain(&self, env: usize) -> &Terrain;
    /// Configuration of environment `env` (model convention: base position, quaternion
    /// w x y z, joint angles).
    fn q(&self, env: usize) -> &[f64];
    /// Foot contacts of the first four legs of environment `env` after the last step.
    fn feet_in_contact(&self, env: usize) -> [bool; 4];
    /// The policy observation that ended environment `env`'s last episode (valid when the
    /// last step ended it; before its auto-reset).
    fn final_obs(&self, env: usize) -> &[f32];
    /// How the last step ended environment `env`'s episode (`None`: it goes on).
    fn episode_end(&self, env: usize) -> Option<EpisodeEnd>;
    /// Curriculum level of environment `env`'s running episode.
    fn level(&self, env: usize) -> usize;
    /// Episodes ended by a divergence, over all environments.
    fn diverged(&self) -> u64;
}

impl<T: Task> DynTaskEnv for TaskVecEnv<T> {
    fn obs_spec(&self) -> ObsSpec {
        self.task().obs_spec()
    }
    fn action_spec(&self) -> ActionSpec {
        self.task().action_spec()
    }
    fn policy_dt(&self) -> f64 {
        self.task().core_config().policy_dt()
    }
    fn max_episode_steps(&self) -> usize {
        self.task().max_episode_steps()
    }
    fn model(&self) -> &Model {
        self.slots()[0].core.model()
    }
    fn terrain(&self, env: usize) -> &Terrain {
        self.slots()[env].core.world().terrain()
    }
    fn q(&self, env: usize) -> &[f64] {
        self.slots()[env].core.world().q()
    }
    fn feet_in_contact(&self, env: usize) -> [bool; 4] {
        let s = &self.slots()[env];
        std::array::from_fn(|l| s.core.contacts.feet_now.get(l).copied().unwrap_or(false))
    }
    fn final_obs(&self, env: usize) -> &[f32] {
        self.slots()[env].final_obs()
    }
    fn episode_end(&self, env: usize) -> Option<EpisodeEnd> {
        self.slots()[env].end
    }
    fn level(&self, env: usize) -> usize {
        self.slots()[env].level
    }
    fn diverged(&self) -> u64 {
        TaskVecEnv::diverged(self)
    }
}
