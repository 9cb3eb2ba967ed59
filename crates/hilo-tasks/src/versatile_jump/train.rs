//! Default training of the residual policy (`[train]` of `hilo config versatile-jumping`): ARS
//! over the thesis policy (one hidden layer of 256 tanh units; tanh output scaled by
//! `task.residual_scale`), from zero output weights, i.e. from the acceleration controller alone.
//!
//! The E2E baseline of §4.3.4 trains with the same settings and `--set task.mode=end-to-end`.

use crate::run::{EsSettings, HiddenInit, TrainAlgo, TrainSettings};
use hilo_learn::es::{ArsConfig, CmaesConfig};
use hilo_learn::nn::Activation;
use hilo_learn::policy::ActorCriticConfig;
use hilo_learn::ppo::PpoConfig;

/// The `[train]` defaults: ARS, 16 directions (top 8), noise 0.03, step 0.02, observation
/// normalisation (the ARS V2-t of Mania et al. 2018, the reference's ARS defaults), 1 episode per
/// candidate, 250 iterations (the committed checkpoint: 8 000 episodes, 28.8 min on 2 cores).
pub fn train_settings() -> TrainSettings {
    let es = EsSettings {
        hidden: vec![256],
        output: Activation::Tanh,
        hidden_init: HiddenInit::FanIn,
        episodes: 1,
        cmaes: CmaesConfig { sigma0: 0.02, popsize: 16, ..CmaesConfig::default() },
        ars: ArsConfig { num_directions: 16, top_directions: 8, noise: 0.03, step_size: 0.02, normalize_obs: true, seed: 0 },
    };
    let policy = ActorCriticConfig { actor_hidden: vec![256], critic_hidden: vec![256], activation: Activation::Tanh, init_noise_std: 0.3, actor_output_scale: 0.01 };
    TrainSettings { algo: TrainAlgo::Ars, iterations: 250, num_envs: 32, seed: 1, save_interval: 10, ppo: PpoConfig::default(), policy, init_from: String::new(), es, sac: Default::default() }
}
