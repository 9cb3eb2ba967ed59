//! Bad commands are errors, divergence is reported and reset, and runs are deterministic.
use crate::common::*;
use hilo_model::spatial::Vec3;
use hilo_sim::bench::scenario_command;
use hilo_sim::{Divergence, MotorCommand, RandomizationRanges, Scenario, SensorNoise, SimConfig, SimError, Terrain, World};

#[test]
fn nan_and_bad_commands_are_errors_not_panics() {
    let mut w = go1_standing(SimConfig::default(), 100.0, 2.0);
    let nj = w.model().nj();
    let good = w.command().clone();
    let mut bad = MotorCommand::torque(&vec![0.0; nj]);
    bad.tau_ff[4] = f64::NAN;
    assert!(matches!(w.set_command(&bad), Err(SimError::InvalidCommand { field: "tau_ff", joint: 4, .. })));
    let mut neg = good.clone();
    neg.kp[0] = -1.0;
    assert!(matches!(w.set_command(&neg), Err(SimError::InvalidCommand { field: "kp", joint: 0, .. })));
    let mut inf = good.clone();
    inf.q_des[11] = f64::INFINITY;
    assert!(matches!(w.set_command(&inf), Err(SimError::InvalidCommand { field: "q_des", joint: 11, .. })));
    assert!(matches!(w.set_command(&MotorCommand::zeros(3)), Err(SimError::Size { .. })));
    // the previous command stays in force
    assert_eq!(w.command(), &good);
    w.step_n(10).unwrap();
    let nanq = vec![f64::NAN; w.model().nq()];
    assert!(w.reset(&nanq, &vec![0.0; w.model().nv()]).is_err());
}

#[test]
fn divergence_is_detected_reported_and_cleared_by_reset() {
    let mut w = go1_standing(SimConfig::default(), 100.0, 2.0);
    w.set_external_wrench(Vec3::new(0.0, 0.0, -1e9), Vec3::zeros());
    let err = w.step_n(100).unwrap_err();
    println!("divergence: {err}");
    assert!(matches!(err, SimError::Diverged { reason: Divergence::EnergyRunaway { .. } | Divergence::Penetration { .. } | Divergence::NonFinite { .. }, .. }));
    assert!(w.divergence().is_some());
    assert_eq!(w.step(), Err(err));
    let h = w.model().standing_height;
    w.reset_standing(h).unwrap();
    assert!(w.divergence().is_none());
    w.step_n(100).unwrap();
}

fn trot_run(seed: u64, steps: usize) -> World {
    let model = hilo_model::robots::go1();
    let mut w = World::new(model.clone(), Terrain::Rough { amplitude: 0.02, cell_size: 0.2, seed: 3 }, SimConfig { dt: 0.002, ..Default::default() }).unwrap();
    let mut rng = hilo_model::config::SplitMix64::new(seed);
    let ranges = RandomizationRanges { payload_mass: [0.0, 2.0], com_shift: [-0.02, 0.02], friction_scale: [0.6, 1.2], motor_strength: [0.9, 1.1], latency_steps: [0, 3] };
    w.set_randomization(&ranges.sample(model.nj(), &mut rng)).unwrap();
    w.set_sensor_noise(SensorNoise { gyro: 0.005, accel: 0.005, orientation: 0.003, joint_pos: 0.001, joint_vel: 0.01, joint_torque: 0.1 });
    w.seed(seed);
    w.reset_standing(model.standing_height + 0.03).unwrap();
    let mut cmd = w.command().clone();
    for k in 0..steps {
        scenario_command(&model, Scenario::Trot, w.time(), &mut cmd);
        w.set_command(&cmd).unwrap();
        if k == 300 {
            w.push_base(Vec3::new(0.3, 0.2, 0.0));
        }
        w.step().unwrap();
    }
    w
}

#[test]
fn same_seed_and_commands_give_bitwise_identical_trajectories() {
    let a = trot_run(42, 1500);
    let b = trot_run(42, 1500);
    assert_eq!(a.q(), b.q());
    assert_eq!(a.v(), b.v());
    assert_eq!(a.sensors(), b.sensors());
    let c = trot_run(43, 1500);
    assert_ne!(a.q(), c.q());
    // a clone is an exact save point
    let mut s1 = trot_run(7, 500);
    let mut s2 = s1.clone();
    for _ in 0..500 {
        s1.step().unwrap();
        s2.step().unwrap();
    }
    assert_eq!(s1.q(), s2.q());
    assert_eq!(s1.sensors(), s2.sensors());
}
