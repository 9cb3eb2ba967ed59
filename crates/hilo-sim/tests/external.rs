//! External physics engines: the world hands each step to the engine with the delayed
//! command, adopts its state, reads contacts and sensors from it, and diverges on its errors.

use hilo_model::robots;
use hilo_model::spatial::Vec3;
use hilo_sim::{BaseInertia, ExternalHandle, ExternalPhysics, ExternalStep, MotorCommand, Randomization, SimConfig, SimError, Terrain, World};
use std::sync::{Arc, Mutex};

/// A ballistic engine: the base falls freely, joints hold; it records what it was given.
#[derive(Default)]
struct Ballistic {
    seen_tau_ff: Vec<f64>,
    base_mass: f64,
    friction: f64,
    fail_at: Option<usize>,
    steps: usize,
    stand_on: Option<usize>,
}

impl ExternalPhysics for Ballistic {
    fn step(&mut self, s: ExternalStep<'_>) -> Result<(), String> {
        self.steps += 1;
        if Some(self.steps) == self.fail_at {
            return Err("solver blew up".into());
        }
        self.seen_tau_ff.push(s.command.tau_ff[0]);
        // base frame = world frame here (identity orientation): v_z -= g dt, z += v_z dt
        s.v[2] -= 9.81 * s.dt;
        s.q[2] += s.v[2] * s.dt;
        s.joint_torque.iter_mut().zip(s.command.tau_ff.iter()).for_each(|(t, f)| *t = *f);
        if let Some(l) = self.stand_on {
            s.foot_force[l] = Vec3::new(0.0, 0.0, 50.0);
        }
        Ok(())
    }
    fn randomize(&mut self, base: BaseInertia, friction: f64) -> Result<(), String> {
        self.base_mass = base.mass;
        self.friction = friction;
        Ok(())
    }
}

fn world(engine: Arc<Mutex<Ballistic>>, latency: usize) -> World {
    let model = robots::by_name("go1").unwrap();
    let mut w = World::new(model, Terrain::Flat { height: 0.0 }, SimConfig { dt: 0.001, ..SimConfig::default() }).unwrap();
    let mut q = w.model().standing_configuration();
    q[2] = 3.0;
    w.reset(&q, &vec![0.0; 18]).unwrap();
    w.set_randomization(&Randomization { latency_steps: latency, payload_mass: 2.0, ..Randomization::default() }).unwrap();
    w.set_external_physics(Some(ExternalHandle(engine))).unwrap();
    w
}

#[test]
fn the_engine_steps_the_world_with_the_delayed_command_and_its_state_is_adopted() {
    let engine = Arc::new(Mutex::new(Ballistic { stand_on: Some(2), ..Ballistic::default() }));
    let mut w = world(engine.clone(), 2);
    let nominal = robots::by_name("go1").unwrap().bodies[0].inertia.mass;
    {
        let e = engine.lock().unwrap();
        assert!((e.base_mass - (nominal + 2.0)).abs() < 1e-12, "randomised base mass passed on: {}", e.base_mass);
        assert!((e.friction - SimConfig::default().friction).abs() < 1e-12);
    }
    // tau_ff = k on step k: with 2 steps of latency the engine sees 0, 0 (the delay line's
    // fill), then 1, 2, ...
    for k in 1..=6 {
        let mut c = MotorCommand::zeros(12);
        c.tau_ff[0] = k as f64;
        w.set_command(&c).unwrap();
        w.step().unwrap();
    }
    assert_eq!(engine.lock().unwrap().seen_tau_ff, vec![0.0, 0.0, 1.0, 2.0, 3.0, 4.0]);
    // ballistic: z = 3 − g dt² n(n+1)/2 after n semi-implicit steps
    let n = 6.0;
    let z = 3.0 - 9.81 * 1e-6 * n * (n + 1.0) / 2.0;
    let s = w.sensors();
    assert!((s.base_position.z - z).abs() < 1e-12, "{} vs {z}", s.base_position.z);
    assert!((w.time() - 0.006).abs() < 1e-12);
    assert_eq!(s.joint_torque[0], 4.0);
    assert_eq!(s.foot_contact, vec![false, false, true, false], "contact from the engine's foot forces");
    assert_eq!(s.foot_force[2], Vec3::new(0.0, 0.0, 50.0));
    // the accelerometer reads the engine's motion: free fall is weightless
    assert!(s.imu.linear_acceleration.norm() < 1e-9, "{:?}", s.imu.linear_acceleration);
}

#[test]
fn an_engine_error_diverges_the_world_and_geometric_contacts_are_still_found() {
    let engine = Arc::new(Mutex::new(Ballistic { fail_at: Some(3), ..Ballistic::default() }));
    let mut w = world(engine, 0);
    w.step().unwrap();
    w.step().unwrap();
    let e = w.step().unwrap_err();
    assert!(matches!(&e, SimError::Diverged { .. }) && e.to_string().contains("solver blew up"), "{e}");
    assert!(w.step().is_err(), "a diverged world refuses to step");

    // a pose that puts the trunk into the ground: the world reports the contact even though
    // the engine computed no impulse
    let engine = Arc::new(Mutex::new(Ballistic::default()));
    let mut w = world(engine, 0);
    let mut q = w.model().standing_configuration();
    q[2] = 0.01;
    w.reset(&q, &vec![0.0; 18]).unwrap();
    w.step().unwrap();
    assert!(!w.contacts().is_empty(), "trunk and legs below the ground make contacts");
}
