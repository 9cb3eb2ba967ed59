//! Resting contact: a Go1 under PD on flat ground and on a slope.
use crate::common::*;
use hilo_sim::SimConfig;

#[test]
fn standing_go1_sinks_less_than_2mm() {
    for dt in [0.001, 0.002] {
        let mut w = go1_standing(SimConfig { dt, ..Default::default() }, 100.0, 2.0);
        let steps = (3.0 / dt) as usize;
        let mut worst: f64 = 0.0;
        for k in 0..steps {
            w.step().unwrap();
            if k > steps / 3 {
                for c in w.contacts() {
                    worst = worst.max(-c.distance);
                }
            }
        }
        let s = w.sensors();
        println!("dt {dt}: base z {:.5} m, worst penetration {:.3} mm, contacts {}, iters {}", s.base_position.z, worst * 1e3, s.num_contacts, s.solver_iterations);
        assert!(worst < 0.002, "sink {worst}");
        assert!(s.foot_contact.iter().all(|&c| c));
    }
}

#[test]
fn limp_go1_collapses_onto_knees_and_trunk_without_passing_through() {
    use hilo_model::CollisionKind;
    for dt in [0.001, 0.002] {
        let model = hilo_model::robots::go1();
        let mut w = hilo_sim::World::new(model.clone(), hilo_sim::Terrain::default(), SimConfig { dt, ..Default::default() }).unwrap();
        w.reset_standing(model.standing_height + 0.05).unwrap();
        w.step_n((2.0 / dt) as usize).unwrap();
        let kinds: Vec<CollisionKind> = w.contacts().iter().filter(|c| c.impulse.x > 0.0).map(|c| model.collisions[c.collision].kind).collect();
        let deepest = w.contacts().iter().map(|c| -c.distance).fold(0.0, f64::max);
        let (ke, _) = w.energy();
        println!("limp collapse dt {dt}: base z {:.4}, contact kinds {:?}, deepest {:.3} mm, KE {:.2e} J", w.q()[2], kinds, deepest * 1e3, ke);
        assert!(kinds.iter().any(|k| matches!(k, CollisionKind::Knee | CollisionKind::Trunk)));
        assert!(deepest < 0.002);
        assert!(ke < 1e-3);
    }
}

#[test]
fn upside_down_go1_rests_on_its_trunk_box() {
    use hilo_model::CollisionKind;
    let model = hilo_model::robots::go1();
    let mut w = hilo_sim::World::new(model.clone(), hilo_sim::Terrain::default(), SimConfig { dt: 0.002, ..Default::default() }).unwrap();
    w.set_command(&hilo_sim::MotorCommand::pd(&model.default_joint_pos, 100.0, 2.0)).unwrap();
    let mut q = model.standing_configuration();
    q[2] = 0.2;
    q[3..7].copy_from_slice(&[0.0, 1.0, 0.0, 0.0]); // 180° about x
    w.reset(&q, &vec![0.0; model.nv()]).unwrap();
    w.step_n(1500).unwrap();
    let trunk = w.contacts().iter().filter(|c| c.impulse.x > 0.0 && model.collisions[c.collision].kind == CollisionKind::Trunk).count();
    let half = 0.114 / 2.0;
    println!("upside down: base z {:.5} (box half height {half}), trunk contacts {trunk}", w.q()[2]);
    assert!(trunk >= 3);
    assert!((w.q()[2] - half).abs() < 0.002);
}

#[test]
fn a1_drop_and_stand_and_go1_trot_stay_stable_at_2ms() {
    use hilo_sim::bench::scenario_command;
    use hilo_sim::{MotorCommand, Scenario, Terrain, World};
    let a1 = hilo_model::robots::a1();
    let mut w = World::new(a1.clone(), Terrain::default(), SimConfig { dt: 0.002, ..Default::default() }).unwrap();
    w.set_command(&MotorCommand::pd(&a1.default_joint_pos, 100.0, 2.0)).unwrap();
    w.reset_standing(0.4).unwrap();
    w.step_n(1500).unwrap();
    let worst = w.contacts().iter().map(|c| -c.distance).fold(0.0, f64::max);
    println!("A1 drop: base z {:.4} (standing {:.4}), penetration {:.3} mm", w.q()[2], a1.standing_height, worst * 1e3);
    assert!(w.sensors().foot_contact.iter().all(|&c| c) && worst < 0.002);
    // 10 s of the trot benchmark command: contacts change every half cycle
    let go1 = hilo_model::robots::go1();
    let mut w = World::new(go1.clone(), Terrain::default(), SimConfig { dt: 0.002, ..Default::default() }).unwrap();
    let mut cmd = w.command().clone();
    let mut changes = 0;
    let mut last = vec![true; 4];
    for _ in 0..5000 {
        scenario_command(&go1, Scenario::Trot, w.time(), &mut cmd);
        w.set_command(&cmd).unwrap();
        w.step().unwrap();
        let now = w.sensors().foot_contact.clone();
        changes += now.iter().zip(&last).filter(|(a, b)| a != b).count();
        last = now;
    }
    println!("Go1 trot 10 s: base z {:.4}, contact flag changes {changes}", w.q()[2]);
    assert!(changes >= 4 * 20 && w.q()[2] > 0.2);
}
