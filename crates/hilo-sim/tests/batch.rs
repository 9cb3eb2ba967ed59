//! BatchSim: parallel stepping equals sequential stepping, reset, and no allocation per step.
use crate::alloc_counter::{allocations, allocations_global};
use crate::common::*;
use hilo_sim::bench::scenario_command;
use hilo_sim::{BatchSim, MotorCommand, Scenario, SimConfig};

#[test]
fn batch_in_parallel_matches_worlds_stepped_alone() {
    let w = go1_standing(SimConfig::default(), 100.0, 2.0);
    let model = w.model().clone();
    let mut batch = BatchSim::new(w.clone(), 4, Some(2)).unwrap();
    let mut alone: Vec<_> = (0..4).map(|_| w.clone()).collect();
    for i in 0..4 {
        let mut q = model.default_joint_pos.clone();
        q[1] += 0.05 * i as f64;
        let c = MotorCommand::pd(&q, 100.0, 2.0);
        batch.set_command(i, &c).unwrap();
        alone[i].set_command(&c).unwrap();
    }
    for _ in 0..50 {
        batch.step_n(10);
    }
    let dim = batch.obs_dim();
    assert_eq!(batch.observations().len(), 4 * dim);
    for (i, a) in alone.iter_mut().enumerate() {
        a.step_n(500).unwrap();
        assert_eq!(batch.world(i).q(), a.q());
        let mut o = vec![0.0f32; dim];
        hilo_sim::batch::write_observation(a, &mut o);
        assert_eq!(&batch.observations()[i * dim..(i + 1) * dim], &o[..]);
    }
    // per-world reset
    let q0 = model.standing_configuration();
    batch.reset(2, &q0, &vec![0.0; model.nv()]).unwrap();
    assert_eq!(batch.world(2).q(), &q0[..]);
    assert_eq!(batch.world(2).steps(), 0);
    assert!(batch.reset(9, &q0, &vec![0.0; model.nv()]).is_err());
}

#[test]
fn diverged_world_is_flagged_and_others_continue() {
    let w = go1_standing(SimConfig::default(), 100.0, 2.0);
    let mut batch = BatchSim::new(w, 3, Some(1)).unwrap();
    batch.world_mut(1).set_external_wrench(hilo_model::spatial::Vec3::new(0.0, 0.0, -1e9), hilo_model::spatial::Vec3::zeros());
    let bad = batch.step_n(20);
    assert_eq!(bad, 1);
    assert!(batch.status(1).is_some() && batch.status(0).is_none() && batch.status(2).is_none());
    assert_eq!(batch.world(0).steps(), 20);
    let m = batch.world(1).model().clone();
    batch.reset(1, &m.standing_configuration(), &vec![0.0; m.nv()]).unwrap();
    assert!(batch.status(1).is_none());
}

#[test]
fn world_step_and_batch_step_do_not_allocate() {
    let mut w = go1_standing(SimConfig { dt: 0.002, ..Default::default() }, 60.0, 1.5);
    let model = w.model().clone();
    let mut cmd = w.command().clone();
    // warm up through contact changes
    for _ in 0..500 {
        scenario_command(&model, Scenario::Trot, w.time(), &mut cmd);
        w.set_command(&cmd).unwrap();
        w.step().unwrap();
    }
    let n = allocations(|| {
        for _ in 0..500 {
            scenario_command(&model, Scenario::Trot, w.time(), &mut cmd);
            w.set_command(&cmd).unwrap();
            w.step().unwrap();
        }
    });
    assert_eq!(n, 0, "World::step allocated {n} times");
    let mut batch = BatchSim::new(w, 4, Some(2)).unwrap();
    batch.step_n(10);
    // the batch work runs on pool threads: count process-wide, minimum over tries (other tests
    // of this binary may run concurrently and allocate)
    let n = (0..5).map(|_| allocations_global(|| {
        for _ in 0..20 {
            batch.step();
        }
    })).min().unwrap();
    assert_eq!(n, 0, "BatchSim::step allocated {n} times");
}
