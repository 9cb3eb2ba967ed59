//! Networks: a hand-written f32 MLP on an allocation-free blocked gemm, Adam, gradient clipping.
//!
//! Chosen over candle by measurement (see `docs/decisions.md`, "Networks").

pub mod activation;
pub mod adam;
pub mod gemm;
pub mod mlp;

pub use activation::Activation;
pub use adam::{clip_global_norm, global_norm, Adam};
pub use mlp::{forward_with, Mlp, MlpSpec, MlpWorkspace};
