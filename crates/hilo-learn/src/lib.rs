//! # hilo-learn
//!
//! The learning half of hilo. It knows nothing of robots: it trains policies on anything that
//! implements [`env::VecEnv`] and is tested on the toy environments in [`env`].
//!
//! - [`env`]: the batched environment contract (observation groups, terminated vs truncated,
//!   per-term rewards, auto-reset) and toy tasks (pendulum, point mass, cart-pole);
//! - [`wrappers`]: observation normalisation, action rescaling, reward scaling;
//! - [`nn`]: a hand-written f32 MLP on `matrixmultiply` with explicit backward and Adam;
//! - [`ppo`]: PPO with rsl_rl semantics (Schulman et al. 2017);
//! - [`es`]: ARS V2-t (Mania et al. 2018) and CMA-ES (Hansen 2016);
//! - [`imitation`]: dataset buffer, behaviour cloning and DAgger (Ross et al. 2011);
//! - [`runner`]: the training loop, checkpoints, JSONL metrics;
//! - [`bench`]: the `hilo bench learn` measurement.

pub mod bench;
pub mod checkpoint;
pub mod env;
pub mod error;
pub mod es;
pub mod imitation;
pub mod nn;
pub mod policy;
pub mod ppo;
pub mod rng;
pub mod runner;
pub mod stats;
pub mod wrappers;

pub use error::{Error, Result};
