//! `hilo._hilo.World`: hilo-sim's deterministic rigid-body world (PD motors, PGS contacts,
//! terrain) stepped from Python, with its sensor readings as numpy arrays.

use crate::errors;
use crate::model::Model;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::sync::MutexExt;
use pyo3::types::PyDict;
use std::sync::Mutex;

/// A simulated robot on a terrain.
#[pyclass(module = "hilo._hilo")]
pub struct World {
    pub(crate) inner: Mutex<hilo_sim::World>,
}

impl World {
    pub(crate) fn lock(&self) -> std::sync::MutexGuard<'_, hilo_sim::World> {
        // GIL released while waiting (see env.rs)
        Python::attach(|py| self.inner.lock_py_attached(py).unwrap_or_else(|p| p.into_inner()))
    }
}

fn vec(a: Option<PyReadonlyArray1<'_, f64>>, name: &str, n: usize, default: f64) -> PyResult<Vec<f64>> {
    match a {
        None => Ok(vec![default; n]),
        Some(a) => {
            let v = a.as_slice().map_err(|_| errors::config(format!("{name} must be a contiguous float64 array")))?;
            if v.len() != n {
                return Err(errors::config(format!("{name} has length {}, expected {n} (one per joint)", v.len())));
            }
            Ok(v.to_vec())
        }
    }
}

#[pymethods]
impl World {
    /// `model` on `terrain` (TOML text, e.g. `'type = "incline"\nangle_deg = 10'`; flat ground
    /// when `None`), physics step `dt` (s); the robot starts standing.
    #[new]
    #[pyo3(signature = (model, terrain = None, dt = 0.001))]
    fn new(model: &Model, terrain: Option<&str>, dt: f64) -> PyResult<Self> {
        let terrain = match terrain {
            None => hilo_sim::Terrain::Flat { height: 0.0 },
            Some(t) => hilo_sim::Terrain::from_toml(t).map_err(errors::sim)?,
        };
        let cfg = hilo_sim::SimConfig { dt, ..Default::default() };
        let mut w = hilo_sim::World::new(model.inner.clone(), terrain, cfg).map_err(errors::sim)?;
        w.reset_standing(model.inner.standing_height).map_err(errors::sim)?;
        Ok(World { inner: Mutex::new(w) })
    }

    /// Puts the robot in its standing pose with the base at `height` (m; the model's standing
    /// height when `None`), at rest.
    #[pyo3(signature = (height = None))]
    fn reset_standing(&self, height: Option<f64>) -> PyResult<()> {
        let mut w = self.lock();
        let h = height.unwrap_or(w.model().standing_height);
        w.reset_standing(h).map_err(errors::sim)
    }

    /// Sets configuration `q` (nq) and velocity `v` (nv).
    fn reset(&self, q: PyReadonlyArray1<'_, f64>, v: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        let (q, v) = (q.as_slice().map_err(|_| errors::config("q must be contiguous"))?, v.as_slice().map_err(|_| errors::config("v must be contiguous"))?);
        self.lock().reset(q, v).map_err(errors::sim)
    }

    /// The motor command held until the next call: per joint, τ = kp (q_des − q) + kd (qd_des −
    /// q̇) + tau_ff, clipped by the motor's torque–speed curve. Omitted arrays are zero.
    #[pyo3(signature = (q_des = None, qd_des = None, kp = None, kd = None, tau_ff = None))]
    fn set_command(&self, q_des: Option<PyReadonlyArray1<'_, f64>>, qd_des: Option<PyReadonlyArray1<'_, f64>>, kp: Option<PyReadonlyArray1<'_, f64>>, kd: Option<PyReadonlyArray1<'_, f64>>, tau_ff: Option<PyReadonlyArray1<'_, f64>>) -> PyResult<()> {
        let mut w = self.lock();
        let n = w.model().nj();
        let cmd = hilo_sim::MotorCommand { q_des: vec(q_des, "q_des", n, 0.0)?, qd_des: vec(qd_des, "qd_des", n, 0.0)?, kp: vec(kp, "kp", n, 0.0)?, kd: vec(kd, "kd", n, 0.0)?, tau_ff: vec(tau_ff, "tau_ff", n, 0.0)? };
        w.set_command(&cmd).map_err(errors::sim)
    }

    /// Advances `n` physics steps (GIL released). A divergence raises `SimulationError`; the
    /// world must then be reset.
    #[pyo3(signature = (n = 1))]
    fn step(&self, py: Python<'_>, n: usize) -> PyResult<()> {
        let mut g = self.lock();
        let w = &mut *g;
        py.detach(|| (0..n).try_for_each(|_| w.step())).map_err(errors::sim)
    }

    /// External force (N) and torque (N m) on the base, world frame, until changed.
    fn set_external_wrench(&self, force: [f64; 3], torque: [f64; 3]) {
        self.lock().set_external_wrench(force.into(), torque.into());
    }

    /// Configuration: base position (m), quaternion w x y z, joint angles (rad).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.lock().q())
    }
    /// Velocity: base linear (m/s) and angular (rad/s) velocity in the base frame, joint rates.
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.lock().v())
    }
    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.lock().time()
    }
    /// Active contact points after the last step.
    #[getter]
    fn num_contacts(&self) -> usize {
        self.lock().contacts().len()
    }

    /// Sensor readings after the last step: base pose and velocities (truth), IMU (noisy),
    /// joint positions/velocities/torques (true and measured), foot contacts and forces (N,
    /// world).
    fn sensors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let w = self.lock();
        let s = w.sensors();
        let d = PyDict::new(py);
        let v3 = |v: &hilo_model::spatial::Vec3| [v.x, v.y, v.z];
        d.set_item("time", s.time)?;
        d.set_item("base_position", v3(&s.base_position))?;
        d.set_item("base_quaternion", s.base_quaternion)?;
        d.set_item("base_linear_velocity_world", v3(&s.base_linear_velocity_world))?;
        d.set_item("base_linear_velocity", v3(&s.base_linear_velocity))?;
        d.set_item("base_angular_velocity", v3(&s.base_angular_velocity))?;
        d.set_item("imu_angular_velocity", v3(&s.imu.angular_velocity))?;
        d.set_item("imu_linear_acceleration", v3(&s.imu.linear_acceleration))?;
        d.set_item("imu_quaternion", s.imu.quaternion)?;
        d.set_item("joint_pos", PyArray1::from_slice(py, &s.joint_pos))?;
        d.set_item("joint_vel", PyArray1::from_slice(py, &s.joint_vel))?;
        d.set_item("joint_torque", PyArray1::from_slice(py, &s.joint_torque))?;
        d.set_item("joint_pos_measured", PyArray1::from_slice(py, &s.joint_pos_measured))?;
        d.set_item("joint_vel_measured", PyArray1::from_slice(py, &s.joint_vel_measured))?;
        d.set_item("foot_contact", s.foot_contact.clone())?;
        d.set_item("foot_force", s.foot_force.iter().map(v3).collect::<Vec<_>>())?;
        Ok(d)
    }
}
