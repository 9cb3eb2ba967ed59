//! Small dense helpers and the tree-sparse `LᵀDL` factorisation of the mass matrix
//! (n = nv ≤ ~30), written out so the step never allocates. Matrices are symmetric, so storage
//! order does not matter for inputs.

/// Dot product with four independent accumulators (breaks the add-latency chain; the
/// summation order is fixed, so results stay deterministic).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    if let (Ok(x), Ok(y)) = (<&[f64; 18]>::try_from(a), <&[f64; 18]>::try_from(b)) {
        let mut acc = [0.0f64; 4];
        for i in 0..4 {
            for k in 0..4 {
                acc[k] += x[4 * i + k] * y[4 * i + k];
            }
        }
        return (acc[0] + acc[1]) + (acc[2] + acc[3]) + x[16] * y[16] + x[17] * y[17];
    }
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// `y += a · x`.
#[inline(always)]
pub(crate) fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    // the Go1/A1 velocity length: a fixed-size path the compiler fully unrolls
    if let (Ok(x), Ok(y)) = (<&[f64; 18]>::try_from(x), <&mut [f64; 18]>::try_from(&mut *y)) {
        for i in 0..18 {
            y[i] += a * x[i];
        }
        return;
    }
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// "No parent" in a dof parent array.
pub(crate) const NONE: usize = usize::MAX;

/// Sparse `M = Lᵀ D L` factorisation of a symmetric positive-definite matrix with the sparsity
/// of a kinematic tree (Featherstone's LTDL, RBDA §6.5): `L` is unit lower triangular with
/// `L[k][i] ≠ 0` only for `i` an ancestor of dof `k` in the dof parent array, so there is no
/// fill-in and factor and solves only visit ancestor pairs. For hilo's floating base the six
/// base dofs form a chain (a dense 6 × 6 block) and each leg hangs from the last, so a Go1
/// factorisation costs Σ depth² ≈ 450 multiply-adds and a solve ≈ 2 · 100 (instead of a dense
/// n³ inverse). `M⁻¹` is never formed: solves give `M⁻¹ b`, and [`TreeLdl::lt_solve`] alone
/// (`L⁻ᵀ b`, which keeps the support of `b` when that is closed under ancestors) gives the
/// Delassus entries `J M⁻¹ Jᵀ = (L⁻ᵀ Jᵀ)ᵀ D⁻¹ (L⁻ᵀ Jᵀ)` from chain-sparse vectors.
#[derive(Clone, Debug)]
pub(crate) struct TreeLdl {
    n: usize,
    /// Ancestors of each dof, nearest first, flattened: `anc[start[k]..start[k + 1]]`.
    start: Vec<usize>,
    anc: Vec<usize>,
    /// `1 / D[k]`.
    dinv: Vec<f64>,
    /// n × n row-major: the input copy, then `L` below the diagonal (ancestor pairs only).
    h: Vec<f64>,
}

impl TreeLdl {
    /// For a dof parent array (`parent[k] < k` or [`NONE`]).
    pub(crate) fn new(parent: &[usize]) -> Self {
        let n = parent.len();
        let (mut start, mut anc) = (Vec::with_capacity(n + 1), Vec::new());
        for k in 0..n {
            start.push(anc.len());
            let mut i = parent[k];
            while i != NONE {
                assert!(i < k, "dof parent array must be parents-first");
                anc.push(i);
                i = parent[i];
            }
        }
        start.push(anc.len());
        Self { n, start, anc, dinv: vec![0.0; n], h: vec![0.0; n * n] }
    }

    /// The dof tree of a floating-base model: base dofs 0..6 a chain, joint dof `5 + body`
    /// below its parent body's joint dof (or below dof 5 on the base).
    pub(crate) fn for_model(model: &hilo_model::Model) -> Self {
        let nv = model.nv();
        let mut parent = vec![NONE; nv];
        for (k, p) in parent.iter_mut().enumerate().take(6).skip(1) {
            *p = k - 1;
        }
        for b in 1..model.bodies.len() {
            let pb = model.bodies[b].parent;
            parent[5 + b] = if pb == hilo_model::BASE { 5 } else { 5 + pb };
        }
        Self::new(&parent)
    }

    /// `1 / D`.
    #[inline]
    pub(crate) fn dinv(&self) -> &[f64] {
        &self.dinv
    }

    /// Factorises the n × n symmetric `a` (row- or column-major; only entries between a dof and
    /// its ancestors are read). False when `a` is not positive definite (a pivot ≤ 0 or not
    /// finite); the factor is then unusable.
    pub(crate) fn factor(&mut self, a: &[f64]) -> bool {
        let n = self.n;
        let h = &mut self.h;
        for k in 0..n {
            h[k * n + k] = a[k * n + k];
            for &i in &self.anc[self.start[k]..self.start[k + 1]] {
                h[k * n + i] = a[k * n + i];
            }
        }
        for k in (0..n).rev() {
            let dk = h[k * n + k];
            if !(dk > 0.0) || !dk.is_finite() {
                return false;
            }
            let inv = 1.0 / dk;
            self.dinv[k] = inv;
            let (s0, s1) = (self.start[k], self.start[k + 1]);
            for p in s0..s1 {
                let i = self.anc[p];
                let hki = h[k * n + i];
                let a = hki * inv;
                // H[i][j] −= a · H[k][j] for j = i and its ancestors (= the rest of k's list)
                h[i * n + i] -= a * hki;
                for &j in &self.anc[p + 1..s1] {
                    h[i * n + j] -= a * h[k * n + j];
                }
                h[k * n + i] = a;
            }
        }
        true
    }

    /// `b ← L⁻ᵀ b` (leaves to root). Zero entries are skipped, so a `b` supported on a set of
    /// dofs closed under ancestors (a body's chain) stays supported there.
    #[inline]
    pub(crate) fn lt_solve(&self, b: &mut [f64]) {
        let n = self.n;
        for k in (0..n).rev() {
            let bk = b[k];
            if bk != 0.0 {
                let row = &self.h[k * n..(k + 1) * n];
                for &i in &self.anc[self.start[k]..self.start[k + 1]] {
                    b[i] -= row[i] * bk;
                }
            }
        }
    }

    /// `x ← L⁻¹ x` (root to leaves).
    #[inline]
    pub(crate) fn l_solve(&self, x: &mut [f64]) {
        let n = self.n;
        for k in 0..n {
            let row = &self.h[k * n..(k + 1) * n];
            let mut s = x[k];
            for &i in &self.anc[self.start[k]..self.start[k + 1]] {
                s -= row[i] * x[i];
            }
            x[k] = s;
        }
    }

    /// `x ← D⁻¹ x` then `x ← L⁻¹ x`: turns `L⁻ᵀ b` into `M⁻¹ b`.
    #[inline]
    pub(crate) fn finish_solve(&self, x: &mut [f64]) {
        x.iter_mut().zip(&self.dinv).for_each(|(v, d)| *v *= d);
        self.l_solve(x);
    }

    /// `b ← M⁻¹ b`.
    #[inline]
    pub(crate) fn solve(&self, b: &mut [f64]) {
        self.lt_solve(b);
        self.finish_solve(b);
    }
}

/// `½ xᵀ A x` for symmetric `a`.
#[inline]
pub(crate) fn quad_form(a: &[f64], n: usize, x: &[f64]) -> f64 {
    let mut s = 0.0;
    for r in 0..n {
        s += x[r] * dot(&a[r * n..(r + 1) * n], x);
    }
    0.5 * s
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    fn check_solves(f: &mut TreeLdl, a: &DMatrix<f64>, seed: u64) {
        let n = a.nrows();
        assert!(f.factor(a.as_slice()));
        let chol = a.clone().cholesky().unwrap();
        let mut rng = hilo_model::config::SplitMix64::new(seed);
        for _ in 0..5 {
            let b = DVector::from_fn(n, |_, _| rng.uniform(-1.0, 1.0));
            let x_ref = chol.solve(&b);
            let mut x = b.as_slice().to_vec();
            f.solve(&mut x);
            let err = (0..n).map(|k| (x[k] - x_ref[k]).abs()).fold(0.0, f64::max);
            assert!(err < 1e-10 * x_ref.amax().max(1.0), "solve error {err}");
            // Delassus form: bᵀ M⁻¹ b = (L⁻ᵀ b)ᵀ D⁻¹ (L⁻ᵀ b)
            let mut y = b.as_slice().to_vec();
            f.lt_solve(&mut y);
            let q: f64 = (0..n).map(|k| y[k] * y[k] * f.dinv()[k]).sum();
            let q_ref = b.dot(&x_ref);
            assert!((q - q_ref).abs() < 1e-10 * q_ref.abs().max(1.0), "{q} vs {q_ref}");
        }
    }

    #[test]
    fn tree_ldl_solves_match_a_dense_cholesky_on_go1_and_a1_mass_matrices() {
        for (seed, m) in [(3, hilo_model::robots::go1()), (7, hilo_model::robots::a1())] {
            let mut d = hilo_model::Data::new(&m);
            let mut rng = hilo_model::config::SplitMix64::new(seed);
            let mut f = TreeLdl::for_model(&m);
            for trial in 0..10 {
                let q = hilo_model::config::random_configuration(&m, &mut rng);
                let mut mm = hilo_model::crba(&m, &mut d, &q).clone();
                for j in 6..m.nv() {
                    mm[(j, j)] += 0.01 * trial as f64; // the implicit PD/damping diagonal
                }
                check_solves(&mut f, &mm, seed + trial);
            }
        }
    }

    #[test]
    fn tree_ldl_on_a_chain_is_a_dense_ldl_and_rejects_indefinite_matrices() {
        let n = 9;
        let mut rng = hilo_model::config::SplitMix64::new(11);
        let b = DMatrix::from_fn(n, n, |_, _| rng.uniform(-1.0, 1.0));
        let a = &b * b.transpose() + DMatrix::identity(n, n) * 0.1;
        let parent: Vec<usize> = (0..n).map(|k| if k == 0 { NONE } else { k - 1 }).collect();
        let mut f = TreeLdl::new(&parent);
        check_solves(&mut f, &a, 5);
        let mut bad = a.clone();
        bad[(4, 4)] = -1.0;
        assert!(!f.factor(bad.as_slice()));
        bad[(4, 4)] = f64::NAN;
        assert!(!f.factor(bad.as_slice()));
    }

    #[test]
    fn tree_ldl_on_a_branched_tree_with_tree_sparsity() {
        // two branches {1, 2} and {3, 4} below root 0: M = Lᵀ D L with random tree-sparse L
        let parent = [NONE, 0, 1, 0, 3];
        let n = parent.len();
        let mut rng = hilo_model::config::SplitMix64::new(2);
        let mut l = DMatrix::identity(n, n);
        for k in 0..n {
            let mut i = parent[k];
            while i != NONE {
                l[(k, i)] = rng.uniform(-1.0, 1.0);
                i = parent[i];
            }
        }
        let d = DMatrix::from_diagonal(&DVector::from_fn(n, |_, _| rng.uniform(0.5, 2.0)));
        let a = l.transpose() * d * &l;
        assert_eq!(a[(2, 4)], 0.0);
        let mut f = TreeLdl::new(&parent);
        check_solves(&mut f, &a, 9);
    }
}
