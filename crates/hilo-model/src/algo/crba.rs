//! Composite rigid-body algorithm: the joint-space mass matrix `M(q)`.

use crate::algo::kinematics::joint_placement;
use crate::config::base_placement;
use crate::data::Data;
use crate::model::{Model, BASE};
use crate::spatial::{Motion, Vec3};
use nalgebra::DMatrix;

/// Mass matrix at `q` (armature on the joint diagonal); writes both triangles of
/// `data.mass_matrix` and returns it. Also updates `data.li_m_i` and `data.o_m_i`.
pub fn crba<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> &'a DMatrix<f64> {
    assert_eq!(q.len(), model.nq(), "crba: q has size {}, nq = {}", q.len(), model.nq());
    let nb = model.bodies.len();
    data.o_m_i[BASE] = base_placement(q);
    data.li_m_i[BASE] = data.o_m_i[BASE];
    for i in 0..nb {
        data.ycrb[i] = model.bodies[i].inertia;
        if i > 0 {
            let li = joint_placement(model, i, q[6 + i]);
            data.o_m_i[i] = data.o_m_i[model.bodies[i].parent].compose(&li);
            data.li_m_i[i] = li;
        }
    }
    for i in (1..nb).rev() {
        let p = model.bodies[i].parent;
        let child = data.ycrb[i].transformed(&data.li_m_i[i]);
        data.ycrb[p] = data.ycrb[p].add(&child);
    }
    let m = &mut data.mass_matrix;
    for i in 1..nb {
        let j = i - 1;
        let axis = model.joints[j].axis;
        let mut f = data.ycrb[i].mul_motion(&Motion::new(Vec3::zeros(), axis));
        m[(6 + j, 6 + j)] = axis.dot(&f.ang) + model.joints[j].armature;
        let mut k = i;
        loop {
            f = data.li_m_i[k].act_force(&f);
            k = model.bodies[k].parent;
            if k == BASE {
                for r in 0..3 {
                    m[(r, 6 + j)] = f.lin[r];
                    m[(3 + r, 6 + j)] = f.ang[r];
                    m[(6 + j, r)] = f.lin[r];
                    m[(6 + j, 3 + r)] = f.ang[r];
                }
                break;
            }
            let val = model.joints[k - 1].axis.dot(&f.ang);
            m[(5 + k, 6 + j)] = val;
            m[(6 + j, 5 + k)] = val;
        }
    }
    let base = data.ycrb[BASE].matrix();
    m.view_mut((0, 0), (6, 6)).copy_from(&base);
    &data.mass_matrix
}
