//! Dense symmetric positive-definite helpers on `n × n` slices (n = nv ≤ ~30), written out so
//! the step never allocates. Matrices are symmetric, so storage order does not matter for
//! inputs and outputs; the factors are kept row-major so every inner loop is a contiguous dot
//! product.

/// Dot product with four independent accumulators (breaks the add-latency chain; the
/// summation order is fixed, so results stay deterministic).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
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
#[inline]
pub(crate) fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// In-place Cholesky `A = L Lᵀ`; the lower triangle of `a` (row-major: `L[i][k]` at
/// `i·n + k`) becomes `L`. Returns false when `A` is not positive definite.
pub(crate) fn cholesky(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let (head, tail) = a.split_at_mut(j * n);
        let row_j = &mut tail[..n];
        // L[j][k] for k < j: (A[j][k] − L[j][..k]·L[k][..k]) / L[k][k]
        for k in 0..j {
            let row_k = &head[k * n..k * n + k + 1];
            let s = row_j[k] - dot(&row_j[..k], &row_k[..k]);
            row_j[k] = s / row_k[k];
        }
        let d = row_j[j] - dot(&row_j[..j], &row_j[..j]);
        if !(d > 0.0) || !d.is_finite() {
            return false;
        }
        row_j[j] = d.sqrt();
    }
    true
}

/// Writes `A⁻¹ = L⁻ᵀ L⁻¹` (full, symmetric) into `out`, given `L` from [`cholesky`] in `l`;
/// `tmp` (n × n) receives `(L⁻¹)ᵀ` row-major.
pub(crate) fn cholesky_inverse(l: &[f64], n: usize, tmp: &mut [f64], out: &mut [f64]) {
    // column c of X = L⁻¹ is stored as row c of tmp: tmp[c][r] = X[r][c], zero for r < c
    for c in 0..n {
        let xc = &mut tmp[c * n..(c + 1) * n];
        xc[..c].iter_mut().for_each(|x| *x = 0.0);
        xc[c] = 1.0 / l[c * n + c];
        for r in (c + 1)..n {
            let lr = &l[r * n..r * n + r + 1];
            let s = dot(&lr[c..r], &xc[c..r]);
            xc[r] = -s / lr[r];
        }
    }
    // A⁻¹[i][j] = Σ_{k ≥ max(i, j)} X[k][i] X[k][j]
    for i in 0..n {
        for j in 0..=i {
            let s = dot(&tmp[i * n + i..(i + 1) * n], &tmp[j * n + i..(j + 1) * n]);
            out[i * n + j] = s;
            out[j * n + i] = s;
        }
    }
}

/// `y = A x` for symmetric `a`.
#[inline]
pub(crate) fn mat_vec(a: &[f64], n: usize, x: &[f64], y: &mut [f64]) {
    for (r, yr) in y.iter_mut().enumerate().take(n) {
        *yr = dot(&a[r * n..(r + 1) * n], x);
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
