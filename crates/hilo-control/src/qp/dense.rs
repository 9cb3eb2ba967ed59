//! Dense column-major kernels for the QP solver: in-place Cholesky, triangular solves, dots.
//!
//! Matrices are `&[f64]` slices in column-major order with leading dimension `n`, so column `j`
//! is the contiguous slice `[j*n, (j+1)*n)`; the inner loops are contiguous and vectorise.

/// Dot product of two equally long slices.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    // the constraint rows' spans are 2–3 long: skip the chunked set-up (same sum, same order)
    if a.len() < 4 {
        let mut t = 0.0;
        for (x, y) in a.iter().zip(b) {
            t += x * y;
        }
        return t;
    }
    // four accumulators so the compiler can vectorise without reassociation
    let mut s = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

/// The non-zero span `[start, end)` of a row: first and one past the last entry that is not ±0
/// (NaN and ±∞ count as non-zero); `(0, 0)` for an all-zero row.
pub(crate) fn nonzero_span(row: &[f64]) -> (usize, usize) {
    // integer test of the bits without the sign: ±0 ↔ 0
    let nz = |x: &f64| x.to_bits() << 1 != 0;
    match row.iter().position(nz) {
        None => (0, 0),
        Some(start) => (start, row.len() - row.iter().rev().position(nz).unwrap_or(0)),
    }
}

/// y ← y + alpha·x.
#[inline]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// In-place Cholesky H = L Lᵀ of the lower triangle of the n×n column-major `a`.
///
/// Returns `false` if a pivot is not positive (or not finite) relative to `min_pivot`·max|diag|,
/// i.e. the matrix is not (numerically) positive definite. The strict upper triangle is left as is.
pub(crate) fn cholesky_in_place(a: &mut [f64], n: usize, min_pivot: f64) -> bool {
    let mut max_diag = 0.0f64;
    for j in 0..n {
        max_diag = max_diag.max(a[j * n + j].abs());
    }
    let floor = min_pivot * max_diag.max(f64::MIN_POSITIVE);
    // the GRF and WBC QPs have 3 variables per stance foot, ≤ 12: fully unrolled at those sizes
    match n {
        3 => return cholesky_fixed::<3>(a, floor),
        6 => return cholesky_fixed::<6>(a, floor),
        9 => return cholesky_fixed::<9>(a, floor),
        12 => return cholesky_fixed::<12>(a, floor),
        _ => {}
    }
    for j in 0..n {
        // left-looking: column j -= L[j,k]·column k for k < j (rows j..n), four columns k per
        // pass so column j is loaded and stored once per four updates
        let (done, rest) = a.split_at_mut(j * n);
        let len = n - j;
        let colj = &mut rest[j..n];
        let mut k = 0;
        while k + 4 <= j {
            // equal-length slices: the indexed loop compiles without bounds checks
            let c0 = &done[k * n + j..][..len];
            let c1 = &done[(k + 1) * n + j..][..len];
            let c2 = &done[(k + 2) * n + j..][..len];
            let c3 = &done[(k + 3) * n + j..][..len];
            let y = &mut colj[..len];
            let (l0, l1, l2, l3) = (c0[0], c1[0], c2[0], c3[0]);
            for i in 0..len {
                y[i] -= (l0 * c0[i] + l1 * c1[i]) + (l2 * c2[i] + l3 * c3[i]);
            }
            k += 4;
        }
        for k in k..j {
            let colk = &done[k * n + j..(k + 1) * n];
            let ljk = colk[0];
            if ljk != 0.0 {
                axpy(-ljk, colk, colj);
            }
        }
        let colj = &mut rest[..n];
        let piv = colj[j];
        if piv.is_nan() || piv <= floor || !piv.is_finite() {
            return false;
        }
        let d = piv.sqrt();
        colj[j] = d;
        let inv = 1.0 / d;
        for v in &mut colj[j + 1..] {
            *v *= inv;
        }
    }
    true
}

/// [`cholesky_in_place`] for a compile-time size `N` (the loops unroll): the plain
/// left-looking column update, pivots checked against `floor`.
fn cholesky_fixed<const N: usize>(a: &mut [f64], floor: f64) -> bool {
    let a = &mut a[..N * N];
    for j in 0..N {
        for k in 0..j {
            let ljk = a[k * N + j];
            for i in j..N {
                a[j * N + i] -= ljk * a[k * N + i];
            }
        }
        let piv = a[j * N + j];
        if piv.is_nan() || piv <= floor || !piv.is_finite() {
            return false;
        }
        let d = piv.sqrt();
        a[j * N + j] = d;
        let inv = 1.0 / d;
        for i in j + 1..N {
            a[j * N + i] *= inv;
        }
    }
    true
}

/// Solve L y = b in place (`y` holds b on entry), for b with zeros before index `start`.
pub(crate) fn forward_solve(l: &[f64], n: usize, y: &mut [f64], start: usize) {
    // constant sizes of the GRF/WBC QPs get their own unrolled copy (same arithmetic)
    match n {
        3 => forward_body(l, 3, y, start),
        6 => forward_body(l, 6, y, start),
        9 => forward_body(l, 9, y, start),
        12 => forward_body(l, 12, y, start),
        _ => forward_body(l, n, y, start),
    }
}

#[inline(always)]
fn forward_body(l: &[f64], n: usize, y: &mut [f64], start: usize) {
    for k in start..n {
        let col = &l[k * n..(k + 1) * n];
        let yk = y[k] / col[k];
        y[k] = yk;
        if yk != 0.0 {
            axpy(-yk, &col[k + 1..], &mut y[k + 1..n]);
        }
    }
}

/// Solve Lᵀ x = y in place (`x` holds y on entry).
pub(crate) fn backward_solve(l: &[f64], n: usize, x: &mut [f64]) {
    match n {
        3 => backward_body(l, 3, x),
        6 => backward_body(l, 6, x),
        9 => backward_body(l, 9, x),
        12 => backward_body(l, 12, x),
        _ => backward_body(l, n, x),
    }
}

#[inline(always)]
fn backward_body(l: &[f64], n: usize, x: &mut [f64]) {
    for i in (0..n).rev() {
        let col = &l[i * n..(i + 1) * n];
        let s = dot(&col[i + 1..], &x[i + 1..n]);
        x[i] = (x[i] - s) / col[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::Rng;

    #[test]
    fn cholesky_reconstructs_and_solves() {
        let n = 9;
        let mut rng = Rng::new(3);
        let b: Vec<f64> = (0..n * n).map(|_| rng.range(-1.0, 1.0)).collect();
        // H = B Bᵀ + I
        let mut h = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let mut s = if i == j { 1.0 } else { 0.0 };
                for k in 0..n {
                    s += b[k * n + i] * b[k * n + j];
                }
                h[j * n + i] = s;
            }
        }
        let mut l = h.clone();
        assert!(cholesky_in_place(&mut l, n, 1e-14));
        for i in 0..n {
            for j in 0..=i {
                let mut s = 0.0;
                for k in 0..=j {
                    s += l[k * n + i] * l[k * n + j];
                }
                assert!((s - h[j * n + i]).abs() < 1e-12);
            }
        }
        // solve H x = r
        let r: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let mut x = r.clone();
        forward_solve(&l, n, &mut x, 0);
        backward_solve(&l, n, &mut x);
        for i in 0..n {
            let s: f64 = (0..n).map(|j| h[j * n + i] * x[j]).sum();
            assert!((s - r[i]).abs() < 1e-11);
        }
    }

    #[test]
    fn unrolled_and_general_sizes_reconstruct_h() {
        let mut rng = Rng::new(5);
        for n in [3usize, 6, 9, 11, 12, 13] {
            let b: Vec<f64> = (0..n * n).map(|_| rng.range(-1.0, 1.0)).collect();
            let mut h = vec![f64::NAN; n * n]; // the strict upper triangle must not be read
            for j in 0..n {
                for i in j..n {
                    h[j * n + i] = (0..n).map(|k| b[k * n + i] * b[k * n + j]).sum::<f64>() + if i == j { 0.5 } else { 0.0 };
                }
            }
            let mut l = h.clone();
            assert!(cholesky_in_place(&mut l, n, 1e-14), "n {n}");
            for j in 0..n {
                for i in j..n {
                    let s: f64 = (0..=j).map(|k| l[k * n + i] * l[k * n + j]).sum();
                    assert!((s - h[j * n + i]).abs() < 1e-12, "n {n} ({i}, {j})");
                }
            }
            let mut ind = h.clone();
            ind[0] = -1.0;
            assert!(!cholesky_in_place(&mut ind, n, 1e-14), "n {n}: indefinite accepted");
        }
    }

    #[test]
    fn nonzero_span_finds_first_and_last_non_zero() {
        assert_eq!(nonzero_span(&[0.0; 9]), (0, 0));
        assert_eq!(nonzero_span(&[]), (0, 0));
        for n in 1..14 {
            for a in 0..n {
                for b in a..n {
                    let mut r = vec![0.0; n];
                    r[a] = 1.5;
                    r[b] = -2.0;
                    if a > 0 {
                        r[a - 1] = -0.0;
                    }
                    assert_eq!(nonzero_span(&r), (a, b + 1), "n {n} a {a} b {b}");
                }
            }
        }
        let mut r = vec![0.0; 10];
        r[6] = f64::NAN;
        assert_eq!(nonzero_span(&r), (6, 7));
        r[2] = f64::NEG_INFINITY;
        assert_eq!(nonzero_span(&r), (2, 7));
    }

    #[test]
    fn cholesky_rejects_indefinite() {
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_in_place(&mut a, 2, 1e-14));
        let mut nan = vec![f64::NAN, 0.0, 0.0, 1.0];
        assert!(!cholesky_in_place(&mut nan, 2, 1e-14));
    }
}
