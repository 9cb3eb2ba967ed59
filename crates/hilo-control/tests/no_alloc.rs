//! Hot paths (gait step and prediction, GRF closed form and QP, MPC build + solve) allocate
//! nothing once constructed: a counting global allocator wraps the calls.

use hilo_control::bench::bench_body;
use hilo_control::gait::{ContactSchedule, GaitGenerator, GaitPreset};
use hilo_control::grf::{ClosedFormGrf, GrfConfig, GrfProblem, GrfQp};
use hilo_control::mpc::{ConvexMpc, MpcConfig, MpcInput, State, srb, velocity_reference};
use nalgebra::{Matrix3, Vector3, Vector6};
use hilo_testkit::allocations;

#[test]
fn control_hot_paths_do_not_allocate() {
    let (model, feet) = bench_body();
    let p = GrfProblem {
        accel_des: Vector6::new(0.0, 6.0, 0.0, 1.0, 0.0, 0.0),
        mass: model.mass,
        inertia: model.inertia_body,
        feet,
        contacts: [true, false, true, true],
        rot_world_frame: Matrix3::identity(),
        gravity: model.gravity,
    };
    let cf = ClosedFormGrf::new(GrfConfig::default());
    let mut qp = GrfQp::new(GrfConfig::default());
    let mut gait = GaitGenerator::from_preset(GaitPreset::SlowTrot);
    let cfg = MpcConfig::default();
    let mut mpc = ConvexMpc::new(cfg, model);
    let x0 = srb::state(Vector3::zeros(), Vector3::new(0.0, 0.0, 0.26), Vector3::zeros(), Vector3::new(0.5, 0.0, 0.0), model.gravity);
    let mut reference = [State::zeros(); 10];
    let stand = ContactSchedule::all_stance(10);
    qp.solve(&p);
    let n = allocations(|| {
        for _ in 0..50 {
            gait.step(0.002);
            let trot = gait.predict_contacts(10, 0.025);
            std::hint::black_box(cf.solve(&p));
            std::hint::black_box(qp.solve(&p));
            velocity_reference(&x0, [1.0, 0.3], 0.5, 0.26, cfg.dt, model.gravity, &mut reference);
            std::hint::black_box(mpc.build_and_solve(&MpcInput { x0, reference: &reference, feet, contacts: &trot }));
            std::hint::black_box(mpc.build_and_solve(&MpcInput { x0, reference: &reference, feet, contacts: &stand }));
        }
    });
    assert_eq!(n, 0, "hot paths allocated {n} times");
}
