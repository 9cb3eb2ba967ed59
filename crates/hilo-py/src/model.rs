//! `hilo._hilo.Model`: a robot model (built-in or imported from URDF) and its export to URDF
//! and MuJoCo MJCF.

use crate::errors;
use numpy::PyArray1;
use pyo3::prelude::*;

/// A rigid-body robot model: Go1 or A1 built in, or any URDF file.
#[pyclass(module = "hilo._hilo", frozen)]
#[derive(Clone)]
pub struct Model {
    pub(crate) inner: hilo_model::Model,
}

#[pymethods]
impl Model {
    /// A built-in robot by name (`"go1"`, `"a1"`).
    #[new]
    #[pyo3(signature = (name = "go1"))]
    fn new(name: &str) -> PyResult<Self> {
        Ok(Model { inner: hilo_model::robots::by_name(name).map_err(errors::model)? })
    }

    /// A robot imported from a URDF file (legs detected from link and joint names). What the
    /// importer approximated or left out (a collision mesh replaced by its bounding box, a mesh
    /// not found) is reported as Python `UserWarning`s naming the link and file.
    #[staticmethod]
    fn from_urdf(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let import = hilo_model::io::from_urdf_file(&path).map_err(errors::model)?;
        for w in &import.warnings {
            let msg = std::ffi::CString::new(format!("{}: {w}", path.display())).unwrap_or_default();
            PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &msg, 1)?;
        }
        Ok(Model { inner: import.model })
    }

    /// Name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }
    /// Configuration size: base position (3), quaternion w x y z (4), joint angles.
    #[getter]
    fn nq(&self) -> usize {
        self.inner.nq()
    }
    /// Velocity size: base linear and angular velocity in the base frame (6), joint rates.
    #[getter]
    fn nv(&self) -> usize {
        self.inner.nv()
    }
    /// Actuated joints.
    #[getter]
    fn nj(&self) -> usize {
        self.inner.nj()
    }
    /// Total mass (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.total_mass()
    }
    /// Base height when standing (m).
    #[getter]
    fn standing_height(&self) -> f64 {
        self.inner.standing_height
    }
    /// Actuated joint names, in the order of joint vectors.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joints.iter().map(|j| j.name.clone()).collect()
    }
    /// Per joint: peak torque (N m), maximum speed (rad/s) and torque–speed curve (`"flat"`:
    /// |τ| ≤ effort; `"linear"`: derated as effort (1 − |q̇| / velocity) when τ and q̇ share a
    /// sign), the motor model hilo-sim applies.
    fn motor_limits(&self) -> Vec<(f64, f64, &'static str)> {
        self.inner.joints.iter().map(|j| (j.motor.effort, j.motor.velocity, match j.motor.curve {
            hilo_model::TorqueSpeedCurve::Flat => "flat",
            hilo_model::TorqueSpeedCurve::Linear => "linear",
        })).collect()
    }

    /// The standing configuration (nq).
    fn standing_configuration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.standing_configuration())
    }
    /// URDF text (with hilo's extension elements: armature, motor curve, default pose).
    fn to_urdf(&self) -> String {
        hilo_model::io::to_urdf(&self.inner)
    }
    /// MuJoCo MJCF text with a floor, torque motors and a `home` keyframe.
    #[pyo3(signature = (timestep = 0.001))]
    fn to_mjcf(&self, timestep: f64) -> PyResult<String> {
        let o = hilo_model::io::MjcfOptions { timestep, ..Default::default() };
        o.validate().map_err(errors::model)?;
        Ok(hilo_model::io::to_mjcf(&self.inner, &o))
    }
    fn __repr__(&self) -> String {
        format!("hilo.Model({:?}, nj={}, mass={:.3} kg)", self.inner.name, self.inner.nj(), self.inner.total_mass())
    }
}
