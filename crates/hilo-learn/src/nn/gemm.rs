//! A hand-written, cache-blocked f32 matrix multiply that allocates nothing on the hot path.
//!
//! All matrices are row-major slices; transposes are expressed through strides (the packing step
//! reads any strides), so no transposed copy is made. Structure (Goto/BLIS): for each block of
//! `KC` inner-dimension steps and `NC` columns, B is packed into `NR`-wide column panels; for each
//! block of `MC` rows, A is packed into `MR`-tall row panels; an `MR × NR` register-tile
//! microkernel runs over the packed panels. Microkernels: AVX-512F (12 × 32), AVX2 + FMA (6 × 16),
//! selected once at run time, and a portable 4 × 8 one (written so that LLVM vectorises it).
//!
//! **Memory.** Packing buffers live in a per-thread buffer that is sized once for the largest
//! blocks (`KC · NC + MC · KC` floats, ≈ 1.1 MiB) on the first product a thread computes, or up
//! front with [`reserve_scratch`]; after that no call allocates.
//!
//! **Threads.** [`Par::Rayon`] splits the rows of C into one contiguous range per rayon thread
//! when the product is large (≥ [`PAR_MIN_FLOPS`]); every element of C is still computed by one
//! thread in the same order, so results do not depend on the thread count. [`Par::Seq`] never
//! touches rayon; note that dispatching work to rayon from outside its pool may itself allocate
//! (its job queue grows in blocks), which is why the allocation-free inference path is `Seq`.
#![allow(unsafe_code, reason = "SIMD microkernels with run-time feature detection; each unsafe block states its bounds")]

use rayon::prelude::*;
use std::cell::RefCell;
use std::sync::OnceLock;

/// Inner-dimension block.
const KC: usize = 256;
/// Column block.
const NC: usize = 1024;
/// Row panels per row block (MC = MR · MC_PANELS).
const MC_PANELS: usize = 8;
/// Largest MR and NR of any microkernel (scratch sizing).
const MAX_MR: usize = 12;
const MAX_NR: usize = 32;
/// Floats of per-thread scratch: packed B block plus packed A block.
const SCRATCH: usize = KC * NC + MAX_MR * MC_PANELS * KC;
/// Products with fewer FLOPs than this run on the calling thread even with [`Par::Rayon`].
pub const PAR_MIN_FLOPS: usize = 1 << 22;

/// Threading of one product.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Par {
    /// Calling thread only; never dispatches to rayon (allocation-free).
    Seq,
    /// Large products split their rows over rayon's threads.
    #[default]
    Rayon,
}

thread_local! {
    static SCRATCH_BUF: RefCell<Vec<f32>> = const { RefCell::new(Vec::new()) };
}

/// Sizes this thread's packing buffer now (and selects the microkernel, which reads the
/// environment once), so that the first product on this thread does not allocate.
pub fn reserve_scratch() {
    let _ = kernel();
    SCRATCH_BUF.with(|s| {
        let mut s = s.borrow_mut();
        if s.len() < SCRATCH {
            *s = vec![0.0; SCRATCH];
        }
    });
}

/// The microkernel of the running CPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kernel {
    Avx512,
    Avx2,
    Portable,
}

impl Kernel {
    fn mr(self) -> usize {
        match self {
            Kernel::Avx512 => 12,
            Kernel::Avx2 => 6,
            Kernel::Portable => 4,
        }
    }
    fn nr(self) -> usize {
        match self {
            Kernel::Avx512 => 32,
            Kernel::Avx2 => 16,
            Kernel::Portable => 8,
        }
    }
}

fn kernel() -> Kernel {
    static K: OnceLock<Kernel> = OnceLock::new();
    *K.get_or_init(|| {
        if let Ok(v) = std::env::var("HILO_GEMM_KERNEL") {
            match v.as_str() {
                "portable" => return Kernel::Portable,
                "avx2" if detect_avx2() => return Kernel::Avx2,
                _ => {}
            }
        }
        if detect_avx512() {
            Kernel::Avx512
        } else if detect_avx2() {
            Kernel::Avx2
        } else {
            Kernel::Portable
        }
    })
}

/// Name of the microkernel selected on this CPU: `avx512`, `avx2` or `portable` (the
/// environment variable `HILO_GEMM_KERNEL=avx2|portable` forces a narrower one).
pub fn kernel_name() -> &'static str {
    match kernel() {
        Kernel::Avx512 => "avx512",
        Kernel::Avx2 => "avx2",
        Kernel::Portable => "portable",
    }
}

#[cfg(target_arch = "x86_64")]
fn detect_avx512() -> bool {
    std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("fma")
}
#[cfg(target_arch = "x86_64")]
fn detect_avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}
#[cfg(not(target_arch = "x86_64"))]
fn detect_avx512() -> bool {
    false
}
#[cfg(not(target_arch = "x86_64"))]
fn detect_avx2() -> bool {
    false
}

/// Register-tile microkernels with intrinsics: `C (MR × NR, row stride ldc) = alpha · Σ_p
/// a[p] ⊗ b[p] + beta · C` over packed panels (`a`: kc × MR, `b`: kc × NR, `kc = a.len() / MR`);
/// with `beta == 0`, C is not read.
#[cfg(target_arch = "x86_64")]
macro_rules! simd_kernel {
    ($name:ident, $feat:literal, $mr:literal, $nv:literal, $w:literal, $vt:ty, $zero:ident, $load:ident, $set1:ident, $fma:ident, $mul:ident, $store:ident) => {
        #[target_feature(enable = $feat)]
        fn $name(a: &[f32], b: &[f32], c: &mut [f32], ldc: usize, alpha: f32, beta: f32) {
            use std::arch::x86_64::*;
            const NR: usize = $nv * $w;
            let kc = a.len() / $mr;
            assert!(b.len() >= kc * NR && c.len() >= ($mr - 1) * ldc + NR, "microkernel panel sizes");
            let mut acc: [[$vt; $nv]; $mr] = [[$zero(); $nv]; $mr];
            let (ap, bp) = (a.as_ptr(), b.as_ptr());
            macro_rules! step {
                ($p:expr) => {{
                    let p = $p;
                    let mut bv: [$vt; $nv] = [$zero(); $nv];
                    for v in 0..$nv {
                        bv[v] = $load(bp.add(p * NR + v * $w));
                    }
                    for i in 0..$mr {
                        let av = $set1(*ap.add(p * $mr + i));
                        for v in 0..$nv {
                            acc[i][v] = $fma(av, bv[v], acc[i][v]);
                        }
                    }
                }};
            }
            let mut p = 0;
            // SAFETY: every p < kc, so the NR floats at bp + p·NR and the MR floats at ap + p·MR
            // lie inside `b` and `a` (asserted above); unaligned loads.
            unsafe {
                while p + 4 <= kc {
                    step!(p);
                    step!(p + 1);
                    step!(p + 2);
                    step!(p + 3);
                    p += 4;
                }
                while p < kc {
                    step!(p);
                    p += 1;
                }
            }
            let (alv, bev) = ($set1(alpha), $set1(beta));
            let cp = c.as_mut_ptr();
            for i in 0..$mr {
                for v in 0..$nv {
                    // SAFETY: i·ldc + v·W + W ≤ (MR − 1)·ldc + NR ≤ c.len() (asserted above).
                    unsafe {
                        let q = cp.add(i * ldc + v * $w);
                        let r = if beta == 0.0 { $mul(alv, acc[i][v]) } else { $fma(alv, acc[i][v], $mul(bev, $load(q))) };
                        $store(q, r);
                    }
                }
            }
        }
    };
}

#[cfg(target_arch = "x86_64")]
simd_kernel!(micro_avx512, "avx512f,fma", 12, 2, 16, __m512, _mm512_setzero_ps, _mm512_loadu_ps, _mm512_set1_ps, _mm512_fmadd_ps, _mm512_mul_ps, _mm512_storeu_ps);
#[cfg(target_arch = "x86_64")]
simd_kernel!(micro_avx2, "avx2,fma", 6, 2, 8, __m256, _mm256_setzero_ps, _mm256_loadu_ps, _mm256_set1_ps, _mm256_fmadd_ps, _mm256_mul_ps, _mm256_storeu_ps);

/// Portable microkernel (same contract as the SIMD ones), written so that LLVM vectorises it.
#[inline(always)]
fn micro<const MR: usize, const NR: usize>(a: &[f32], b: &[f32], c: &mut [f32], ldc: usize, alpha: f32, beta: f32) {
    let mut acc = [[0.0f32; NR]; MR];
    for (ap, bp) in a.chunks_exact(MR).zip(b.chunks_exact(NR)) {
        let ap: &[f32; MR] = ap.try_into().expect("MR chunk");
        let bp: &[f32; NR] = bp.try_into().expect("NR chunk");
        for i in 0..MR {
            for j in 0..NR {
                acc[i][j] += ap[i] * bp[j];
            }
        }
    }
    for (i, row) in acc.iter().enumerate() {
        let cr = &mut c[i * ldc..i * ldc + NR];
        for (cv, &t) in cr.iter_mut().zip(row) {
            *cv = if beta == 0.0 { alpha * t } else { alpha * t + beta * *cv };
        }
    }
}

fn micro_portable(a: &[f32], b: &[f32], c: &mut [f32], ldc: usize, alpha: f32, beta: f32) {
    micro::<4, 8>(a, b, c, ldc, alpha, beta);
}

fn run_micro(k: Kernel, a: &[f32], b: &[f32], c: &mut [f32], ldc: usize, alpha: f32, beta: f32) {
    match k {
        // SAFETY: `kernel()` selects these only after detecting the CPU features they enable.
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 => unsafe { micro_avx512(a, b, c, ldc, alpha, beta) },
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 => unsafe { micro_avx2(a, b, c, ldc, alpha, beta) },
        _ => micro_portable(a, b, c, ldc, alpha, beta),
    }
}

/// Strided read-only view of a matrix.
#[derive(Clone, Copy)]
struct View<'a> {
    data: &'a [f32],
    rs: usize,
    cs: usize,
}

impl View<'_> {
    #[inline(always)]
    fn at(&self, r: usize, c: usize) -> f32 {
        self.data[r * self.rs + c * self.cs]
    }
}

/// Packs rows `i0..i0+mc`, inner indices `p0..p0+kc` of A into MR-tall panels (zero-padded).
fn pack_a(a: View<'_>, m: usize, i0: usize, mc: usize, p0: usize, kc: usize, mr: usize, buf: &mut [f32]) {
    for (panel, dst) in (i0..i0 + mc).step_by(mr).zip(buf.chunks_exact_mut(kc * mr)) {
        let rows = mr.min(m - panel);
        if a.cs == 1 {
            for i in 0..mr {
                if i < rows {
                    let src = &a.data[(panel + i) * a.rs + p0..][..kc];
                    for (p, &v) in src.iter().enumerate() {
                        dst[p * mr + i] = v;
                    }
                } else {
                    for p in 0..kc {
                        dst[p * mr + i] = 0.0;
                    }
                }
            }
        } else if a.rs == 1 && rows == mr {
            for (p, d) in dst.chunks_exact_mut(mr).take(kc).enumerate() {
                d.copy_from_slice(&a.data[(p0 + p) * a.cs + panel..][..mr]);
            }
        } else {
            for p in 0..kc {
                let d = &mut dst[p * mr..(p + 1) * mr];
                for (i, x) in d.iter_mut().enumerate() {
                    *x = if i < rows { a.at(panel + i, p0 + p) } else { 0.0 };
                }
            }
        }
    }
}

/// Packs inner indices `p0..p0+kc`, columns `j0..j0+nc` of B into NR-wide panels (zero-padded).
fn pack_b(b: View<'_>, n: usize, p0: usize, kc: usize, j0: usize, nc: usize, nr: usize, buf: &mut [f32]) {
    for (panel, dst) in (j0..j0 + nc).step_by(nr).zip(buf.chunks_exact_mut(kc * nr)) {
        let cols = nr.min(n - panel);
        if b.cs == 1 && cols == nr {
            for p in 0..kc {
                let src = &b.data[(p0 + p) * b.rs + panel..][..nr];
                dst[p * nr..(p + 1) * nr].copy_from_slice(src);
            }
        } else if b.rs == 1 {
            for j in 0..nr {
                if j < cols {
                    let src = &b.data[(panel + j) * b.cs + p0..][..kc];
                    for (p, &v) in src.iter().enumerate() {
                        dst[p * nr + j] = v;
                    }
                } else {
                    for p in 0..kc {
                        dst[p * nr + j] = 0.0;
                    }
                }
            }
        } else {
            for p in 0..kc {
                let d = &mut dst[p * nr..(p + 1) * nr];
                for (j, x) in d.iter_mut().enumerate() {
                    *x = if j < cols { b.at(p0 + p, panel + j) } else { 0.0 };
                }
            }
        }
    }
}

/// Sequential blocked product for rows `r0..r0+rows` of C; `c` holds exactly those rows.
#[allow(clippy::too_many_arguments)]
fn gemm_rows(kern: Kernel, k: usize, n: usize, alpha: f32, a: View<'_>, r0: usize, rows: usize, b: View<'_>, beta: f32, c: &mut [f32], scratch: &mut [f32]) {
    let (mr, nr) = (kern.mr(), kern.nr());
    let mc_max = mr * MC_PANELS;
    let (bbuf, abuf) = scratch.split_at_mut(KC * NC);
    let mut tile = [0.0f32; MAX_MR * MAX_NR];
    let tile = &mut tile[..mr * nr];
    let m_all = r0 + rows;
    for j0 in (0..n).step_by(NC) {
        let nc = NC.min(n - j0);
        let nc_pad = nc.div_ceil(nr) * nr;
        for p0 in (0..k).step_by(KC) {
            let kc = KC.min(k - p0);
            let beta_eff = if p0 == 0 { beta } else { 1.0 };
            pack_b(b, n, p0, kc, j0, nc, nr, &mut bbuf[..kc * nc_pad]);
            for i0 in (r0..m_all).step_by(mc_max) {
                let mc = mc_max.min(m_all - i0);
                let mc_pad = mc.div_ceil(mr) * mr;
                pack_a(a, m_all, i0, mc, p0, kc, mr, &mut abuf[..kc * mc_pad]);
                for (jp, bp) in bbuf[..kc * nc_pad].chunks_exact(kc * nr).enumerate() {
                    let jj = j0 + jp * nr;
                    let cols = nr.min(n - jj);
                    for (ip, ap) in abuf[..kc * mc_pad].chunks_exact(kc * mr).enumerate() {
                        let ii = i0 + ip * mr;
                        let rws = mr.min(m_all - ii);
                        if rws == mr && cols == nr {
                            let off = (ii - r0) * n + jj;
                            run_micro(kern, ap, bp, &mut c[off..], n, alpha, beta_eff);
                            continue;
                        }
                        // Edge tile: compute into a local tile, copy the valid part.
                        run_micro(kern, ap, bp, tile, nr, 1.0, 0.0);
                        for (i, trow) in tile.chunks_exact(nr).take(rws).enumerate() {
                            let crow = &mut c[(ii - r0 + i) * n + jj..][..cols];
                            if beta_eff == 0.0 {
                                for (cv, &t) in crow.iter_mut().zip(trow) {
                                    *cv = alpha * t;
                                }
                            } else {
                                for (cv, &t) in crow.iter_mut().zip(trow) {
                                    *cv = alpha * t + beta_eff * *cv;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

fn with_scratch<R>(f: impl FnOnce(&mut [f32]) -> R) -> R {
    SCRATCH_BUF.with(|s| {
        let mut s = s.borrow_mut();
        if s.len() < SCRATCH {
            *s = vec![0.0; SCRATCH];
        }
        f(&mut s[..])
    })
}

/// Checks that a strided `rows × cols` matrix fits in `len` elements.
fn fits(len: usize, rows: usize, cols: usize, rs: usize, cs: usize) -> bool {
    rows == 0 || cols == 0 || (rows - 1) * rs + (cols - 1) * cs < len
}

/// C (m×n, row-major) = alpha · A (m×k, strides rsa, csa) · B (k×n, strides rsb, csb) + beta · C.
/// With `beta == 0`, C is overwritten (never read).
///
/// # Panics
/// If a matrix does not fit its slice.
#[allow(clippy::too_many_arguments)]
pub fn sgemm_strided(
    par: Par,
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
    let c = &mut c[..m * n];
    if k == 0 {
        if beta == 0.0 {
            c.fill(0.0);
        } else {
            c.iter_mut().for_each(|x| *x *= beta);
        }
        return;
    }
    let av = View { data: a, rs: rsa, cs: csa };
    let bv = View { data: b, rs: rsb, cs: csb };
    let kern = kernel();
    let mr = kern.mr();
    // `Seq` is decided before asking rayon anything: its first use builds the global pool.
    if par == Par::Seq || 2 * m * n * k < PAR_MIN_FLOPS || m < 2 * mr || rayon::current_num_threads() < 2 {
        with_scratch(|s| gemm_rows(kern, k, n, alpha, av, 0, m, bv, beta, c, s));
        return;
    }
    // Contiguous row ranges, a multiple of MR each, one per thread.
    let per = m.div_ceil(rayon::current_num_threads()).div_ceil(mr) * mr;
    c.par_chunks_mut(per * n).enumerate().for_each(|(t, cc)| {
        let r0 = t * per;
        let rows = cc.len() / n;
        with_scratch(|s| gemm_rows(kern, k, n, alpha, av, r0, rows, bv, beta, cc, s));
    });
}

/// C (m×n) = A (m×k) · B (k×n) + beta · C.
pub fn matmul(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], beta: f32, c: &mut [f32]) {
    sgemm_strided(Par::Rayon, m, k, n, 1.0, a, k, 1, b, n, 1, beta, c);
}

/// [`matmul`] with explicit threading.
#[allow(clippy::too_many_arguments)]
pub fn matmul_par(par: Par, m: usize, k: usize, n: usize, a: &[f32], b: &[f32], beta: f32, c: &mut [f32]) {
    sgemm_strided(par, m, k, n, 1.0, a, k, 1, b, n, 1, beta, c);
}

/// C (k×n) = Aᵀ · B with A (m×k), B (m×n), plus beta · C.
#[allow(clippy::too_many_arguments)]
pub fn matmul_at_b(par: Par, m: usize, k: usize, n: usize, a: &[f32], b: &[f32], beta: f32, c: &mut [f32]) {
    sgemm_strided(par, k, m, n, 1.0, a, 1, k, b, n, 1, beta, c);
}

/// C (m×k) = A · Bᵀ with A (m×n), B (k×n), plus beta · C.
#[allow(clippy::too_many_arguments)]
pub fn matmul_a_bt(par: Par, m: usize, n: usize, k: usize, a: &[f32], b: &[f32], beta: f32, c: &mut [f32]) {
    sgemm_strided(par, m, n, k, 1.0, a, n, 1, b, 1, n, beta, c);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(m: usize, k: usize, n: usize, a: &[f32], rsa: usize, csa: usize, b: &[f32], rsb: usize, csb: usize) -> Vec<f64> {
        let mut c = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                c[i * n + j] = (0..k).map(|p| a[i * rsa + p * csa] as f64 * b[p * rsb + j * csb] as f64).sum();
            }
        }
        c
    }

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
        matmul_at_b(Par::Seq, m, k, n, &a, &c, 0.0, &mut d);
        for p in 0..k {
            for j in 0..n {
                let s: f32 = (0..m).map(|i| a[i * k + p] * c[i * n + j]).sum();
                assert!((d[p * n + j] - s).abs() < 1e-4);
            }
        }
        // C·Bᵀ (m×k) with C (m×n), B (k×n).
        let mut e = vec![0.0; m * k];
        matmul_a_bt(Par::Seq, m, n, k, &c, &b, 0.0, &mut e);
        for i in 0..m {
            for p in 0..k {
                let s: f32 = (0..n).map(|j| c[i * n + j] * b[p * n + j]).sum();
                assert!((e[i * k + p] - s).abs() < 1e-4);
            }
        }
    }

    /// Edge tiles, several K and N blocks, all stride patterns, alpha/beta, both threadings.
    #[test]
    fn blocked_kernel_matches_naive_on_awkward_shapes() {
        for &(m, k, n) in &[(1, 1, 1), (7, 300, 33), (45, 513, 17), (130, 70, 1100), (2, 600, 1)] {
            let a: Vec<f32> = (0..m * k).map(|i| ((i * 7 % 13) as f32 - 6.0) * 0.1).collect();
            let b: Vec<f32> = (0..k * n).map(|i| ((i * 5 % 11) as f32 - 5.0) * 0.1).collect();
            for &(ta, tb) in &[(false, false), (true, false), (false, true), (true, true)] {
                let (rsa, csa) = if ta { (1, m) } else { (k, 1) };
                let (rsb, csb) = if tb { (1, k) } else { (n, 1) };
                let want = naive(m, k, n, &a, rsa, csa, &b, rsb, csb);
                for par in [Par::Seq, Par::Rayon] {
                    let c0: Vec<f32> = (0..m * n).map(|i| (i % 3) as f32).collect();
                    let mut c = c0.clone();
                    sgemm_strided(par, m, k, n, 0.5, &a, rsa, csa, &b, rsb, csb, 2.0, &mut c);
                    for i in 0..m * n {
                        let w = 0.5 * want[i] + 2.0 * c0[i] as f64;
                        assert!((c[i] as f64 - w).abs() < 1e-3 * (1.0 + w.abs()), "{m}×{k}×{n} {ta} {tb} {par:?} [{i}]: {} vs {w}", c[i]);
                    }
                    let mut c = vec![f32::NAN; m * n];
                    sgemm_strided(par, m, k, n, 1.0, &a, rsa, csa, &b, rsb, csb, 0.0, &mut c);
                    for i in 0..m * n {
                        assert!((c[i] as f64 - want[i]).abs() < 1e-3 * (1.0 + want[i].abs()), "beta 0 overwrites NaN");
                    }
                }
            }
        }
    }

    /// Every microkernel this CPU supports, not only the one selected.
    #[test]
    fn every_available_kernel_matches_naive() {
        let (m, k, n) = (29, 300, 70);
        let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.013).sin()).collect();
        let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.007).cos()).collect();
        let want = naive(m, k, n, &a, k, 1, &b, n, 1);
        let mut kernels = vec![Kernel::Portable];
        if detect_avx2() {
            kernels.push(Kernel::Avx2);
        }
        if detect_avx512() {
            kernels.push(Kernel::Avx512);
        }
        for kern in kernels {
            let mut c = vec![1.0; m * n];
            let (av, bv) = (View { data: &a, rs: k, cs: 1 }, View { data: &b, rs: n, cs: 1 });
            with_scratch(|s| gemm_rows(kern, k, n, 1.0, av, 0, m, bv, 0.5, &mut c, s));
            for i in 0..m * n {
                assert!((c[i] as f64 - want[i] - 0.5).abs() < 1e-3, "{kern:?} [{i}]");
            }
        }
    }

    #[test]
    fn row_split_is_bitwise_identical_to_sequential() {
        let (m, k, n) = (300, 200, 150);
        let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.013).sin()).collect();
        let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.007).cos()).collect();
        let mut c1 = vec![0.0; m * n];
        let mut c2 = vec![0.0; m * n];
        sgemm_strided(Par::Seq, m, k, n, 1.0, &a, k, 1, &b, n, 1, 0.0, &mut c1);
        sgemm_strided(Par::Rayon, m, k, n, 1.0, &a, k, 1, &b, n, 1, 0.0, &mut c2);
        assert_eq!(c1, c2);
    }
}
