//! Small dense kernels on row-major slices for the WBIC (sizes ≤ nv = 18; nothing allocates).
//!
//! A matrix `k × n` is stored row-major in the first `k·n` entries of a slice; the caller owns
//! every buffer (sized at construction).

/// `out (r×c) = a (r×m) · b (m×c)`.
pub(crate) fn matmul(a: &[f64], b: &[f64], out: &mut [f64], r: usize, m: usize, c: usize) {
    for i in 0..r {
        let o = &mut out[i * c..(i + 1) * c];
        o.fill(0.0);
        for k in 0..m {
            let aik = a[i * m + k];
            if aik != 0.0 {
                let bk = &b[k * c..(k + 1) * c];
                for j in 0..c {
                    o[j] += aik * bk[j];
                }
            }
        }
    }
}

/// `out (r×c) = a (r×m) · bᵀ` with `b` stored `c×m`.
pub(crate) fn matmul_bt(a: &[f64], b: &[f64], out: &mut [f64], r: usize, m: usize, c: usize) {
    for i in 0..r {
        let ai = &a[i * m..(i + 1) * m];
        for j in 0..c {
            let bj = &b[j * m..(j + 1) * m];
            out[i * c + j] = ai.iter().zip(bj).map(|(x, y)| x * y).sum();
        }
    }
}

/// `y (r) = a (r×c) · x (c)`.
pub(crate) fn matvec(a: &[f64], x: &[f64], y: &mut [f64], r: usize, c: usize) {
    for i in 0..r {
        y[i] = a[i * c..(i + 1) * c].iter().zip(&x[..c]).map(|(p, q)| p * q).sum();
    }
}

/// `y += a (r×c) · x (c)`.
pub(crate) fn matvec_add(a: &[f64], x: &[f64], y: &mut [f64], r: usize, c: usize) {
    for i in 0..r {
        y[i] += a[i * c..(i + 1) * c].iter().zip(&x[..c]).map(|(p, q)| p * q).sum::<f64>();
    }
}

/// In-place Cholesky A = LLᵀ of an SPD `n×n` row-major matrix (lower triangle of `l` written,
/// upper zeroed). Returns false if a pivot is not positive.
pub(crate) fn cholesky(a: &[f64], l: &mut [f64], n: usize) -> bool {
    l[..n * n].fill(0.0);
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= l[j * n + k] * l[j * n + k];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        l[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = s / d;
        }
    }
    true
}

/// Solve LLᵀ x = b in place (`x` holds b on entry).
pub(crate) fn cholesky_solve(l: &[f64], x: &mut [f64], n: usize) {
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[i * n + k] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= l[k * n + i] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
}

/// Inverse of an SPD matrix from its Cholesky factor into `out` (`col` is an n-scratch).
pub(crate) fn cholesky_inverse(l: &[f64], out: &mut [f64], col: &mut [f64], n: usize) {
    for j in 0..n {
        col[..n].fill(0.0);
        col[j] = 1.0;
        cholesky_solve(l, col, n);
        for i in 0..n {
            out[i * n + j] = col[i];
        }
    }
    // symmetrise the round-off
    for i in 0..n {
        for j in i + 1..n {
            let m = 0.5 * (out[i * n + j] + out[j * n + i]);
            out[i * n + j] = m;
            out[j * n + i] = m;
        }
    }
}

/// Pseudo-inverse of a symmetric positive semi-definite `k×k` matrix `m` by cyclic Jacobi
/// eigen-decomposition: eigenvalues ≤ `threshold` are dropped (the MIT `pseudoInverse` rule on
/// singular values, which equal the eigenvalues here). `m` is overwritten (`a`), `v` is a `k×k`
/// scratch, `out` receives the pseudo-inverse. Returns the rank kept.
pub(crate) fn sym_pinv(m: &mut [f64], v: &mut [f64], out: &mut [f64], k: usize, threshold: f64) -> usize {
    let a = m;
    v[..k * k].fill(0.0);
    for i in 0..k {
        v[i * k + i] = 1.0;
    }
    let frob2: f64 = a[..k * k].iter().map(|x| x * x).sum();
    let tol2 = frob2 * 1e-30 + f64::MIN_POSITIVE;
    for _sweep in 0..50 {
        let mut off = 0.0;
        for p in 0..k {
            for q in p + 1..k {
                off += a[p * k + q] * a[p * k + q];
            }
        }
        if off <= tol2 {
            break;
        }
        for p in 0..k {
            for q in p + 1..k {
                let apq = a[p * k + q];
                if apq.abs() <= f64::MIN_POSITIVE {
                    continue;
                }
                let theta = (a[q * k + q] - a[p * k + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                // A ← Jᵀ A J on rows/columns p, q
                for r in 0..k {
                    let (arp, arq) = (a[r * k + p], a[r * k + q]);
                    a[r * k + p] = c * arp - s * arq;
                    a[r * k + q] = s * arp + c * arq;
                }
                for r in 0..k {
                    let (apr, aqr) = (a[p * k + r], a[q * k + r]);
                    a[p * k + r] = c * apr - s * aqr;
                    a[q * k + r] = s * apr + c * aqr;
                }
                for r in 0..k {
                    let (vrp, vrq) = (v[r * k + p], v[r * k + q]);
                    v[r * k + p] = c * vrp - s * vrq;
                    v[r * k + q] = s * vrp + c * vrq;
                }
            }
        }
    }
    out[..k * k].fill(0.0);
    let mut rank = 0;
    for e in 0..k {
        let lam = a[e * k + e];
        if lam > threshold {
            rank += 1;
            let inv = 1.0 / lam;
            for i in 0..k {
                let vi = v[i * k + e] * inv;
                for j in 0..k {
                    out[i * k + j] += vi * v[j * k + e];
                }
            }
        }
    }
    rank
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sym_pinv_matches_inverse_and_drops_null_directions() {
        // full rank: B = MᵀM + I
        let k = 5;
        let mut b = vec![0.0; k * k];
        for i in 0..k {
            for j in 0..k {
                b[i * k + j] = ((i * 7 + j * 3) % 5) as f64 * 0.3 + if i == j { 2.0 } else { 0.0 };
            }
        }
        let mut s = vec![0.0; k * k];
        matmul_bt(&b, &b, &mut s, k, k, k);
        let mut m = s.clone();
        let (mut v, mut out) = (vec![0.0; k * k], vec![0.0; k * k]);
        assert_eq!(sym_pinv(&mut m, &mut v, &mut out, k, 1e-9), k);
        let mut prod = vec![0.0; k * k];
        matmul(&s, &out, &mut prod, k, k, k);
        for i in 0..k {
            for j in 0..k {
                assert!((prod[i * k + j] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-10);
            }
        }
        // rank 1: u uᵀ → pinv = u uᵀ / |u|⁴
        let u = [1.0, 2.0, -1.0, 0.5, 0.0];
        let mut r1: Vec<f64> = (0..k * k).map(|e| u[e / k] * u[e % k]).collect();
        let n2: f64 = u.iter().map(|x| x * x).sum();
        assert_eq!(sym_pinv(&mut r1, &mut v, &mut out, k, 1e-9), 1);
        for e in 0..k * k {
            assert!((out[e] - u[e / k] * u[e % k] / (n2 * n2)).abs() < 1e-12);
        }
    }

    #[test]
    fn cholesky_inverse_is_inverse() {
        let n = 6;
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = 1.0 / (1.0 + i as f64 + j as f64) + if i == j { 1.0 } else { 0.0 };
            }
        }
        let (mut l, mut inv, mut col, mut prod) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n], vec![0.0; n * n]);
        assert!(cholesky(&a, &mut l, n));
        cholesky_inverse(&l, &mut inv, &mut col, n);
        matmul(&a, &inv, &mut prod, n, n, n);
        for i in 0..n {
            for j in 0..n {
                assert!((prod[i * n + j] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
    }
}
