//! LocoMan in closed loop: the commander's switchers, the unified WBC and the anchored estimator
//! on hilo-sim (thesis chapter 8).

use hilo_control::locoman::commander::{Effector, PoseScript};
use hilo_control::wbc::{Mode, Side};
use hilo_model::robots;
use hilo_sim::Terrain;
use hilo_tasks::locoman::sim::{rotation_error, LocomanSim, LocomanSimConfig};
use hilo_tasks::locoman::table84::{run_set, table84_sets};

#[test]
fn standing_torso_trajectory_is_tracked_to_the_millimetre() {
    // Table 8.4's last row, its first two segments (4 s): estimator MAE below the thesis's figures
    let model = robots::locoman();
    let mut set = table84_sets().pop().unwrap();
    set.torso.keyframes.truncate(3);
    let row = run_set(&model, &set, LocomanSimConfig::default()).unwrap();
    assert_eq!(row.targets, 1600);
    assert!(row.estimator.torso_translation_mm < 1.05, "{:?}", row.estimator);
    assert!(row.estimator.torso_rotation_rad < 0.014, "{:?}", row.estimator);
    // the estimator agrees with the truth (rolling feet compensated)
    assert!((row.estimator.torso_translation_mm - row.truth.torso_translation_mm).abs() < 0.3, "{row:?}");
}

#[test]
fn switch_to_single_gripper_manipulation_and_back_keeps_the_robot_up() {
    let model = robots::locoman();
    let mut sim = LocomanSim::new(&model, Terrain::Flat { height: 0.0 }, LocomanSimConfig::default()).unwrap();
    let h0 = sim.world.q()[2];
    let mode = Mode::SingleGripper { side: Side::Right };
    sim.commander.switch_to(mode).unwrap();
    sim.settle_switch(5.0).unwrap();
    assert_eq!(sim.mode(), mode);
    // the FR foot is off the ground, the other three carry the robot
    let s = sim.world.sensors();
    assert_eq!(&s.foot_contact[..4], &[false, true, true, true]);
    // a 5 cm gripper move is tracked to within a few mm once it has settled
    let t0 = sim.time();
    sim.commander.play(Effector::Gripper(Side::Right), PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ([0.0, 0.0, 0.05], [0.0, 0.2, 0.0])], 1.0), t0);
    for _ in 0..600 {
        sim.tick().unwrap();
    }
    let g = sim.controller.layout().frames.grippers[0];
    let d = sim.commander.target(Effector::Gripper(Side::Right), sim.time());
    let p = sim.frame_poses(g);
    assert!((d.pos - p.truth.0).norm() < 0.003, "gripper off by {} m", (d.pos - p.truth.0).norm());
    assert!(rotation_error(&d.rot, &p.truth.1) < 0.02);
    sim.commander.switch_to(Mode::Stance).unwrap();
    sim.settle_switch(5.0).unwrap();
    for _ in 0..200 {
        sim.tick().unwrap();
    }
    assert_eq!(sim.mode(), Mode::Stance);
    assert!(sim.world.sensors().foot_contact[..4].iter().all(|&c| c), "all feet down again");
    assert!((sim.world.q()[2] - h0).abs() < 0.01, "torso back at its height: {} vs {h0}", sim.world.q()[2]);
    // the arm is stowed again
    let arm = sim.controller.layout().arms[0];
    for (k, &j) in arm.iter().enumerate() {
        assert!((sim.world.q()[7 + j] - model.default_joint_pos[j]).abs() < 0.05, "arm joint {k} at {}", sim.world.q()[7 + j]);
    }
}

#[test]
fn unsupported_switches_are_refused_with_the_pair_named() {
    let model = robots::locoman();
    let mut sim = LocomanSim::new(&model, Terrain::Flat { height: 0.0 }, LocomanSimConfig::default()).unwrap();
    let e = sim.commander.switch_to(Mode::SingleFoot { leg: 2 }).unwrap_err();
    assert!(e.contains("Stance") && e.contains("SingleFoot"), "{e}");
}

#[test]
fn bimanual_stand_up_sits_upright_on_the_rear_calves_and_sits_back_down() {
    let model = robots::locoman();
    let mut sim = LocomanSim::new(&model, Terrain::Flat { height: 0.0 }, LocomanSimConfig::default()).unwrap();
    for _ in 0..100 {
        sim.tick().unwrap();
    }
    let fr = sim.controller.layout().frames;
    sim.commander.switch_to(Mode::Bimanual).unwrap();
    let mut worst = 0.0f64;
    while sim.commander.switching() {
        sim.tick().unwrap();
        let (tilt, fell) = sim.tilt_and_fall();
        assert!(!fell, "fell standing up at {:.2} s", sim.time());
        worst = worst.max(tilt);
    }
    for _ in 0..200 {
        sim.tick().unwrap();
    }
    assert_eq!(sim.mode(), Mode::Bimanual);
    let q = sim.world.q().to_vec();
    let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy([q[3], q[4], q[5], q[6]]);
    // upright (nose up ≈ 88°), torso centre ≈ 0.39 m up, on the rear feet and knees only
    assert!(rpy.y < -1.4 && q[2] > 0.35 && worst < 0.1, "pitch {} height {} roll {worst}", rpy.y, q[2]);
    let touching: Vec<String> = sim.world.contacts().iter().filter(|c| c.impulse.x > 0.0).map(|c| model.collisions[c.collision].name.clone()).collect();
    assert!(touching.iter().all(|n| n.starts_with("RR_") || n.starts_with("RL_")) && touching.iter().any(|n| n.ends_with("knee")), "{touching:?}");
    // both grippers move 5 cm up and come back, tracked by the WBC on the front legs and arms
    let t = sim.time();
    for s in [Side::Right, Side::Left] {
        sim.commander.play(Effector::Gripper(s), PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ([0.0, 0.0, 0.05], [0.0; 3])], 1.5), t);
    }
    for _ in 0..800 {
        sim.tick().unwrap();
    }
    for s in [Side::Right, Side::Left] {
        let d = sim.commander.target(Effector::Gripper(s), sim.time()).pos;
        let e = (sim.frame_poses(fr.grippers[s.index()]).estimate.0 - d).norm();
        assert!(e < 0.01, "{s:?} gripper {e} m from its target");
    }
    sim.commander.switch_to(Mode::Stance).unwrap();
    while sim.commander.switching() {
        sim.tick().unwrap();
        assert!(!sim.tilt_and_fall().1, "fell sitting down at {:.2} s", sim.time());
    }
    for _ in 0..200 {
        sim.tick().unwrap();
    }
    let q = sim.world.q();
    assert_eq!(sim.mode(), Mode::Stance);
    assert!(q[2] > 0.26 && q[0].abs() < 0.03, "back standing at {:?}", &q[..3]);
    assert!(sim.world.sensors().foot_contact[..4].iter().all(|&c| c));
}

#[test]
fn one_pick_and_place_trial_puts_the_cube_on_the_box() {
    use hilo_tasks::locoman::pick::{pick_trial, PickConfig};
    let model = robots::locoman();
    let cfg = PickConfig::default();
    let t = pick_trial(&model, &cfg, 7, 0).unwrap();
    assert!(t.success, "{:?} cube at {:?}", t.failure, t.cube_final);
    // on the box top, lifted on the way
    assert!((t.cube_final[2] - (cfg.box_size[2] + cfg.cube_side / 2.0)).abs() < 0.002, "{:?}", t.cube_final);
    assert!(t.lift_height > 0.03, "lifted {} m off the ground", t.lift_height);
}

#[test]
fn one_carry_trial_walks_two_metres_with_the_cube_in_the_gripper() {
    use hilo_tasks::locoman::pick::{pick_trial, PickConfig};
    let model = robots::locoman();
    let cfg = PickConfig::carry();
    let t = pick_trial(&model, &cfg, 2, 3).unwrap();
    assert!(t.success, "{:?} cube at {:?}", t.failure, t.cube_final);
    assert!(t.walked >= cfg.carry_distance && t.walked < cfg.carry_distance + 0.3, "walked {} m", t.walked);
    // the cube came along: 2 m ahead of where it lay, up in the folded gripper
    assert!(t.cube_final[0] - t.cube_start[0] > 1.5 && t.cube_final[2] > 0.1, "cube from {:?} to {:?}", t.cube_start, t.cube_final);
    assert!(t.hold_shift < 0.015, "cube moved {} m in the gripper", t.hold_shift);
}

#[test]
fn a_carry_with_a_cube_too_heavy_for_the_grip_fails() {
    use hilo_tasks::locoman::pick::{pick_trial, PickConfig};
    let model = robots::locoman();
    let cfg = PickConfig { cube_mass: 1.5, ..PickConfig::carry() };
    let t = pick_trial(&model, &cfg, 2, 3).unwrap();
    assert!(!t.success && t.failure.is_some(), "a 1.5 kg cube was carried: {:?}", t.cube_final);
    assert!(t.cube_final[2] < 0.02, "the heavy cube stayed on the ground: {:?}", t.cube_final);
}

#[test]
fn bimanual_pick_lifts_the_rod_with_both_grippers_and_a_too_heavy_rod_stays_down() {
    use hilo_tasks::locoman::bimanual_pick::{bimanual_pick, BimanualPickConfig};
    let model = robots::locoman();
    let cfg = BimanualPickConfig::default();
    let ok = bimanual_pick(&model, &cfg, 1, 1).unwrap();
    let t = &ok.trials[0];
    assert!(t.success, "{:?}: rod from {:?} to {:?}", t.failure, t.rod_start, t.rod_final);
    assert!((t.lifted - cfg.lift).abs() < 0.005, "lifted {} m", t.lifted);
    // both jaws stopped on the 8 mm rod (closed on nothing they reach 0)
    assert!(t.jaw_angles.iter().all(|&a| a > 0.15), "jaws at {:?}", t.jaw_angles);
    let heavy = bimanual_pick(&model, &BimanualPickConfig { mass: 3.0, ..cfg }, 1, 1).unwrap();
    let t = &heavy.trials[0];
    assert!(!t.success && t.lifted < 0.8 * cfg.lift, "a 3 kg rod was lifted {} m", t.lifted);
}

#[test]
fn walking_trot_moves_forward_and_stops_on_four_feet() {
    use hilo_control::locoman::commander::WalkCommand;
    let model = robots::locoman();
    let mut sim = LocomanSim::new(&model, Terrain::Flat { height: 0.0 }, LocomanSimConfig::default()).unwrap();
    sim.commander.switch_to(Mode::Locomotion).unwrap();
    sim.commander.set_walk(WalkCommand { velocity: [0.3, 0.0, 0.0], ..WalkCommand::default() });
    let x0 = sim.world.q()[0];
    let mut swung = [false; 4];
    for _ in 0..800 {
        sim.tick().unwrap();
        for (l, c) in sim.world.sensors().foot_contact.iter().take(4).enumerate() {
            swung[l] |= !c;
        }
    }
    let dx = sim.world.q()[0] - x0;
    assert!(swung.iter().all(|&s| s), "every foot stepped: {swung:?}");
    assert!(dx > 0.25 && dx < 0.7, "2 s at 0.3 m/s moved {dx} m");
    // the estimate (leg odometry) follows the truth
    assert!((sim.controller.q_est()[0] - sim.world.q()[0]).abs() < 0.03);
    sim.commander.switch_to(Mode::Stance).unwrap();
    sim.settle_switch(3.0).unwrap();
    for _ in 0..200 {
        sim.tick().unwrap();
    }
    assert_eq!(sim.mode(), Mode::Stance);
    assert!(sim.world.sensors().foot_contact[..4].iter().all(|&c| c));
    assert!(sim.world.q()[2] > 0.25, "standing at {} m", sim.world.q()[2]);
}
