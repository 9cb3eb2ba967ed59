//! Typed errors of hilo-viz.

use thiserror::Error;

/// Errors writing images or animations.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum VizError {
    /// File could not be created or written.
    #[error("cannot write {path}: {error}")]
    Io {
        /// File path.
        path: String,
        /// The OS error.
        error: std::io::Error,
    },
    /// PNG encoder failure.
    #[error("PNG encoding failed: {0}")]
    Png(String),
    /// GIF encoder failure.
    #[error("GIF encoding failed: {0}")]
    Gif(String),
    /// Bad input (empty data, size mismatch, non-finite values).
    #[error("invalid input: {0}")]
    Invalid(String),
}
