//! RNEA, CRBA and ABA checked against each other and against energy.

use crate::alloc_counter::allocations;
use crate::common::{models, rel_err, states};
use hilo_model::{aba, crba, crba_at_placements, forward_kinematics, forward_kinematics_bodies, nonlinear_effects, nonlinear_effects_at_placements, rnea, Data};
use nalgebra::DVector;

#[test]
fn aba_satisfies_crba_rnea_equation() {
    for model in models() {
        let mut data = Data::new(&model);
        for (q, v, tau) in states(&model, 50, 1) {
            let ddq = aba(&model, &mut data, &q, &v, &tau).expect("aba").clone();
            let m = crba(&model, &mut data, &q).clone();
            let h = nonlinear_effects(&model, &mut data, &q, &v).clone();
            let lhs = &m * &ddq + &h;
            let err = rel_err(lhs.as_slice(), &tau);
            assert!(err < 1e-9, "{}: |M a + h - tau| rel = {err:e}", model.name);
            // and RNEA at ABA's output returns tau
            let back = rnea(&model, &mut data, &q, &v, ddq.as_slice()).clone();
            assert!(rel_err(back.as_slice(), &tau) < 1e-9);
        }
    }
}

/// The simulator computes kinematics once and reuses the placements: the `_at_placements`
/// entry points must give exactly what the self-contained algorithms give, after a
/// `forward_kinematics_bodies` at the same q, even when `data` held another state before.
#[test]
fn algorithms_at_precomputed_placements_equal_the_self_contained_ones_bit_for_bit() {
    for model in models() {
        let (mut full, mut reuse) = (Data::new(&model), Data::new(&model));
        let st = states(&model, 20, 7);
        for (k, (q, v, _)) in st.iter().enumerate() {
            // leave `reuse` at a different state first, so stale placements would show
            let (q_prev, v_prev, _) = &st[(k + 1) % st.len()];
            crba(&model, &mut reuse, q_prev);
            nonlinear_effects(&model, &mut reuse, q_prev, v_prev);
            let m = crba(&model, &mut full, q).clone();
            let h = nonlinear_effects(&model, &mut full, q, v).clone();
            forward_kinematics_bodies(&model, &mut reuse, q);
            assert_eq!(crba_at_placements(&model, &mut reuse), &m, "{}: mass matrix", model.name);
            assert_eq!(nonlinear_effects_at_placements(&model, &mut reuse, v), &h, "{}: bias forces", model.name);
            forward_kinematics(&model, &mut full, q);
            assert_eq!(full.o_m_i, reuse.o_m_i, "{}: world placements", model.name);
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_matches_rnea_columns() {
    for model in models() {
        let mut data = Data::new(&model);
        let nv = model.nv();
        for (q, _, _) in states(&model, 20, 2) {
            let m = crba(&model, &mut data, &q).clone();
            assert!((&m - m.transpose()).amax() < 1e-12, "M not symmetric");
            assert!(m.clone().cholesky().is_some(), "M not positive definite");
            let zeros = vec![0.0; nv];
            let g = rnea(&model, &mut data, &q, &zeros, &zeros).clone();
            for i in 0..nv {
                let mut e = vec![0.0; nv];
                e[i] = 1.0;
                let col = rnea(&model, &mut data, &q, &zeros, &e).clone() - &g;
                let err = (col - m.column(i)).amax();
                assert!(err < 1e-10, "column {i} differs by {err:e}");
            }
        }
    }
}

#[test]
fn kinetic_energy_rate_equals_power_without_gravity() {
    // d/dt (½ vᵀ M v) = vᵀ τ when gravity is off: checks ABA and CRBA consistency along a
    // trajectory (an independent relation, not the equation ABA is built from).
    for mut model in models() {
        model.gravity = nalgebra::Vector3::zeros();
        let mut data = Data::new(&model);
        for (q, v, tau) in states(&model, 10, 3) {
            let ddq = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
            let h = 1e-6;
            let energy = |data: &mut Data, q: &[f64], v: &[f64]| {
                let m = crba(&model, data, q).clone();
                let vv = DVector::from_column_slice(v);
                0.5 * vv.dot(&(&m * &vv))
            };
            let step = |s: f64| {
                let vs: Vec<f64> = v.iter().zip(ddq.iter()).map(|(a, b)| a + b * s).collect();
                let mut qs = vec![0.0; model.nq()];
                hilo_model::config::integrate(&model, &q, &v, s, &mut qs);
                (qs, vs)
            };
            let (q1, v1) = step(h);
            let (q0, v0) = step(-h);
            let de = (energy(&mut data, &q1, &v1) - energy(&mut data, &q0, &v0)) / (2.0 * h);
            let power: f64 = v.iter().zip(&tau).map(|(a, b)| a * b).sum();
            assert!((de - power).abs() < 1e-4 * (1.0 + power.abs()), "dE/dt {de} vs power {power}");
        }
    }
}

#[test]
fn free_fall_of_a_standing_robot() {
    for model in models() {
        let mut data = Data::new(&model);
        let q = model.standing_configuration();
        let v = vec![0.0; model.nv()];
        let ddq = aba(&model, &mut data, &q, &v, &v).unwrap();
        assert!((ddq[2] + 9.81).abs() < 1e-12);
        assert!(ddq.rows(6, model.nj()).amax() < 1e-10, "joints accelerate in free fall");
    }
}

#[test]
fn dynamics_do_not_allocate() {
    let model = hilo_model::robots::go1();
    let mut data = Data::new(&model);
    let (q, v, a) = states(&model, 1, 4).remove(0);
    let n = allocations(|| {
        forward_kinematics(&model, &mut data, &q);
        rnea(&model, &mut data, &q, &v, &a);
        crba(&model, &mut data, &q);
        aba(&model, &mut data, &q, &v, &a);
        nonlinear_effects(&model, &mut data, &q, &v);
    });
    assert_eq!(n, 0, "dynamics allocated {n} times");
}
