//! Forward kinematics: body and frame placements, body and frame velocities.

use crate::config::base_placement;
use crate::data::Data;
use crate::model::{Model, BASE};
use crate::spatial::{is_identity, Mat3, Motion, Se3, Vec3};

/// Rotation about a unit axis by `angle` (Rodrigues), written out to avoid temporaries.
#[inline]
pub(crate) fn joint_rotation(axis: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Mat3::new(
        c + t * x * x,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        c + t * y * y,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        c + t * z * z,
    )
}

/// `parent_M_body` of body `i ≥ 1` at joint angle `qj`.
#[inline]
pub(crate) fn joint_placement(model: &Model, i: usize, qj: f64) -> Se3 {
    let b = &model.bodies[i];
    let r = joint_rotation(&model.joints[i - 1].axis, qj);
    // most URDF joints do not rotate their frame; skipping the product saves ~10 % of ABA
    let rot = if is_identity(&b.placement.rot) { r } else { b.placement.rot * r };
    Se3 { rot, trans: b.placement.trans }
}

fn check_q(model: &Model, q: &[f64]) {
    assert_eq!(q.len(), model.nq(), "q has size {} but the model needs nq = {}", q.len(), model.nq());
}

/// Computes `data.li_m_i`, `data.o_m_i` (bodies) and `data.o_m_f` (frames) at configuration `q`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    forward_kinematics_bodies(model, data, q);
    update_frame_placements(model, data);
}

/// [`forward_kinematics`] without the frames: `data.li_m_i` and `data.o_m_i` only (what a
/// simulator step needs; `data.o_m_f` is left as it was).
pub fn forward_kinematics_bodies(model: &Model, data: &mut Data, q: &[f64]) {
    check_q(model, q);
    data.o_m_i[BASE] = base_placement(q);
    data.li_m_i[BASE] = data.o_m_i[BASE];
    for i in 1..model.bodies.len() {
        let li = joint_placement(model, i, q[6 + i]);
        data.o_m_i[i] = data.o_m_i[model.bodies[i].parent].compose(&li);
        data.li_m_i[i] = li;
    }
}

/// Recomputes `data.o_m_f` from `data.o_m_i` (after [`forward_kinematics`]).
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for (k, f) in model.frames.iter().enumerate() {
        data.o_m_f[k] = data.o_m_i[f.body].compose(&f.placement);
    }
}

/// [`forward_kinematics`] plus body spatial velocities `data.v` (own frame) at `(q, v)`.
pub fn forward_kinematics_velocity(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    forward_kinematics(model, data, q);
    assert_eq!(v.len(), model.nv(), "v has size {} but the model needs nv = {}", v.len(), model.nv());
    data.v[BASE] = Motion::new(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
    for i in 1..model.bodies.len() {
        let p = model.bodies[i].parent;
        let mut vi = data.li_m_i[i].inv_act_motion(&data.v[p]);
        vi.ang += model.joints[i - 1].axis * v[5 + i];
        data.v[i] = vi;
    }
}

/// Which axes a frame quantity is expressed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// World-aligned axes, at the frame's origin (Pinocchio's LOCAL_WORLD_ALIGNED): the linear
    /// part is the velocity of the frame's origin in world coordinates.
    World,
    /// The frame's own axes, at its origin (Pinocchio's LOCAL).
    Local,
}

/// Spatial velocity of frame `frame` (after [`forward_kinematics_velocity`]).
pub fn frame_velocity(model: &Model, data: &Data, frame: usize, rf: ReferenceFrame) -> Motion {
    let f = &model.frames[frame];
    let local = f.placement.inv_act_motion(&data.v[f.body]);
    match rf {
        ReferenceFrame::Local => local,
        ReferenceFrame::World => {
            let r = &data.o_m_f[frame].rot;
            Motion::new(r * local.lin, r * local.ang)
        }
    }
}
