//! Timing entry point for `hilo bench control`: median wall time of the GRF solvers and the
//! convex MPC, the whole-body controller and full controller steps on fixed, representative problems (Go1-like mass properties, FE/CAJun defaults).
//!
//! Each case is warmed up, then timed in `samples` batches of `batch` calls; the reported value
//! is the median batch mean in µs. Solves are warm-started from the previous call, as in a
//! control loop. Timings belong in benchmarks, never in tests.

use crate::gait::{ContactSchedule, GaitGenerator, GaitPreset};
use crate::grf::{ClosedFormGrf, GrfConfig, GrfProblem, GrfQp};
use crate::mpc::{ConvexMpc, MpcConfig, MpcInput, SrbModel, State, srb, velocity_reference};
use nalgebra::{Matrix3, Vector3, Vector6};
use std::hint::black_box;
use std::time::Instant;

/// Bench options.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BenchOptions {
    /// Timed batches per case.
    pub samples: usize,
    /// Calls per batch.
    pub batch: usize,
    /// Untimed warm-up calls per case.
    pub warmup: usize,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions { samples: 51, batch: 20, warmup: 200 }
    }
}

/// One timed case.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BenchCase {
    /// Case name.
    pub name: String,
    /// Median time per call, µs.
    pub median_us: f64,
    /// Fastest batch mean, µs.
    pub min_us: f64,
    /// QP variables (0 for the closed form).
    pub vars: usize,
    /// QP inequality rows (two-sided).
    pub rows: usize,
    /// Active-set changes in the last call.
    pub iterations: usize,
    /// Active inequality sides at the solution.
    pub active: usize,
}

/// Results of [`bench_control`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ControlBenchReport {
    /// Options used.
    pub options: BenchOptions,
    /// CAJun closed-form GRF, four feet, no bound binding.
    pub closed_form_grf: BenchCase,
    /// GRF QP, four feet, no bound binding.
    pub grf_qp: BenchCase,
    /// GRF QP, four feet, 6 m/s² lateral demand (friction binds).
    pub grf_qp_friction_binding: BenchCase,
    /// MPC N = 10 standing: solve alone (factorisation + active set).
    pub mpc_stand_solve: BenchCase,
    /// MPC N = 10 standing: build (discretise + condense) + solve.
    pub mpc_stand_build_solve: BenchCase,
    /// MPC N = 10 standing: solve alone, cold start (no warm active set).
    pub mpc_stand_solve_cold: BenchCase,
    /// MPC N = 10 trotting at 1 m/s: solve alone, cold start.
    pub mpc_trot_solve_cold: BenchCase,
    /// MPC N = 10 trotting at 1 m/s: solve alone.
    pub mpc_trot_solve: BenchCase,
    /// MPC N = 10 trotting at 1 m/s: build + solve.
    pub mpc_trot_build_solve: BenchCase,
    /// Full `LocomotionController::step` (Go1, slow trot at 1 m/s command, Kalman filter),
    /// closed-form stance.
    pub controller_step_closed_form: BenchCase,
    /// Full controller step, one-step GRF QP stance.
    pub controller_step_qp: BenchCase,
    /// Full controller step, convex MPC stance (N = 10, built and solved every step).
    pub controller_step_mpc: BenchCase,
    /// One `Wbic::step` on Go1 (nv 18) in trot: 2 stance feet, tasks trunk orientation > trunk
    /// position > 2 swing feet, moving state; model terms, J̇q̇, KinWBC, WBIC and the 12-variable
    /// relaxation QP.
    pub wbc_step: BenchCase,
    /// Full controller step, closed-form stance + WBC (`use_wbc`).
    pub controller_step_wbc: BenchCase,
}

fn time<F: FnMut()>(opts: &BenchOptions, mut f: F) -> (f64, f64) {
    for _ in 0..opts.warmup {
        f();
    }
    let mut means = Vec::with_capacity(opts.samples);
    for _ in 0..opts.samples.max(1) {
        let t = Instant::now();
        for _ in 0..opts.batch.max(1) {
            f();
        }
        means.push(t.elapsed().as_secs_f64() * 1e6 / opts.batch.max(1) as f64);
    }
    means.sort_by(|a, b| a.total_cmp(b));
    (means[means.len() / 2], means[0])
}

fn case(name: &str, (median_us, min_us): (f64, f64), vars: usize, rows: usize, iterations: usize, active: usize) -> BenchCase {
    BenchCase { name: name.to_string(), median_us, min_us, vars, rows, iterations, active }
}

/// The Go1-like rigid body and nominal feet used by the bench (mass 12 kg, inertia diag
/// (0.07, 0.26, 0.24) kg·m², feet (±0.19, ±0.13, −0.26) m from the CoM).
pub fn bench_body() -> (SrbModel, [Vector3<f64>; 4]) {
    let model = SrbModel { mass: 12.0, inertia_body: Matrix3::from_diagonal(&Vector3::new(0.07, 0.26, 0.24)), gravity: 9.81 };
    let feet = [Vector3::new(0.19, -0.13, -0.26), Vector3::new(0.19, 0.13, -0.26), Vector3::new(-0.19, -0.13, -0.26), Vector3::new(-0.19, 0.13, -0.26)];
    (model, feet)
}

/// Run every case and return the medians.
pub fn bench_control(opts: &BenchOptions) -> ControlBenchReport {
    let (model, feet) = bench_body();
    let grf_problem = |a: [f64; 6]| GrfProblem {
        accel_des: Vector6::from_column_slice(&a),
        mass: model.mass,
        inertia: model.inertia_body,
        feet,
        contacts: [true; 4],
        rot_world_frame: Matrix3::identity(),
        gravity: model.gravity,
    };
    let easy = grf_problem([0.3, -0.2, 0.5, 1.0, -1.0, 0.5]);
    let hard = grf_problem([0.0, 6.0, 0.0, 0.0, 0.0, 0.0]);
    let cf = ClosedFormGrf::new(GrfConfig::default());
    let closed_form_grf = case("closed_form_grf", time(opts, || {
        black_box(cf.solve(black_box(&easy)));
    }), 0, 0, 0, 0);
    let mut qp = GrfQp::new(GrfConfig::default());
    let t = time(opts, || {
        black_box(qp.solve(black_box(&easy)));
    });
    let grf_qp = case("grf_qp", t, 12, 20, qp.solver().iterations(), qp.solver().active_set().len());
    let mut qp = GrfQp::new(GrfConfig::default());
    let t = time(opts, || {
        black_box(qp.solve(black_box(&hard)));
    });
    let grf_qp_friction_binding = case("grf_qp_friction_binding", t, 12, 20, qp.solver().iterations(), qp.solver().active_set().len());

    // MPC: standing at the reference, and trotting at 1 m/s
    let cfg = MpcConfig::default();
    let x_stand = srb::state(Vector3::zeros(), Vector3::new(0.0, 0.0, 0.26), Vector3::zeros(), Vector3::zeros(), model.gravity);
    let x_trot = srb::state(Vector3::new(0.01, -0.02, 0.0), Vector3::new(0.0, 0.0, 0.26), Vector3::new(0.0, 0.1, 0.0), Vector3::new(0.8, 0.0, 0.0), model.gravity);
    let mut reference = [State::zeros(); 10];
    let stand_contacts = ContactSchedule::all_stance(cfg.horizon);
    let mut gait = GaitGenerator::from_preset(GaitPreset::SlowTrot);
    for _ in 0..30 {
        gait.step(0.002);
    }
    let trot_contacts = gait.predict_contacts(cfg.horizon, cfg.dt);
    let mut run_mpc = |name: &str, x0: State, vel: [f64; 2], contacts: &ContactSchedule| -> (BenchCase, BenchCase, BenchCase) {
        velocity_reference(&x0, vel, 0.0, 0.26, cfg.dt, model.gravity, &mut reference);
        let input = MpcInput { x0, reference: &reference, feet, contacts };
        let mut mpc = ConvexMpc::new(cfg, model);
        let t = time(opts, || {
            black_box(mpc.build_and_solve(black_box(&input)));
        });
        let sol = mpc.build_and_solve(&input);
        let rows = mpc.problem().m_in();
        let nact = mpc.solver().active_set().len();
        let both = case(&format!("mpc_{name}_build_solve"), t, sol.num_vars, rows, sol.iterations, nact);
        let t = time(opts, || {
            black_box(mpc.solve());
        });
        let alone = case(&format!("mpc_{name}_solve"), t, sol.num_vars, rows, mpc.solver().iterations(), nact);
        let mut cold = ConvexMpc::new(MpcConfig { warm_start: false, ..cfg }, model);
        let _ = cold.build(&input);
        let t = time(opts, || {
            black_box(cold.solve());
        });
        let cold_case = case(&format!("mpc_{name}_solve_cold"), t, sol.num_vars, rows, cold.solver().iterations(), cold.solver().active_set().len());
        (alone, both, cold_case)
    };
    let (mpc_stand_solve, mpc_stand_build_solve, mpc_stand_solve_cold) = run_mpc("stand", x_stand, [0.0, 0.0], &stand_contacts);
    let (mpc_trot_solve, mpc_trot_build_solve, mpc_trot_solve_cold) = run_mpc("trot", x_trot, [1.0, 0.0], &trot_contacts);
    let controller_case = |name: &str, solver: crate::stance::StanceSolver, use_wbc: bool| {
        let model = hilo_model::robots::go1();
        let mut cfg = crate::controller::ControllerConfig { use_wbc, ..Default::default() };
        cfg.stance.solver = solver;
        let mut c = crate::controller::LocomotionController::new(&model, cfg).expect("go1 has the analytic leg layout");
        let mut s = crate::io::RobotState::at_rest(&c.robot.standing_joints, c.robot.gravity);
        s.joint_vel[1] = 0.3;
        let cmd = crate::controller::Command::walk(1.0, 0.0, 0.0, model.standing_height);
        let t = time(opts, || {
            black_box(c.step(black_box(&s), &cmd, 0.002));
        });
        case(name, t, 0, 0, 0, 0)
    };
    let controller_step_closed_form = controller_case("controller_step_closed_form", crate::stance::StanceSolver::ClosedForm, false);
    let controller_step_qp = controller_case("controller_step_qp", crate::stance::StanceSolver::Qp, false);
    let controller_step_mpc = controller_case("controller_step_mpc", crate::stance::StanceSolver::Mpc, false);
    let controller_step_wbc = controller_case("controller_step_wbc", crate::stance::StanceSolver::ClosedForm, true);
    let wbc_step = bench_wbc(opts);
    ControlBenchReport {
        options: *opts,
        controller_step_closed_form,
        controller_step_qp,
        controller_step_mpc,
        closed_form_grf,
        grf_qp,
        grf_qp_friction_binding,
        mpc_stand_solve,
        mpc_stand_build_solve,
        mpc_stand_solve_cold,
        mpc_trot_solve,
        mpc_trot_build_solve,
        mpc_trot_solve_cold,
        wbc_step,
        controller_step_wbc,
    }
}

fn bench_wbc(opts: &BenchOptions) -> BenchCase {
    use crate::wbc::{Task, Wbic, WbicConfig};
    let model = hilo_model::robots::go1();
    let feet = model.foot_frames();
    let mut w = Wbic::new(&model, &feet, 6, WbicConfig::default());
    let mut q = model.standing_configuration();
    q[4] = 0.02;
    let v: Vec<f64> = (0..model.nv()).map(|k| 0.2 * ((k as f64) * 0.7).sin()).collect();
    let contacts = [true, false, false, true];
    let mg2 = model.total_mass() * model.gravity.norm() / 2.0;
    let forces = [Vector3::new(1.0, 0.5, mg2), Vector3::zeros(), Vector3::zeros(), Vector3::new(-1.0, 0.5, mg2)];
    let tasks = [
        Task::orientation(0, Matrix3::identity(), Vector3::zeros(), Vector3::zeros(), 100.0, 10.0),
        Task::position(0, Vector3::new(0.0, 0.0, model.standing_height), Vector3::new(1.0, 0.0, 0.0), Vector3::zeros(), 100.0, 10.0),
        Task::position(feet[1], Vector3::new(0.19, 0.13, 0.05), Vector3::new(1.5, 0.0, 0.2), Vector3::zeros(), 500.0, 10.0),
        Task::position(feet[2], Vector3::new(-0.19, -0.13, 0.05), Vector3::new(1.5, 0.0, 0.2), Vector3::zeros(), 500.0, 10.0),
    ];
    let t = time(opts, || {
        black_box(w.step(black_box(&q), black_box(&v), &contacts, &forces, &tasks));
    });
    let _ = w.step(&q, &v, &contacts, &forces, &tasks);
    case("wbc_step", t, 12, 10, w.qp_solver().iterations(), w.qp_solver().active_set().len())
}

impl ControlBenchReport {
    /// All cases in report order.
    pub fn cases(&self) -> [&BenchCase; 14] {
        [
            &self.closed_form_grf,
            &self.grf_qp,
            &self.grf_qp_friction_binding,
            &self.mpc_stand_solve,
            &self.mpc_stand_solve_cold,
            &self.mpc_stand_build_solve,
            &self.mpc_trot_solve,
            &self.mpc_trot_solve_cold,
            &self.mpc_trot_build_solve,
            &self.controller_step_closed_form,
            &self.controller_step_qp,
            &self.controller_step_mpc,
            &self.wbc_step,
            &self.controller_step_wbc,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_runs_and_reports_problem_sizes() {
        let r = bench_control(&BenchOptions { samples: 3, batch: 1, warmup: 1 });
        assert_eq!(r.mpc_stand_solve.vars, 120);
        assert_eq!(r.mpc_stand_solve.rows, 200);
        assert_eq!(r.mpc_trot_solve.vars, 60);
        assert_eq!(r.mpc_trot_solve.rows, 100);
        assert!(r.cases().iter().all(|c| c.median_us.is_finite() && c.median_us > 0.0));
        let json = serde_json::to_string(&r).unwrap();
        assert!(json.contains("mpc_trot_build_solve"));
        assert!(json.contains("wbc_step") && r.wbc_step.vars == 12);
    }
}
