//! `hilo._hilo.LocomotionController`: hilo-control's gait generator, state estimator, swing
//! and stance control (closed-form GRF, GRF QP or convex MPC, optionally WBIC) driving a
//! [`World`] at the control rate.

use crate::errors;
use crate::model::Model;
use crate::world::World;
use hilo_control::controller::{Command, ControllerConfig};
use hilo_control::stance::StanceSolver;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Mutex;

/// The low-level locomotion controller of hilo for a quadruped model.
#[pyclass(module = "hilo._hilo")]
pub struct LocomotionController {
    inner: Mutex<hilo_control::controller::LocomotionController>,
    sim_cmd: Mutex<hilo_sim::MotorCommand>,
}

#[pymethods]
impl LocomotionController {
    /// A controller for `model` with gait preset `gait` (walk, crawl, slow-trot, rapid-trot,
    /// fly-trot, pace, pronk, bound), stance solver `solver` (closed-form, qp, mpc), the
    /// whole-body controller on top when `wbc`, and the simulator's base truth instead of the
    /// estimator when `use_truth`.
    #[new]
    #[pyo3(signature = (model, gait = "slow-trot", solver = "qp", wbc = false, use_truth = false))]
    fn new(model: &Model, gait: &str, solver: &str, wbc: bool, use_truth: bool) -> PyResult<Self> {
        let g = hilo_tasks::walk::gait_by_name(gait).ok_or_else(|| errors::config(format!("unknown gait `{gait}` (walk, crawl, slow-trot, rapid-trot, fly-trot, pace, pronk, bound)")))?;
        let mut cfg = ControllerConfig { gait: g.params(), use_truth, use_wbc: wbc, ..ControllerConfig::default() };
        cfg.stance.solver = solver.parse::<StanceSolver>().map_err(errors::config)?;
        let c = hilo_control::controller::LocomotionController::new(&model.inner, cfg).map_err(errors::controller)?;
        Ok(LocomotionController { inner: Mutex::new(c), sim_cmd: Mutex::new(hilo_sim::MotorCommand::zeros(model.inner.nj())) })
    }

    /// Reads `world`'s sensors, computes the motor command for base velocity command (`vx`,
    /// `vy` m/s in the yaw frame, `yaw_rate` rad/s) at base `height` (m; the model's standing
    /// height − 2 cm when `None`) and sets it on `world`; then steps `world` by
    /// `physics_steps` (the control period is `physics_steps × world dt`).
    #[pyo3(signature = (world, vx = 0.0, vy = 0.0, yaw_rate = 0.0, height = None, physics_steps = 2))]
    fn step(&self, py: Python<'_>, world: &World, vx: f64, vy: f64, yaw_rate: f64, height: Option<f64>, physics_steps: usize) -> PyResult<()> {
        if physics_steps == 0 {
            return Err(errors::config("physics_steps must be at least 1"));
        }
        let mut cg = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        let mut cmdg = self.sim_cmd.lock().unwrap_or_else(|p| p.into_inner());
        let mut wg = world.lock();
        let (c, cmd, w) = (&mut *cg, &mut *cmdg, &mut *wg);
        let h = height.unwrap_or(w.model().standing_height - 0.02);
        let dt = w.config().dt * physics_steps as f64;
        py.detach(|| {
            let state = hilo_tasks::bridge::robot_state(w.sensors());
            let out = c.step(&state, &Command::walk(vx, vy, yaw_rate, h), dt);
            hilo_tasks::bridge::sim_command(&out, cmd);
            w.set_command(cmd)?;
            (0..physics_steps).try_for_each(|_| w.step())
        })
        .map_err(errors::sim)
    }

    /// The estimator's base state: position (m, world), linear velocity (m/s, world).
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let e = self.inner.lock().unwrap_or_else(|p| p.into_inner()).estimate();
        let d = PyDict::new(py);
        d.set_item("position", [e.position.x, e.position.y, e.position.z])?;
        d.set_item("velocity", [e.velocity.x, e.velocity.y, e.velocity.z])?;
        Ok(d)
    }
}
