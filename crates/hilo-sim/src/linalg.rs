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

/// The three dot products of the rows of `rows` (3 × n, row-major) with `b`, each summed
/// exactly as [`dot`] sums it (so results are identical), in one pass over `b`.
#[inline(always)]
pub(crate) fn dot3(rows: &[f64], b: &[f64]) -> [f64; 3] {
    if let (Ok(x), Ok(y)) = (<&[f64; 54]>::try_from(rows), <&[f64; 18]>::try_from(b)) {
        let mut acc = [[0.0f64; 4]; 3];
        for i in 0..4 {
            for k in 0..4 {
                let yk = y[4 * i + k];
                for r in 0..3 {
                    acc[r][k] += x[18 * r + 4 * i + k] * yk;
                }
            }
        }
        return [0, 1, 2].map(|r| (acc[r][0] + acc[r][1]) + (acc[r][2] + acc[r][3]) + x[18 * r + 16] * y[16] + x[18 * r + 17] * y[17]);
    }
    let n = rows.len() / 3;
    [0, 1, 2].map(|r| dot(&rows[r * n..(r + 1) * n], b))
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
    /// When every dof's ancestors are two contiguous ranges `0..a` and `s..k` (a floating base
    /// whose branches are serial chains numbered depth-first: every legged robot hilo builds),
    /// `(a, s)` per dof. The loops then run over slices (no per-entry index lists or bounds
    /// checks) with the same arithmetic in the same order as the index-list path, so results
    /// are bit-identical (test).
    segments: Option<Vec<(usize, usize)>>,
    /// Dofs 0..6 are a chain with every deeper dof below dof 5 (a floating base): the base
    /// block of `L⁻ᵀ` runs as fixed-size code.
    base6: bool,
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
        let mut segments: Option<Vec<(usize, usize)>> = (0..n).map(|k| two_ranges(&anc[start[k]..start[k + 1]], k)).collect();
        let mut base6 = n >= 6 && segments.as_ref().is_some_and(|seg| (0..6).all(|k| seg[k] == (0, 0)));
        if let Some(seg) = segments.as_mut().filter(|_| base6) {
            // a floating base: write every deeper dof's ancestors as 0..6 plus its own range,
            // so the base part is one fixed 6 × 6 block (same sets, same order)
            for sk in seg.iter_mut().skip(6) {
                if sk.0 == 0 && sk.1 <= 6 {
                    *sk = (6, 6);
                }
            }
            base6 = seg.iter().skip(6).all(|&(a, s)| a == 6 && s >= 6);
        }
        Self { n, start, anc, dinv: vec![0.0; n], h: vec![0.0; n * n], segments, base6 }
    }

    /// The same factorisation through the index lists only (the reference the segmented
    /// loops are tested against).
    #[cfg(test)]
    pub(crate) fn without_segments(mut self) -> Self {
        self.segments = None;
        self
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
        if let Some(seg) = &self.segments {
            if self.base6 {
                return factor_base6(n, h, &mut self.dinv, seg);
            }
            return factor_segmented(n, h, &mut self.dinv, seg);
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
        if let Some(seg) = &self.segments {
            let lo = if self.base6 { 6 } else { 0 };
            for k in (lo..n).rev() {
                lt_step_segmented(&self.h[k * n..(k + 1) * n], seg[k], k, b);
            }
            if self.base6 {
                lt_base6(&self.h, n, b);
            }
            return;
        }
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

    /// [`TreeLdl::lt_solve`] of a `b` that is zero outside dof `top` and its ancestors: visits
    /// only that chain (the other entries would be skipped as zeros), same result.
    #[inline]
    pub(crate) fn lt_solve_chain(&self, b: &mut [f64], top: usize) {
        let n = self.n;
        let Some(seg) = &self.segments else { return self.lt_solve(b) };
        if self.base6 {
            if top >= 6 {
                for k in (seg[top].1..=top).rev() {
                    lt_step_segmented(&self.h[k * n..(k + 1) * n], seg[k], k, b);
                }
            }
            return lt_base6(&self.h, n, b);
        }
        let (a, s) = seg[top];
        for k in (s..=top).rev() {
            lt_step_segmented(&self.h[k * n..(k + 1) * n], seg[k], k, b);
        }
        for k in (0..a).rev() {
            lt_step_segmented(&self.h[k * n..(k + 1) * n], seg[k], k, b);
        }
    }

    /// [`TreeLdl::lt_solve_chain`] of several stacked `n`-vectors (`bs.len()` a multiple of n),
    /// each zero outside `top`'s chain, in one pass over the chain: the same operations per
    /// vector as one call each (entries that are zero are skipped either way).
    #[inline]
    pub(crate) fn lt_solve_chain_rows(&self, bs: &mut [f64], top: usize) {
        let n = self.n;
        let Some(seg) = self.segments.as_ref().filter(|_| self.base6) else {
            for b in bs.chunks_exact_mut(n) {
                self.lt_solve_chain(b, top);
            }
            return;
        };
        if top >= 6 {
            for k in (seg[top].1..=top).rev() {
                let row = &self.h[k * n..(k + 1) * n];
                for b in bs.chunks_exact_mut(n) {
                    lt_step_segmented(row, seg[k], k, b);
                }
            }
        }
        for b in bs.chunks_exact_mut(n) {
            lt_base6(&self.h, n, b);
        }
    }

    /// One past the last dof of `d`'s branch run that starts at `d`: the dofs `d..end` each
    /// hang from the previous one (a serial chain), so one chain solve from `end − 1` covers all.
    /// `d + 1` when the tree is not a floating base of chains.
    pub(crate) fn branch_end(&self, d: usize) -> usize {
        let mut end = d + 1;
        if let Some(seg) = self.segments.as_ref().filter(|_| self.base6 && d >= 6) {
            while end < self.n && seg[end].1 == seg[d].1 {
                end += 1;
            }
        }
        end
    }

    /// `x ← L⁻¹ x` (root to leaves).
    #[inline]
    pub(crate) fn l_solve(&self, x: &mut [f64]) {
        let n = self.n;
        if let Some(seg) = &self.segments {
            let lo = if self.base6 { 6 } else { 0 };
            if self.base6 {
                let x6: &mut [f64; 6] = (&mut x[..6]).try_into().expect("n >= 6");
                for k in 1..6 {
                    let row: &[f64; 6] = self.h[k * n..k * n + 6].try_into().expect("n >= 6");
                    let mut acc = x6[k];
                    for i in (0..k).rev() {
                        acc -= row[i] * x6[i];
                    }
                    x6[k] = acc;
                }
            }
            for k in lo..n {
                let (a, s) = seg[k];
                let row = &self.h[k * n..(k + 1) * n];
                // nearest ancestor first, as the index lists order them (the sum order matters)
                let mut acc = x[k];
                for (r, xi) in row[s..k].iter().zip(&x[s..k]).rev() {
                    acc -= r * xi;
                }
                if let (Ok(r6), Ok(x6)) = (<&[f64; 6]>::try_from(&row[..a]), <&[f64; 6]>::try_from(&x[..a])) {
                    for i in (0..6).rev() {
                        acc -= r6[i] * x6[i];
                    }
                } else {
                    for (r, xi) in row[..a].iter().zip(&x[..a]).rev() {
                        acc -= r * xi;
                    }
                }
                x[k] = acc;
            }
            return;
        }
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

/// `(a, s)` when the ancestor list of dof `k` (nearest first) is `s..k` reversed followed by
/// `0..a` reversed, with `a ≤ s`.
fn two_ranges(anc: &[usize], k: usize) -> Option<(usize, usize)> {
    // descending run from k − 1 down to s, then a descending run ending at 0
    let mut it = anc.iter().copied().peekable();
    let mut s = k;
    while it.peek() == Some(&(s.wrapping_sub(1))) {
        s -= 1;
        it.next();
    }
    let rest: Vec<usize> = it.collect();
    if rest.is_empty() {
        return Some((0, s));
    }
    let a = rest[0] + 1;
    let ok = a <= s && rest.iter().rev().copied().eq(0..a);
    ok.then_some((a, s))
}

/// One step of `L⁻ᵀ b` for dof `k` with ancestors `0..a ∪ s..k` (each entry updated once, so
/// the order within the step does not change the result).
#[inline(always)]
fn lt_step_segmented(row: &[f64], (a, s): (usize, usize), k: usize, b: &mut [f64]) {
    let bk = b[k];
    if bk != 0.0 {
        for (bi, r) in b[s..k].iter_mut().zip(&row[s..k]) {
            *bi -= r * bk;
        }
        // a leg dof below a floating base: a fixed-size block the compiler unrolls
        if let (Ok(bb), Ok(rb)) = (<&mut [f64; 6]>::try_from(&mut b[..a]), <&[f64; 6]>::try_from(&row[..a])) {
            for i in 0..6 {
                bb[i] -= rb[i] * bk;
            }
            return;
        }
        for (bi, r) in b[..a].iter_mut().zip(&row[..a]) {
            *bi -= r * bk;
        }
    }
}

/// The floating-base block of `L⁻ᵀ b` (dofs 5 down to 0, each below the previous), unrolled.
#[inline(always)]
fn lt_base6(h: &[f64], n: usize, b: &mut [f64]) {
    let b6: &mut [f64; 6] = (&mut b[..6]).try_into().expect("n >= 6");
    for k in (1..6).rev() {
        let bk = b6[k];
        if bk != 0.0 {
            let row: &[f64; 6] = h[k * n..k * n + 6].try_into().expect("n >= 6");
            for i in 0..k {
                b6[i] -= row[i] * bk;
            }
        }
    }
}

/// The `LᵀDL` elimination of [`TreeLdl::factor`] over contiguous ancestor ranges; `h` holds the
/// copied input. Each `H[i][j]` receives the same updates in the same order of `k` as the
/// index-list loop.
fn factor_segmented(n: usize, h: &mut [f64], dinv: &mut [f64], seg: &[(usize, usize)]) -> bool {
    for k in (0..n).rev() {
        let Some((lo, row_k, inv)) = pivot(n, h, dinv, k) else {
            return false;
        };
        let (ak, sk) = seg[k];
        for i in (sk..k).rev().chain((0..ak).rev()) {
            eliminate_into_ancestor(&mut lo[i * n..(i + 1) * n], row_k, i, seg[i], inv);
        }
    }
    true
}

/// The pivot of dof `k`: stores `1 / H[k][k]` in `dinv[k]` and returns the rows above k, row k
/// and that inverse; `None` if the pivot is not positive and finite (not positive definite).
#[inline(always)]
fn pivot<'h>(n: usize, h: &'h mut [f64], dinv: &mut [f64], k: usize) -> Option<(&'h mut [f64], &'h mut [f64], f64)> {
    let dk = h[k * n + k];
    if !(dk > 0.0) || !dk.is_finite() {
        return None;
    }
    let inv = 1.0 / dk;
    dinv[k] = inv;
    let (lo, hi) = h.split_at_mut(k * n);
    Some((lo, &mut hi[..n], inv))
}

/// One elimination step of the factor: dof k (row `row_k`, pivot `1 / inv`) updates the row of
/// its ancestor `i`, whose own ancestors are `0..a ∪ s..i` (the rest of k's), then stores
/// `L[k][i]` in `row_k[i]`.
#[inline(always)]
fn eliminate_into_ancestor(row_i: &mut [f64], row_k: &mut [f64], i: usize, (ai, si): (usize, usize), inv: f64) {
    let hki = row_k[i];
    let a = hki * inv;
    row_i[i] -= a * hki;
    for (x, y) in row_i[si..i].iter_mut().zip(&row_k[si..i]) {
        *x -= a * y;
    }
    if let (Ok(x6), Ok(y6)) = (<&mut [f64; 6]>::try_from(&mut row_i[..ai]), <&[f64; 6]>::try_from(&row_k[..ai])) {
        for j in 0..6 {
            x6[j] -= a * y6[j];
        }
    } else {
        for (x, y) in row_i[..ai].iter_mut().zip(&row_k[..ai]) {
            *x -= a * y;
        }
    }
    row_k[i] = a;
}

/// [`factor_segmented`] for a floating base: the 6 × 6 base block lives in a local array while
/// every deeper dof applies its rank-1 update to it, then is factored there, all with
/// fixed-size loops. Each entry receives the same updates in the same order as the index-list
/// loop (test: bit-identical).
fn factor_base6(n: usize, h: &mut [f64], dinv: &mut [f64], seg: &[(usize, usize)]) -> bool {
    let mut b = [[0.0f64; 6]; 6];
    for (i, row) in b.iter_mut().enumerate() {
        row.copy_from_slice(&h[i * n..i * n + 6]);
    }
    for k in (6..n).rev() {
        let Some((lo, row_k, inv)) = pivot(n, h, dinv, k) else {
            return false;
        };
        // ancestors on k's own branch, nearest first
        for i in (seg[k].1..k).rev() {
            eliminate_into_ancestor(&mut lo[i * n..(i + 1) * n], row_k, i, seg[i], inv);
        }
        // then the base dofs 5..0: a rank-1 update of the base block
        let r6: [f64; 6] = row_k[..6].try_into().expect("n >= 6");
        for i in (0..6).rev() {
            let a = r6[i] * inv;
            b[i][i] -= a * r6[i];
            for j in 0..i {
                b[i][j] -= a * r6[j];
            }
            row_k[i] = a;
        }
    }
    for k in (0..6).rev() {
        let dk = b[k][k];
        if !(dk > 0.0) || !dk.is_finite() {
            return false;
        }
        let inv = 1.0 / dk;
        dinv[k] = inv;
        for i in (0..k).rev() {
            let hki = b[k][i];
            let a = hki * inv;
            b[i][i] -= a * hki;
            for j in 0..i {
                b[i][j] -= a * b[k][j];
            }
            b[k][i] = a;
        }
    }
    for (i, row) in b.iter().enumerate() {
        h[i * n..i * n + 6].copy_from_slice(row);
    }
    true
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

    /// `M = Lᵀ D L` with a random unit lower-triangular `L` that is non-zero only between a dof
    /// and its ancestors in `parent`, and a random positive `D`.
    fn tree_sparse_spd(parent: &[usize], seed: u64) -> DMatrix<f64> {
        let n = parent.len();
        let mut rng = hilo_model::config::SplitMix64::new(seed);
        let mut l = DMatrix::identity(n, n);
        for k in 0..n {
            let mut i = parent[k];
            while i != NONE {
                l[(k, i)] = rng.uniform(-1.0, 1.0);
                i = parent[i];
            }
        }
        let d = DMatrix::from_diagonal(&DVector::from_fn(n, |_, _| rng.uniform(0.5, 2.0)));
        l.transpose() * d * &l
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

    /// The slice loops (two ancestor ranges, the fixed 6 × 6 base block) must reproduce the
    /// index-list loops exactly: same factor, same solves, same chain solves, to the last bit.
    #[test]
    fn segmented_loops_are_bit_identical_to_the_index_list_loops() {
        for (seed, m) in [(5, hilo_model::robots::go1()), (9, hilo_model::robots::a1())] {
            let mut d = hilo_model::Data::new(&m);
            let mut rng = hilo_model::config::SplitMix64::new(seed);
            let (mut fast, mut reference) = (TreeLdl::for_model(&m), TreeLdl::for_model(&m).without_segments());
            assert!(fast.segments.is_some() && fast.base6, "{}: expected the floating-base layout", m.name);
            let nv = m.nv();
            let chains = crate::contact::dof_chains(&m);
            for _ in 0..10 {
                let q = hilo_model::config::random_configuration(&m, &mut rng);
                let mut mm = hilo_model::crba(&m, &mut d, &q).clone();
                for j in 6..nv {
                    mm[(j, j)] += rng.uniform(0.0, 0.1);
                }
                assert!(fast.factor(mm.as_slice()) && reference.factor(mm.as_slice()));
                assert_eq!(fast.dinv, reference.dinv);
                let b: Vec<f64> = (0..nv).map(|_| rng.uniform(-1.0, 1.0)).collect();
                let (mut x, mut y) = (b.clone(), b.clone());
                fast.solve(&mut x);
                reference.solve(&mut y);
                assert_eq!(x, y);
                for chain in &chains {
                    let top = chain[chain.len() - 1];
                    let mut x = vec![0.0; nv];
                    for &k in chain {
                        x[k] = rng.uniform(-1.0, 1.0);
                    }
                    let mut y = x.clone();
                    fast.lt_solve_chain(&mut x, top);
                    reference.lt_solve(&mut y);
                    assert_eq!(x, y, "chain solve from dof {top}");
                }
            }
        }
    }

    /// A tree whose ancestor sets are not two ranges (dof 5 above 3, 1, 0 but not 2, 4) takes
    /// the index-list loops; they must still solve exactly.
    #[test]
    fn tree_ldl_without_contiguous_ancestors_uses_the_index_lists_and_solves() {
        let parent = [NONE, 0, 0, 1, 2, 3];
        let a = tree_sparse_spd(&parent, 4);
        let mut f = TreeLdl::new(&parent);
        assert!(f.segments.is_none() && !f.base6);
        check_solves(&mut f, &a, 13);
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
        let a = tree_sparse_spd(&parent, 2);
        assert_eq!(a[(2, 4)], 0.0);
        let mut f = TreeLdl::new(&parent);
        check_solves(&mut f, &a, 9);
    }
}
