//! Recursive Newton–Euler algorithm: inverse dynamics `τ = M(q)·a + h(q, v)`.

use crate::algo::kinematics::{forward_kinematics, joint_placement};
use crate::config::base_placement;
use crate::data::Data;
use crate::model::{Model, BASE};
use crate::spatial::{Motion, Vec3};
use nalgebra::DVector;

/// Generalised forces needed for acceleration `a` at `(q, v)`, gravity included; writes and
/// returns `data.tau`. The base part is the wrench on the base in the base frame (force, moment);
/// joint parts include the armature term `armature · a`. Joint damping and friction are not
/// part of the rigid-body dynamics (the simulator's motor model applies them). Writes
/// `data.li_m_i`, `data.v`, `data.a`, `data.f`; world placements need [`forward_kinematics`].
pub fn rnea<'a>(model: &Model, data: &'a mut Data, q: &[f64], v: &[f64], a: &[f64]) -> &'a DVector<f64> {
    assert_eq!(q.len(), model.nq(), "rnea: q has size {}, nq = {}", q.len(), model.nq());
    assert_eq!(v.len(), model.nv(), "rnea: v has size {}, nv = {}", v.len(), model.nv());
    assert_eq!(a.len(), model.nv(), "rnea: a has size {}, nv = {}", a.len(), model.nv());
    data.li_m_i[BASE] = base_placement(q);
    for i in 1..model.bodies.len() {
        data.li_m_i[i] = joint_placement(model, i, q[6 + i]);
    }
    rnea_at_placements(model, data, v, a)
}

/// [`rnea`] from the placements already in `data.li_m_i` (base placement included), written by
/// [`forward_kinematics`] or [`crate::forward_kinematics_bodies`] at the same `q`.
pub fn rnea_at_placements<'a>(model: &Model, data: &'a mut Data, v: &[f64], a: &[f64]) -> &'a DVector<f64> {
    assert_eq!(v.len(), model.nv(), "rnea: v has size {}, nv = {}", v.len(), model.nv());
    assert_eq!(a.len(), model.nv(), "rnea: a has size {}, nv = {}", a.len(), model.nv());
    let m0 = data.li_m_i[BASE];
    let g_local = m0.rot.tr_mul(&model.gravity);
    let v0 = Motion::new(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
    let a0 = Motion::new(Vec3::new(a[0], a[1], a[2]) - g_local, Vec3::new(a[3], a[4], a[5]));
    data.v[BASE] = v0;
    data.a[BASE] = a0;
    let i0 = &model.bodies[BASE].inertia;
    data.f[BASE] = i0.mul_motion(&a0) + v0.cross_force(&i0.mul_motion(&v0));
    for i in 1..model.bodies.len() {
        let p = model.bodies[i].parent;
        let axis = model.joints[i - 1].axis;
        let li = data.li_m_i[i];
        let vj = Motion::new(Vec3::zeros(), axis * v[5 + i]);
        let vi = li.inv_act_motion(&data.v[p]) + vj;
        let mut ai = li.inv_act_motion(&data.a[p]) + vi.cross_motion(&vj);
        ai.ang += axis * a[5 + i];
        let inertia = &model.bodies[i].inertia;
        data.f[i] = inertia.mul_motion(&ai) + vi.cross_force(&inertia.mul_motion(&vi));
        data.v[i] = vi;
        data.a[i] = ai;
    }
    for i in (1..model.bodies.len()).rev() {
        let j = i - 1;
        let joint = &model.joints[j];
        data.tau[6 + j] = joint.axis.dot(&data.f[i].ang) + joint.armature * a[6 + j];
        let fp = data.li_m_i[i].act_force(&data.f[i]);
        data.f[model.bodies[i].parent] += fp;
    }
    let f0 = data.f[BASE];
    for k in 0..3 {
        data.tau[k] = f0.lin[k];
        data.tau[3 + k] = f0.ang[k];
    }
    &data.tau
}

/// Nonlinear effects `h(q, v) = rnea(q, v, 0)` (Coriolis, centrifugal and gravity); writes
/// `data.tau`.
pub fn nonlinear_effects<'a>(model: &Model, data: &'a mut Data, q: &[f64], v: &[f64]) -> &'a DVector<f64> {
    let zeros = [0.0; 64];
    assert!(model.nv() <= zeros.len(), "nonlinear_effects supports nv <= 64");
    rnea(model, data, q, v, &zeros[..model.nv()])
}

/// [`nonlinear_effects`] from the placements already in `data.li_m_i` (see
/// [`rnea_at_placements`]).
pub fn nonlinear_effects_at_placements<'a>(model: &Model, data: &'a mut Data, v: &[f64]) -> &'a DVector<f64> {
    let zeros = [0.0; 64];
    assert!(model.nv() <= zeros.len(), "nonlinear_effects supports nv <= 64");
    rnea_at_placements(model, data, v, &zeros[..model.nv()])
}

/// Generalised gravity `g(q) = rnea(q, 0, 0)`; writes `data.tau`.
pub fn gravity_torques<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> &'a DVector<f64> {
    let zeros = [0.0; 64];
    assert!(model.nv() <= zeros.len(), "gravity_torques supports nv <= 64");
    forward_kinematics(model, data, q);
    rnea(model, data, q, &zeros[..model.nv()], &zeros[..model.nv()])
}
