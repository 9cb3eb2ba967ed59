//! Oracle tests of the condensed MPC: prediction and cost against a step-by-step rollout, KKT
//! of the solved QP, a standing robot carrying its weight, swing legs, warm start, fallback.

use super::condensed::{ConvexMpc, MpcInput, velocity_reference};
use super::srb::{self, State};
use super::{MpcConfig, SrbModel};
use crate::gait::{ContactSchedule, GaitGenerator, GaitPreset};
use crate::qp::QpStatus;
use crate::testutil::Rng;
use nalgebra::{Matrix3, Vector3};

fn model() -> SrbModel {
    SrbModel { mass: 12.0, inertia_body: Matrix3::from_diagonal(&Vector3::new(0.07, 0.26, 0.24)), gravity: 9.81 }
}

fn feet() -> [Vector3<f64>; 4] {
    [Vector3::new(0.19, -0.13, -0.26), Vector3::new(0.19, 0.13, -0.26), Vector3::new(-0.19, -0.13, -0.26), Vector3::new(-0.19, 0.13, -0.26)]
}

fn stand_state(vel: [f64; 2]) -> State {
    srb::state(Vector3::new(0.0, 0.0, 0.3), Vector3::new(0.1, -0.2, 0.26), Vector3::zeros(), Vector3::new(vel[0], vel[1], 0.0), 9.81)
}

fn trot_schedule(n: usize) -> ContactSchedule {
    let mut g = GaitGenerator::from_preset(GaitPreset::SlowTrot);
    for _ in 0..60 {
        g.step(0.002);
    }
    g.predict_contacts(n, 0.025)
}

#[test]
fn standing_forces_carry_the_weight() {
    // with a negligible force weight (α = 1e-13; FE's 1e-5 outweighs the µm-scale height errors
    // a force change causes over one 25 ms step) the constant plan u = mg/4 per foot, which has
    // zero state error, is optimal, so the first-step forces sum to m·g
    let cfg = MpcConfig { force_weight: 1e-13, ..MpcConfig::default() };
    let mut mpc = ConvexMpc::new(cfg, model());
    let x0 = stand_state([0.0, 0.0]);
    let mut reference = [State::zeros(); 10];
    velocity_reference(&x0, [0.0, 0.0], 0.0, 0.26, cfg.dt, 9.81, &mut reference);
    let contacts = ContactSchedule::all_stance(10);
    let sol = mpc.build_and_solve(&MpcInput { x0, reference: &reference, feet: feet(), contacts: &contacts });
    assert_eq!(sol.status, QpStatus::Solved);
    assert!(!sol.fallback_used);
    assert_eq!(sol.num_vars, 120);
    let total: Vector3<f64> = sol.forces.iter().sum();
    let mg = 12.0 * 9.81;
    assert!((total.z - mg).abs() < 1e-4 * mg, "Σf_z = {} vs mg = {mg}", total.z);
    assert!(total.x.abs() < 1e-6 && total.y.abs() < 1e-6);
    let torque: Vector3<f64> = (0..4).map(|i| feet()[i].cross(&sol.forces[i])).sum();
    assert!(torque.norm() < 1e-4, "net torque {torque}");
}

#[test]
fn closed_loop_stand_with_fe_weights_settles_at_mg() {
    // FE weights (α = 1e-5) trade height error for force at the end of the horizon, so the first
    // open-loop force is not m·g; re-solving every 2 ms on the SRB model must settle where it is
    let cfg = MpcConfig::default();
    let m = model();
    let mut mpc = ConvexMpc::new(cfg, m);
    let mut x = stand_state([0.0, 0.0]);
    let contacts = ContactSchedule::all_stance(10);
    let mut reference = [State::zeros(); 10];
    let dt_sim = 0.002;
    let mut total = Vector3::zeros();
    for _ in 0..1500 {
        velocity_reference(&x, [0.0, 0.0], 0.0, 0.26, cfg.dt, 9.81, &mut reference);
        let sol = mpc.build_and_solve(&MpcInput { x0: x, reference: &reference, feet: feet(), contacts: &contacts });
        assert_eq!(sol.status, QpStatus::Solved);
        let (a, b) = srb::continuous(&m, x[2], &feet()).unwrap();
        let (ad, bd) = srb::discretise(&a, &b, dt_sim);
        let u = nalgebra::SVector::<f64, 12>::from_fn(|i, _| sol.forces[i / 3][i % 3]);
        x = ad * x + bd * u;
        total = sol.forces.iter().sum();
    }
    let mg = 12.0 * 9.81;
    assert!((total.z - mg).abs() < 1e-3 * mg, "Σf_z = {} vs mg = {mg}", total.z);
    assert!(x.fixed_rows::<3>(9).norm() < 1e-3, "velocity {}", x.fixed_rows::<3>(9));
    assert!((x[5] - 0.26).abs() < 0.02, "height {}", x[5]);
    assert!(x[0].abs() < 1e-3 && x[1].abs() < 1e-3);
}

#[test]
fn condensed_prediction_and_cost_match_rollout() {
    let cfg = MpcConfig { horizon: 7, ..MpcConfig::default() };
    let mut mpc = ConvexMpc::new(cfg, model());
    let mut rng = Rng::new(4);
    let mut x0 = stand_state([0.4, -0.1]);
    x0[0] = 0.05;
    x0[7] = -0.2;
    let mut reference = [State::zeros(); 7];
    velocity_reference(&x0, [1.0, 0.2], 0.5, 0.27, cfg.dt, 9.81, &mut reference);
    let contacts = trot_schedule(7);
    mpc.build(&MpcInput { x0, reference: &reference, feet: feet(), contacts: &contacts }).unwrap();
    let p = mpc.problem();
    let n = p.n;
    assert_eq!(n, 3 * contacts.rows().iter().map(|r| r.iter().filter(|c| **c).count()).sum::<usize>());
    let (ad, bd) = mpc.discrete_model();
    let (ad, bd) = (*ad, *bd);
    let s = cfg.state_weight;
    for _ in 0..5 {
        let u: Vec<f64> = (0..n).map(|_| rng.range(-40.0, 80.0)).collect();
        // rollout with the full 12-force input, swing forces zero
        let mut x = x0;
        let mut rollout = Vec::new();
        let mut off = 0;
        let mut cost = 0.0;
        for k in 0..7 {
            let mut full = nalgebra::SVector::<f64, 12>::zeros();
            for leg in 0..4 {
                if contacts.rows()[k][leg] {
                    for d in 0..3 {
                        full[3 * leg + d] = u[off + d];
                        cost += cfg.force_weight * u[off + d] * u[off + d];
                    }
                    off += 3;
                }
            }
            x = ad * x + bd * full;
            let e = x - reference[k];
            cost += (0..13).map(|j| s[j] * e[j] * e[j]).sum::<f64>();
            rollout.push(x);
        }
        let mut pred = [State::zeros(); 7];
        mpc.predict(&u, &mut pred);
        for k in 0..7 {
            assert!((pred[k] - rollout[k]).abs().max() < 1e-10, "step {k}");
        }
        let mut quad = mpc.constant_cost();
        for i in 0..n {
            quad += p.g[i] * u[i];
            for j in 0..n {
                quad += 0.5 * u[i] * p.h[j * n + i] * u[j];
            }
        }
        assert!((quad - cost).abs() < 1e-9 * (1.0 + cost), "condensed {quad} vs rollout {cost}");
    }
}

#[test]
fn trotting_solution_satisfies_kkt() {
    let cfg = MpcConfig::default();
    let mut mpc = ConvexMpc::new(cfg, model());
    let x0 = stand_state([0.0, 0.0]);
    let mut reference = [State::zeros(); 10];
    // a hard lateral demand so friction rows bind
    velocity_reference(&x0, [1.5, 1.0], 1.0, 0.26, cfg.dt, 9.81, &mut reference);
    let contacts = trot_schedule(10);
    let sol = mpc.build_and_solve(&MpcInput { x0, reference: &reference, feet: feet(), contacts: &contacts });
    assert_eq!(sol.status, QpStatus::Solved);
    assert_eq!(sol.num_vars, 60);
    let p = mpc.problem();
    let scale = 1.0 + p.g.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let r = crate::testutil::kkt(&p, mpc.solver().x(), &[], mpc.solver().lambda_in());
    assert!(r.stationarity < 1e-8 * scale, "stationarity {}", r.stationarity);
    assert!(r.bounds <= 1e-8, "bounds {}", r.bounds);
    assert!(r.complementarity < 1e-8, "complementarity {}", r.complementarity);
    assert!(!mpc.solver().active_set().is_empty(), "friction should bind");
    for leg in 0..4 {
        if !contacts.rows()[0][leg] {
            assert_eq!(sol.forces[leg], Vector3::zeros());
        }
    }
}

#[test]
fn warm_start_repeats_solution_with_fewer_iterations() {
    let cfg = MpcConfig::default();
    let mut mpc = ConvexMpc::new(cfg, model());
    let x0 = stand_state([0.2, 0.0]);
    let mut reference = [State::zeros(); 10];
    velocity_reference(&x0, [1.5, 1.0], 1.0, 0.26, cfg.dt, 9.81, &mut reference);
    let contacts = trot_schedule(10);
    let input = MpcInput { x0, reference: &reference, feet: feet(), contacts: &contacts };
    let a = mpc.build_and_solve(&input);
    let cold = a.iterations;
    let b = mpc.build_and_solve(&input);
    assert!(b.iterations < cold, "warm {} vs cold {cold}", b.iterations);
    for leg in 0..4 {
        assert!((a.forces[leg] - b.forces[leg]).norm() < 1e-7);
    }
}

#[test]
fn failed_solve_uses_the_one_step_fallback() {
    let cfg = MpcConfig { max_iter: 1, ..MpcConfig::default() };
    let mut mpc = ConvexMpc::new(cfg, model());
    let x0 = stand_state([0.0, 0.0]);
    let mut reference = [State::zeros(); 10];
    velocity_reference(&x0, [1.5, 1.0], 1.0, 0.26, cfg.dt, 9.81, &mut reference);
    let contacts = trot_schedule(10);
    let sol = mpc.build_and_solve(&MpcInput { x0, reference: &reference, feet: feet(), contacts: &contacts });
    assert_eq!(sol.status, QpStatus::MaxIterations);
    assert!(sol.fallback_used);
    let total: Vector3<f64> = sol.forces.iter().sum();
    assert!(total.z > 0.0);
    for leg in 0..4 {
        let f = sol.forces[leg];
        if contacts.rows()[0][leg] {
            assert!(f.x.abs() <= cfg.mu * f.z + 1e-8 && f.y.abs() <= cfg.mu * f.z + 1e-8);
        } else {
            assert_eq!(f, Vector3::zeros());
        }
    }
    // bad input is a status, not a panic
    let mut bad = x0;
    bad[3] = f64::NAN;
    let sol = mpc.build_and_solve(&MpcInput { x0: bad, reference: &reference, feet: feet(), contacts: &contacts });
    assert!(matches!(sol.status, QpStatus::BadInput(_)) && sol.fallback_used);
}

