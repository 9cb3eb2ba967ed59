//! Oracle tests of the GRF solvers: the 12×12 normal equations, closed form = QP when nothing
//! binds, optimality of the QP against random feasible points, binding friction.

use super::*;
use crate::qp::QpStatus;
use crate::testutil::Rng;
use nalgebra::{SMatrix, SVector};

fn standing(accel: [f64; 6], contacts: [bool; 4]) -> GrfProblem {
    GrfProblem {
        accel_des: Vector6::from_column_slice(&accel),
        mass: 12.0,
        inertia: Matrix3::from_diagonal(&Vector3::new(0.07, 0.26, 0.24)),
        feet: [
            Vector3::new(0.19, -0.13, -0.26),
            Vector3::new(0.19, 0.13, -0.26),
            Vector3::new(-0.19, -0.13, -0.26),
            Vector3::new(-0.19, 0.13, -0.26),
        ],
        contacts,
        rot_world_frame: Matrix3::identity(),
        gravity: 9.81,
    }
}

/// Objective (Mf − b)ᵀQ(Mf − b) + w_f‖f‖² of the QP.
fn objective(p: &GrfProblem, c: &GrfConfig, f: &[Vector3<f64>; 4]) -> f64 {
    let (_, cost) = evaluate(p, &c.acc_weight, f);
    cost + c.force_reg * f.iter().map(|v| v.norm_squared()).sum::<f64>()
}

fn feasible(p: &GrfProblem, c: &GrfConfig, f: &[Vector3<f64>; 4], tol: f64) -> bool {
    (0..4).all(|i| {
        let fw = p.rot_world_frame * f[i];
        if !p.contacts[i] {
            return f[i].norm() == 0.0;
        }
        fw.z >= c.fz_min - tol && fw.z <= c.fz_max + tol && fw.x.abs() <= c.mu * fw.z + tol && fw.y.abs() <= c.mu * fw.z + tol
    })
}

#[test]
fn closed_form_matches_normal_equations() {
    let c = GrfConfig::default();
    let mut p = standing([0.5, -0.3, 1.0, 2.0, -1.0, 0.5], [true, false, true, true]);
    p.rot_world_frame = nalgebra::Rotation3::from_euler_angles(0.1, -0.05, 0.3).into_inner();
    let inv = p.inertia.try_inverse().unwrap();
    // M (6×12) with the swing column zeroed; f = (MᵀQM + w I)⁻¹ MᵀQ b
    let mut m = SMatrix::<f64, 6, 12>::zeros();
    for i in 0..4 {
        if p.contacts[i] {
            m.fixed_view_mut::<6, 3>(0, 3 * i).copy_from(&foot_block(p.mass, &inv, &p.feet[i]));
        }
    }
    let q = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::<f64, 6>::from_column_slice(&c.acc_weight));
    let lhs = m.transpose() * q * m + SMatrix::<f64, 12, 12>::identity() * c.force_reg;
    let f_ref = lhs.lu().solve(&(m.transpose() * q * target(&p))).unwrap();
    let f = ClosedFormGrf::new(c).unclipped(&p).unwrap();
    for i in 0..4 {
        for d in 0..3 {
            assert!((f[i][d] - f_ref[3 * i + d]).abs() < 1e-9, "leg {i} axis {d}");
        }
    }
    assert_eq!(f[1], Vector3::zeros());
}

#[test]
fn closed_form_equals_qp_when_no_bound_binds() {
    let c = GrfConfig::default();
    let cf = ClosedFormGrf::new(c);
    let mut qp = GrfQp::new(c);
    let mut rng = Rng::new(3);
    for _ in 0..50 {
        let a = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-2.0, 2.0), rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)];
        let p = standing(a, [true; 4]);
        let s_cf = cf.solve(&p);
        let s_qp = qp.solve(&p);
        assert_eq!(s_qp.status, QpStatus::Solved);
        assert_eq!(s_cf.clipped_legs, 0);
        assert!(qp.solver().active_set().is_empty());
        for i in 0..4 {
            assert!((s_cf.forces[i] - s_qp.forces[i]).norm() < 1e-8);
        }
        assert!((s_cf.cost - s_qp.cost).abs() < 1e-9);
        // standing: vertical forces support the weight plus the demanded vertical acceleration
        let fz: f64 = s_qp.forces.iter().map(|f| f.z).sum();
        assert!((fz - p.mass * (p.gravity + s_qp.accel[2])).abs() < 1e-9);
    }
}

#[test]
fn qp_is_optimal_against_feasible_points() {
    let c = GrfConfig::default();
    let mut qp = GrfQp::new(c);
    let mut rng = Rng::new(9);
    for trial in 0..40 {
        let a = [rng.range(-8.0, 8.0), rng.range(-8.0, 8.0), rng.range(-5.0, 15.0), rng.range(-20.0, 20.0), rng.range(-20.0, 20.0), rng.range(-10.0, 10.0)];
        let contacts = [trial % 4 != 1, trial % 4 != 2, true, trial % 3 != 0];
        let mut p = standing(a, contacts);
        p.rot_world_frame = nalgebra::Rotation3::from_euler_angles(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2), rng.range(-3.0, 3.0)).into_inner();
        let s = qp.solve(&p);
        assert_eq!(s.status, QpStatus::Solved, "trial {trial}");
        assert!(feasible(&p, &c, &s.forces, 1e-8));
        let j = objective(&p, &c, &s.forces);
        // J(f*) ≤ J(f* + t(f_r − f*)) for random feasible f_r (convexity ⇒ optimality test)
        for _ in 0..20 {
            let r = p.rot_world_frame;
            let fr: [Vector3<f64>; 4] = std::array::from_fn(|i| {
                if !contacts[i] {
                    return Vector3::zeros();
                }
                let fz = rng.range(c.fz_min, c.fz_max);
                let w = Vector3::new(rng.range(-1.0, 1.0) * c.mu * fz, rng.range(-1.0, 1.0) * c.mu * fz, fz);
                r.transpose() * w
            });
            for t in [1e-3, 1e-2, 0.1, 1.0] {
                let ft: [Vector3<f64>; 4] = std::array::from_fn(|i| s.forces[i] + t * (fr[i] - s.forces[i]));
                assert!(j <= objective(&p, &c, &ft) + 1e-9 * (1.0 + j), "trial {trial}");
            }
        }
    }
}

#[test]
fn qp_kkt_holds() {
    let c = GrfConfig::default();
    let mut qp = GrfQp::new(c);
    let p = standing([6.0, 0.0, 0.0, 0.0, 0.0, 0.0], [true, false, false, true]);
    assert_eq!(qp.solve(&p).status, QpStatus::Solved);
    let r = crate::testutil::kkt(&qp.last_problem(), qp.solver().x(), &[], qp.solver().lambda_in());
    assert!(r.stationarity < 1e-8, "stationarity {}", r.stationarity);
    assert!(r.bounds <= 1e-9, "bounds {}", r.bounds);
    assert!(r.complementarity < 1e-8, "complementarity {}", r.complementarity);
    assert!(!qp.solver().active_set().is_empty(), "friction binds for a 6 m/s² trot-pair demand");
}

#[test]
fn binding_friction_qp_beats_clipped_closed_form() {
    // 6 m/s² lateral demand on four feet (facts §6: residual 7.5× the QP optimum when binding)
    let c = GrfConfig::default();
    let p = standing([0.0, 6.0, 0.0, 0.0, 0.0, 0.0], [true; 4]);
    let s_cf = ClosedFormGrf::new(c).solve(&p);
    let s_qp = GrfQp::new(c).solve(&p);
    assert!(s_cf.clipped_legs > 0);
    assert_eq!(s_qp.status, QpStatus::Solved);
    let slack = c.force_reg * s_cf.forces.iter().map(|f| f.norm_squared()).sum::<f64>();
    assert!(s_qp.cost <= s_cf.cost + slack, "QP {} vs closed form {}", s_qp.cost, s_cf.cost);
    assert!(objective(&p, &c, &s_qp.forces) <= objective(&p, &c, &s_cf.forces));
    assert!(feasible(&p, &c, &s_cf.forces, 1e-9), "the circular cone lies inside the pyramid");
    assert!(s_qp.cost < 0.5 * s_cf.cost);
}

#[test]
fn warm_start_and_flight_phase() {
    let c = GrfConfig::default();
    let mut qp = GrfQp::new(c);
    let p = standing([0.0, 6.0, 0.0, 1.0, 0.0, 0.0], [true; 4]);
    let cold = qp.solve(&p);
    let cold_iters = qp.solver().iterations();
    let warm = qp.solve(&p);
    assert!(qp.solver().iterations() < cold_iters);
    for i in 0..4 {
        assert!((cold.forces[i] - warm.forces[i]).norm() < 1e-9);
    }
    let flight = qp.solve(&standing([0.0; 6], [false; 4]));
    assert_eq!(flight.status, QpStatus::Solved);
    assert!(flight.forces.iter().all(|f| f.norm() == 0.0));
    assert!((flight.accel[2] + 9.81).abs() < 1e-12, "free fall");
}

#[test]
fn stance_torque_sign() {
    // τ = −Jᵀf computed by hand for an arbitrary Jacobian
    let j = Matrix3::new(0.0, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0, -0.25, -0.1);
    let f = Vector3::new(1.0, 2.0, 50.0);
    let tau = stance_torques(&j, &f);
    assert!((tau - Vector3::new(-0.6, -(0.1 - 12.5), -(0.2 - 5.0))).norm() < 1e-12);
}
