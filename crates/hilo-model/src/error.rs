//! Typed errors of hilo-model.

use thiserror::Error;

/// Errors from building, querying or importing a model.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// A name that is not in the model.
    #[error("unknown {what} '{name}'{}", if choices.is_empty() { String::new() } else { format!(" (choose one of: {choices})") })]
    UnknownName {
        /// Kind of thing looked up (frame, joint, body, robot).
        what: &'static str,
        /// The name asked for.
        name: String,
        /// The names that exist, comma-separated (empty when too many to list).
        choices: String,
    },
    /// A model field with an inadmissible value.
    #[error("invalid model field {field}: {reason}")]
    Invalid {
        /// Path of the field at fault.
        field: String,
        /// Why it is rejected.
        reason: String,
    },
    /// A malformed URDF.
    #[error("URDF error at <{element}{}> attribute '{attribute}': {reason}", name.as_ref().map(|n| format!(" name=\"{n}\"")).unwrap_or_default())]
    Urdf {
        /// Element at fault (e.g. `joint`, `inertia`).
        element: String,
        /// The `name` attribute of the enclosing link or joint, if any.
        name: Option<String>,
        /// Attribute at fault (or `-` when the element itself is).
        attribute: String,
        /// What is wrong.
        reason: String,
    },
    /// An I/O failure reading or writing a model file.
    #[error("cannot access {path}: {reason}")]
    Io {
        /// File path.
        path: String,
        /// The OS error.
        reason: String,
    },
}

/// Leg inverse-kinematics failures.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum IkError {
    /// The target lies outside the leg's workspace.
    #[error("foot target out of reach: distance {distance:.4} m from the hip is outside [{min:.4}, {max:.4}] m")]
    OutOfReach {
        /// Distance of the target from the hip-abduction axis origin (m).
        distance: f64,
        /// Smallest reachable distance (m).
        min: f64,
        /// Largest reachable distance (m).
        max: f64,
    },
    /// The target is non-finite.
    #[error("foot target is not finite")]
    NotFinite,
    /// The leg Jacobian is singular (leg fully stretched or folded).
    #[error("leg Jacobian is singular (|det| = {det:.3e})")]
    Singular {
        /// Determinant of the 3×3 leg Jacobian.
        det: f64,
    },
    /// The leg's structure does not fit the analytic 3-DoF solution.
    #[error("leg {leg} is not an abduction/pitch/pitch chain: {reason}")]
    UnsupportedLeg {
        /// Leg name.
        leg: String,
        /// What does not fit.
        reason: String,
    },
}
