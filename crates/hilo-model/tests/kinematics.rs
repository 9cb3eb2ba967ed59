//! Forward kinematics, Jacobians, frame velocities and centroidal quantities against finite
//! differences.

use crate::alloc_counter::allocations;
use crate::common::{models, states};
use hilo_model::config::integrate;
use hilo_model::spatial::Vec3;
use hilo_model::{centroidal, forward_kinematics, forward_kinematics_velocity, frame_jacobian, frame_velocity, point_jacobian_world, Data, ReferenceFrame};
use nalgebra::{DMatrix, Matrix3xX};

/// Angular velocity vector ω with dR/dt ≈ [ω]× R from two rotations 2h apart.
fn omega_world(r1: &nalgebra::Matrix3<f64>, r0: &nalgebra::Matrix3<f64>, mid: &nalgebra::Matrix3<f64>, h: f64) -> Vec3 {
    let w = (r1 - r0) / (2.0 * h) * mid.transpose();
    Vec3::new(w[(2, 1)] - w[(1, 2)], w[(0, 2)] - w[(2, 0)], w[(1, 0)] - w[(0, 1)]) * 0.5
}

#[test]
fn frame_jacobians_match_finite_differences() {
    let h = 1e-6;
    for model in models() {
        let mut data = Data::new(&model);
        let nv = model.nv();
        let mut jw = DMatrix::zeros(6, nv);
        let mut jl = DMatrix::zeros(6, nv);
        for (q, _, _) in states(&model, 5, 10) {
            forward_kinematics(&model, &mut data, &q);
            let mid: Vec<_> = data.o_m_f.clone();
            for f in 0..model.frames.len() {
                frame_jacobian(&model, &data, f, ReferenceFrame::World, &mut jw);
                frame_jacobian(&model, &data, f, ReferenceFrame::Local, &mut jl);
                let mut d0 = Data::new(&model);
                let mut d1 = Data::new(&model);
                for k in 0..nv {
                    let mut e = vec![0.0; nv];
                    e[k] = 1.0;
                    let mut qp = vec![0.0; model.nq()];
                    let mut qm = vec![0.0; model.nq()];
                    integrate(&model, &q, &e, h, &mut qp);
                    integrate(&model, &q, &e, -h, &mut qm);
                    forward_kinematics(&model, &mut d1, &qp);
                    forward_kinematics(&model, &mut d0, &qm);
                    let dp = (d1.o_m_f[f].trans - d0.o_m_f[f].trans) / (2.0 * h);
                    let w = omega_world(&d1.o_m_f[f].rot, &d0.o_m_f[f].rot, &mid[f].rot, h);
                    for r in 0..3 {
                        assert!((jw[(r, k)] - dp[r]).abs() < 1e-7, "{} frame {} lin col {k}", model.name, model.frames[f].name);
                        assert!((jw[(3 + r, k)] - w[r]).abs() < 1e-7, "{} frame {} ang col {k}", model.name, model.frames[f].name);
                    }
                    let rt = mid[f].rot.transpose();
                    let dpl = rt * dp;
                    let wl = rt * w;
                    for r in 0..3 {
                        assert!((jl[(r, k)] - dpl[r]).abs() < 1e-7);
                        assert!((jl[(3 + r, k)] - wl[r]).abs() < 1e-7);
                    }
                }
            }
        }
    }
}

#[test]
fn frame_velocity_and_point_jacobian_agree_with_the_full_jacobian() {
    for model in models() {
        let mut data = Data::new(&model);
        let nv = model.nv();
        let mut j = DMatrix::zeros(6, nv);
        let mut jp = Matrix3xX::zeros(nv);
        for (q, v, _) in states(&model, 5, 11) {
            forward_kinematics_velocity(&model, &mut data, &q, &v);
            let vv = nalgebra::DVector::from_column_slice(&v);
            for f in 0..model.frames.len() {
                for rf in [ReferenceFrame::World, ReferenceFrame::Local] {
                    frame_jacobian(&model, &data, f, rf, &mut j);
                    let jv = &j * &vv;
                    let fv = frame_velocity(&model, &data, f, rf);
                    let expect = [fv.lin.x, fv.lin.y, fv.lin.z, fv.ang.x, fv.ang.y, fv.ang.z];
                    for r in 0..6 {
                        assert!((jv[r] - expect[r]).abs() < 1e-10);
                    }
                }
                frame_jacobian(&model, &data, f, ReferenceFrame::World, &mut j);
                point_jacobian_world(&model, &data, f, &mut jp);
                assert!((j.rows(0, 3) - &jp).amax() < 1e-14);
            }
        }
    }
}

#[test]
fn centroidal_momentum_matches_finite_differences_of_body_motion() {
    let h = 1e-6;
    for model in models() {
        let mut data = Data::new(&model);
        for (q, v, _) in states(&model, 5, 12) {
            let c = centroidal(&model, &mut data, &q, &v);
            assert!((c.mass - model.total_mass()).abs() < 1e-12);
            let mut qp = vec![0.0; model.nq()];
            let mut qm = vec![0.0; model.nq()];
            integrate(&model, &q, &v, h, &mut qp);
            integrate(&model, &q, &v, -h, &mut qm);
            let mut d1 = Data::new(&model);
            let mut d0 = Data::new(&model);
            forward_kinematics(&model, &mut d1, &qp);
            forward_kinematics(&model, &mut d0, &qm);
            forward_kinematics(&model, &mut data, &q);
            // independent sum over bodies: m ċ_i and I_i ω_i + c_i × m ċ_i about the CoM
            let mut lin = Vec3::zeros();
            let mut ang = Vec3::zeros();
            for (i, b) in model.bodies.iter().enumerate() {
                let ci = |d: &Data| d.o_m_i[i].act_point(&b.inertia.com);
                let vc = (ci(&d1) - ci(&d0)) / (2.0 * h);
                let w = omega_world(&d1.o_m_i[i].rot, &d0.o_m_i[i].rot, &data.o_m_i[i].rot, h);
                let r = data.o_m_i[i].rot;
                let iw = r * b.inertia.inertia * r.transpose();
                lin += vc * b.inertia.mass;
                ang += iw * w + (ci(&data) - c.com).cross(&(vc * b.inertia.mass));
            }
            assert!((lin - c.linear_momentum).norm() < 1e-6 * (1.0 + lin.norm()));
            assert!((ang - c.angular_momentum).norm() < 1e-6 * (1.0 + ang.norm()));
            assert!((c.com_velocity * c.mass - lin).norm() < 1e-6 * (1.0 + lin.norm()));
        }
    }
}

#[test]
fn kinematics_do_not_allocate() {
    let model = hilo_model::robots::go1();
    let mut data = Data::new(&model);
    let (q, v, _) = states(&model, 1, 13).remove(0);
    let mut j = DMatrix::zeros(6, model.nv());
    let mut jp = Matrix3xX::zeros(model.nv());
    let feet = model.foot_frames();
    let n = allocations(|| {
        forward_kinematics_velocity(&model, &mut data, &q, &v);
        for &f in &feet {
            frame_jacobian(&model, &data, f, ReferenceFrame::World, &mut j);
            point_jacobian_world(&model, &data, f, &mut jp);
            let _ = frame_velocity(&model, &data, f, ReferenceFrame::World);
        }
    });
    assert_eq!(n, 0);
}
