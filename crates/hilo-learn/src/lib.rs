//! # hilo-learn
//!
//! The learning half of hilo. It knows nothing of robots: it trains policies on anything that
//! implements [`env::VecEnv`] and is tested on the toy environments in [`mod@env`].
//!
//! - [`mod@env`]: the batched environment contract (observation groups, terminated vs truncated,
//!   per-term rewards, auto-reset) and toy tasks (pendulum, point mass, cart-pole);
//! - [`wrappers`]: observation normalisation, action rescaling, reward scaling;
//! - [`nn`]: a hand-written f32 MLP on an allocation-free blocked gemm, explicit backward, Adam;
//! - [`policy`]: the Gaussian actor-critic and its batched inference path;
//! - [`ppo`]: PPO with rsl_rl semantics (Schulman et al. 2017);
//! - [`sac`]: soft actor-critic with twin critics and automatic entropy tuning (Haarnoja et al.
//!   2018a, b), a ring replay buffer and its off-policy runner;
//! - [`es`]: ARS V2-t (Mania et al. 2018) and CMA-ES (Hansen 2016);
//! - [`imitation`]: dataset buffer, behaviour cloning and DAgger (Ross et al. 2011);
//! - [`runner`]: the training loop, JSONL metrics, progress bar, checkpoints and resume;
//! - [`checkpoint`]: safetensors + TOML, written atomically;
//! - [`onnx`]: ONNX export of a deterministic policy (hand-written protobuf, no extra crate);
//! - [`stats`]: running mean/variance with merge;
//! - [`mod@bench`]: the `hilo bench learn` measurement ([`bench::bench_learn`]).
//!
//! ```
//! use hilo_learn::env::{BatchEnv, PointMass};
//! use hilo_learn::policy::ActorCriticConfig;
//! use hilo_learn::ppo::PpoConfig;
//! use hilo_learn::runner::{OnPolicyRunner, RunnerConfig};
//!
//! let env = BatchEnv::new(4, 50, |_| PointMass::new());
//! let ac = ActorCriticConfig { actor_hidden: vec![16], critic_hidden: vec![16], ..Default::default() };
//! let ppo = PpoConfig { num_steps_per_env: 8, ..Default::default() };
//! let mut runner = OnPolicyRunner::new(env, ac, ppo, RunnerConfig { progress: false, ..Default::default() })?;
//! let logs = runner.learn(2)?;
//! assert_eq!(logs[1].iteration, 2);
//! # Ok::<(), hilo_learn::Error>(())
//! ```

pub mod bench;
pub mod checkpoint;
pub mod env;
pub mod error;
pub mod es;
pub mod imitation;
pub mod nn;
pub mod onnx;
pub mod policy;
pub mod ppo;
pub mod presets;
pub mod rng;
pub mod runner;
pub mod sac;
pub mod stats;
pub mod wrappers;

pub use error::{Error, Result};
