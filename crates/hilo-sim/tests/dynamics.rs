//! Contact-free dynamics against analytic solutions and conservation laws.
use crate::common::*;
use hilo_model::config::SplitMix64;
use hilo_model::{centroidal, Data};
use hilo_sim::World;

/// Momentum drift bound relative to the motion's momentum scale (first-order integrator, dt 1 ms, 2 s).
const MOMENTUM_TOL: f64 = 2e-3;

#[test]
fn free_fall_matches_analytic() {
    let dt = 0.001;
    let model = hilo_model::robots::go1();
    let mut w = World::new(model.clone(), no_ground(), free_config(dt)).unwrap();
    let mut q = model.standing_configuration();
    q[2] = 10.0;
    let mut v = vec![0.0; model.nv()];
    v[0] = 0.5;
    v[2] = 2.0;
    w.reset(&q, &v).unwrap();
    let n = 1000;
    w.step_n(n).unwrap();
    let t = n as f64 * dt;
    let g = 9.81;
    // semi-implicit Euler of a constant acceleration: z_n = z0 + vz0 t − g dt² n(n+1)/2
    let z_discrete = 10.0 + 2.0 * t - g * dt * dt * (n * (n + 1)) as f64 / 2.0;
    let z_exact = 10.0 + 2.0 * t - 0.5 * g * t * t;
    let s = w.sensors();
    println!("free fall 1 s: z {:.9} discrete {:.9} exact {:.9}; vz {:.9}", s.base_position.z, z_discrete, z_exact, s.base_linear_velocity_world.z);
    assert!((s.base_position.z - z_discrete).abs() < 1e-9);
    assert!((s.base_position.z - z_exact).abs() <= 0.5 * g * dt * t + 1e-9);
    assert!((s.base_linear_velocity_world.z - (2.0 - g * t)).abs() < 1e-9);
    assert!((s.base_position.x - 0.5 * t).abs() < 1e-9);
    // limp joints in uniform gravity keep their angles
    for j in 0..model.nj() {
        assert!((s.joint_pos[j] - model.default_joint_pos[j]).abs() < 1e-9);
    }
}

fn random_motion(model: &hilo_model::Model, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = SplitMix64::new(seed);
    let mut q = model.standing_configuration();
    q[2] = 100.0;
    let mut v = vec![0.0; model.nv()];
    for k in 3..6 {
        v[k] = rng.uniform(-1.0, 1.0);
    }
    for k in 6..model.nv() {
        v[k] = rng.uniform(-2.0, 2.0);
    }
    (q, v)
}

#[test]
fn energy_drift_below_0p1_percent_over_10s() {
    let dt = 0.001;
    let model = conservative_go1(true);
    let mut w = World::new(model.clone(), no_ground(), free_config(dt)).unwrap();
    let (q, mut v) = random_motion(&model, 7);
    v[2] = 9.81 * 5.0; // thrown up: back at the start height after 10 s
    w.reset(&q, &v).unwrap();
    let (ke0, pe0) = w.energy();
    let mut worst: f64 = 0.0;
    let mut max_dpe: f64 = 0.0;
    for _ in 0..10 {
        w.step_n(1000).unwrap();
        let (ke, pe) = w.energy();
        worst = worst.max((ke + pe - ke0 - pe0).abs());
        max_dpe = max_dpe.max((pe - pe0).abs());
    }
    let scale = ke0 + max_dpe;
    println!("energy: E0 scale {scale:.3} J, worst |dE| {worst:.4e} J = {:.4e} %", 100.0 * worst / scale);
    assert!(worst / scale < 1e-3);
}

/// Worst (linear, angular, kinetic-energy) drifts over 2 s relative to the motion's scales.
fn zero_g_drifts(dt: f64) -> (f64, f64, f64) {
    let model = conservative_go1(false);
    let mut w = World::new(model.clone(), no_ground(), free_config(dt)).unwrap();
    let (q, v) = random_motion(&model, 11);
    w.reset(&q, &v).unwrap();
    let mut d = Data::new(&model);
    let c0 = centroidal(&model, &mut d, w.q(), w.v());
    let (ke0, _) = w.energy();
    let (mut wl, mut wh, mut we) = (0.0f64, 0.0f64, 0.0f64);
    let n = (0.1 / dt).round() as usize;
    for _ in 0..20 {
        w.step_n(n).unwrap();
        let c = centroidal(&model, &mut d, w.q(), w.v());
        wl = wl.max((c.linear_momentum - c0.linear_momentum).norm());
        wh = wh.max((c.angular_momentum - c0.angular_momentum).norm());
        we = we.max((w.energy().0 - ke0).abs() / ke0);
    }
    // momentum scales of the motion: sqrt(2 m KE) and sqrt(2 I KE), I the mean principal inertia
    let p_scale = (2.0 * c0.mass * ke0).sqrt();
    let l_scale = (2.0 * c0.inertia.trace() / 3.0 * ke0).sqrt();
    (wl / p_scale, wh / l_scale, we)
}

#[test]
fn momentum_conserved_in_zero_gravity_to_first_order() {
    let a = zero_g_drifts(0.001);
    let b = zero_g_drifts(0.0005);
    println!("zero g, 2 s, relative drifts (linear, angular, KE): dt 1 ms ({:.3e}, {:.3e}, {:.3e}); dt 0.5 ms ({:.3e}, {:.3e}, {:.3e})", a.0, a.1, a.2, b.0, b.1, b.2);
    assert!(a.0 < MOMENTUM_TOL && a.1 < MOMENTUM_TOL, "momentum drift {a:?}");
    assert!(a.2 < 5e-3, "kinetic energy drift {a:?}");
    // first-order integrator: halving dt halves the drift
    assert!(b.0 < 0.6 * a.0 && b.1 < 0.6 * a.1 && b.2 < 0.6 * a.2, "no first-order convergence: {a:?} vs {b:?}");
}
