//! Sim-to-sim from Python: a Python object as the physics engine of hilo's worlds
//! ([`hilo_sim::ExternalPhysics`]), registered for every env core made afterwards
//! ([`hilo_tasks::core::backend`]), and a task's own evaluation run on it (`evaluate`).
//!
//! The engine is any object with
//! `step(q, v, q_des, qd_des, kp, kd, tau_ff, strength, force, torque, dt) -> (q, v, tau, foot_force)`
//! (numpy arrays; `foot_force` is `[num_legs, 3]`, N, world) and
//! `randomize(mass, com, inertia, friction)`; the factory is called as
//! `factory(model: Model, terrain: Terrain)` for each new world.

use crate::errors;
use crate::model::Model;
use hilo_model::spatial::Vec3;
use hilo_sim::{BaseInertia, ExternalHandle, ExternalPhysics, ExternalStep};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use std::sync::{Arc, Mutex};

/// The ground of a world, as the engine must model it.
#[pyclass(module = "hilo._hilo", frozen)]
pub struct Terrain {
    inner: hilo_sim::Terrain,
}

#[pymethods]
impl Terrain {
    /// A terrain from hilo's TOML (`type = "flat" | "incline" | "stairs" | "rough" | ...`).
    #[new]
    fn new(toml: &str) -> PyResult<Self> {
        Ok(Terrain { inner: hilo_sim::Terrain::from_toml(toml).map_err(errors::sim)? })
    }
    /// True for flat ground at height 0.
    fn is_flat(&self) -> bool {
        matches!(self.inner, hilo_sim::Terrain::Flat { height } if height == 0.0)
    }
    /// Ground height (m) at world (x, y).
    fn height(&self, x: f64, y: f64) -> f64 {
        self.inner.height(x, y)
    }
    /// Heights on the grid x0 + i dx, y0 + j dx: float64 `[ny, nx]` (row j, column i).
    fn heights<'py>(&self, py: Python<'py>, x0: f64, y0: f64, dx: f64, nx: usize, ny: usize) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        if !(dx > 0.0) || nx == 0 || ny == 0 || nx * ny > 1 << 26 {
            return Err(errors::config(format!("grid {nx} x {ny} with spacing {dx} m is not usable")));
        }
        let v: Vec<f64> = (0..ny).flat_map(|j| (0..nx).map(move |i| (i, j))).map(|(i, j)| self.inner.height(x0 + i as f64 * dx, y0 + j as f64 * dx)).collect();
        Ok(numpy::ndarray::Array2::from_shape_vec((ny, nx), v).expect("ny x nx").into_pyarray(py))
    }
    /// The terrain as hilo's TOML.
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.inner).map_err(|e| errors::config(e.to_string()))
    }
}

struct PyEngine {
    obj: Py<PyAny>,
}

fn py_text(py: Python<'_>, e: PyErr) -> String {
    let tb = e.traceback(py).and_then(|t| t.format().ok()).unwrap_or_default();
    format!("{e}\n{tb}")
}

impl ExternalPhysics for PyEngine {
    fn step(&mut self, s: ExternalStep<'_>) -> Result<(), String> {
        Python::attach(|py| {
            let a = |x: &[f64]| PyArray1::from_slice(py, x);
            let c = s.command;
            let args = (a(s.q), a(s.v), a(&c.q_des), a(&c.qd_des), a(&c.kp), a(&c.kd), a(&c.tau_ff), a(s.strength), [s.wrench.0.x, s.wrench.0.y, s.wrench.0.z], [s.wrench.1.x, s.wrench.1.y, s.wrench.1.z], s.dt);
            let out = self.obj.call_method1(py, "step", args).map_err(|e| py_text(py, e))?;
            let (q, v, tau, feet): (PyReadonlyArray1<f64>, PyReadonlyArray1<f64>, PyReadonlyArray1<f64>, PyReadonlyArray2<f64>) = out.extract(py).map_err(|e| format!("step() must return (q, v, tau, foot_force) float64 arrays: {e}"))?;
            let copy = |name: &str, src: &PyReadonlyArray1<f64>, dst: &mut [f64]| -> Result<(), String> {
                let v = src.as_slice().map_err(|e| format!("{name}: {e}"))?;
                if v.len() != dst.len() {
                    return Err(format!("step() returned {name} of length {}, expected {}", v.len(), dst.len()));
                }
                dst.copy_from_slice(v);
                Ok(())
            };
            copy("q", &q, s.q)?;
            copy("v", &v, s.v)?;
            copy("tau", &tau, s.joint_torque)?;
            let f = feet.as_array();
            if f.shape()[1] != 3 || f.shape()[0] < s.foot_force.len() {
                return Err(format!("step() returned foot_force of shape {:?}, expected [{}, 3]", feet.shape(), s.foot_force.len()));
            }
            for (l, out) in s.foot_force.iter_mut().enumerate() {
                *out = Vec3::new(f[[l, 0]], f[[l, 1]], f[[l, 2]]);
            }
            Ok(())
        })
    }

    fn randomize(&mut self, base: BaseInertia, friction: f64) -> Result<(), String> {
        Python::attach(|py| {
            let i = base.inertia;
            let inertia = [[i[(0, 0)], i[(0, 1)], i[(0, 2)]], [i[(1, 0)], i[(1, 1)], i[(1, 2)]], [i[(2, 0)], i[(2, 1)], i[(2, 2)]]];
            self.obj.call_method1(py, "randomize", (base.mass, [base.com.x, base.com.y, base.com.z], inertia, friction)).map(|_| ()).map_err(|e| py_text(py, e))
        })
    }
}

/// Makes every env core built from now on step its robot with engines from `factory(model,
/// terrain)` (`None`: hilo-sim again). See the module docs for the engine's methods.
#[pyfunction]
#[pyo3(signature = (factory))]
pub fn set_physics_backend(factory: Option<Py<PyAny>>) {
    let Some(factory) = factory else {
        hilo_tasks::core::backend::set_physics_backend(None);
        return;
    };
    let f = move |model: &hilo_model::Model, terrain: &hilo_sim::Terrain| -> Result<ExternalHandle, String> {
        Python::attach(|py| {
            let m = Py::new(py, Model { inner: model.clone() }).map_err(|e| py_text(py, e))?;
            let t = Py::new(py, Terrain { inner: terrain.clone() }).map_err(|e| py_text(py, e))?;
            let obj = factory.call1(py, (m, t)).map_err(|e| py_text(py, e))?;
            Ok(ExternalHandle(Arc::new(Mutex::new(PyEngine { obj }))))
        })
    };
    hilo_tasks::core::backend::set_physics_backend(Some(Arc::new(f)));
}

/// Runs task `task`'s own evaluation of `checkpoint` (the task is detected from the checkpoint
/// when `None`) on the current physics backend; returns `(json_text, report_text)`. `sets`
/// are the task's eval options (`hilo eval TASK --set`), `seconds` and `seed` as on the CLI.
#[pyfunction]
#[pyo3(signature = (checkpoint, task = None, sets = Vec::new(), seconds = None, seed = 1000))]
pub fn evaluate(py: Python<'_>, checkpoint: std::path::PathBuf, task: Option<&str>, sets: Vec<String>, seconds: Option<f64>, seed: u64) -> PyResult<(String, String)> {
    let entry = match task {
        Some(t) => hilo_tasks::registry::find(t).map_err(errors::task)?,
        None => hilo_tasks::registry::detect(&checkpoint).map_err(errors::task)?.0,
    };
    let o = hilo_tasks::registry::RunOptions { seconds, seed, sets };
    let (j, text) = py.detach(|| entry.eval(&checkpoint, &o)).map_err(errors::task)?;
    Ok((serde_json::to_string_pretty(&j).map_err(|e| errors::config(e.to_string()))?, text))
}
