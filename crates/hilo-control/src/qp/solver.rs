//! The Goldfarb–Idnani iteration over preallocated workspaces (see the module doc of [`crate::qp`]).

use super::dense::{axpy, backward_solve, cholesky_in_place, dot, forward_solve, nonzero_span};
use super::{ConstraintSide, QpArg, QpProblem, QpSettings, QpStatus};

/// Dense dual active-set QP solver with workspaces sized once for at most `n_max` variables,
/// `m_eq_max` equality rows and `m_in_max` two-sided inequality rows. `solve` does not allocate.
#[derive(Debug, Clone)]
pub struct QpSolver {
    /// Tolerances and the iteration cap; may be changed between solves.
    pub settings: QpSettings,
    n_max: usize,
    m_eq_max: usize,
    m_in_max: usize,
    // current problem
    n: usize,
    factored: bool,
    m_eq: usize,
    m_in: usize,
    // Cholesky factor L (n×n column-major, ld n) and unconstrained minimiser x0 = −H⁻¹g
    l: Vec<f64>,
    x0: Vec<f64>,
    x: Vec<f64>,
    // per row (eq rows then inequality rows): non-zero span [start, end) and ‖a‖² (the norm
    // itself is taken only for violated rows)
    span: Vec<(usize, usize)>,
    norm2: Vec<f64>,
    // per internal id (eq rows, then 2 sides per inequality row): currently active?
    active_flag: Vec<bool>,
    // active set of size q: ids, signs σ (normal = σ·row), multipliers u
    q: usize,
    act_id: Vec<usize>,
    act_sign: Vec<f64>,
    u: Vec<f64>,
    // M_A = L⁻¹N_A columns (ld n) with their first non-zero index; R (ld n_max) with RᵀR = M_AᵀM_A
    mcols: Vec<f64>,
    mstart: Vec<usize>,
    rmat: Vec<f64>,
    // scratch
    mp: Vec<f64>,
    w: Vec<f64>,
    z: Vec<f64>,
    v: Vec<f64>,
    d1: Vec<f64>,
    rr: Vec<f64>,
    dep_eq: Vec<usize>,
    // outputs
    lambda_eq: Vec<f64>,
    lambda_in: Vec<f64>,
    active_out: Vec<ConstraintSide>,
    iterations: usize,
    objective: f64,
    status: QpStatus,
}

/// Row, sign and right-hand side of one one-sided constraint σ·aᵀx ≥ b.
struct Side<'a> {
    row: &'a [f64],
    sign: f64,
    rhs: f64,
    span: (usize, usize),
}

impl QpSolver {
    /// A solver for problems with at most `n_max` variables, `m_eq_max` equality rows and
    /// `m_in_max` two-sided inequality rows. All memory is allocated here.
    pub fn new(n_max: usize, m_eq_max: usize, m_in_max: usize) -> Self {
        let rows = m_eq_max + m_in_max;
        let ids = m_eq_max + 2 * m_in_max;
        QpSolver {
            settings: QpSettings::default(),
            n_max,
            m_eq_max,
            m_in_max,
            n: 0,
            factored: false,
            m_eq: 0,
            m_in: 0,
            l: vec![0.0; n_max * n_max],
            x0: vec![0.0; n_max],
            x: vec![0.0; n_max],
            span: vec![(0, 0); rows],
            norm2: vec![0.0; rows],
            active_flag: vec![false; ids],
            q: 0,
            act_id: vec![0; n_max],
            act_sign: vec![0.0; n_max],
            u: vec![0.0; n_max],
            mcols: vec![0.0; n_max * n_max],
            mstart: vec![0; n_max],
            rmat: vec![0.0; n_max * n_max],
            mp: vec![0.0; n_max],
            w: vec![0.0; n_max],
            z: vec![0.0; n_max],
            v: vec![0.0; n_max],
            d1: vec![0.0; n_max],
            rr: vec![0.0; n_max],
            dep_eq: Vec::with_capacity(m_eq_max),
            lambda_eq: vec![0.0; m_eq_max],
            lambda_in: vec![0.0; m_in_max],
            active_out: Vec::with_capacity(n_max),
            iterations: 0,
            objective: f64::NAN,
            status: QpStatus::BadInput(QpArg::NotFactored),
        }
    }

    /// Capacity (n_max, m_eq_max, m_in_max) given at construction.
    pub fn capacity(&self) -> (usize, usize, usize) {
        (self.n_max, self.m_eq_max, self.m_in_max)
    }

    /// Factor H = LLᵀ (n × n column-major, lower triangle read) for subsequent solves.
    pub fn factor(&mut self, n: usize, h: &[f64]) -> Result<(), QpStatus> {
        self.factored = false;
        if n == 0 || n > self.n_max {
            return Err(QpStatus::BadInput(QpArg::N));
        }
        if h.len() != n * n {
            return Err(QpStatus::BadInput(QpArg::H));
        }
        let l = &mut self.l[..n * n];
        for j in 0..n {
            l[j * n + j..(j + 1) * n].copy_from_slice(&h[j * n + j..(j + 1) * n]);
        }
        if !cholesky_in_place(l, n, self.settings.min_pivot) {
            // a NaN or ±∞ anywhere in the lower triangle reaches some pivot and fails the
            // factorisation, so finiteness needs checking only here
            let finite = (0..n).all(|j| h[j * n + j..(j + 1) * n].iter().all(|v| v.is_finite()));
            return Err(if finite { QpStatus::NotConvex } else { QpStatus::BadInput(QpArg::H) });
        }
        self.n = n;
        self.factored = true;
        Ok(())
    }

    /// Factor `p.h` and solve. `warm` is an optional previous active set (inequality sides, as
    /// returned by [`QpSolver::active_set`]); pass `&[]` for a cold start.
    pub fn solve(&mut self, p: &QpProblem<'_>, warm: &[ConstraintSide]) -> QpStatus {
        if let Err(s) = self.factor(p.n, p.h) {
            self.status = s;
            return s;
        }
        self.solve_factored(p, warm)
    }

    /// Solve reusing the factor of the last successful [`QpSolver::factor`] (`p.h` is ignored).
    pub fn solve_factored(&mut self, p: &QpProblem<'_>, warm: &[ConstraintSide]) -> QpStatus {
        let s = self.run(p, warm);
        self.status = s;
        s
    }

    /// Status of the last solve.
    pub fn status(&self) -> QpStatus {
        self.status
    }
    /// Solution x of the last solve (length n).
    pub fn x(&self) -> &[f64] {
        &self.x[..self.n]
    }
    /// Equality multipliers λ_eq of the last solve (Hx + g = A_eqᵀλ_eq + A_inᵀλ_in).
    pub fn lambda_eq(&self) -> &[f64] {
        &self.lambda_eq[..self.m_eq]
    }
    /// Inequality multipliers λ_in: ≥ 0 at an active lower bound, ≤ 0 at an active upper bound.
    pub fn lambda_in(&self) -> &[f64] {
        &self.lambda_in[..self.m_in]
    }
    /// Active inequality sides of the last solve (`2·row` lower, `2·row + 1` upper), usable as
    /// the warm start of the next solve.
    pub fn active_set(&self) -> &[ConstraintSide] {
        &self.active_out
    }
    /// Active-set changes (adds and drops) of the last solve.
    pub fn iterations(&self) -> usize {
        self.iterations
    }
    /// Objective ½xᵀHx + gᵀx at the returned x.
    pub fn objective(&self) -> f64 {
        self.objective
    }

    fn side<'a>(&self, p: &QpProblem<'a>, id: usize, eq_sign: f64) -> Side<'a> {
        let n = self.n;
        if id < self.m_eq {
            Side { row: &p.a_eq[id * n..(id + 1) * n], sign: eq_sign, rhs: eq_sign * p.b_eq[id], span: self.span[id] }
        } else {
            let k = id - self.m_eq;
            let j = k / 2;
            let row = &p.a_in[j * n..(j + 1) * n];
            let span = self.span[self.m_eq + j];
            if k.is_multiple_of(2) {
                Side { row, sign: 1.0, rhs: bound(p.lb, j, f64::NEG_INFINITY), span }
            } else {
                Side { row, sign: -1.0, rhs: -bound(p.ub, j, f64::INFINITY), span }
            }
        }
    }

    fn validate(&mut self, p: &QpProblem<'_>) -> Result<(), QpStatus> {
        let n = self.n;
        if !self.factored || p.n != n {
            return Err(QpStatus::BadInput(QpArg::NotFactored));
        }
        let (m_eq, m_in) = (p.m_eq(), p.m_in());
        if m_eq > self.m_eq_max || p.a_eq.len() != m_eq * n {
            return Err(QpStatus::BadInput(QpArg::AEq));
        }
        if m_in > self.m_in_max || p.a_in.len() != m_in * n {
            return Err(QpStatus::BadInput(QpArg::AIn));
        }
        if !(p.lb.is_empty() || p.lb.len() == m_in) {
            return Err(QpStatus::BadInput(QpArg::Lb));
        }
        if !(p.ub.is_empty() || p.ub.len() == m_in) {
            return Err(QpStatus::BadInput(QpArg::Ub));
        }
        if p.g.len() != n || p.g.iter().any(|v| !v.is_finite()) {
            return Err(QpStatus::BadInput(QpArg::G));
        }
        if p.b_eq.iter().any(|v| !v.is_finite()) {
            return Err(QpStatus::BadInput(QpArg::BEq));
        }
        self.m_eq = m_eq;
        self.m_in = m_in;
        // row spans and norms: the first and last non-zero bound the span (NaN and ±∞ count as
        // non-zero, so they fall inside it and make the norm non-finite)
        for r in 0..m_eq {
            let row = &p.a_eq[r * n..(r + 1) * n];
            let (span, nrm) = span_and_norm2(row).ok_or(QpStatus::BadInput(QpArg::AEq))?;
            self.span[r] = span;
            self.norm2[r] = nrm;
        }
        // inequality rows, with their bounds in the same pass: NaN bounds are bad input; crossed
        // bounds, or bounds that exclude 0 on an all-zero row, are infeasible (reported after
        // every row has been checked for bad input)
        let tol = self.settings.feas_tol;
        let mut infeasible = false;
        for j in 0..m_in {
            let row = &p.a_in[j * n..(j + 1) * n];
            let (span, nrm) = span_and_norm2(row).ok_or(QpStatus::BadInput(QpArg::AIn))?;
            self.span[m_eq + j] = span;
            self.norm2[m_eq + j] = nrm;
            let (lo, hi) = (bound(p.lb, j, f64::NEG_INFINITY), bound(p.ub, j, f64::INFINITY));
            if lo.is_nan() {
                return Err(QpStatus::BadInput(QpArg::Lb));
            }
            if hi.is_nan() {
                return Err(QpStatus::BadInput(QpArg::Ub));
            }
            infeasible |= lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY || (span.1 == 0 && (lo > tol || hi < -tol));
        }
        for f in &mut self.active_flag[..m_eq + 2 * m_in] {
            *f = false;
        }
        if infeasible {
            return Err(QpStatus::Infeasible);
        }
        Ok(())
    }

    fn run(&mut self, p: &QpProblem<'_>, warm: &[ConstraintSide]) -> QpStatus {
        self.iterations = 0;
        self.q = 0;
        self.active_out.clear();
        self.objective = f64::NAN;
        if let Err(s) = self.validate(p) {
            return s;
        }
        let n = self.n;
        let (m_eq, m_in) = (self.m_eq, self.m_in);
        // x0 = −H⁻¹g
        for i in 0..n {
            self.x0[i] = -p.g[i];
        }
        forward_solve(&self.l[..n * n], n, &mut self.x0, 0);
        backward_solve(&self.l[..n * n], n, &mut self.x0[..n]);

        // impose equalities and the warm-start sides, then release negative multipliers
        self.dep_eq.clear();
        for i in 0..m_eq {
            if !self.try_add_to_factor(p, i, 1.0) {
                self.dep_eq.push(i);
            }
        }
        for &k in warm {
            if k >= 2 * m_in {
                return QpStatus::BadInput(QpArg::WarmStart);
            }
            let id = m_eq + k;
            if self.active_flag[id] || !self.side(p, id, 1.0).rhs.is_finite() {
                continue;
            }
            self.try_add_to_factor(p, id, 1.0);
        }
        loop {
            self.solve_eqp(p);
            let mut worst = usize::MAX;
            let mut worst_u = -1e-14;
            for j in 0..self.q {
                if self.act_id[j] >= m_eq && self.u[j] < worst_u {
                    worst_u = self.u[j];
                    worst = j;
                }
            }
            if worst == usize::MAX {
                break;
            }
            self.drop_active(worst);
            self.iterations += 1;
        }
        for &i in &self.dep_eq {
            let row = &p.a_eq[i * n..(i + 1) * n];
            let r = dot(row, &self.x[..n]) - p.b_eq[i];
            if self.norm2[i] > 0.0 && r.abs() / self.norm2[i].sqrt() > self.settings.feas_tol.max(1e-7) {
                return QpStatus::Infeasible;
            }
        }

        let status = self.dual_iterations(p);
        self.finish(p, status == QpStatus::Solved);
        status
    }

    /// Main Goldfarb–Idnani loop from a dual feasible pair (x, active set).
    fn dual_iterations(&mut self, p: &QpProblem<'_>) -> QpStatus {
        let n = self.n;
        let m_eq = self.m_eq;
        let tol = self.settings.feas_tol;
        loop {
            // most violated inactive side, scaled by the row norm
            let mut best = usize::MAX;
            let mut best_s = -tol;
            for j in 0..self.m_in {
                let r = m_eq + j;
                let (s0, s1) = self.span[r];
                if s1 == 0 {
                    continue;
                }
                let ax = dot(&p.a_in[j * n + s0..j * n + s1], &self.x[s0..s1]);
                let id_lo = m_eq + 2 * j;
                let lo = bound(p.lb, j, f64::NEG_INFINITY);
                let hi = bound(p.ub, j, f64::INFINITY);
                // slacks are scaled by 1/‖a‖ only where negative (violated), the only rows
                // that can be the most violated
                if ax - lo < 0.0 || hi - ax < 0.0 {
                    let norm = self.norm2[r].sqrt();
                    if norm == 0.0 {
                        continue; // entries so small that ‖a‖² underflows: ignored, as before
                    }
                    let sl = (ax - lo) / norm;
                    if sl < best_s && !self.active_flag[id_lo] {
                        best_s = sl;
                        best = id_lo;
                    }
                    let su = (hi - ax) / norm;
                    if su < best_s && !self.active_flag[id_lo + 1] {
                        best_s = su;
                        best = id_lo + 1;
                    }
                }
            }
            if best == usize::MAX {
                return QpStatus::Solved;
            }
            // m_p = L⁻¹ n_p
            let side = self.side(p, best, 1.0);
            let (s0, s1) = side.span;
            for i in 0..n {
                self.mp[i] = 0.0;
            }
            for i in s0..s1 {
                self.mp[i] = side.sign * side.row[i];
            }
            forward_solve(&self.l[..n * n], n, &mut self.mp, s0);
            let mpp = dot(&self.mp[s0..n], &self.mp[s0..n]);
            let mut u_p = 0.0;
            loop {
                if self.iterations >= self.settings.max_iter {
                    return QpStatus::MaxIterations;
                }
                self.iterations += 1;
                let ww = self.direction(s0);
                let full = ww > self.settings.dep_tol * self.settings.dep_tol * mpp;
                // partial step: largest t keeping active inequality multipliers ≥ 0
                let mut t1 = f64::INFINITY;
                let mut k_drop = usize::MAX;
                for j in 0..self.q {
                    if self.act_id[j] >= m_eq && self.rr[j] > 0.0 {
                        let t = self.u[j] / self.rr[j];
                        if t < t1 {
                            t1 = t;
                            k_drop = j;
                        }
                    }
                }
                let slack = side.sign * dot(&side.row[s0..s1], &self.x[s0..s1]) - side.rhs;
                let t2 = if full { (-slack / ww).max(0.0) } else { f64::INFINITY };
                let t = t1.min(t2);
                if t == f64::INFINITY {
                    return QpStatus::Infeasible;
                }
                for j in 0..self.q {
                    self.u[j] -= t * self.rr[j];
                }
                u_p += t;
                if full {
                    // z = L⁻ᵀ w
                    self.z[..n].copy_from_slice(&self.w[..n]);
                    backward_solve(&self.l[..n * n], n, &mut self.z[..n]);
                    axpy(t, &self.z[..n], &mut self.x[..n]);
                }
                if full && t2 <= t1 {
                    self.append(best, side.sign, s0, ww.sqrt(), u_p);
                    break;
                }
                self.drop_active(k_drop);
            }
        }
    }

    /// For the candidate column m_p (in `self.mp`, zero before `start`): d1 = R⁻ᵀM_Aᵀm_p,
    /// r = R⁻¹d1 (into `rr`), w = m_p − M_A r; returns ‖w‖².
    fn direction(&mut self, start: usize) -> f64 {
        let n = self.n;
        let q = self.q;
        let ld = self.n_max;
        for j in 0..q {
            let s = self.mstart[j].max(start);
            self.v[j] = dot(&self.mcols[j * n + s..(j + 1) * n], &self.mp[s..n]);
        }
        // RᵀR r = v
        solve_rtr(&self.rmat, ld, q, &self.v, &mut self.d1, &mut self.rr);
        self.w[..n].copy_from_slice(&self.mp[..n]);
        for j in 0..q {
            let s = self.mstart[j];
            axpy(-self.rr[j], &self.mcols[j * n + s..(j + 1) * n], &mut self.w[s..n]);
        }
        dot(&self.w[..n], &self.w[..n])
    }

    /// Append the constraint whose column is in `mp`, with R column [d1; rnew].
    fn append(&mut self, id: usize, sign: f64, start: usize, rnew: f64, u: f64) {
        let n = self.n;
        let q = self.q;
        let ld = self.n_max;
        self.mcols[q * n..(q + 1) * n].copy_from_slice(&self.mp[..n]);
        self.mstart[q] = start;
        self.rmat[q * ld..q * ld + q].copy_from_slice(&self.d1[..q]);
        self.rmat[q * ld + q] = rnew;
        self.act_id[q] = id;
        self.act_sign[q] = sign;
        self.u[q] = u;
        self.active_flag[id] = true;
        self.q += 1;
    }

    /// Add a constraint to the factorisation without a step; false if it is linearly dependent.
    fn try_add_to_factor(&mut self, p: &QpProblem<'_>, id: usize, eq_sign: f64) -> bool {
        if self.q >= self.n {
            return false;
        }
        let n = self.n;
        let side = self.side(p, id, eq_sign);
        let (s0, s1) = side.span;
        if s1 == 0 {
            return false;
        }
        for i in 0..n {
            self.mp[i] = 0.0;
        }
        for i in s0..s1 {
            self.mp[i] = side.sign * side.row[i];
        }
        forward_solve(&self.l[..n * n], n, &mut self.mp, s0);
        let mpp = dot(&self.mp[s0..n], &self.mp[s0..n]);
        let ww = self.direction(s0);
        if ww <= self.settings.dep_tol * self.settings.dep_tol * mpp {
            return false;
        }
        self.append(id, side.sign, s0, ww.sqrt(), 0.0);
        true
    }

    /// Remove active position `k`: shift columns, restore R to triangular with Givens rotations.
    fn drop_active(&mut self, k: usize) {
        let n = self.n;
        let q = self.q;
        let ld = self.n_max;
        self.active_flag[self.act_id[k]] = false;
        for j in k..q - 1 {
            self.mcols.copy_within((j + 1) * n..(j + 2) * n, j * n);
            self.rmat.copy_within((j + 1) * ld..(j + 1) * ld + j + 2, j * ld);
            self.mstart[j] = self.mstart[j + 1];
            self.act_id[j] = self.act_id[j + 1];
            self.act_sign[j] = self.act_sign[j + 1];
            self.u[j] = self.u[j + 1];
            self.rr[j] = self.rr[j + 1];
        }
        for j in k..q.saturating_sub(1) {
            let a = self.rmat[j * ld + j];
            let b = self.rmat[j * ld + j + 1];
            if b == 0.0 {
                continue;
            }
            let h = a.hypot(b);
            let (c, s) = (a / h, b / h);
            for col in j..q - 1 {
                let rj = self.rmat[col * ld + j];
                let rj1 = self.rmat[col * ld + j + 1];
                self.rmat[col * ld + j] = c * rj + s * rj1;
                self.rmat[col * ld + j + 1] = -s * rj + c * rj1;
            }
            self.rmat[j * ld + j + 1] = 0.0;
        }
        self.q -= 1;
    }

    /// Minimiser over the current active set as equalities: RᵀR u = b_A − N_Aᵀx0,
    /// x = x0 + L⁻ᵀ M_A u.
    fn solve_eqp(&mut self, p: &QpProblem<'_>) {
        let n = self.n;
        let q = self.q;
        let ld = self.n_max;
        for j in 0..q {
            let side = self.side(p, self.act_id[j], self.act_sign[j]);
            let (s0, s1) = side.span;
            self.v[j] = side.rhs - side.sign * dot(&side.row[s0..s1], &self.x0[s0..s1]);
        }
        if q == 0 {
            // no active constraint: the unconstrained minimiser
            self.x[..n].copy_from_slice(&self.x0[..n]);
            return;
        }
        solve_rtr(&self.rmat, ld, q, &self.v, &mut self.d1, &mut self.u);
        for i in 0..n {
            self.w[i] = 0.0;
        }
        for j in 0..q {
            let s = self.mstart[j];
            axpy(self.u[j], &self.mcols[j * n + s..(j + 1) * n], &mut self.w[s..n]);
        }
        backward_solve(&self.l[..n * n], n, &mut self.w[..n]);
        for i in 0..n {
            self.x[i] = self.x0[i] + self.w[i];
        }
    }

    /// Multipliers, active set and objective of the current iterate (`optimal`: it is the
    /// solution, so stationarity holds with the active multipliers).
    fn finish(&mut self, p: &QpProblem<'_>, optimal: bool) {
        let n = self.n;
        for v in &mut self.lambda_eq[..self.m_eq] {
            *v = 0.0;
        }
        for v in &mut self.lambda_in[..self.m_in] {
            *v = 0.0;
        }
        self.active_out.clear();
        for j in 0..self.q {
            let id = self.act_id[j];
            let su = self.act_sign[j] * self.u[j];
            if id < self.m_eq {
                self.lambda_eq[id] += su;
            } else {
                let k = id - self.m_eq;
                self.lambda_in[k / 2] += su;
                self.active_out.push(k);
            }
        }
        let gx = dot(&p.g[..n], &self.x[..n]);
        if optimal {
            // Hx + g = Σ u_j n_j at the solution, so ½xᵀHx + gᵀx = ½(gᵀx + Σ u_j n_jᵀx): O(n + q)
            // instead of the O(n²) product (agrees with it to rounding, see the tests)
            let mut s = gx;
            for j in 0..self.q {
                let side = self.side(p, self.act_id[j], self.act_sign[j]);
                let (s0, s1) = side.span;
                s += self.u[j] * side.sign * dot(&side.row[s0..s1], &self.x[s0..s1]);
            }
            self.objective = 0.5 * s;
            return;
        }
        // ½‖Lᵀx‖² + gᵀx
        let mut quad = 0.0;
        for i in 0..n {
            let y = dot(&self.l[i * n + i..(i + 1) * n], &self.x[i..n]);
            quad += y * y;
        }
        self.objective = 0.5 * quad + gx;
    }
}

/// Non-zero span and squared norm of a constraint row; `None` if an entry is NaN or ±∞.
#[inline]
fn span_and_norm2(row: &[f64]) -> Option<((usize, usize), f64)> {
    let (start, end) = nonzero_span(row);
    let nrm = dot(&row[start..end], &row[start..end]);
    if !nrm.is_finite() && row.iter().any(|a| !a.is_finite()) {
        return None;
    }
    Some(((start, end), nrm))
}

#[inline]
fn bound(b: &[f64], j: usize, default: f64) -> f64 {
    if b.is_empty() { default } else { b[j] }
}

/// Solves `RᵀR x = v` for the upper-triangular `R` stored column-wise in `rmat` (column `j`
/// holds its `j + 1` leading entries at `j·ld`): forward `Rᵀ d = v` into `d`, then back `R x = d`
/// into `x`; only the first `q` entries are used.
fn solve_rtr(rmat: &[f64], ld: usize, q: usize, v: &[f64], d: &mut [f64], x: &mut [f64]) {
    for j in 0..q {
        let col = &rmat[j * ld..j * ld + j + 1];
        let s = dot(&col[..j], &d[..j]);
        d[j] = (v[j] - s) / col[j];
    }
    x[..q].copy_from_slice(&d[..q]);
    for j in (0..q).rev() {
        let col = &rmat[j * ld..j * ld + j + 1];
        let xj = x[j] / col[j];
        x[j] = xj;
        axpy(-xj, &col[..j], &mut x[..j]);
    }
}
