//! Same-run comparison of hilo-learn's blocked gemm with `matrixmultiply::sgemm` on the MLP
//! products of the PPO benchmark (batch 24 576 forward, weight- and input-gradient shapes):
//! `cargo run --release -p hilo-learn --example bench_gemm [-- 48,256,128,64,12]`.
#![allow(unsafe_code, reason = "calls matrixmultiply::sgemm for the comparison")]

use hilo_learn::nn::gemm::{sgemm_strided, Par};
use std::time::Instant;

fn mm(m: usize, k: usize, n: usize, a: &[f32], rsa: usize, csa: usize, b: &[f32], rsb: usize, csb: usize, c: &mut [f32]) {
    // SAFETY: the shapes and strides below address only elements inside the slices.
    unsafe {
        matrixmultiply::sgemm(m, k, n, 1.0, a.as_ptr(), rsa as isize, csa as isize, b.as_ptr(), rsb as isize, csb as isize, 0.0, c.as_mut_ptr(), n as isize, 1);
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let batch = 24_576;
    // Layer widths from the first argument, e.g. `48,256,128,64,12` (default the large net).
    let arg = std::env::args().nth(1).unwrap_or_else(|| "48,512,256,128,12".into());
    let sizes: Vec<usize> = arg.split(',').map(|x| x.parse().expect("comma-separated widths")).collect();
    let sizes = &sizes[..];
    let reps = 7;
    let (mut ours, mut theirs, mut ours_seq) = (vec![], vec![], vec![]);
    let mut flops = 0.0;
    let bufs: Vec<(usize, usize, Vec<f32>, Vec<f32>, Vec<f32>)> = sizes
        .windows(2)
        .map(|w| {
            let x: Vec<f32> = (0..batch * w[0]).map(|i| ((i * 7 % 13) as f32 - 6.0) * 0.1).collect();
            let wt: Vec<f32> = (0..w[0] * w[1]).map(|i| ((i * 5 % 11) as f32 - 5.0) * 0.1).collect();
            let d: Vec<f32> = (0..batch * w[1]).map(|i| ((i * 3 % 7) as f32 - 3.0) * 0.1).collect();
            (w[0], w[1], x, wt, d)
        })
        .collect();
    for &(i, o, ..) in &bufs {
        flops += 2.0 * batch as f64 * (i * o) as f64 * 3.0;
    }
    let mut out = vec![0.0f32; batch * 512];
    let mut gw = vec![0.0f32; 512 * 512];
    for r in 0..=reps {
        let mut run = |which: u8| {
            let t = Instant::now();
            for (i, o, x, w, d) in &bufs {
                let (i, o) = (*i, *o);
                match which {
                    0 | 2 => {
                        let par = if which == 0 { Par::Rayon } else { Par::Seq };
                        sgemm_strided(par, batch, i, o, 1.0, x, i, 1, w, o, 1, 0.0, &mut out);
                        sgemm_strided(par, i, batch, o, 1.0, x, 1, i, d, o, 1, 0.0, &mut gw);
                        sgemm_strided(par, batch, o, i, 1.0, d, o, 1, w, 1, o, 0.0, &mut out);
                    }
                    _ => {
                        mm(batch, i, o, x, i, 1, w, o, 1, &mut out);
                        mm(i, batch, o, x, 1, i, d, o, 1, &mut gw);
                        mm(batch, o, i, d, o, 1, w, 1, o, &mut out);
                    }
                }
            }
            t.elapsed().as_secs_f64()
        };
        let (a, b, c) = (run(0), run(1), run(2));
        if r > 0 {
            ours.push(a);
            theirs.push(b);
            ours_seq.push(c);
        }
    }
    // Per product kind, 1 thread each, to see where time goes.
    for kind in 0..3 {
        let (mut t_ours, mut t_mm) = (vec![], vec![]);
        for _ in 0..5 {
            for which in 0..2 {
                let t = Instant::now();
                for (i, o, x, w, d) in &bufs {
                    let (i, o) = (*i, *o);
                    match (kind, which) {
                        (0, 0) => sgemm_strided(Par::Seq, batch, i, o, 1.0, x, i, 1, w, o, 1, 0.0, &mut out),
                        (1, 0) => sgemm_strided(Par::Seq, i, batch, o, 1.0, x, 1, i, d, o, 1, 0.0, &mut gw),
                        (2, 0) => sgemm_strided(Par::Seq, batch, o, i, 1.0, d, o, 1, w, 1, o, 0.0, &mut out),
                        (0, _) => mm(batch, i, o, x, i, 1, w, o, 1, &mut out),
                        (1, _) => mm(i, batch, o, x, 1, i, d, o, 1, &mut gw),
                        _ => mm(batch, o, i, d, o, 1, w, 1, o, &mut out),
                    }
                }
                if which == 0 { t_ours.push(t.elapsed().as_secs_f64()) } else { t_mm.push(t.elapsed().as_secs_f64()) }
            }
        }
        println!("  kind {} (X·W, Xᵀ·Δ, Δ·Wᵀ): hilo 1-thread {:.1} ms, matrixmultiply (its threads) {:.1} ms", kind, median(t_ours) * 1e3, median(t_mm) * 1e3);
    }
    let (a, b, c) = (median(ours), median(theirs), median(ours_seq));
    println!("fwd + weight-grad + input-grad products of {sizes:?} at batch {batch}, medians of {reps}:");
    println!("  hilo gemm (rayon)      {:.1} ms  {:.1} GFLOP/s", a * 1e3, flops / a / 1e9);
    println!("  matrixmultiply 0.3     {:.1} ms  {:.1} GFLOP/s", b * 1e3, flops / b / 1e9);
    println!("  hilo gemm (1 thread)   {:.1} ms  {:.1} GFLOP/s", c * 1e3, flops / c / 1e9);
}
