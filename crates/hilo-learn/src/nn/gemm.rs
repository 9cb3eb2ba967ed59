//! Safe, bounds-checked wrappers over `matrixmultiply::sgemm` (the only `unsafe` in the crate).
//!
//! All matrices are row-major slices; transposes are expressed through strides, so no copy is
//! made. matrixmultiply splits large products over threads (`MATMUL_NUM_THREADS`, default: the
//! number of cores, at most 4); each output element is computed by one thread in a fixed order,
//! so results are deterministic.
#![allow(unsafe_code)]

/// Checks that a strided `rows × cols` matrix fits in `len` elements.
fn fits(len: usize, rows: usize, cols: usize, rs: usize, cs: usize) -> bool {
    rows == 0 || cols == 0 || (rows - 1) * rs + (cols - 1) * cs < len
}

/// C (m×n) = alpha · A (m×k, strides rsa, csa) · B (k×n, strides rsb, csb) + beta · C (row-major).
///
/// # Panics
/// If a matrix does not fit its slice.
pub fn sgemm_strided(
    m: usize,
    k: usize,
    n: usize,
    alpha: f32,
    a: &[f32],
    rsa: usize,
    csa: usize,
    b: &[f32],
    rsb: usize,
    csb: usize,
    beta: f32,
    c: &mut [f32],
) {
    assert!(fits(a.len(), m, k, rsa, csa), "gemm: A ({m}×{k}) does not fit its slice of {}", a.len());
    assert!(fits(b.len(), k, n, rsb, csb), "gemm: B ({k}×{n}) does not fit its slice of {}", b.len());
    assert!(c.len() >= m * n, "gemm: C ({m}×{n}) does not fit its slice of {}", c.len());
    if m == 0 || n == 0 {
        return;
    }
    // SAFETY: the asserts above guarantee every element addressed through the given strides lies
    // inside the slices; `c` is borrowed mutably and cannot alias `a` or `b`.
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            alpha,
            a.as_ptr(),
            rsa as isize,
            csa as isize,
            b.as_ptr(),
            rsb as isize,
            csb as isize,
            beta,
            c.as_mut_ptr(),
            n as isize,
            1,
        );
    }
}

/// C (m×n) = A (m×k) · B (k×n) + beta · C.
pub fn matmul(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], beta: f32, c: &mut [f32]) {
    sgemm_strided(m, k, n, 1.0, a, k, 1, b, n, 1, beta, c);
}

/// C (k×n) = Aᵀ · B with A (m×k), B (m×n), plus beta · C.
pub fn matmul_at_b(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], beta: f32, c: &mut [f32]) {
    sgemm_strided(k, m, n, 1.0, a, 1, k, b, n, 1, beta, c);
}

/// C (m×k) = A · Bᵀ with A (m×n), B (k×n), plus beta · C.
pub fn matmul_a_bt(m: usize, n: usize, k: usize, a: &[f32], b: &[f32], beta: f32, c: &mut [f32]) {
    sgemm_strided(m, n, k, 1.0, a, n, 1, b, 1, n, beta, c);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transposed_products_match_naive() {
        let (m, k, n) = (3, 4, 5);
        let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.11).cos()).collect();
        let mut c = vec![0.0; m * n];
        matmul(m, k, n, &a, &b, 0.0, &mut c);
        for i in 0..m {
            for j in 0..n {
                let s: f32 = (0..k).map(|p| a[i * k + p] * b[p * n + j]).sum();
                assert!((c[i * n + j] - s).abs() < 1e-5);
            }
        }
        // Aᵀ·C (k×n) with A (m×k), C (m×n).
        let mut d = vec![0.0; k * n];
        matmul_at_b(m, k, n, &a, &c, 0.0, &mut d);
        for p in 0..k {
            for j in 0..n {
                let s: f32 = (0..m).map(|i| a[i * k + p] * c[i * n + j]).sum();
                assert!((d[p * n + j] - s).abs() < 1e-4);
            }
        }
        // C·Bᵀ (m×k) with C (m×n), B (k×n).
        let mut e = vec![0.0; m * k];
        matmul_a_bt(m, n, k, &c, &b, 0.0, &mut e);
        for i in 0..m {
            for p in 0..k {
                let s: f32 = (0..n).map(|j| c[i * n + j] * b[p * n + j]).sum();
                assert!((e[i * k + p] - s).abs() < 1e-4);
            }
        }
    }
}
