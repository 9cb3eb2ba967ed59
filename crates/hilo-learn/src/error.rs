//! The crate's error type.

use std::path::PathBuf;

/// Errors of hilo-learn: I/O, checkpoint parsing, configuration and shape mismatches.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or written.
    #[error("I/O error on {path}: {error}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        error: std::io::Error,
    },
    /// A checkpoint could not be parsed or lacks a tensor.
    #[error("checkpoint {path}: {msg}")]
    Checkpoint {
        /// The checkpoint file.
        path: PathBuf,
        /// What is wrong.
        msg: String,
    },
    /// A tensor of a checkpoint is missing or holds a value that cannot be used.
    #[error("tensor {name}: {msg}")]
    Tensor {
        /// Tensor name.
        name: String,
        /// What is wrong.
        msg: String,
    },
    /// A fresh run was asked for in a folder that already holds a complete checkpoint.
    #[error("{dir} already holds a run: pass --resume to continue it or choose another --out")]
    RunExists {
        /// The run folder.
        dir: PathBuf,
    },
    /// Another run holds the run folder.
    #[error("{dir} is in use by another run (pid {pid}; lock file {dir}/.lock): wait for it, or remove the lock if that process is gone")]
    Locked {
        /// The run folder.
        dir: PathBuf,
        /// Process id recorded in the lock.
        pid: u32,
    },
    /// A configuration value is invalid.
    #[error("invalid config: {field}: {msg}")]
    Config {
        /// The field concerned.
        field: &'static str,
        /// What is wrong.
        msg: String,
    },
    /// Two sizes that must agree do not.
    #[error("shape mismatch for {what}: expected {expected}, got {got}")]
    Shape {
        /// The vector or tensor concerned.
        what: String,
        /// The expected length.
        expected: usize,
        /// The length found.
        got: usize,
    },
    /// A non-finite number appeared where it must not (observation, reward, loss).
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Where it appeared.
        what: &'static str,
    },
    /// A non-finite number in a training run, with where it appeared.
    #[error("non-finite {what} at iteration {iteration}, step {step} of the rollout, environment {env}: the run is stopped (nothing is saved from it)")]
    NonFiniteAt {
        /// What held it (action, observation, reward).
        what: &'static str,
        /// Iteration of the run (1-based, the one being collected).
        iteration: usize,
        /// Step of the iteration's rollout.
        step: usize,
        /// Environment index.
        env: usize,
    },
    /// TOML (de)serialisation failed.
    #[error("TOML error: {0}")]
    Toml(String),
    /// JSON serialisation failed.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// Result alias for this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), error: source }
    }
}
