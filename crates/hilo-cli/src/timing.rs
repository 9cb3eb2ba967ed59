//! A small timing harness: warm up, then median over batches (the machines are noisy; medians
//! of batch means are stable where single-call timings are not).

use std::hint::black_box;
use std::time::Instant;

/// Median time per call in microseconds of `f`, over `batches` batches sized to ~2 ms each.
pub fn median_us<F: FnMut()>(mut f: F, batches: usize) -> f64 {
    // calibrate a batch size
    let t0 = Instant::now();
    let mut n = 0usize;
    while t0.elapsed().as_secs_f64() < 0.02 {
        f();
        n += 1;
    }
    let per_batch = ((n as f64) / 10.0).ceil().max(1.0) as usize;
    let mut samples: Vec<f64> = (0..batches)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..per_batch {
                f();
            }
            black_box(());
            t.elapsed().as_secs_f64() * 1e6 / per_batch as f64
        })
        .collect();
    samples.sort_by(|a, b| a.total_cmp(b));
    samples[samples.len() / 2]
}
