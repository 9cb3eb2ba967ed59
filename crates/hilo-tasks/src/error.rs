//! Typed errors of hilo-tasks.

use thiserror::Error;

/// Why a task could not be set up, trained, evaluated or loaded.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TaskError {
    /// A robot model problem (unknown robot, malformed model).
    #[error(transparent)]
    Model(#[from] hilo_model::ModelError),
    /// The simulator rejected a command or diverged.
    #[error(transparent)]
    Sim(#[from] hilo_sim::SimError),
    /// A learning-library problem (checkpoint I/O, non-finite training values, shapes).
    #[error(transparent)]
    Learn(#[from] hilo_learn::Error),
    /// The controller cannot be built for the model.
    #[error(transparent)]
    Controller(#[from] hilo_control::legs::QuadrupedError),
    /// A configuration value, checkpoint or file that cannot be used; the message names it.
    #[error("{0}")]
    Invalid(String),
}

impl From<String> for TaskError {
    fn from(s: String) -> Self {
        TaskError::Invalid(s)
    }
}

impl From<&str> for TaskError {
    fn from(s: &str) -> Self {
        TaskError::Invalid(s.to_string())
    }
}
