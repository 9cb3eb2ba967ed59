//! The QP dump format (`hilo-qp-dump/1`): one QP exactly as [`QpSolver`] received it, with
//! hilo's solution and timings, for comparing other solvers on identical problems
//! (`hilo bench control --dump-qp DIR`, `tools/qp_reference.sh`). The schema is documented in
//! `crates/hilo-control/BENCH.md`.
//!
//! This module owns the conversion between the solver's buffers (column-major H, row-major
//! constraint rows, ±∞ bounds) and the serialisable [`QpDump`] (row-major nested arrays, `null`
//! for an infinite bound), and back to owned buffers ([`QpBuffers`]) that a test can solve
//! again. Every finite number is carried unchanged: JSON writers that print the shortest
//! round-trip representation (serde_json, Python's `json`) and exact parsers reproduce the same
//! bits.

use super::{ConstraintSide, QpProblem, QpSolver, QpStatus};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The `schema` tag of this format version.
pub const SCHEMA: &str = "hilo-qp-dump/1";

/// The inequality form of the dumped rows, as hilo solves them.
pub const INEQUALITY_FORM: &str = "lb <= A_in x <= ub (row-wise; null lb = -inf, null ub = +inf)";

/// One dumped QP: min ½xᵀHx + gᵀx s.t. A_eq x = b_eq, lb ≤ A_in x ≤ ub. There are no separate
/// variable bounds (hilo writes force bounds as rows of A_in).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QpDump {
    /// Format tag, [`SCHEMA`].
    pub schema: String,
    /// Problem name (also the file stem), e.g. `mpc_trot`.
    pub name: String,
    /// What the problem is, in words.
    pub description: String,
    /// Number of variables n.
    pub n: usize,
    /// Hessian, row-major n × n, the full symmetric matrix the solver factors (built from the
    /// lower triangle it reads; hilo's MPC and GRF buffers are bitwise symmetric).
    #[serde(rename = "H")]
    pub h: Vec<Vec<f64>>,
    /// Linear cost g, length n.
    pub g: Vec<f64>,
    /// Equality rows A_eq (m_eq × n, row-major; empty if none).
    #[serde(rename = "A_eq")]
    pub a_eq: Vec<Vec<f64>>,
    /// Equality right-hand side b_eq (length m_eq).
    pub b_eq: Vec<f64>,
    /// Inequality rows A_in (m_in × n, row-major).
    #[serde(rename = "A_in")]
    pub a_in: Vec<Vec<f64>>,
    /// Lower bounds of A_in x (length m_in; `null` in JSON is −∞).
    #[serde(serialize_with = "ser_inf", deserialize_with = "de_lower")]
    pub lb: Vec<f64>,
    /// Upper bounds of A_in x (length m_in; `null` in JSON is +∞).
    #[serde(serialize_with = "ser_inf", deserialize_with = "de_upper")]
    pub ub: Vec<f64>,
    /// [`INEQUALITY_FORM`].
    pub inequality_form: String,
    /// The active set hilo passes as the warm start (sides: `2·row` lower, `2·row + 1` upper).
    pub warm_start: Vec<ConstraintSide>,
    /// hilo's cold-start solution of exactly these buffers.
    pub solution: DumpSolution,
    /// hilo's timings of `QpSolver::solve` on exactly these buffers, in the same bench run.
    pub timing: DumpTiming,
}

/// hilo's solution of a dumped QP (cold start).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DumpSolution {
    /// Solver status (`Solved`).
    pub status: QpStatus,
    /// Primal solution x.
    pub x: Vec<f64>,
    /// Objective ½xᵀHx + gᵀx.
    pub objective: f64,
    /// Equality multipliers (Hx + g = A_eqᵀλ_eq + A_inᵀλ_in).
    pub lambda_eq: Vec<f64>,
    /// Inequality multipliers: ≥ 0 where the lower bound is active, ≤ 0 where the upper is.
    pub lambda_in: Vec<f64>,
    /// Active inequality sides at the solution.
    pub active_set: Vec<ConstraintSide>,
    /// Active-set changes of the cold solve.
    pub iterations: usize,
}

/// hilo's timings of one dumped QP: median (and fastest) batch mean of `QpSolver::solve`
/// (Cholesky of H + dual active set, everything from these buffers to x), µs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DumpTiming {
    /// What was timed, in words.
    pub what: String,
    /// Warm start from [`QpDump::warm_start`]: median µs.
    pub warm_median_us: f64,
    /// Warm start: fastest batch mean, µs.
    pub warm_min_us: f64,
    /// Active-set changes of one warm solve.
    pub warm_iterations: usize,
    /// Cold start (empty active set): median µs.
    pub cold_median_us: f64,
    /// Cold start: fastest batch mean, µs.
    pub cold_min_us: f64,
    /// Active-set changes of one cold solve.
    pub cold_iterations: usize,
    /// The same problem through its wrapper as the controller calls it (`ConvexMpc::solve` or
    /// `GrfQp::solve`, warm), median µs; includes the wrapper's bookkeeping.
    pub wrapper_warm_median_us: f64,
    /// Timed batches.
    pub samples: usize,
    /// Calls per batch (at least ~2 ms of solves).
    pub batch: usize,
}

/// Owned solver buffers of a dumped QP (column-major H, row-major rows), as [`QpProblem`] wants.
#[derive(Debug, Clone, PartialEq)]
pub struct QpBuffers {
    /// Number of variables.
    pub n: usize,
    /// H, n × n column-major.
    pub h: Vec<f64>,
    /// g.
    pub g: Vec<f64>,
    /// A_eq, row-major.
    pub a_eq: Vec<f64>,
    /// b_eq.
    pub b_eq: Vec<f64>,
    /// A_in, row-major.
    pub a_in: Vec<f64>,
    /// lb (±∞ allowed).
    pub lb: Vec<f64>,
    /// ub (±∞ allowed).
    pub ub: Vec<f64>,
}

impl QpBuffers {
    /// The problem view over these buffers.
    pub fn problem(&self) -> QpProblem<'_> {
        QpProblem { n: self.n, h: &self.h, g: &self.g, a_eq: &self.a_eq, b_eq: &self.b_eq, a_in: &self.a_in, lb: &self.lb, ub: &self.ub }
    }
}

/// Why a [`QpDump`] cannot be turned back into solver buffers.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DumpError {
    /// The schema tag is not [`SCHEMA`].
    #[error("unknown QP dump schema {0:?} (expected {SCHEMA:?})")]
    Schema(String),
    /// A matrix or vector does not have the size that `n` and the row counts imply.
    #[error("QP dump field {0} has the wrong shape")]
    Shape(&'static str),
}

impl QpDump {
    /// Record problem `p` (the buffers a solver was given), the warm start passed with it,
    /// the solution and timings. `h` is written from its lower triangle, the part the solver reads.
    pub fn new(name: &str, description: &str, p: &QpProblem<'_>, warm_start: &[ConstraintSide], solution: DumpSolution, timing: DumpTiming) -> Self {
        let n = p.n;
        let (m_eq, m_in) = (p.m_eq(), p.m_in());
        let h = (0..n).map(|i| (0..n).map(|j| if i >= j { p.h[j * n + i] } else { p.h[i * n + j] }).collect()).collect();
        let rows = |a: &[f64], m: usize| -> Vec<Vec<f64>> { (0..m).map(|k| a[k * n..(k + 1) * n].to_vec()).collect() };
        let side = |b: &[f64], inf: f64| -> Vec<f64> { if b.is_empty() { vec![inf; m_in] } else { b.to_vec() } };
        QpDump {
            schema: SCHEMA.to_string(),
            name: name.to_string(),
            description: description.to_string(),
            n,
            h,
            g: p.g.to_vec(),
            a_eq: rows(p.a_eq, m_eq),
            b_eq: p.b_eq.to_vec(),
            a_in: rows(p.a_in, m_in),
            lb: side(p.lb, f64::NEG_INFINITY),
            ub: side(p.ub, f64::INFINITY),
            inequality_form: INEQUALITY_FORM.to_string(),
            warm_start: warm_start.to_vec(),
            solution,
            timing,
        }
    }

    /// The solution a solver holds after a solve of this problem.
    pub fn solution_of(solver: &QpSolver) -> DumpSolution {
        DumpSolution {
            status: solver.status(),
            x: solver.x().to_vec(),
            objective: solver.objective(),
            lambda_eq: solver.lambda_eq().to_vec(),
            lambda_in: solver.lambda_in().to_vec(),
            active_set: solver.active_set().to_vec(),
            iterations: solver.iterations(),
        }
    }

    /// Solver buffers for this problem (checks the schema tag and every shape).
    pub fn buffers(&self) -> Result<QpBuffers, DumpError> {
        if self.schema != SCHEMA {
            return Err(DumpError::Schema(self.schema.clone()));
        }
        let n = self.n;
        if self.h.len() != n || self.h.iter().any(|r| r.len() != n) {
            return Err(DumpError::Shape("H"));
        }
        if self.g.len() != n {
            return Err(DumpError::Shape("g"));
        }
        if self.a_eq.len() != self.b_eq.len() || self.a_eq.iter().any(|r| r.len() != n) {
            return Err(DumpError::Shape("A_eq"));
        }
        let m_in = self.a_in.len();
        if self.a_in.iter().any(|r| r.len() != n) {
            return Err(DumpError::Shape("A_in"));
        }
        if self.lb.len() != m_in {
            return Err(DumpError::Shape("lb"));
        }
        if self.ub.len() != m_in {
            return Err(DumpError::Shape("ub"));
        }
        let mut h = vec![0.0; n * n];
        for (i, row) in self.h.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                h[j * n + i] = v;
            }
        }
        Ok(QpBuffers {
            n,
            h,
            g: self.g.clone(),
            a_eq: self.a_eq.concat(),
            b_eq: self.b_eq.clone(),
            a_in: self.a_in.concat(),
            lb: self.lb.clone(),
            ub: self.ub.clone(),
        })
    }
}

fn ser_inf<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
    let opt: Vec<Option<f64>> = v.iter().map(|x| x.is_finite().then_some(*x)).collect();
    opt.serialize(s)
}

fn de_lower<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let opt: Vec<Option<f64>> = Vec::deserialize(d)?;
    Ok(opt.into_iter().map(|x| x.unwrap_or(f64::NEG_INFINITY)).collect())
}

fn de_upper<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let opt: Vec<Option<f64>> = Vec::deserialize(d)?;
    Ok(opt.into_iter().map(|x| x.unwrap_or(f64::INFINITY)).collect())
}
