//! # hilo-py
//!
//! The native module `hilo._hilo` behind the `hilo` Python package: every registered task as
//! a vector environment ([`env::VecEnv`], wrapped as Gymnasium `VectorEnv`/`Env` in
//! `python/hilo/envs.py`), robot models ([`model::Model`]), the simulator ([`world::World`]) and
//! the locomotion controller ([`controller::LocomotionController`]). Errors become the typed
//! Python exceptions of `hilo.errors` ([`errors`]), carrying the Rust error text.

use pyo3::prelude::*;

mod backend;
mod controller;
mod env;
mod errors;
mod model;
mod world;

/// Names of the registered tasks.
#[pyfunction]
fn tasks() -> Vec<&'static str> {
    hilo_tasks::registry::tasks()
        .iter()
        .map(|t| t.name())
        .collect()
}

/// The full run config of `task` (TOML text) from its defaults, an optional file and
/// `key=value` overrides (`task.gait=bound`), validated.
#[pyfunction]
#[pyo3(signature = (task, sets = Vec::new(), config = None))]
fn task_config(
    task: &str,
    sets: Vec<String>,
    config: Option<std::path::PathBuf>,
) -> PyResult<String> {
    let entry = hilo_tasks::registry::find(task).map_err(errors::task)?;
    let t = hilo_tasks::registry::resolve(entry, config.as_deref(), &sets).map_err(errors::task)?;
    toml::to_string(&t).map_err(|e| errors::config(e.to_string()))
}

/// Module initialisation.
#[pymodule]
fn _hilo(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(tasks, m)?)?;
    m.add_function(wrap_pyfunction!(task_config, m)?)?;
    m.add_function(wrap_pyfunction!(backend::set_physics_backend, m)?)?;
    m.add_function(wrap_pyfunction!(backend::evaluate, m)?)?;
    m.add_class::<backend::Terrain>()?;
    m.add_class::<env::VecEnv>()?;
    m.add_class::<model::Model>()?;
    m.add_class::<world::World>()?;
    m.add_class::<controller::LocomotionController>()?;
    Ok(())
}
