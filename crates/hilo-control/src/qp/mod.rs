//! Dense strictly convex QP solver: Goldfarb–Idnani dual active-set method.
//!
//! Solves
//!
//! ```text
//! min ½ xᵀHx + gᵀx   s.t.   A_eq x = b_eq,   lb ≤ A_in x ≤ ub
//! ```
//!
//! with H symmetric positive definite (Goldfarb & Idnani 1983, "A numerically stable dual method
//! for solving strictly convex quadratic programs"). The unconstrained minimiser −H⁻¹g is dual
//! feasible; violated constraints are added one at a time, keeping the multipliers non-negative.
//!
//! Implementation notes:
//! - H = LLᵀ is factored once per problem ([`QpSolver::factor`]); a caller whose H did not change
//!   can call [`QpSolver::solve_factored`] and skip the O(n³) factorisation.
//! - Instead of the explicit J = L⁻ᵀQ of the original paper, the active constraints are kept as
//!   the columns of M_A = L⁻¹N_A together with the triangular R with RᵀR = M_AᵀM_A. Each step then
//!   costs two triangular solves with L plus O(nq); adding a constraint appends one column of R,
//!   dropping one is a Givens sweep over R only.
//! - Constraint rows are scanned for their non-zero span once per solve, so the sparse rows of the
//!   GRF and MPC problems (2–3 non-zeros) cost O(span), not O(n), per evaluation.
//! - At n = 3, 6, 9, 12 (3 variables per stance foot: the GRF and WBC QPs) the Cholesky
//!   factorisation and the triangular solves are compiled for the fixed size; above, the
//!   left-looking Cholesky updates a column with four previous columns per pass.
//! - At the solution the objective is ½(gᵀx + Σ u_j n_jᵀx) (stationarity), O(n + q).
//! - Warm start: a previous active set is imposed as equalities, constraints with negative
//!   multipliers are released until the point is dual feasible, then the dual iteration proceeds.
//! - Nothing is allocated per solve: all workspaces are sized at construction.
//!
//! Multipliers satisfy Hx + g = A_eqᵀλ_eq + A_inᵀλ_in with λ_in ≥ 0 where the lower bound is
//! active and λ_in ≤ 0 where the upper bound is active.

mod dense;
pub mod dump;
mod solver;
#[cfg(test)]
mod tests;

pub use solver::QpSolver;

/// Which argument of a QP was malformed (wrong length, NaN, or out of range).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum QpArg {
    /// The problem size n exceeds the solver's capacity, or n is 0.
    N,
    /// The Hessian H (length n², or a non-finite entry).
    H,
    /// The linear cost g.
    G,
    /// The equality matrix A_eq (row-major, m_eq × n).
    AEq,
    /// The equality right-hand side b_eq.
    BEq,
    /// The inequality matrix A_in (row-major, m_in × n).
    AIn,
    /// The inequality lower bounds lb.
    Lb,
    /// The inequality upper bounds ub.
    Ub,
    /// A warm-start index out of range.
    WarmStart,
    /// `solve_factored` called without a successful `factor` of the same size.
    NotFactored,
}

/// Outcome of a QP solve. Numerical outcomes are data, not panics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum QpStatus {
    /// Optimal to the solver tolerances.
    #[error("solved")]
    Solved,
    /// The iteration cap was reached; the solution holds the last (dual feasible) iterate.
    #[error("iteration cap reached")]
    MaxIterations,
    /// The constraints admit no point (detected by an unbounded dual step or inconsistent equalities).
    #[error("infeasible constraints")]
    Infeasible,
    /// H is not (numerically) positive definite.
    #[error("Hessian is not positive definite")]
    NotConvex,
    /// A malformed argument.
    #[error("bad QP input: {0:?}")]
    BadInput(QpArg),
}

/// A QP instance, borrowed from the caller's buffers.
///
/// `lb` or `ub` may be empty, meaning −∞ or +∞ on every row; individual entries may be ±∞.
/// The C x ≥ d form is `a_in = C, lb = d, ub = &[]`.
#[derive(Debug, Clone, Copy)]
pub struct QpProblem<'a> {
    /// Number of variables n.
    pub n: usize,
    /// Hessian H, n × n column-major, symmetric positive definite; only the lower triangle is read.
    pub h: &'a [f64],
    /// Linear cost g, length n.
    pub g: &'a [f64],
    /// Equality rows A_eq, row-major, m_eq × n (m_eq = `b_eq.len()`).
    pub a_eq: &'a [f64],
    /// Equality right-hand side b_eq.
    pub b_eq: &'a [f64],
    /// Inequality rows A_in, row-major, m_in × n (m_in = `max(lb.len(), ub.len())`).
    pub a_in: &'a [f64],
    /// Lower bounds of A_in x (length m_in, or empty for −∞).
    pub lb: &'a [f64],
    /// Upper bounds of A_in x (length m_in, or empty for +∞).
    pub ub: &'a [f64],
}

impl QpProblem<'_> {
    /// Number of equality rows.
    pub fn m_eq(&self) -> usize {
        self.b_eq.len()
    }
    /// Number of two-sided inequality rows.
    pub fn m_in(&self) -> usize {
        self.lb.len().max(self.ub.len())
    }
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct QpSettings {
    /// Maximum number of active-set changes (adds + drops) per solve.
    pub max_iter: usize,
    /// Primal feasibility tolerance on (a_iᵀx − b_i)/‖a_i‖.
    pub feas_tol: f64,
    /// Relative tolerance below which a new constraint is taken as linearly dependent.
    pub dep_tol: f64,
    /// Smallest accepted Cholesky pivot relative to max |H_ii|.
    pub min_pivot: f64,
}

impl Default for QpSettings {
    fn default() -> Self {
        QpSettings { max_iter: 1000, feas_tol: 1e-9, dep_tol: 1e-10, min_pivot: 1e-14 }
    }
}

/// One side of an inequality row, as stored in an active set: `2·row` is the lower bound
/// a_rowᵀx ≥ lb_row, `2·row + 1` the upper bound a_rowᵀx ≤ ub_row.
pub type ConstraintSide = usize;
