//! Networks: a hand-written f32 MLP on an allocation-free blocked gemm, Adam, gradient clipping;
//! conv / max-pool / leaky-ReLU and GRU building blocks with explicit backward passes; a small
//! encoder–decoder segmentation network and a per-pixel speed head ([`segnet`]).
//!
//! Chosen over candle by measurement (see `docs/decisions.md`, "Networks").

pub mod activation;
pub mod adam;
pub mod conv;
pub mod conv_gru;
pub mod gemm;
pub mod gru;
pub mod mlp;
pub mod segnet;

pub use activation::Activation;
pub use adam::{clip_global_norm, global_norm, Adam};
pub use conv_gru::{ConvGruOptimizer, ConvGruRegressor, ConvGruSpec, ConvGruWorkspace};
pub use conv::{Conv2d, Conv2dSpec, Conv2dWorkspace, LeakyRelu, MaxPool2d, MaxPoolWorkspace};
pub use gru::{Gru, GruWorkspace};
pub use mlp::{forward_with, Mlp, MlpSpec, MlpWorkspace};
pub use segnet::{
    argmax_classes, mse_loss, one_hot, rect_mask, softmax_cross_entropy, AdamW, Pad2d, Relu, SameConv2d, SameConvWorkspace, SegNet, SegNetGrad, SegNetSpec,
    SegNetWorkspace, SpeedHead, SpeedHeadWorkspace, Upsample2x,
};
