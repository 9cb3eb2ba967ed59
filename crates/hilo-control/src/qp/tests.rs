//! Oracle tests for the QP solver: KKT conditions on random strictly convex problems, an
//! equality-only problem against a direct KKT solve, infeasibility, warm start, bad input.

use super::*;
use crate::testutil::Rng;
use nalgebra::{DMatrix, DVector};

/// KKT tolerance (scaled by problem magnitude).
const KKT_TOL: f64 = 1e-8;

struct Random {
    n: usize,
    h: Vec<f64>,
    g: Vec<f64>,
    a_eq: Vec<f64>,
    b_eq: Vec<f64>,
    a_in: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
}

impl Random {
    fn problem(&self) -> QpProblem<'_> {
        QpProblem { n: self.n, h: &self.h, g: &self.g, a_eq: &self.a_eq, b_eq: &self.b_eq, a_in: &self.a_in, lb: &self.lb, ub: &self.ub }
    }
}

/// Random feasible strictly convex QP: H = BBᵀ + εI, constraints around a feasible point, with
/// the unconstrained optimum pushed far away so that many constraints bind.
fn random_qp(rng: &mut Rng, n: usize, m_eq: usize, m_in: usize, sparse: bool) -> Random {
    let mut b = vec![0.0; n * n];
    for v in &mut b {
        *v = rng.range(-1.0, 1.0);
    }
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let mut s = if i == j { 0.1 } else { 0.0 };
            for k in 0..n {
                s += b[k * n + i] * b[k * n + j];
            }
            h[j * n + i] = s;
        }
    }
    let g: Vec<f64> = (0..n).map(|_| rng.range(-10.0, 10.0)).collect();
    let xf: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
    let row = |rng: &mut Rng| -> Vec<f64> {
        let mut r = vec![0.0; n];
        if sparse {
            let i = (rng.next_u64() as usize) % n;
            let j = (rng.next_u64() as usize) % n;
            r[i] = rng.range(-1.0, 1.0);
            r[j] += rng.range(-1.0, 1.0);
        } else {
            for v in &mut r {
                *v = rng.range(-1.0, 1.0);
            }
        }
        r
    };
    let mut a_eq = Vec::new();
    let mut b_eq = Vec::new();
    for _ in 0..m_eq {
        let r = row(rng);
        b_eq.push(r.iter().zip(&xf).map(|(a, x)| a * x).sum());
        a_eq.extend(r);
    }
    let mut a_in = Vec::new();
    let (mut lb, mut ub) = (Vec::new(), Vec::new());
    for i in 0..m_in {
        let r = row(rng);
        let ax: f64 = r.iter().zip(&xf).map(|(a, x)| a * x).sum();
        lb.push(if i % 5 == 3 { f64::NEG_INFINITY } else { ax - rng.range(0.0, 0.5) });
        ub.push(if i % 7 == 2 { f64::INFINITY } else { ax + rng.range(0.0, 0.5) });
        a_in.extend(r);
    }
    Random { n, h, g, a_eq, b_eq, a_in, lb, ub }
}

/// Max KKT violation of (x, λ) for the problem: stationarity, primal feasibility, dual sign,
/// complementarity.
fn kkt_violation(p: &Random, x: &[f64], l_eq: &[f64], l_in: &[f64]) -> f64 {
    let scale = 1.0 + p.g.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let r = crate::testutil::kkt(&p.problem(), x, l_eq, l_in);
    (r.stationarity / scale).max(r.equality).max(r.bounds).max(r.complementarity / scale)
}

#[test]
fn random_qps_satisfy_kkt() {
    let mut rng = Rng::new(42);
    let mut solver = QpSolver::new(40, 10, 80);
    let mut total_active = 0;
    for trial in 0..200 {
        let n = 2 + trial % 38;
        let m_eq = (trial / 3) % (n.min(10) / 2 + 1);
        let m_in = (trial * 7) % 80 + 1;
        let p = random_qp(&mut rng, n, m_eq, m_in, trial % 2 == 0);
        let st = solver.solve(&p.problem(), &[]);
        assert_eq!(st, QpStatus::Solved, "trial {trial} n {n} m_eq {m_eq} m_in {m_in}");
        let v = kkt_violation(&p, solver.x(), solver.lambda_eq(), solver.lambda_in());
        assert!(v < KKT_TOL, "trial {trial}: KKT violation {v}");
        // objective reported = ½xᵀHx + gᵀx
        let x = solver.x();
        let mut obj = 0.0;
        for i in 0..n {
            obj += p.g[i] * x[i];
            for j in 0..n {
                obj += 0.5 * x[i] * p.h[j * n + i] * x[j];
            }
        }
        assert!((obj - solver.objective()).abs() < 1e-8 * (1.0 + obj.abs()));
        total_active += solver.active_set().len();
    }
    assert!(total_active > 400, "test problems should have many active constraints ({total_active})");
}

#[test]
fn warm_start_gives_same_solution_in_fewer_iterations() {
    let mut rng = Rng::new(7);
    let mut solver = QpSolver::new(30, 4, 60);
    let mut cold_iters = 0;
    let mut warm_iters = 0;
    for _ in 0..30 {
        let mut p = random_qp(&mut rng, 30, 4, 60, true);
        assert_eq!(solver.solve(&p.problem(), &[]), QpStatus::Solved);
        let active: Vec<usize> = solver.active_set().to_vec();
        cold_iters += solver.iterations();
        // perturb the cost slightly, as between two control ticks
        for v in &mut p.g {
            *v += rng.range(-0.01, 0.01);
        }
        assert_eq!(solver.solve(&p.problem(), &[]), QpStatus::Solved);
        let x_cold: Vec<f64> = solver.x().to_vec();
        assert_eq!(solver.solve(&p.problem(), &active), QpStatus::Solved);
        warm_iters += solver.iterations();
        let v = kkt_violation(&p, solver.x(), solver.lambda_eq(), solver.lambda_in());
        assert!(v < KKT_TOL, "warm KKT {v}");
        for (a, b) in solver.x().iter().zip(&x_cold) {
            assert!((a - b).abs() < 1e-7);
        }
    }
    assert!(warm_iters < cold_iters, "warm {warm_iters} vs cold {cold_iters}");
}

#[test]
fn equality_only_matches_direct_kkt_solve() {
    let mut rng = Rng::new(5);
    let (n, m) = (12, 5);
    let p = random_qp(&mut rng, n, m, 0, false);
    let mut solver = QpSolver::new(n, m, 0);
    assert_eq!(solver.solve(&p.problem(), &[]), QpStatus::Solved);
    // [H  −Aᵀ; A  0] [x; λ] = [−g; b]
    let mut k = DMatrix::<f64>::zeros(n + m, n + m);
    let mut rhs = DVector::<f64>::zeros(n + m);
    for i in 0..n {
        for j in 0..n {
            k[(i, j)] = p.h[j * n + i];
        }
        rhs[i] = -p.g[i];
    }
    for r in 0..m {
        for i in 0..n {
            k[(n + r, i)] = p.a_eq[r * n + i];
            k[(i, n + r)] = -p.a_eq[r * n + i];
        }
        rhs[n + r] = p.b_eq[r];
    }
    let sol = k.lu().solve(&rhs).expect("KKT matrix is regular");
    for i in 0..n {
        assert!((solver.x()[i] - sol[i]).abs() < 1e-9, "x[{i}]");
    }
    for r in 0..m {
        assert!((solver.lambda_eq()[r] - sol[n + r]).abs() < 1e-8, "lambda[{r}]");
    }
}

#[test]
fn infeasible_problems_are_reported() {
    let h = [1.0, 0.0, 0.0, 1.0];
    let g = [0.0, 0.0];
    let mut solver = QpSolver::new(2, 2, 3);
    // x1 + x2 ≥ 2, x1 ≤ 0, x2 ≤ 0
    let a_in = [1.0, 1.0, 1.0, 0.0, 0.0, 1.0];
    let lb = [2.0, f64::NEG_INFINITY, f64::NEG_INFINITY];
    let ub = [f64::INFINITY, 0.0, 0.0];
    let p = QpProblem { n: 2, h: &h, g: &g, a_eq: &[], b_eq: &[], a_in: &a_in, lb: &lb, ub: &ub };
    assert_eq!(solver.solve(&p, &[]), QpStatus::Infeasible);
    // inconsistent equalities: x1 = 1, 2·x1 = 3
    let a_eq = [1.0, 0.0, 2.0, 0.0];
    let b_eq = [1.0, 3.0];
    let p = QpProblem { n: 2, h: &h, g: &g, a_eq: &a_eq, b_eq: &b_eq, a_in: &[], lb: &[], ub: &[] };
    assert_eq!(solver.solve(&p, &[]), QpStatus::Infeasible);
    // consistent dependent equalities are fine: x1 = 1, 2·x1 = 2
    let b_eq = [1.0, 2.0];
    let p = QpProblem { n: 2, h: &h, g: &g, a_eq: &a_eq, b_eq: &b_eq, a_in: &[], lb: &[], ub: &[] };
    assert_eq!(solver.solve(&p, &[]), QpStatus::Solved);
    assert!((solver.x()[0] - 1.0).abs() < 1e-12);
    // lb > ub
    let p = QpProblem { n: 2, h: &h, g: &g, a_eq: &[], b_eq: &[], a_in: &[1.0, 0.0], lb: &[1.0], ub: &[0.0] };
    assert_eq!(solver.solve(&p, &[]), QpStatus::Infeasible);
}

#[test]
fn bad_input_and_nonconvex_are_statuses() {
    let mut solver = QpSolver::new(2, 0, 1);
    let h = [1.0, 0.0, 0.0, 1.0];
    let p = QpProblem { n: 2, h: &h, g: &[f64::NAN, 0.0], a_eq: &[], b_eq: &[], a_in: &[], lb: &[], ub: &[] };
    assert_eq!(solver.solve(&p, &[]), QpStatus::BadInput(QpArg::G));
    let p = QpProblem { n: 3, h: &h, g: &[0.0; 3], a_eq: &[], b_eq: &[], a_in: &[], lb: &[], ub: &[] };
    assert_eq!(solver.solve(&p, &[]), QpStatus::BadInput(QpArg::N));
    let p = QpProblem { n: 2, h: &h, g: &[0.0; 2], a_eq: &[], b_eq: &[], a_in: &[1.0], lb: &[0.0], ub: &[] };
    assert_eq!(solver.solve(&p, &[]), QpStatus::BadInput(QpArg::AIn));
    let p = QpProblem { n: 2, h: &h, g: &[0.0; 2], a_eq: &[], b_eq: &[], a_in: &[1.0, 0.0], lb: &[0.0], ub: &[] };
    assert_eq!(solver.solve(&p, &[9]), QpStatus::BadInput(QpArg::WarmStart));
    let ind = [1.0, 2.0, 2.0, 1.0];
    let p = QpProblem { n: 2, h: &ind, g: &[0.0; 2], a_eq: &[], b_eq: &[], a_in: &[], lb: &[], ub: &[] };
    assert_eq!(solver.solve(&p, &[]), QpStatus::NotConvex);
    let mut fresh = QpSolver::new(2, 0, 0);
    let p = QpProblem { n: 2, h: &h, g: &[0.0; 2], a_eq: &[], b_eq: &[], a_in: &[], lb: &[], ub: &[] };
    assert_eq!(fresh.solve_factored(&p, &[]), QpStatus::BadInput(QpArg::NotFactored));
}

#[test]
fn iteration_cap_is_a_status() {
    let mut rng = Rng::new(11);
    let p = random_qp(&mut rng, 20, 0, 40, false);
    let mut solver = QpSolver::new(20, 0, 40);
    assert_eq!(solver.solve(&p.problem(), &[]), QpStatus::Solved);
    assert!(solver.iterations() > 2);
    solver.settings.max_iter = 1;
    assert_eq!(solver.solve(&p.problem(), &[]), QpStatus::MaxIterations);
}

#[test]
fn solve_factored_reuses_the_factor() {
    let mut rng = Rng::new(13);
    let mut p = random_qp(&mut rng, 15, 2, 30, true);
    let mut solver = QpSolver::new(15, 2, 30);
    assert_eq!(solver.solve(&p.problem(), &[]), QpStatus::Solved);
    p.g[0] += 1.0;
    let st = solver.solve_factored(&p.problem(), &[]);
    assert_eq!(st, QpStatus::Solved);
    let v = kkt_violation(&p, solver.x(), solver.lambda_eq(), solver.lambda_in());
    assert!(v < KKT_TOL);
}

#[test]
fn hand_computed_box_case() {
    // min ½‖x‖² − (3, −3)·x, −1 ≤ x ≤ 1 → x = (1, −1), λ = (2, −2)
    let h = [1.0, 0.0, 0.0, 1.0];
    let g = [-3.0, 3.0];
    let a_in = [1.0, 0.0, 0.0, 1.0];
    let p = QpProblem { n: 2, h: &h, g: &g, a_eq: &[], b_eq: &[], a_in: &a_in, lb: &[-1.0, -1.0], ub: &[1.0, 1.0] };
    let mut solver = QpSolver::new(2, 0, 2);
    assert_eq!(solver.solve(&p, &[]), QpStatus::Solved);
    assert!((solver.x()[0] - 1.0).abs() < 1e-14 && (solver.x()[1] + 1.0).abs() < 1e-14);
    assert!((solver.lambda_in()[0] + 2.0).abs() < 1e-12 && (solver.lambda_in()[1] - 2.0).abs() < 1e-12);
    let mut act = solver.active_set().to_vec();
    act.sort();
    assert_eq!(act, vec![1, 2]);
}

#[test]
fn a_non_finite_hessian_entry_is_bad_input_wherever_it_is_read() {
    // sizes 3 and 12 take the unrolled factorisation, 5 the general one; the factorisation is
    // trusted to fail on any non-finite lower-triangle entry, and only then is H scanned
    for n in [3usize, 5, 12] {
        let mut rng = Rng::new(n as u64);
        let p = random_qp(&mut rng, n, 0, 2 * n, true);
        let mut solver = QpSolver::new(n, 0, 2 * n);
        for (i, j) in [(0, 0), (n - 1, 0), (n - 1, n - 1), (n / 2, n / 3), (n - 1, n - 2)] {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut h = p.h.clone();
                h[j * n + i] = bad; // lower triangle (i ≥ j): read
                let q = QpProblem { h: &h, ..p.problem() };
                assert_eq!(solver.solve(&q, &[]), QpStatus::BadInput(QpArg::H), "n {n} ({i}, {j}) = {bad}");
                if i != j {
                    let mut h = p.h.clone();
                    h[i * n + j] = bad; // strict upper triangle: never read
                    let q = QpProblem { h: &h, ..p.problem() };
                    assert_eq!(solver.solve(&q, &[]), QpStatus::Solved, "n {n} upper ({j}, {i}) = {bad}");
                }
            }
        }
    }
}

#[test]
fn nan_bounds_are_bad_input_even_when_another_row_is_infeasible() {
    let h = [1.0, 0.0, 0.0, 1.0];
    let a_in = [1.0, 0.0, 0.0, 1.0];
    let mut solver = QpSolver::new(2, 0, 2);
    let p = QpProblem { n: 2, h: &h, g: &[0.0; 2], a_eq: &[], b_eq: &[], a_in: &a_in, lb: &[1.0, f64::NAN], ub: &[0.0, 1.0] };
    assert_eq!(solver.solve(&p, &[]), QpStatus::BadInput(QpArg::Lb));
    let p = QpProblem { ub: &[0.0, f64::NAN], lb: &[1.0, 0.0], ..p };
    assert_eq!(solver.solve(&p, &[]), QpStatus::BadInput(QpArg::Ub));
    let p = QpProblem { ub: &[0.0, 2.0], ..p };
    assert_eq!(solver.solve(&p, &[]), QpStatus::Infeasible);
    // an all-zero row whose bounds exclude 0
    let p = QpProblem { a_in: &[0.0, 0.0, 0.0, 1.0], lb: &[0.5, 0.0], ub: &[1.0, 1.0], ..p };
    assert_eq!(solver.solve(&p, &[]), QpStatus::Infeasible);
}
