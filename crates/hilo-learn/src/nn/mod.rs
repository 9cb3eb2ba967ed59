//! Networks: a hand-written f32 MLP on an allocation-free blocked gemm, Adam, gradient clipping;
//! conv / max-pool / leaky-ReLU and GRU building blocks with explicit backward passes.
//!
//! Chosen over candle by measurement (see `docs/decisions.md`, "Networks").

pub mod activation;
pub mod adam;
pub mod conv;
pub mod conv_gru;
pub mod gemm;
pub mod gru;
pub mod mlp;

pub use activation::Activation;
pub use adam::{clip_global_norm, global_norm, Adam};
pub use conv_gru::{ConvGruOptimizer, ConvGruRegressor, ConvGruSpec, ConvGruWorkspace};
pub use conv::{Conv2d, Conv2dSpec, Conv2dWorkspace, LeakyRelu, MaxPool2d, MaxPoolWorkspace};
pub use gru::{Gru, GruWorkspace};
pub use mlp::{forward_with, Mlp, MlpSpec, MlpWorkspace};
