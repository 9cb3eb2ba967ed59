//! PPO settings of the CAJun centroidal policy: the CPU preset sized by measurement on the
//! 2-core machine (`docs/cajun.md`), the default of `hilo train cajun`, and the thesis's
//! Table 5.1 for reference.

use crate::run::TrainSettings;
use hilo_learn::nn::Activation;
use hilo_learn::policy::ActorCriticConfig;
use hilo_learn::ppo::PpoConfig;

/// Measured (docs/cajun.md, examples/cajun_bench.rs, 2 threads): the env runs at ≈ 38k policy
/// steps/s; with [512, 256, 128] the update takes 1.6× the collection (13k steps/s overall),
/// with [256, 128, 64] 0.7× (22k steps/s). 1024 envs × 24 steps = 24 576 steps per update (a
/// quarter of the thesis batch), 4 minibatches.
pub fn train_settings() -> TrainSettings {
    let policy = ActorCriticConfig { actor_hidden: vec![256, 128, 64], critic_hidden: vec![256, 128, 64], activation: Activation::Elu, init_noise_std: 0.5, actor_output_scale: 0.1 };
    TrainSettings { iterations: 500, num_envs: 1024, seed: 1, save_interval: 10, ppo: PpoConfig { num_steps_per_env: 24, ..PpoConfig::default() }, policy, ..TrainSettings::default() }
}

/// Thesis Table 5.1: [512, 256, 128] ELU, 4096 envs × 24 steps, 5 epochs × 4 minibatches
/// (`hilo train cajun --set train.num_envs=4096 --set train.policy.actor_hidden=[512,256,128]
/// --set train.policy.critic_hidden=[512,256,128] --set train.policy.actor_output_scale=1.0`).
pub fn thesis_settings() -> TrainSettings {
    let policy = ActorCriticConfig { actor_hidden: vec![512, 256, 128], critic_hidden: vec![512, 256, 128], activation: Activation::Elu, init_noise_std: 0.5, actor_output_scale: 1.0 };
    TrainSettings { num_envs: 4096, policy, ..train_settings() }
}
