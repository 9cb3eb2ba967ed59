//! Rust errors as the typed Python exceptions of `hilo.errors` (defined in Python so that
//! `ConfigError` can be both a `HiloError` and a `ValueError`), each carrying the Rust error's
//! text, which names the field, file or value at fault.

use pyo3::prelude::*;
use pyo3::types::PyType;

/// An exception of class `kind` from `hilo.errors` with message `text`.
fn raise(kind: &str, text: String) -> PyErr {
    Python::attach(|py| {
        let cls = py
            .import("hilo.errors")
            .and_then(|m| m.getattr(kind))
            .and_then(|c| c.cast_into::<PyType>().map_err(PyErr::from));
        match cls {
            Ok(cls) => PyErr::from_type(cls, text),
            Err(e) => e,
        }
    })
}

/// A bad argument, key, value or file (`ConfigError`, a `ValueError`).
pub fn config(text: impl Into<String>) -> PyErr {
    raise("ConfigError", text.into())
}

/// A task-layer error as the matching Python exception.
pub fn task(e: hilo_tasks::TaskError) -> PyErr {
    use hilo_tasks::TaskError as E;
    let text = e.to_string();
    match e {
        E::Model(_) => raise("ModelError", text),
        E::Sim(_) => raise("SimulationError", text),
        E::Controller(_) => raise("ControllerError", text),
        _ => raise("ConfigError", text),
    }
}

/// A model error (`ModelError`).
pub fn model(e: hilo_model::ModelError) -> PyErr {
    raise("ModelError", e.to_string())
}

/// A simulator error (`SimulationError`).
pub fn sim(e: hilo_sim::SimError) -> PyErr {
    raise("SimulationError", e.to_string())
}

/// A controller error (`ControllerError`).
pub fn controller(e: impl std::fmt::Display) -> PyErr {
    raise("ControllerError", e.to_string())
}
