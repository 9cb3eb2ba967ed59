//! Dense symmetric positive-definite helpers on column-major `n × n` slices (n = nv ≤ ~30),
//! written out so the step never allocates.

/// In-place Cholesky `A = L Lᵀ`; the lower triangle of `a` becomes `L` (upper left unused).
/// Returns false when `A` is not positive definite.
pub(crate) fn cholesky(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j + j * n];
        for k in 0..j {
            let l = a[j + k * n];
            d -= l * l;
        }
        if !(d > 0.0) || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j + j * n] = d;
        let inv = 1.0 / d;
        for i in (j + 1)..n {
            let mut s = a[i + j * n];
            for k in 0..j {
                s -= a[i + k * n] * a[j + k * n];
            }
            a[i + j * n] = s * inv;
        }
    }
    true
}

/// Writes `A⁻¹ = L⁻ᵀ L⁻¹` (both triangles) into `out`, given `L` from [`cholesky`] in `l`;
/// `tmp` (n × n) receives `L⁻¹`.
pub(crate) fn cholesky_inverse(l: &[f64], n: usize, tmp: &mut [f64], out: &mut [f64]) {
    // L⁻¹ column by column (lower triangular), column-major in tmp
    for c in 0..n {
        for r in 0..n {
            tmp[r + c * n] = 0.0;
        }
        tmp[c + c * n] = 1.0 / l[c + c * n];
        for r in (c + 1)..n {
            let mut s = 0.0;
            for k in c..r {
                s -= l[r + k * n] * tmp[k + c * n];
            }
            tmp[r + c * n] = s / l[r + r * n];
        }
    }
    // A⁻¹[i][j] = Σ_{k ≥ max(i, j)} L⁻¹[k][i] L⁻¹[k][j]
    for j in 0..n {
        for i in j..n {
            let mut s = 0.0;
            for k in i..n {
                s += tmp[k + i * n] * tmp[k + j * n];
            }
            out[i + j * n] = s;
            out[j + i * n] = s;
        }
    }
}

/// `y = A x` for symmetric column-major `a`.
#[inline]
pub(crate) fn mat_vec(a: &[f64], n: usize, x: &[f64], y: &mut [f64]) {
    for r in 0..n {
        y[r] = 0.0;
    }
    for c in 0..n {
        let xc = x[c];
        if xc != 0.0 {
            let col = &a[c * n..(c + 1) * n];
            for r in 0..n {
                y[r] += col[r] * xc;
            }
        }
    }
}
