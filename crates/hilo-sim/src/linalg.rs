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

/// Inverse of the symmetric positive-definite `a` (n × n) into `out`, by Cholesky of the
/// order-reversed matrix. For a kinematic tree numbered parents-first (hilo's dof order), the
/// reversed order puts leaves first, so the factor has no fill-in (Featherstone's LTL
/// factorisation, RBDA §6.5) and structural zeros are skipped; all inner loops are contiguous
/// row updates. `l` and `x` are n × n scratch, `col` is n scratch. Returns false when `a` is
/// not positive definite.
pub(crate) fn spd_inverse(a: &[f64], n: usize, l: &mut [f64], x: &mut [f64], col: &mut [f64], out: &mut [f64]) -> bool {
    // reversed copy: L ← P A Pᵀ, then right-looking Cholesky on its lower triangle (row-major)
    for (dst, src) in l[..n * n].chunks_exact_mut(n).zip(a[..n * n].chunks_exact(n).rev()) {
        dst.iter_mut().zip(src.iter().rev()).for_each(|(d, s)| *d = *s);
    }
    for j in 0..n {
        let d = l[j * n + j];
        if !(d > 0.0) || !d.is_finite() {
            return false;
        }
        let ljj = d.sqrt();
        l[j * n + j] = ljj;
        let inv = 1.0 / ljj;
        for i in (j + 1)..n {
            let v = l[i * n + j] * inv;
            l[i * n + j] = v;
            col[i] = v;
        }
        for i in (j + 1)..n {
            let lij = col[i];
            if lij != 0.0 {
                axpy(-lij, &col[j + 1..=i], &mut l[i * n + j + 1..=i * n + i]);
            }
        }
    }
    // X = L⁻¹ row by row: x_i = (e_i − Σ_{k<i} L[i][k] x_k) / L[i][i]
    x.iter_mut().for_each(|v| *v = 0.0);
    for i in 0..n {
        let (done, rest) = x.split_at_mut(i * n);
        let xi = &mut rest[..n];
        xi[i] = 1.0;
        for k in 0..i {
            let lik = l[i * n + k];
            if lik != 0.0 {
                axpy(-lik, &done[k * n..=k * n + k], &mut xi[..=k]);
            }
        }
        let inv = 1.0 / l[i * n + i];
        xi[..=i].iter_mut().for_each(|v| *v *= inv);
    }
    // Y = Xᵀ X (reversed order), written back un-reversed: out[a][b] = Y[n−1−a][n−1−b]
    let y = l; // L no longer needed
    y.iter_mut().for_each(|v| *v = 0.0);
    for k in 0..n {
        let xk = &x[k * n..=k * n + k];
        for a in 0..=k {
            let xa = xk[a];
            if xa != 0.0 {
                axpy(xa, xk, &mut y[a * n..=a * n + k]);
            }
        }
    }
    for (dst, src) in out[..n * n].chunks_exact_mut(n).zip(y[..n * n].chunks_exact(n).rev()) {
        dst.iter_mut().zip(src.iter().rev()).for_each(|(d, s)| *d = *s);
    }
    true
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spd_inverse_matches_nalgebra_on_the_go1_mass_matrix() {
        let m = hilo_model::robots::go1();
        let mut d = hilo_model::Data::new(&m);
        let mut rng = hilo_model::config::SplitMix64::new(3);
        let q = hilo_model::config::random_configuration(&m, &mut rng);
        let mm = hilo_model::crba(&m, &mut d, &q).clone();
        let n = m.nv();
        let (mut l, mut x, mut col, mut out) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n], vec![0.0; n * n]);
        assert!(spd_inverse(mm.as_slice(), n, &mut l, &mut x, &mut col, &mut out));
        let inv = mm.clone().try_inverse().unwrap();
        let err = (0..n * n).map(|k| (out[k] - inv.as_slice()[k]).abs()).fold(0.0, f64::max);
        assert!(err < 1e-9 * inv.amax(), "{err}");
        let mut bad = mm.clone();
        bad[(3, 3)] = -1.0;
        assert!(!spd_inverse(bad.as_slice(), n, &mut l, &mut x, &mut col, &mut out));
    }
}
