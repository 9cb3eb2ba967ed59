//! Contact behaviour: drop and settle vs the static solution, creep on a slope, box on an incline.
use crate::common::*;
use hilo_model::spatial::{skew, Vec3};
use hilo_model::{frame_jacobian, forward_kinematics, rnea, Data, Model, ReferenceFrame};
use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion};
use hilo_sim::{MotorCommand, SimConfig, Terrain, World};

const KP: f64 = 100.0;
const KD: f64 = 2.0;

/// Configuration from the unknowns of the static problem: base position, rotation increment
/// (applied on the right of `quat0`), joints.
fn config_of(model: &Model, quat0: &UnitQuaternion<f64>, x: &DVector<f64>) -> Vec<f64> {
    let mut q = vec![0.0; model.nq()];
    q[..3].copy_from_slice(&x.as_slice()[..3]);
    let r = quat0 * UnitQuaternion::from_scaled_axis(Vec3::new(x[3], x[4], x[5]));
    let r = r.into_inner();
    q[3..7].copy_from_slice(&[r.w, r.i, r.j, r.k]);
    q[7..].copy_from_slice(&x.as_slice()[6..6 + model.nj()]);
    q
}

/// Residual of the static PD stance with the foot spheres resting at `feet` (centre targets):
/// foot positions (12) and `g(q) − Σ J_cᵀ f_c − [0; kp (q_des − q)]` (18), unknowns (base 6,
/// joints 12, contact forces 12, world).
fn static_residual(model: &Model, quat0: &UnitQuaternion<f64>, feet: &[Vec3], x: &DVector<f64>) -> DVector<f64> {
    let nv = model.nv();
    let q = config_of(model, quat0, x);
    let mut d = Data::new(model);
    forward_kinematics(model, &mut d, &q);
    let mut res = DVector::zeros(12 + nv);
    let zero = vec![0.0; nv];
    let g = rnea(model, &mut d, &q, &zero, &zero).clone();
    for r in 0..nv {
        res[12 + r] = g[r];
    }
    for j in 0..model.nj() {
        res[12 + 6 + j] -= KP * (model.default_joint_pos[j] - q[7 + j]);
    }
    let mut jac = DMatrix::zeros(6, nv);
    for (i, leg) in model.legs.iter().enumerate() {
        let p = d.o_m_f[leg.foot_frame].trans;
        for k in 0..3 {
            res[3 * i + k] = p[k] - feet[i][k];
        }
        // force acts at the sphere bottom: J_bottom = J_lin − [d]× J_ang, d = −r ez
        frame_jacobian(model, &d, leg.foot_frame, ReferenceFrame::World, &mut jac);
        let dvec = Vec3::new(0.0, 0.0, -0.02);
        let jl = jac.fixed_view::<3, 18>(0, 0) - skew(&dvec) * jac.fixed_view::<3, 18>(3, 0);
        let f = Vec3::new(x[18 + 3 * i], x[19 + 3 * i], x[20 + 3 * i]);
        let gf = jl.transpose() * f;
        for r in 0..nv {
            res[12 + r] -= gf[r];
        }
    }
    res
}

/// Newton's method with a finite-difference Jacobian from the sim's rest state.
fn static_solution(model: &Model, w: &World) -> (Vec<f64>, Vec<f64>) {
    let q = w.q();
    let quat0 = UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[4], q[5], q[6]));
    let mut d = Data::new(model);
    forward_kinematics(model, &mut d, q);
    let feet: Vec<Vec3> = model.legs.iter().map(|l| {
        let p = d.o_m_f[l.foot_frame].trans;
        Vec3::new(p.x, p.y, 0.02)
    }).collect();
    let mut x = DVector::zeros(30);
    for k in 0..3 {
        x[k] = q[k];
    }
    for j in 0..12 {
        x[6 + j] = q[7 + j];
    }
    for i in 0..4 {
        x[20 + 3 * i] = model.total_mass() * 9.81 / 4.0;
    }
    for _ in 0..30 {
        let r = static_residual(model, &quat0, &feet, &x);
        if r.amax() < 1e-10 {
            break;
        }
        let mut jac = DMatrix::zeros(30, 30);
        for c in 0..30 {
            let mut xp = x.clone();
            let h = 1e-7 * (1.0 + x[c].abs());
            xp[c] += h;
            let rp = static_residual(model, &quat0, &feet, &xp);
            jac.set_column(c, &((rp - &r) / h));
        }
        let dx = jac.lu().solve(&(-r)).expect("static Jacobian singular");
        x += dx;
    }
    let qs = config_of(model, &quat0, &x);
    let tau = (0..12).map(|j| KP * (model.default_joint_pos[j] - qs[7 + j])).collect();
    (qs, tau)
}

#[test]
fn go1_dropped_from_0p4m_settles_at_the_static_solution() {
    for dt in [0.001, 0.002] {
        let mut model = hilo_model::robots::go1();
        // without dry friction the rest state is unique (friction could hold any offset ±0.2 N·m)
        model.joints.iter_mut().for_each(|j| j.friction = 0.0);
        let mut w = World::new(model.clone(), Terrain::default(), SimConfig { dt, ..Default::default() }).unwrap();
        w.set_command(&MotorCommand::pd(&model.default_joint_pos, KP, KD)).unwrap();
        w.reset_standing(0.4).unwrap();
        w.step_n((4.0 / dt) as usize).unwrap();
        let s = w.sensors().clone();
        assert!(s.foot_contact.iter().all(|&c| c), "not on its feet: {:?}", s.foot_contact);
        assert!(w.v().iter().all(|x| x.abs() < 1e-3), "not at rest");
        let (qs, tau_s) = static_solution(&model, &w);
        let dz = s.base_position.z - qs[2];
        let err: f64 = (0..12).map(|j| (s.joint_torque[j] - tau_s[j]).powi(2)).sum::<f64>().sqrt();
        let norm: f64 = tau_s.iter().map(|t| t * t).sum::<f64>().sqrt();
        let worst = (0..12).map(|j| (s.joint_torque[j] - tau_s[j]).abs()).fold(0.0, f64::max);
        let fz: f64 = s.foot_force.iter().map(|f| f.z).sum();
        println!(
            "dt {dt}: settle z {:.5} m, static z {:.5} m (diff {:.3} mm); torque error {:.3} % (worst joint {:.4} N·m of max {:.3}); feet Fz {:.3} N vs m g {:.3} N",
            s.base_position.z, qs[2], dz * 1e3, 100.0 * err / norm, worst, tau_s.iter().fold(0.0f64, |a, t| a.max(t.abs())), fz, model.total_mass() * 9.81
        );
        assert!(dz.abs() < 0.005);
        assert!(err / norm < 0.05);
        assert!((fz - model.total_mass() * 9.81).abs() < 0.01 * model.total_mass() * 9.81);
    }
}

#[test]
fn go1_on_20_degree_slope_creeps_less_than_1mm_per_s() {
    let angle = 20f64.to_radians();
    for dt in [0.001, 0.002] {
        let model = hilo_model::robots::go1();
        let config = SimConfig { dt, friction: 0.6, ..Default::default() };
        let mut w = World::new(model.clone(), Terrain::Incline { angle }, config).unwrap();
        w.set_command(&MotorCommand::pd(&model.default_joint_pos, KP, KD)).unwrap();
        let mut q = model.standing_configuration();
        let n = Vec3::new(-angle.sin(), 0.0, angle.cos());
        let base = n * (model.standing_height + 0.002);
        q[..3].copy_from_slice(base.as_slice());
        q[3..7].copy_from_slice(&quat_y(-angle));
        w.reset(&q, &vec![0.0; model.nv()]).unwrap();
        w.step_n((2.0 / dt) as usize).unwrap();
        let p0 = w.sensors().base_position;
        let t = 3.0;
        w.step_n((t / dt) as usize).unwrap();
        let p1 = w.sensors().base_position;
        let creep = (p1 - p0).norm() / t;
        println!("slope 20°, μ 0.6, dt {dt}: creep {:.4} mm/s, contacts {}, feet {:?}", creep * 1e3, w.sensors().num_contacts, w.sensors().foot_contact);
        assert!(w.sensors().foot_contact.iter().all(|&c| c));
        assert!(creep < 1e-3);
    }
}

/// Box on an incline of `angle` with friction `mu`: displacement along the slope after `t` s.
fn box_slide(angle: f64, mu: f64, t: f64) -> f64 {
    let size = Vec3::new(0.2, 0.2, 0.1);
    let model = box_model(size, 2.0);
    let dt = 0.001;
    let mut w = World::new(model.clone(), Terrain::Incline { angle }, SimConfig { dt, friction: mu, ..Default::default() }).unwrap();
    let n = Vec3::new(-angle.sin(), 0.0, angle.cos());
    let c = n * (size.z / 2.0);
    let mut q = vec![0.0; 7];
    q[..3].copy_from_slice(c.as_slice());
    q[3..7].copy_from_slice(&quat_y(-angle));
    w.reset(&q, &[0.0; 6]).unwrap();
    w.step_n((t / dt) as usize).unwrap();
    (w.sensors().base_position - c).norm()
}

#[test]
fn box_on_incline_slides_iff_tan_theta_exceeds_mu() {
    let mu = 0.5;
    let t = 1.0;
    for tan in [0.3, 0.45, 0.49, 0.51, 0.55, 0.7] {
        let angle = f64::atan(tan);
        let s = box_slide(angle, mu, t);
        let a = 9.81 * (angle.sin() - mu * angle.cos());
        let expect = if a > 0.0 { 0.5 * a * t * t } else { 0.0 };
        println!("tan θ {tan} (μ {mu}): slid {:.5} m, Coulomb {:.5} m", s, expect);
        if tan < mu {
            assert!(s < 1e-4, "box slid {s} m at tan θ {tan} < μ");
        } else {
            assert!(s > 1e-3 && (s - expect).abs() < 0.03 * expect + 1e-3, "slid {s}, expected {expect}");
        }
    }
}
