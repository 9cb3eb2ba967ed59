//! hilo-learn integration tests: one binary (one link), one module per topic.

mod alloc;
mod candle_check;
mod conv_gru;
mod envs;
mod es;
mod imitation;
mod mlp;
mod onnx;
mod ppo;
mod runner;
mod sac;
mod segnet;
