//! Running mean and variance per dimension (Welford; batches merged with Chan et al. 1979).

use crate::checkpoint::{Tensor, TensorMap};
use crate::error::Result;

/// Running per-dimension mean and (population) variance, accumulated in f64.
#[derive(Debug, Clone, PartialEq)]
pub struct RunningMeanStd {
    /// Mean per dimension.
    pub mean: Vec<f64>,
    /// Sum of squared deviations per dimension (variance × count).
    pub m2: Vec<f64>,
    /// Number of samples seen.
    pub count: f64,
}

impl RunningMeanStd {
    /// Empty statistics of dimension `dim` (mean 0, variance 1 until data arrives).
    pub fn new(dim: usize) -> Self {
        RunningMeanStd { mean: vec![0.0; dim], m2: vec![0.0; dim], count: 0.0 }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Variance per dimension (1 when fewer than 2 samples were seen).
    pub fn var(&self, k: usize) -> f64 {
        if self.count < 2.0 { 1.0 } else { self.m2[k] / self.count }
    }

    /// Adds one sample (Welford; no allocation).
    pub fn push(&mut self, x: &[f32]) {
        assert_eq!(x.len(), self.dim(), "sample width");
        self.count += 1.0;
        for k in 0..x.len() {
            let delta = x[k] as f64 - self.mean[k];
            self.mean[k] += delta / self.count;
            self.m2[k] += delta * (x[k] as f64 - self.mean[k]);
        }
    }

    /// Adds the rows of `batch` (`[n, dim]`, row-major), computing batch moments first.
    pub fn update(&mut self, batch: &[f32]) {
        let d = self.dim();
        assert_eq!(batch.len() % d, 0, "batch length must be a multiple of dim {d}");
        let n = batch.len() / d;
        if n == 0 {
            return;
        }
        let mut other = RunningMeanStd::new(d);
        other.count = n as f64;
        for row in batch.chunks_exact(d) {
            for k in 0..d {
                other.mean[k] += row[k] as f64;
            }
        }
        for k in 0..d {
            other.mean[k] /= n as f64;
        }
        for row in batch.chunks_exact(d) {
            for k in 0..d {
                let e = row[k] as f64 - other.mean[k];
                other.m2[k] += e * e;
            }
        }
        self.merge(&other);
    }

    /// Merges statistics from another accumulator (parallel workers).
    pub fn merge(&mut self, other: &RunningMeanStd) {
        assert_eq!(self.dim(), other.dim(), "merging statistics of different dimension");
        if other.count == 0.0 {
            return;
        }
        let n = self.count + other.count;
        for k in 0..self.dim() {
            let delta = other.mean[k] - self.mean[k];
            self.mean[k] += delta * other.count / n;
            self.m2[k] += other.m2[k] + delta * delta * self.count * other.count / n;
        }
        self.count = n;
    }

    /// Normalises `x` in place: (x − mean) / sqrt(var + eps), clipped to ±`clip`.
    pub fn normalize(&self, x: &mut [f32], clip: f32, eps: f64) {
        let d = self.dim();
        let inv: Vec<f32> = (0..d).map(|k| (1.0 / (self.var(k) + eps).sqrt()) as f32).collect();
        let mean: Vec<f32> = self.mean.iter().map(|&m| m as f32).collect();
        for row in x.chunks_exact_mut(d) {
            for k in 0..d {
                row[k] = ((row[k] - mean[k]) * inv[k]).clamp(-clip, clip);
            }
        }
    }

    /// Writes the statistics as tensors `<prefix>.mean`, `<prefix>.m2`, `<prefix>.count`.
    pub fn to_tensors(&self, prefix: &str, out: &mut TensorMap) {
        out.insert(format!("{prefix}.mean"), Tensor::f64(vec![self.dim()], self.mean.clone()));
        out.insert(format!("{prefix}.m2"), Tensor::f64(vec![self.dim()], self.m2.clone()));
        out.insert(format!("{prefix}.count"), Tensor::f64(vec![1], vec![self.count]));
    }

    /// Reads statistics written by [`RunningMeanStd::to_tensors`].
    pub fn load_tensors(&mut self, prefix: &str, t: &TensorMap) -> Result<()> {
        let get = |name: &str, len: usize| crate::checkpoint::take_f64(t, &format!("{prefix}.{name}"), len);
        self.mean = get("mean", self.dim())?;
        self.m2 = get("m2", self.dim())?;
        self.count = get("count", 1)?[0];
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn two_pass(data: &[f32], d: usize) -> (Vec<f64>, Vec<f64>) {
        let n = (data.len() / d) as f64;
        let mut mean = vec![0.0; d];
        for r in data.chunks(d) {
            for k in 0..d {
                mean[k] += r[k] as f64 / n;
            }
        }
        let mut var = vec![0.0; d];
        for r in data.chunks(d) {
            for k in 0..d {
                var[k] += (r[k] as f64 - mean[k]).powi(2) / n;
            }
        }
        (mean, var)
    }

    #[test]
    fn update_and_merge_match_two_pass() {
        let d = 3;
        let mut rng = Rng::new(1);
        let data: Vec<f32> =
            (0..300 * d).map(|i| (rng.normal() * (1.0 + (i % d) as f64) + 5.0 * (i % d) as f64) as f32).collect();
        let (mean, var) = two_pass(&data, d);
        // Sequential updates with uneven batches.
        let mut a = RunningMeanStd::new(d);
        a.update(&data[..7 * d]);
        a.update(&data[7 * d..150 * d]);
        for r in data[150 * d..].chunks(d) {
            a.push(r);
        }
        // Two workers merged.
        let mut w1 = RunningMeanStd::new(d);
        w1.update(&data[..100 * d]);
        let mut w2 = RunningMeanStd::new(d);
        w2.update(&data[100 * d..]);
        w1.merge(&w2);
        for s in [&a, &w1] {
            assert_eq!(s.count, 300.0);
            for k in 0..d {
                assert!((s.mean[k] - mean[k]).abs() < 1e-9, "mean {} vs {}", s.mean[k], mean[k]);
                assert!((s.var(k) - var[k]).abs() < 1e-9, "var {} vs {}", s.var(k), var[k]);
            }
        }
        let mut x = data[..d].to_vec();
        a.normalize(&mut x, 100.0, 0.0);
        for k in 0..d {
            let want = (data[k] as f64 - mean[k]) / var[k].sqrt();
            assert!((x[k] as f64 - want).abs() < 1e-4);
        }
    }
}
