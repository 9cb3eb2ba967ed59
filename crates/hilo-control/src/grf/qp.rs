//! The exact one-step GRF QP (facts §2.2–2.3, CJ `use_full_qp`):
//!
//! ```text
//! min_f (Mf − b)ᵀQ(Mf − b) + w_f ‖f‖²
//! s.t. per stance foot (world frame): μ f_z ± f_x ≥ 0, μ f_z ± f_y ≥ 0, fz_min ≤ f_z ≤ fz_max
//! ```
//!
//! with b = g + a_des. Swing-foot variables are removed (n = 3·stance feet, ≤ 12; ≤ 20 rows), and
//! the previous active set warm-starts the next solve while the contact pattern is unchanged.

use super::{GrfConfig, GrfProblem, GrfSolution, evaluate, foot_block, target};
use crate::NUM_LEGS;
use crate::qp::{QpArg, QpProblem, QpSolver, QpStatus};
use nalgebra::{Matrix3, Vector3};

/// Rows per stance foot: 4 pyramid faces and the two-sided normal-force bound.
pub const ROWS_PER_FOOT: usize = 5;

/// GRF QP with preallocated problem buffers and solver; `solve` does not allocate.
#[derive(Debug, Clone)]
pub struct GrfQp {
    /// Weights and bounds.
    pub config: GrfConfig,
    /// Use the previous active set when the contact pattern is unchanged.
    pub warm_start: bool,
    solver: QpSolver,
    h: [f64; 144],
    g: [f64; 12],
    a: [f64; 12 * 4 * ROWS_PER_FOOT],
    lb: [f64; 4 * ROWS_PER_FOOT],
    ub: [f64; 4 * ROWS_PER_FOOT],
    warm: Vec<usize>,
    last_contacts: [bool; NUM_LEGS],
}

impl GrfQp {
    /// A solver with the given configuration.
    pub fn new(config: GrfConfig) -> Self {
        GrfQp {
            config,
            warm_start: true,
            solver: QpSolver::new(12, 0, 4 * ROWS_PER_FOOT),
            h: [0.0; 144],
            g: [0.0; 12],
            a: [0.0; 12 * 4 * ROWS_PER_FOOT],
            lb: [0.0; 4 * ROWS_PER_FOOT],
            ub: [0.0; 4 * ROWS_PER_FOOT],
            warm: Vec::with_capacity(12),
            last_contacts: [false; NUM_LEGS],
        }
    }

    /// The underlying QP solver (iterations, multipliers, active set of the last solve).
    pub fn solver(&self) -> &QpSolver {
        &self.solver
    }

    /// The warm-start active set the next `solve` passes when the contact pattern is unchanged
    /// (the last solve's active sides).
    pub fn warm_start_set(&self) -> &[crate::qp::ConstraintSide] {
        &self.warm
    }

    /// The QP of the last `solve` (½xᵀHx + gᵀx form, variables = stance forces in leg order).
    pub fn last_problem(&self) -> QpProblem<'_> {
        let n = 3 * self.last_contacts.iter().filter(|c| **c).count();
        let m = ROWS_PER_FOOT * n / 3;
        QpProblem { n, h: &self.h[..n * n], g: &self.g[..n], a_eq: &[], b_eq: &[], a_in: &self.a[..m * n], lb: &self.lb[..m], ub: &self.ub[..m] }
    }

    /// Solve; on a solver failure the forces are zero and `status` says why.
    pub fn solve(&mut self, p: &GrfProblem) -> GrfSolution {
        let c = self.config;
        let mut forces = [Vector3::zeros(); NUM_LEGS];
        let Some(inv) = p.inertia.try_inverse() else {
            return self.finish(p, forces, QpStatus::BadInput(QpArg::H));
        };
        let mut legs = [0usize; NUM_LEGS];
        let mut nc = 0;
        for i in 0..NUM_LEGS {
            if p.contacts[i] {
                legs[nc] = i;
                nc += 1;
            }
        }
        if nc == 0 {
            self.last_contacts = p.contacts;
            return self.finish(p, forces, QpStatus::Solved);
        }
        let n = 3 * nc;
        let m = ROWS_PER_FOOT * nc;
        let b = target(p);
        // H = MᵀQM + w_f I, g = −MᵀQb (column-major, n×n)
        let mut qm = [nalgebra::Matrix6x3::zeros(); NUM_LEGS];
        let mut mb = [nalgebra::Matrix6x3::zeros(); NUM_LEGS];
        for k in 0..nc {
            mb[k] = foot_block(p.mass, &inv, &p.feet[legs[k]]);
            qm[k] = mb[k];
            for r in 0..6 {
                for col in 0..3 {
                    qm[k][(r, col)] *= c.acc_weight[r];
                }
            }
        }
        for kc in 0..nc {
            for kr in kc..nc {
                let blk = mb[kr].transpose() * qm[kc];
                for col in 0..3 {
                    for row in 0..3 {
                        let (i, j) = (3 * kr + row, 3 * kc + col);
                        self.h[j * n + i] = blk[(row, col)];
                        self.h[i * n + j] = blk[(row, col)];
                    }
                }
            }
            for d in 0..3 {
                self.h[(3 * kc + d) * n + 3 * kc + d] += c.force_reg;
            }
            let gk = qm[kc].transpose() * b;
            for d in 0..3 {
                self.g[3 * kc + d] = -gk[d];
            }
        }
        // constraint rows in the world frame: f_w = R f
        let r: &Matrix3<f64> = &p.rot_world_frame;
        let (ex, ey, ez) = (r.row(0), r.row(1), r.row(2));
        self.a[..m * n].fill(0.0);
        for k in 0..nc {
            let rows = [
                c.mu * ez - ex,
                c.mu * ez + ex,
                c.mu * ez - ey,
                c.mu * ez + ey,
                ez.into_owned(),
            ];
            for (j, row) in rows.iter().enumerate() {
                let ri = ROWS_PER_FOOT * k + j;
                for d in 0..3 {
                    self.a[ri * n + 3 * k + d] = row[d];
                }
                self.lb[ri] = if j < 4 { 0.0 } else { c.fz_min };
                self.ub[ri] = if j < 4 { f64::INFINITY } else { c.fz_max };
            }
        }
        if !(self.warm_start && self.last_contacts == p.contacts) {
            self.warm.clear();
        }
        self.last_contacts = p.contacts;
        let prob = QpProblem { n, h: &self.h[..n * n], g: &self.g[..n], a_eq: &[], b_eq: &[], a_in: &self.a[..m * n], lb: &self.lb[..m], ub: &self.ub[..m] };
        let status = self.solver.solve(&prob, &self.warm);
        self.warm.clear();
        if status == QpStatus::Solved || status == QpStatus::MaxIterations {
            self.warm.extend_from_slice(self.solver.active_set());
        }
        if status == QpStatus::Solved {
            let x = self.solver.x();
            for k in 0..nc {
                forces[legs[k]] = Vector3::new(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
            }
        }
        self.finish(p, forces, status)
    }

    fn finish(&self, p: &GrfProblem, forces: [Vector3<f64>; NUM_LEGS], status: QpStatus) -> GrfSolution {
        let (accel, cost) = evaluate(p, &self.config.acc_weight, &forces);
        GrfSolution { forces, accel, cost, clipped_legs: 0, status }
    }
}
