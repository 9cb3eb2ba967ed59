//! Articulated-body algorithm: forward dynamics `a = M(q)⁻¹ (τ − h(q, v))` in O(n).

use crate::algo::kinematics::joint_placement;
use crate::config::base_placement;
use crate::data::Data;
use crate::model::{Model, BASE};
use crate::spatial::{rotate_symmetric, skew, Mat3, Motion, Se3, Vec3};
use nalgebra::{DVector, Matrix6, Vector6};

/// `X* · ia · X*ᵀ`: a 6×6 (linear, angular) spatial inertia from child to parent coordinates,
/// written with 3×3 blocks (about half the flops of two dense 6×6 products).
#[inline]
fn transform_inertia_to_parent(m: &Se3, ia: &Matrix6<f64>) -> Matrix6<f64> {
    let r = &m.rot;
    let a: Mat3 = ia.fixed_view::<3, 3>(0, 0).into_owned();
    let b: Mat3 = ia.fixed_view::<3, 3>(0, 3).into_owned();
    let c: Mat3 = ia.fixed_view::<3, 3>(3, 3).into_owned();
    let ra = rotate_symmetric(r, &a);
    let rb = r * b * r.transpose();
    let rc = rotate_symmetric(r, &c);
    let t = skew(&m.trans);
    let at = ra * t;
    let top_right = rb - at;
    let tb = t * rb;
    let bottom_right = rc + tb + tb.transpose() - t * at;
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&ra);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&top_right);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&top_right.transpose());
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&bottom_right);
    out
}

#[inline]
fn v6(lin: &Vec3, ang: &Vec3) -> Vector6<f64> {
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

#[inline]
fn lin(v: &Vector6<f64>) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

#[inline]
fn ang(v: &Vector6<f64>) -> Vec3 {
    Vec3::new(v[3], v[4], v[5])
}

/// Forward dynamics at `(q, v)` under generalised forces `tau` (nv; the first six act on the
/// base as a wrench in the base frame, usually zero); writes and returns `data.ddq`.
///
/// The base part of `ddq` is the time derivative of the base-frame velocity components, the
/// same quantity RNEA takes. Armature enters the joint inertias. Writes `data.li_m_i`, `data.v`,
/// `data.a` (not the world placements: call [`crate::forward_kinematics`] for those). Returns `None` if the
/// base articulated inertia is not positive definite (non-physical model or non-finite state).
pub fn aba<'a>(model: &Model, data: &'a mut Data, q: &[f64], v: &[f64], tau: &[f64]) -> Option<&'a DVector<f64>> {
    assert_eq!(q.len(), model.nq(), "aba: q has size {}, nq = {}", q.len(), model.nq());
    assert_eq!(v.len(), model.nv(), "aba: v has size {}, nv = {}", v.len(), model.nv());
    assert_eq!(tau.len(), model.nv(), "aba: tau has size {}, nv = {}", tau.len(), model.nv());
    let nb = model.bodies.len();
    // pass 1: kinematics, velocity-product terms, rigid inertias and bias forces
    let m0 = base_placement(q);
    data.li_m_i[BASE] = m0;
    let v0 = Motion::new(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
    data.v[BASE] = v0;
    let i0 = &model.bodies[BASE].inertia;
    data.ia[BASE] = i0.matrix();
    data.pa[BASE] = v0.cross_force(&i0.mul_motion(&v0)).to_vector();
    for i in 1..nb {
        let p = model.bodies[i].parent;
        let axis = model.joints[i - 1].axis;
        let li = joint_placement(model, i, q[6 + i]);
        data.li_m_i[i] = li;
        let vj = Motion::new(Vec3::zeros(), axis * v[5 + i]);
        let vi = li.inv_act_motion(&data.v[p]) + vj;
        data.c[i] = vi.cross_motion(&vj);
        let inertia = &model.bodies[i].inertia;
        data.ia[i] = inertia.matrix();
        data.pa[i] = vi.cross_force(&inertia.mul_motion(&vi)).to_vector();
        data.v[i] = vi;
    }
    // pass 2: articulated inertias and bias forces, leaves to root
    for i in (1..nb).rev() {
        let j = i - 1;
        let joint = &model.joints[j];
        let axis = joint.axis;
        let ia = data.ia[i];
        // U = IA·S with S = (0, axis)
        let u = ia.fixed_view::<6, 3>(0, 3) * axis;
        let d = axis.dot(&ang(&u)) + joint.armature;
        let dinv = 1.0 / d;
        let uu = tau[6 + j] - axis.dot(&ang(&data.pa[i]));
        data.u[i] = u;
        data.dinv[i] = dinv;
        data.uu[i] = uu;
        let p = model.bodies[i].parent;
        let ia_a = ia - u * u.transpose() * dinv;
        let c = data.c[i];
        let pa_a = data.pa[i] + ia_a * v6(&c.lin, &c.ang) + u * (uu * dinv);
        let li = &data.li_m_i[i];
        data.ia[p] += transform_inertia_to_parent(li, &ia_a);
        let fl = li.rot * lin(&pa_a);
        let fa = li.rot * ang(&pa_a) + li.trans.cross(&fl);
        data.pa[p] += v6(&fl, &fa);
    }
    // pass 3: accelerations, root to leaves (gravity enters as a fictitious base acceleration)
    let rhs = Vector6::new(tau[0], tau[1], tau[2], tau[3], tau[4], tau[5]) - data.pa[BASE];
    let chol = data.ia[BASE].cholesky()?;
    let a0 = chol.solve(&rhs);
    let g_local = m0.rot.tr_mul(&model.gravity);
    data.a[BASE] = Motion::new(lin(&a0), ang(&a0));
    let base_acc = lin(&a0) + g_local;
    for k in 0..3 {
        data.ddq[k] = base_acc[k];
        data.ddq[3 + k] = a0[3 + k];
    }
    for i in 1..nb {
        let j = i - 1;
        let p = model.bodies[i].parent;
        let mut ai = data.li_m_i[i].inv_act_motion(&data.a[p]) + data.c[i];
        let qdd = (data.uu[i] - data.u[i].dot(&v6(&ai.lin, &ai.ang))) * data.dinv[i];
        ai.ang += model.joints[j].axis * qdd;
        data.a[i] = ai;
        data.ddq[6 + j] = qdd;
    }
    if data.ddq.iter().all(|x| x.is_finite()) { Some(&data.ddq) } else { None }
}
