//! Frame Jacobians: `J(q)` with `[v_frame; ω_frame] = J(q) · v`.

use crate::data::Data;
use crate::model::{Model, BASE};
use crate::spatial::{skew, Vec3};
use crate::algo::kinematics::ReferenceFrame;
use nalgebra::{DMatrix, Matrix3xX};

/// Writes the 6 × nv Jacobian of frame `frame` into `out` (rows: linear, angular) in the axes of
/// `rf`. Needs [`crate::forward_kinematics`] at the current `q`. Columns of joints not on the
/// frame's chain are zero.
pub fn frame_jacobian(model: &Model, data: &Data, frame: usize, rf: ReferenceFrame, out: &mut DMatrix<f64>) {
    assert_eq!(out.shape(), (6, model.nv()), "frame_jacobian: out must be 6 x nv");
    out.fill(0.0);
    let p = data.o_m_f[frame].trans;
    let mut body = model.frames[frame].body;
    while body != BASE {
        let j = body - 1;
        let m = &data.o_m_i[body];
        let a = m.rot * model.joints[j].axis;
        let lin = a.cross(&(p - m.trans));
        for k in 0..3 {
            out[(k, 6 + j)] = lin[k];
            out[(3 + k, 6 + j)] = a[k];
        }
        body = model.bodies[body].parent;
    }
    let m0 = &data.o_m_i[BASE];
    let r0 = m0.rot;
    let lin_ang = -skew(&(p - m0.trans)) * r0;
    for r in 0..3 {
        for c in 0..3 {
            out[(r, c)] = r0[(r, c)];
            out[(r, 3 + c)] = lin_ang[(r, c)];
            out[(3 + r, 3 + c)] = r0[(r, c)];
        }
    }
    if rf == ReferenceFrame::Local {
        let rt = data.o_m_f[frame].rot.transpose();
        for c in 0..model.nv() {
            let l = rt * Vec3::new(out[(0, c)], out[(1, c)], out[(2, c)]);
            let w = rt * Vec3::new(out[(3, c)], out[(4, c)], out[(5, c)]);
            for k in 0..3 {
                out[(k, c)] = l[k];
                out[(3 + k, c)] = w[k];
            }
        }
    }
}

/// Writes the 3 × nv world-frame linear Jacobian of the origin of frame `frame` (e.g. a foot
/// point) into `out`. Needs [`crate::forward_kinematics`]. The fast path for contact points.
pub fn point_jacobian_world(model: &Model, data: &Data, frame: usize, out: &mut Matrix3xX<f64>) {
    assert_eq!(out.ncols(), model.nv(), "point_jacobian_world: out must be 3 x nv");
    out.fill(0.0);
    let p = data.o_m_f[frame].trans;
    let mut body = model.frames[frame].body;
    while body != BASE {
        let m = &data.o_m_i[body];
        let a = m.rot * model.joints[body - 1].axis;
        out.set_column(5 + body, &a.cross(&(p - m.trans)));
        body = model.bodies[body].parent;
    }
    let m0 = &data.o_m_i[BASE];
    let lin_ang = -skew(&(p - m0.trans)) * m0.rot;
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&m0.rot);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&lin_ang);
}
