//! The physics backend of every env core made from now on: hilo-sim's own (the default) or an
//! external engine built per world by a registered factory (sim-to-sim: `tools/sim2sim.py`
//! registers MuJoCo through the Python package, then runs a task's unchanged evaluation).
//! Process-wide on purpose: tasks and their evaluations build their env cores themselves, and a
//! backend chosen here reaches all of them without any task knowing.

use hilo_model::Model;
use hilo_sim::{ExternalHandle, Terrain, World};
use std::sync::{Arc, RwLock};

/// Builds an engine for a world of `model` (as simulated: joint dissipation applied) on
/// `terrain`; the error is the engine's message.
pub type PhysicsFactory = dyn Fn(&Model, &Terrain) -> Result<ExternalHandle, String> + Send + Sync;

static BACKEND: RwLock<Option<Arc<PhysicsFactory>>> = RwLock::new(None);

/// Sets the backend for env cores built from now on (`None`: hilo-sim).
pub fn set_physics_backend(factory: Option<Arc<PhysicsFactory>>) {
    *BACKEND.write().unwrap_or_else(|p| p.into_inner()) = factory;
}

/// Gives `world` an engine from the registered factory, or hilo-sim's own physics when none
/// is set (also dropping an engine it had: a terrain change after the backend was unset).
pub(crate) fn attach(world: &mut World) -> Result<(), crate::TaskError> {
    let factory = BACKEND.read().unwrap_or_else(|p| p.into_inner()).clone();
    let engine = match factory {
        Some(f) => Some(f(world.model(), world.terrain()).map_err(|e| crate::TaskError::Invalid(format!("external physics backend: {e}")))?),
        None => None,
    };
    world.set_external_physics(engine)?;
    Ok(())
}
