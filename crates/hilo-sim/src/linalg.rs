//! Dense symmetric positive-definite helpers on `n × n` slices (n = nv ≤ ~30), written out so
//! the step never allocates. Matrices are symmetric, so storage order does not matter for
//! inputs and outputs; the factors are kept row-major so every inner loop is a contiguous dot
//! product.

/// Dot product with four independent accumulators (breaks the add-latency chain; the
/// summation order is fixed, so results stay deterministic).
#[inline]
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
#[inline]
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

/// Scratch for [`floating_base_inverse`], sized once per model.
#[derive(Clone, Debug)]
pub(crate) struct BlockInverse {
    /// Joint-dof blocks `(first dof, size)`: one per subtree hanging from the base, contiguous.
    pub(crate) blocks: Vec<(usize, usize)>,
    ainv: Vec<f64>,
    b: Vec<f64>,
    e: Vec<f64>,
    s: Vec<f64>,
    sinv: Vec<f64>,
    small: Vec<f64>,
    l: Vec<f64>,
    x: Vec<f64>,
    col: Vec<f64>,
}

impl BlockInverse {
    /// The block structure of `model`'s mass matrix, or `None` when a base subtree's dofs are
    /// not contiguous (then the general [`spd_inverse`] is used).
    pub(crate) fn new(model: &hilo_model::Model) -> Option<Self> {
        let mut blocks: Vec<(usize, usize)> = Vec::new();
        let mut roots: Vec<usize> = Vec::new();
        for j in 0..model.nj() {
            // the child of the base whose subtree holds joint j
            let mut b = j + 1;
            while model.bodies[b].parent != hilo_model::BASE {
                b = model.bodies[b].parent;
            }
            if roots.last() == Some(&b) {
                blocks.last_mut()?.1 += 1;
            } else if roots.contains(&b) {
                return None; // subtree not contiguous in dof order
            } else {
                roots.push(b);
                blocks.push((6 + j, 1));
            }
        }
        let sum2: usize = blocks.iter().map(|&(_, k)| k * k).sum();
        let sum6: usize = blocks.iter().map(|&(_, k)| 6 * k).sum();
        let kmax = blocks.iter().map(|&(_, k)| k).max().unwrap_or(0).max(6);
        Some(Self {
            blocks,
            ainv: vec![0.0; sum2],
            b: vec![0.0; sum6],
            e: vec![0.0; sum6],
            s: vec![0.0; 36],
            sinv: vec![0.0; 36],
            small: vec![0.0; kmax * kmax],
            l: vec![0.0; kmax * kmax],
            x: vec![0.0; kmax * kmax],
            col: vec![0.0; kmax],
        })
    }
}

/// Inverse of a floating-base mass matrix by the Schur complement on the base: with `A_b` the
/// (independent) joint blocks of the base's subtrees and `C_b` their coupling to the base,
/// `B_b = A_b⁻¹ C_b`, `S = M_bb − Σ C_bᵀ B_b`, then `M⁻¹_bb = S⁻¹`, `M⁻¹_b,base = −B_b S⁻¹`
/// and `M⁻¹_bc = δ_bc A_b⁻¹ + B_b S⁻¹ B_cᵀ`. Writes the full symmetric inverse of the
/// `n × n` matrix `a` into `out`; false when not positive definite.
pub(crate) fn floating_base_inverse(a: &[f64], n: usize, w: &mut BlockInverse, out: &mut [f64]) -> bool {
    let (mut o2, mut o6) = (0, 0);
    for &(s0, k) in &w.blocks {
        for i in 0..k {
            w.small[i * k..(i + 1) * k].copy_from_slice(&a[(s0 + i) * n + s0..(s0 + i) * n + s0 + k]);
        }
        if !spd_inverse(&w.small[..k * k], k, &mut w.l, &mut w.x, &mut w.col, &mut w.ainv[o2..o2 + k * k]) {
            return false;
        }
        for i in 0..k {
            for c in 0..6 {
                let mut s = 0.0;
                for m in 0..k {
                    s += w.ainv[o2 + i * k + m] * a[(s0 + m) * n + c];
                }
                w.b[o6 + i * 6 + c] = s;
            }
        }
        o2 += k * k;
        o6 += 6 * k;
    }
    for r in 0..6 {
        w.s[r * 6..r * 6 + 6].copy_from_slice(&a[r * n..r * n + 6]);
    }
    o6 = 0;
    for &(s0, k) in &w.blocks {
        for r in 0..6 {
            for c in 0..6 {
                let mut t = 0.0;
                for m in 0..k {
                    t += a[(s0 + m) * n + r] * w.b[o6 + m * 6 + c];
                }
                w.s[r * 6 + c] -= t;
            }
        }
        o6 += 6 * k;
    }
    if !spd_inverse(&w.s, 6, &mut w.l, &mut w.x, &mut w.col, &mut w.sinv) {
        return false;
    }
    for r in 0..6 {
        out[r * n..r * n + 6].copy_from_slice(&w.sinv[r * 6..r * 6 + 6]);
    }
    o6 = 0;
    for &(s0, k) in &w.blocks {
        for i in 0..k {
            for c in 0..6 {
                let mut e = 0.0;
                for m in 0..6 {
                    e -= w.b[o6 + i * 6 + m] * w.sinv[m * 6 + c];
                }
                w.e[o6 + i * 6 + c] = e;
                out[(s0 + i) * n + c] = e;
                out[c * n + s0 + i] = e;
            }
        }
        o6 += 6 * k;
    }
    let (mut ob2, mut ob6) = (0, 0);
    for &(sb, kb) in &w.blocks {
        let mut oc6 = 0;
        for &(sc, kc) in &w.blocks {
            for i in 0..kb {
                let ei = &w.e[ob6 + i * 6..ob6 + i * 6 + 6];
                for j in 0..kc {
                    let bj = &w.b[oc6 + j * 6..oc6 + j * 6 + 6];
                    let mut v = -(ei[0] * bj[0] + ei[1] * bj[1] + ei[2] * bj[2] + ei[3] * bj[3] + ei[4] * bj[4] + ei[5] * bj[5]);
                    if sb == sc {
                        v += w.ainv[ob2 + i * kb + j];
                    }
                    out[(sb + i) * n + sc + j] = v;
                }
            }
            oc6 += 6 * kc;
        }
        ob2 += kb * kb;
        ob6 += 6 * kb;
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
        let mut bw = BlockInverse::new(&m).unwrap();
        assert_eq!(bw.blocks, vec![(6, 3), (9, 3), (12, 3), (15, 3)]);
        let mut out2 = vec![0.0; n * n];
        assert!(floating_base_inverse(mm.as_slice(), n, &mut bw, &mut out2));
        let err2 = (0..n * n).map(|k| (out2[k] - inv.as_slice()[k]).abs()).fold(0.0, f64::max);
        assert!(err2 < 1e-9 * inv.amax(), "{err2}");
        let mut bad = mm.clone();
        bad[(3, 3)] = -1.0;
        assert!(!spd_inverse(bad.as_slice(), n, &mut l, &mut x, &mut col, &mut out));
    }
}
