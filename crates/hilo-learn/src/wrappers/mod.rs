//! [`VecEnv`](crate::env::VecEnv) wrappers: observation normalisation, action rescaling,
//! reward scaling.

mod normalize;
mod rescale;
mod scale;

pub use normalize::NormalizeObs;
pub use rescale::RescaleAction;
pub use scale::ScaleReward;
