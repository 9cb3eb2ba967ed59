//! Centroidal quantities: total mass, centre of mass, composite inertia about the CoM and the
//! centroidal momentum, all in world coordinates.

use crate::algo::kinematics::forward_kinematics_velocity;
use crate::data::Data;
use crate::model::Model;
use crate::spatial::{Inertia, Mat3, Vec3};

/// Centroidal state of the whole robot, world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Centroidal {
    /// Total mass (kg).
    pub mass: f64,
    /// Centre of mass (m).
    pub com: Vec3,
    /// Velocity of the centre of mass (m/s).
    pub com_velocity: Vec3,
    /// Composite rotational inertia about the CoM, world axes (kg·m²).
    pub inertia: Mat3,
    /// Linear momentum (kg·m/s).
    pub linear_momentum: Vec3,
    /// Angular momentum about the CoM (kg·m²/s).
    pub angular_momentum: Vec3,
}

/// Centroidal quantities at `(q, v)`; runs forward kinematics with velocities into `data`.
pub fn centroidal(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Centroidal {
    forward_kinematics_velocity(model, data, q, v);
    let mut total = Inertia::zero();
    let mut lin = Vec3::zeros();
    let mut ang_origin = Vec3::zeros();
    for (i, b) in model.bodies.iter().enumerate() {
        let m = &data.o_m_i[i];
        total = total.add(&b.inertia.transformed(m));
        let h = m.act_force(&b.inertia.mul_motion(&data.v[i]));
        lin += h.lin;
        ang_origin += h.ang;
    }
    let com = total.com;
    Centroidal {
        mass: total.mass,
        com,
        com_velocity: lin / total.mass,
        inertia: total.inertia,
        linear_momentum: lin,
        angular_momentum: ang_origin - com.cross(&lin),
    }
}

/// Centre of mass in world coordinates at `q` (runs forward kinematics into `data`).
pub fn center_of_mass(model: &Model, data: &mut Data, q: &[f64]) -> Vec3 {
    crate::algo::kinematics::forward_kinematics(model, data, q);
    let mut m = 0.0;
    let mut c = Vec3::zeros();
    for (i, b) in model.bodies.iter().enumerate() {
        m += b.inertia.mass;
        c += data.o_m_i[i].act_point(&b.inertia.com) * b.inertia.mass;
    }
    c / m
}
