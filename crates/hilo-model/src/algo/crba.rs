//! Composite rigid-body algorithm: the joint-space mass matrix `M(q)`.

use crate::algo::kinematics::joint_placement;
use crate::algo::principal::{rot_kind, rot_sym, rot_vec, RotKind};
use crate::config::base_placement;
use crate::data::Data;
use crate::model::{Model, BASE};
use crate::spatial::{skew, Inertia, Mat3, Se3, Vec3};
use nalgebra::DMatrix;

/// A rigid inertia in "origin form" (mass, first moment `h = m·c`, rotational inertia about the
/// frame origin): composites add component-wise, with no division or parallel-axis shift.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct OriginInertia {
    m: f64,
    h: Vec3,
    io: Mat3,
}

impl OriginInertia {
    fn from_inertia(i: &Inertia) -> Self {
        Self { m: i.mass, h: i.com * i.mass, io: i.inertia_about_origin() }
    }

    /// The same inertia expressed in the parent frame of `li`.
    #[inline]
    fn in_parent(&self, li: &Se3, kind: RotKind) -> Self {
        let hr = rot_vec(kind, &li.rot, &self.h);
        let ir = rot_sym(kind, &li.rot, &self.io);
        let t = &li.trans;
        // shift of origin: −[t]×[hr]× − [hr]×[t]× − m[t]×[t]×, with [a]×[b]× = b aᵀ − (a·b) I
        let cross = hr * t.transpose() + t * hr.transpose();
        let tt = t * t.transpose();
        let diag = 2.0 * t.dot(&hr) + self.m * t.norm_squared();
        let io = ir - cross - tt * self.m + Mat3::from_diagonal_element(diag);
        Self { m: self.m, h: hr + t * self.m, io }
    }

    #[inline]
    fn add_assign(&mut self, o: &Self) {
        self.m += o.m;
        self.h += o.h;
        self.io += o.io;
    }
}

/// Mass matrix at `q` (armature on the joint diagonal); writes both triangles of
/// `data.mass_matrix` and returns it. Also updates `data.li_m_i` (the mass matrix does not
/// depend on the base pose, so world placements are not computed).
pub fn crba<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> &'a DMatrix<f64> {
    assert_eq!(q.len(), model.nq(), "crba: q has size {}, nq = {}", q.len(), model.nq());
    data.li_m_i[BASE] = base_placement(q);
    for i in 1..model.bodies.len() {
        data.li_m_i[i] = joint_placement(model, i, q[6 + i]);
    }
    crba_at_placements(model, data)
}

/// [`crba`] from the parent-relative placements already in `data.li_m_i` (written by
/// [`crate::forward_kinematics`] or [`crate::forward_kinematics_bodies`] at the same `q`), so a
/// caller that needs kinematics anyway does not recompute the joint rotations.
pub fn crba_at_placements<'a>(model: &Model, data: &'a mut Data) -> &'a DMatrix<f64> {
    let nb = model.bodies.len();
    for i in 0..nb {
        data.ycrb[i] = OriginInertia::from_inertia(&model.bodies[i].inertia);
    }
    for i in (1..nb).rev() {
        let child = data.ycrb[i].in_parent(&data.li_m_i[i], rot_kind(model, i));
        data.ycrb[model.bodies[i].parent].add_assign(&child);
    }
    let nv = model.nv();
    // column-major storage: entry (r, c) at r + c·nv; each joint writes its column and row
    let m = data.mass_matrix.as_mut_slice();
    for i in 1..nb {
        let j = 6 + i - 1;
        let axis = model.joints[i - 1].axis;
        let y = &data.ycrb[i];
        // F = Y·S with S = (0, axis): (axis × h, I_o·axis)
        let mut f_lin = axis.cross(&y.h);
        let mut f_ang = y.io * axis;
        m[j + j * nv] = axis.dot(&f_ang) + model.joints[i - 1].armature;
        let mut k = i;
        loop {
            let li = &data.li_m_i[k];
            let kind = rot_kind(model, k);
            f_lin = rot_vec(kind, &li.rot, &f_lin);
            f_ang = rot_vec(kind, &li.rot, &f_ang) + li.trans.cross(&f_lin);
            k = model.bodies[k].parent;
            if k == BASE {
                let col = &mut m[j * nv..j * nv + 6];
                col[..3].copy_from_slice(f_lin.as_slice());
                col[3..].copy_from_slice(f_ang.as_slice());
                for r in 0..3 {
                    m[j + r * nv] = f_lin[r];
                    m[j + (3 + r) * nv] = f_ang[r];
                }
                break;
            }
            let val = model.joints[k - 1].axis.dot(&f_ang);
            m[(5 + k) + j * nv] = val;
            m[j + (5 + k) * nv] = val;
        }
    }
    let y0 = &data.ycrb[BASE];
    let hx = skew(&y0.h);
    for c in 0..3 {
        for r in 0..3 {
            m[r + c * nv] = if r == c { y0.m } else { 0.0 };
            m[r + (3 + c) * nv] = -hx[(r, c)];
            m[(3 + r) + c * nv] = hx[(r, c)];
            m[(3 + r) + (3 + c) * nv] = y0.io[(r, c)];
        }
    }
    &data.mass_matrix
}
