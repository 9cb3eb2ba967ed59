//! Default training of the gait policy (`[train]` of `hilo config gait-transition`): CMA-ES over
//! the thesis policy (one hidden layer of 256 tanh units, tanh output) from the fan-in
//! initialisation and the trot prior, the settings of the committed checkpoint.
//!
//! The other algorithms of the thesis's Table 3.2 through `--set`:
//! - ARS: `train.algo=ars train.es.hidden_init=reference` (the reference init: from fan-in ARS
//!   fell in every evaluation of 20 iterations, likely through its observation normaliser, which
//!   scales the nearly constant lateral and vertical velocities up to unit variance);
//! - PPO: `train.algo=ppo task.reward_scale=0.01333` (a policy step's reward summed over 25
//!   controller steps is about 75; PPO's value function trains near O(1));
//! - SAC: `train.algo=sac task.reward_scale=0.01333 train.num_envs=8 train.sac.updates_per_step=2
//!   train.sac.steps_per_iteration=250 train.iterations=60 train.save_interval=5` (hilo-learn's
//!   SAC defaults otherwise: [256, 256] ReLU actor and twin critics, batch 256, Adam 3e-4,
//!   γ 0.99, τ 0.005, 5000 random warm-up transitions, learned α with target entropy −8; one
//!   gradient step per 4 transitions, 120 000 transitions in about 15 min on the 2-core VM),
//!   with `task.extended_obs=true` for the extended-observation row. The actor starts from
//!   scratch (no trot prior: `tanh μ ≈ 0` commands a pronk).
//!
//! The non-hierarchical baselines of thesis §3.4.4 train with the same CMA-ES through
//! `task.architecture=e2e` or `task.architecture=pmtg` ([`super::flat`]; the same [256] tanh
//! policy, wider in and out, from a zero output: E2E stands, PMTG runs its trot trajectory
//! generator); docs/gait_transition.md lists the σ0, reward and rate variants tried.

use super::{SIGMA_FAN_IN, SIGMA_REFERENCE};
use crate::run::{EsSettings, HiddenInit, TrainAlgo, TrainSettings};
use hilo_learn::es::{ArsConfig, CmaesConfig};
use hilo_learn::nn::Activation;
use hilo_learn::policy::ActorCriticConfig;
use hilo_learn::ppo::PpoConfig;
use hilo_learn::sac::SacConfig;

/// The `[train]` defaults: CMA-ES, λ 16, σ0 0.004, 300 generations, seed 1 (the committed
/// checkpoint's run); ARS with FE's 8 directions (top 4), step 0.02, noise 0.03 and observation
/// normalisation; PPO with 16 environments, 50 steps each, γ 0.99, no entropy bonus; SAC with
/// hilo-learn's defaults (kept, so that checkpoints written before `train.sac` existed decode
/// to this config; the recipe above sets its budget).
pub fn train_settings() -> TrainSettings {
    let es = EsSettings {
        hidden: vec![256],
        output: Activation::Tanh,
        hidden_init: HiddenInit::FanIn,
        episodes: 1,
        cmaes: CmaesConfig { sigma0: SIGMA_FAN_IN, popsize: 16, ..CmaesConfig::default() },
        ars: ArsConfig { num_directions: 8, top_directions: 4, noise: SIGMA_REFERENCE as f32, step_size: 0.02, normalize_obs: true, seed: 0 },
    };
    let policy = ActorCriticConfig { actor_hidden: vec![256], critic_hidden: vec![256], activation: Activation::Tanh, init_noise_std: 0.3, actor_output_scale: 0.01 };
    let ppo = PpoConfig { num_steps_per_env: 50, gamma: 0.99, entropy_coef: 0.0, ..PpoConfig::default() };
    TrainSettings { algo: TrainAlgo::Cmaes, iterations: 300, num_envs: 16, seed: 1, save_interval: 25, ppo, policy, init_from: String::new(), es, sac: SacConfig::default() }
}
