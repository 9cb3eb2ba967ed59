//! WBIC tests with oracles independent of the controller's own kernels: hilo-model's CRBA/RNEA
//! and Jacobians evaluated here, exact constant-velocity trajectories for J̇q̇, nalgebra's SVD for
//! the static least-squares forces.

use super::*;
use hilo_model::{Model, frame_velocity, forward_kinematics_velocity, gravity_torques, robots};
use nalgebra::{DMatrix, DVector};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

struct Case {
    model: Model,
    q: Vec<f64>,
    v: Vec<f64>,
    contacts: [bool; 4],
    forces: [Vector3<f64>; 4],
    tasks: Vec<Task>,
}

/// A tilted, moving Go1 with stance feet `contacts`; tasks: trunk orientation > trunk position >
/// swing feet, targets off the current values.
fn case(seed: u64, contacts: [bool; 4], moving: bool) -> Case {
    let model = robots::go1();
    let mut rng = Rng(seed);
    let mut q = model.standing_configuration();
    let rot = UnitQuaternion::from_euler_angles(0.1 * rng.next(), 0.1 * rng.next(), 0.5 * rng.next());
    q[0] = 0.1 * rng.next();
    q[1] = 0.1 * rng.next();
    q[3..7].copy_from_slice(&[rot.w, rot.i, rot.j, rot.k]);
    for j in 7..q.len() {
        q[j] += 0.15 * rng.next();
    }
    let s = if moving { 1.0 } else { 0.0 };
    let v: Vec<f64> = (0..model.nv()).map(|_| s * 0.8 * rng.next()).collect();
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q);
    let trunk = data.o_m_f[0];
    let feet = model.foot_frames();
    let n_st = contacts.iter().filter(|&&c| c).count() as f64;
    let w = model.total_mass() * 9.81 / n_st.max(1.0);
    let forces = std::array::from_fn(|i| if contacts[i] { Vector3::new(3.0 * rng.next(), 3.0 * rng.next(), w + 5.0 * rng.next()) } else { Vector3::zeros() });
    let r = |rng: &mut Rng, a: f64| Vector3::new(a * rng.next(), a * rng.next(), a * rng.next());
    let mut tasks = vec![
        Task::orientation(0, *Rotation3::from_euler_angles(0.05, -0.03, 0.1).matrix() * trunk.rot, r(&mut rng, 0.3), r(&mut rng, 1.0), 100.0, 10.0),
        Task::position(0, trunk.trans + r(&mut rng, 0.02), r(&mut rng, 0.3), r(&mut rng, 1.0), 100.0, 10.0),
    ];
    for (l, &c) in contacts.iter().enumerate() {
        if !c {
            let p = data.o_m_f[feet[l]].trans;
            tasks.push(Task::position(feet[l], p + r(&mut rng, 0.03), r(&mut rng, 0.5), r(&mut rng, 2.0), 500.0, 10.0));
        }
    }
    Case { model, q, v, contacts, forces, tasks }
}

fn wbic_for(model: &Model) -> Wbic {
    Wbic::new(model, &model.foot_frames(), 8, WbicConfig::default())
}

/// Exact configuration at time t of the motion with constant v (base twist in the base frame).
fn exact_q(q: &[f64], v: &[f64], t: f64) -> Vec<f64> {
    let quat = UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[4], q[5], q[6]));
    let w = Vector3::new(v[3], v[4], v[5]);
    let k = w.cross_matrix();
    let wn = w.norm();
    let g = if wn < 1e-12 {
        Matrix3::identity() * t
    } else {
        Matrix3::identity() * t + k * ((1.0 - (t * wn).cos()) / (wn * wn)) + k * k * ((t - (t * wn).sin() / wn) / (wn * wn))
    };
    let p = Vector3::new(q[0], q[1], q[2]) + quat * (g * Vector3::new(v[0], v[1], v[2]));
    let qn = quat * UnitQuaternion::from_scaled_axis(w * t);
    let mut out = q.to_vec();
    out[..3].copy_from_slice(p.as_slice());
    out[3..7].copy_from_slice(&[qn.w, qn.i, qn.j, qn.k]);
    for j in 7..q.len() {
        out[j] = q[j] + t * v[j - 1];
    }
    out
}

/// Oracle J̇q̇ of a task: second difference of the frame position along the exact motion
/// (position tasks) or central difference of the frame's world angular velocity (orientation).
fn jdot_v_oracle(model: &Model, q: &[f64], v: &[f64], kind: TaskKind, frame: usize) -> Vector3<f64> {
    let mut d = Data::new(model);
    match kind {
        TaskKind::Position => {
            let h = 1e-4;
            let mut x = [Vector3::zeros(); 3];
            for (i, t) in [-h, 0.0, h].into_iter().enumerate() {
                forward_kinematics(model, &mut d, &exact_q(q, v, t));
                x[i] = d.o_m_f[frame].trans;
            }
            (x[0] - 2.0 * x[1] + x[2]) / (h * h)
        }
        TaskKind::Orientation => {
            let h = 1e-5;
            let mut w = [Vector3::zeros(); 2];
            for (i, t) in [-h, h].into_iter().enumerate() {
                forward_kinematics_velocity(model, &mut d, &exact_q(q, v, t), v);
                w[i] = frame_velocity(model, &d, frame, ReferenceFrame::World).ang;
            }
            (w[1] - w[0]) / (2.0 * h)
        }
    }
}

fn jacobian3(model: &Model, q: &[f64], kind: TaskKind, frame: usize) -> DMatrix<f64> {
    let mut d = Data::new(model);
    forward_kinematics(model, &mut d, q);
    let mut j = DMatrix::zeros(6, model.nv());
    frame_jacobian(model, &d, frame, ReferenceFrame::World, &mut j);
    let r0 = if kind == TaskKind::Position { 0 } else { 3 };
    j.rows(r0, 3).into_owned()
}

fn err_of(model: &Model, q: &[f64], t: &Task) -> Vector3<f64> {
    let mut d = Data::new(model);
    forward_kinematics(model, &mut d, q);
    let pl = d.o_m_f[t.frame];
    match t.kind {
        TaskKind::Position => t.pos_des - pl.trans,
        TaskKind::Orientation => Rotation3::from_matrix_unchecked(t.rot_des * pl.rot.transpose()).scaled_axis(),
    }
}

#[test]
fn jdot_v_matches_exact_motion() {
    for seed in 1..4 {
        let c = case(seed, [true, false, false, true], true);
        let mut w = wbic_for(&c.model);
        let mut tasks = c.tasks.clone();
        // add orientation rows of a calf frame (non-trivial J̇q̇) and a foot orientation
        let feet = c.model.foot_frames();
        tasks.push(Task::orientation(feet[1], Matrix3::identity(), Vector3::zeros(), Vector3::zeros(), 0.0, 0.0));
        w.step(&c.q, &c.v, &c.contacts, &c.forces, &tasks);
        for (t, task) in tasks.iter().enumerate() {
            let want = jdot_v_oracle(&c.model, &c.q, &c.v, task.kind, task.frame);
            let got = Vector3::from_column_slice(w.task_terms(t).1);
            assert!((got - want).norm() < 1e-5 * (1.0 + want.norm()), "seed {seed} task {t}: {got:?} vs {want:?}");
        }
        // contact rows: stance feet FR (0) and RL (3)
        let (_, jc_dv) = w.contact_terms();
        for (a, l) in [0usize, 3].into_iter().enumerate() {
            let want = jdot_v_oracle(&c.model, &c.q, &c.v, TaskKind::Position, feet[l]);
            let got = Vector3::from_column_slice(&jc_dv[3 * a..3 * a + 3]);
            assert!((got - want).norm() < 1e-5 * (1.0 + want.norm()), "contact {l}: {got:?} vs {want:?}");
        }
    }
}

/// (b) All tasks feasible (2 stance feet 6 + ori 3 + pos 3 + 2 swing feet 6 = 18 = nv): the
/// prioritised q̈ achieves every commanded task acceleration and zero contact acceleration; the
/// KinWBC Δq and q̇ achieve every error and velocity.
#[test]
fn feasible_tasks_are_achieved_exactly() {
    for seed in 1..6 {
        let c = case(seed, [true, false, false, true], true);
        let mut w = wbic_for(&c.model);
        w.step(&c.q, &c.v, &c.contacts, &c.forces, &c.tasks);
        let qdd = DVector::from_column_slice(w.qdd_task());
        let qd = DVector::from_column_slice(w.qd_cmd());
        let dq = DVector::from_column_slice(w.delta_q());
        let v = DVector::from_column_slice(&c.v);
        for t in &c.tasks {
            let j = jacobian3(&c.model, &c.q, t.kind, t.frame);
            let jdv = jdot_v_oracle(&c.model, &c.q, &c.v, t.kind, t.frame);
            let e = err_of(&c.model, &c.q, t);
            let xd = &j * &v;
            let want = t.acc_des + t.kp.component_mul(&e) + t.kd.component_mul(&(t.vel_des - Vector3::from_column_slice(xd.as_slice())));
            let got = &j * &qdd + DVector::from_column_slice(jdv.as_slice());
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1e-5 * (1.0 + want.norm()), "seed {seed} {:?} {}: acc {} vs {}", t.kind, t.frame, got[k], want[k]);
            }
            let jqd = &j * &qd;
            let jdq = &j * &dq;
            for k in 0..3 {
                assert!((jqd[k] - t.vel_des[k]).abs() < 1e-9, "vel {} vs {}", jqd[k], t.vel_des[k]);
                assert!((jdq[k] - e[k]).abs() < 1e-9, "dq {} vs {}", jdq[k], e[k]);
            }
        }
        let feet = c.model.foot_frames();
        for l in [0usize, 3] {
            let j = jacobian3(&c.model, &c.q, TaskKind::Position, feet[l]);
            let jdv = jdot_v_oracle(&c.model, &c.q, &c.v, TaskKind::Position, feet[l]);
            let acc = &j * &qdd + DVector::from_column_slice(jdv.as_slice());
            assert!(acc.norm() < 1e-5 * (1.0 + jdv.norm()), "contact {l} accelerates: {acc:?}");
            assert!((&j * &qd).norm() < 1e-9 && (&j * &dq).norm() < 1e-9);
        }
    }
}

/// (a) Null-space property: changing a lower-priority task's command changes neither the contact
/// rows nor any higher-priority task's velocity/acceleration (J_high · Δ ≈ 0), but does change
/// its own rows. Over-determined (4 stance feet + ori + pos + 2 feet-of-stance-leg tasks).
#[test]
fn lower_priority_commands_stay_in_the_null_space() {
    for (seed, contacts) in [(7u64, [true, false, false, true]), (8, [true; 4]), (9, [true, true, false, true])] {
        let c = case(seed, contacts, true);
        let mut tasks = c.tasks.clone();
        let feet = c.model.foot_frames();
        // an extra lowest-priority task that conflicts with the rest (a thigh-ish frame: calf's parent body)
        tasks.push(Task::position(feet[2], Vector3::new(0.0, 0.0, 0.1), Vector3::new(0.3, 0.0, 0.0), Vector3::zeros(), 50.0, 5.0));
        let mut w = wbic_for(&c.model);
        w.step(&c.q, &c.v, &c.contacts, &c.forces, &tasks);
        let base = (w.qdd_task().to_vec(), w.qd_cmd().to_vec(), w.delta_q().to_vec());
        for low in 1..tasks.len() {
            let mut t2 = tasks.clone();
            t2[low].pos_des += Vector3::new(0.05, -0.04, 0.03);
            t2[low].rot_des = *Rotation3::from_euler_angles(0.1, 0.0, -0.1).matrix() * t2[low].rot_des;
            t2[low].vel_des += Vector3::new(0.4, 0.3, -0.2);
            t2[low].acc_des += Vector3::new(3.0, -2.0, 1.0);
            w.step(&c.q, &c.v, &c.contacts, &c.forces, &t2);
            let d: Vec<DVector<f64>> = [(w.qdd_task(), &base.0), (w.qd_cmd(), &base.1), (w.delta_q(), &base.2)]
                .iter()
                .map(|(a, b)| DVector::from_iterator(a.len(), a.iter().zip(b.iter()).map(|(x, y)| x - y)))
                .collect();
            let mut highs: Vec<DMatrix<f64>> = (0..low).map(|h| jacobian3(&c.model, &c.q, tasks[h].kind, tasks[h].frame)).collect();
            for (l, &st) in contacts.iter().enumerate() {
                if st {
                    highs.push(jacobian3(&c.model, &c.q, TaskKind::Position, feet[l]));
                }
            }
            for dd in &d {
                for j in &highs {
                    let r = j * dd;
                    assert!(r.norm() < 1e-9 * (1.0 + dd.norm()), "seed {seed} low {low}: higher rows moved by {}", r.norm());
                }
            }
            // not vacuous: the own rows moved (unless the task is fully blocked)
            let own = jacobian3(&c.model, &c.q, tasks[low].kind, tasks[low].frame);
            let moved = (&own * &d[1]).norm();
            if low < 4 && contacts.iter().filter(|&&s| s).count() == 2 {
                assert!(moved > 1e-3, "seed {seed} low {low}: own velocity did not change ({moved})");
            }
        }
    }
}

fn dynamics_residual(c: &Case, w: &Wbic) -> f64 {
    let m = &c.model;
    let mut d = Data::new(m);
    let a = crba(m, &mut d, &c.q).clone();
    let h = nonlinear_effects(m, &mut d, &c.q, &c.v).clone();
    let qdd = DVector::from_column_slice(w.qdd());
    let mut rhs = DVector::zeros(m.nv());
    for j in 0..m.nj() {
        rhs[6 + j] = w.joint_torques()[j];
    }
    for (l, &f) in m.foot_frames().iter().enumerate() {
        if c.contacts[l] {
            let j = jacobian3(m, &c.q, TaskKind::Position, f);
            rhs += j.transpose() * DVector::from_column_slice(w.forces()[l].as_slice());
        } else {
            assert_eq!(w.forces()[l], Vector3::zeros());
        }
    }
    (a * qdd + h - rhs).amax()
}

/// (c) + (d): floating-base dynamics hold exactly, forces lie in the pyramid, and the QP
/// solution satisfies its KKT conditions, including cases where the reference forces are
/// inconsistent and friction binds.
#[test]
fn dynamics_rows_and_qp_kkt_hold() {
    let mut friction_bound = 0;
    for seed in 10..22 {
        let contacts = match seed % 3 {
            0 => [true; 4],
            1 => [true, false, false, true],
            _ => [false, true, true, true],
        };
        let mut c = case(seed, contacts, seed % 2 == 0);
        if seed % 4 == 0 {
            // a reference that asks for too much tangential force
            for (l, f) in c.forces.iter_mut().enumerate() {
                if contacts[l] {
                    f.x += 60.0;
                }
            }
        }
        let mut w = wbic_for(&c.model);
        let st = w.step(&c.q, &c.v, &c.contacts, &c.forces, &c.tasks);
        assert_eq!(st, QpStatus::Solved, "seed {seed}");
        let res = dynamics_residual(&c, &w);
        assert!(res < 1e-8, "seed {seed}: dynamics residual {res:e}");
        assert!(w.tau()[..6].iter().all(|x| x.abs() < 1e-8), "floating-base torque {:?}", &w.tau()[..6]);
        let cfg = w.config;
        for (l, f) in w.forces().iter().enumerate() {
            if contacts[l] {
                assert!(f.z >= cfg.fz_bounds[0] - 1e-9 && f.z <= cfg.fz_bounds[1] + 1e-9);
                assert!(f.x.abs() <= cfg.mu * f.z + 1e-9 && f.y.abs() <= cfg.mu * f.z + 1e-9, "leg {l}: {f:?}");
            }
        }
        // KKT: H z = A_eqᵀ λ_eq + A_inᵀ λ_in, feasibility, complementarity, dual signs
        let (nz, aeq, beq, ain, lb, ub) = w.qp_problem();
        let qp = w.qp_solver();
        let z = &qp.x()[..nz];
        let m_in = lb.len();
        for k in 0..nz {
            let hz = z[k] * if k < 6 { cfg.w_fb[k] } else { cfg.w_f };
            let mut s = 0.0;
            for r in 0..6 {
                s += aeq[r * nz + k] * qp.lambda_eq()[r];
            }
            for r in 0..m_in {
                s += ain[r * nz + k] * qp.lambda_in()[r];
            }
            assert!((hz - s).abs() < 1e-8, "stationarity {k}: {hz} vs {s}");
        }
        for r in 0..6 {
            let ax: f64 = (0..nz).map(|k| aeq[r * nz + k] * z[k]).sum();
            assert!((ax - beq[r]).abs() < 1e-9);
        }
        for r in 0..m_in {
            let ax: f64 = (0..nz).map(|k| ain[r * nz + k] * z[k]).sum();
            let lam = qp.lambda_in()[r];
            assert!(ax >= lb[r] - 1e-9 && ax <= ub[r] + 1e-9);
            if lam > 1e-9 {
                assert!((ax - lb[r]).abs() < 1e-8, "lower multiplier on an inactive row");
                friction_bound += (r % 5 != 0) as usize;
            } else if lam < -1e-9 {
                assert!((ax - ub[r]).abs() < 1e-8, "upper multiplier on an inactive row");
                friction_bound += (r % 5 != 0) as usize;
            }
        }
    }
    assert!(friction_bound > 0, "no case exercised an active friction constraint");
}

/// (e) Standing still with the least-squares static forces as reference: no relaxation, no
/// acceleration, and τ = g_j − J_c,jᵀ F, the static solution from the gravity torques.
#[test]
fn standing_torques_equal_the_static_solution() {
    let model = robots::go1();
    let q = model.standing_configuration();
    let v = vec![0.0; model.nv()];
    let feet = model.foot_frames();
    let mut d = Data::new(&model);
    let g = gravity_torques(&model, &mut d, &q).clone();
    // J_cᵀ (18×12) and its floating-base rows; min-norm F with J_c,fbᵀ F = g_fb by SVD
    let mut jct = DMatrix::zeros(model.nv(), 12);
    for (l, &f) in feet.iter().enumerate() {
        let j = jacobian3(&model, &q, TaskKind::Position, f);
        jct.view_mut((0, 3 * l), (model.nv(), 3)).copy_from(&j.transpose());
    }
    let fb = jct.rows(0, 6).into_owned();
    let f_ls = fb.clone().svd(true, true).solve(&g.rows(0, 6).into_owned(), 1e-12).unwrap();
    let tau_static = &g - &jct * &f_ls;
    assert!(tau_static.rows(0, 6).amax() < 1e-9);
    let forces: [Vector3<f64>; 4] = std::array::from_fn(|l| Vector3::new(f_ls[3 * l], f_ls[3 * l + 1], f_ls[3 * l + 2]));
    assert!(forces.iter().all(|f| f.z > 0.0));
    forward_kinematics(&model, &mut d, &q);
    let trunk = d.o_m_f[0];
    let tasks = [
        Task::orientation(0, trunk.rot, Vector3::zeros(), Vector3::zeros(), 100.0, 10.0),
        Task::position(0, trunk.trans, Vector3::zeros(), Vector3::zeros(), 100.0, 10.0),
    ];
    let mut w = wbic_for(&model);
    assert_eq!(w.step(&q, &v, &[true; 4], &forces, &tasks), QpStatus::Solved);
    assert!(w.qdd().iter().all(|x| x.abs() < 1e-9), "qdd {:?}", w.qdd());
    assert!(w.delta_fb().iter().all(|x| x.abs() < 1e-9));
    for l in 0..4 {
        assert!((w.forces()[l] - forces[l]).norm() < 1e-9);
    }
    for j in 0..model.nj() {
        assert!((w.joint_torques()[j] - tau_static[6 + j]).abs() < 1e-8, "joint {j}: {} vs {}", w.joint_torques()[j], tau_static[6 + j]);
    }
    assert!(w.delta_q().iter().all(|x| x.abs() < 1e-12) && w.qd_cmd().iter().all(|x| x.abs() < 1e-12));
    // the motor command holds the pose with these torques
    let qj = &q[7..];
    let e = &model.joints.iter().map(|j| j.motor.effort).collect::<Vec<_>>();
    let lo = &model.joints.iter().map(|j| j.lower).collect::<Vec<_>>();
    let hi = &model.joints.iter().map(|j| j.upper).collect::<Vec<_>>();
    let m = w.motor_command(qj, lo, hi, e, &[10.0; 12], &[1.0; 12]);
    for j in 0..12 {
        assert!((m.q_des[j] - qj[j]).abs() < 1e-12 && m.qd_des[j].abs() < 1e-12);
        assert!((m.tau_ff[j] - tau_static[6 + j]).abs() < 1e-8);
    }
}

#[test]
fn no_contacts_is_free_flight_and_qp_failure_falls_back() {
    let c = case(30, [false; 4], true);
    let mut w = wbic_for(&c.model);
    assert_eq!(w.step(&c.q, &c.v, &c.contacts, &c.forces, &c.tasks), QpStatus::Solved);
    assert!(dynamics_residual(&c, &w) < 1e-8);
    // contradictory bounds: fz_min > fz_max makes the QP infeasible → fallback, dynamics still hold
    let c = case(31, [true; 4], true);
    let mut w = wbic_for(&c.model);
    w.config.fz_bounds = [500.0, 400.0];
    let st = w.step(&c.q, &c.v, &c.contacts, &c.forces, &c.tasks);
    assert_ne!(st, QpStatus::Solved);
    assert!(w.fallback_used());
    assert!(dynamics_residual(&c, &w) < 1e-8);
    for l in 0..4 {
        assert_eq!(w.forces()[l], c.forces[l]);
    }
}

/// An orientation task at (or within rounding of) the current orientation — the acceleration
/// interface of the jump controller (`WbcBody::Acceleration`) — has a zero error and finite
/// outputs: `Rotation3::scaled_axis` of R_des Rᵀ takes acos of a trace that rounding can push
/// above 3 and gave NaN at a 30° pitch in flight.
#[test]
fn orientation_task_at_the_current_pose_is_finite_and_zero_error() {
    let model = robots::go1();
    let mut wbc = Wbic::new(&model, &model.foot_frames(), 6, WbicConfig::default());
    let mut data = Data::new(&model);
    let mut rng = Rng(11);
    for k in 0..400 {
        let mut q = model.standing_configuration();
        let rot = UnitQuaternion::from_euler_angles(0.8 * rng.next(), 0.8 * rng.next(), 3.0 * rng.next());
        q[3..7].copy_from_slice(&[rot.w, rot.i, rot.j, rot.k]);
        let v: Vec<f64> = (0..model.nv()).map(|_| 2.0 * rng.next()).collect();
        forward_kinematics(&model, &mut data, &q);
        let trunk = data.o_m_f[0];
        // the rotation as another code path computes it: off by rounding
        let eps = 1e-13 * rng.next();
        let rot_des = trunk.rot * *Rotation3::from_scaled_axis(Vector3::new(eps, -0.5 * eps, 0.3 * eps)).matrix();
        let contacts = [k % 2 == 0; 4];
        let tasks = [
            Task::orientation(0, rot_des, Vector3::zeros(), Vector3::new(0.0, 0.0, 5.0), 0.0, 0.0),
            Task::position(0, trunk.trans, Vector3::zeros(), Vector3::new(1.0, 0.0, 3.0), 0.0, 0.0),
        ];
        let forces = [Vector3::new(0.0, 0.0, 30.0); 4];
        wbc.step(&q, &v, &contacts, &forces, &tasks);
        assert!(wbc.err[..6].iter().all(|e| e.abs() < 1e-9), "pose {k}: error {:?}", &wbc.err[..6]);
        assert!(wbc.delta_q().iter().chain(wbc.qdd()).chain(wbc.tau()).all(|x| x.is_finite()), "pose {k}: non-finite output");
    }
}
