//! CMA-ES (Hansen, "The CMA Evolution Strategy: A Tutorial", 2016) with ask/tell, minimising.
//!
//! Full covariance for small problems; separable (diagonal) covariance with the faster
//! learning rates of Ros & Hansen (2008) for large ones. Optional mirrored (antithetic)
//! sampling: candidates come in pairs m ± σy.

use super::ars::EsStats;
use super::objective::{evaluate_population, Objective};
use crate::checkpoint::{take_f64, Tensor, TensorMap};
use crate::rng::Rng;
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::{Deserialize, Serialize};

/// Covariance model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Covariance {
    /// Full covariance (O(n²) memory, eigendecomposition every generation).
    Full,
    /// Diagonal covariance (sep-CMA-ES).
    Separable,
    /// Full up to `full_max_dim` parameters, separable above.
    Auto,
}

/// CMA-ES configuration. Defaults follow the thesis ch.3 run where it states them (σ0 0.03,
/// popsize 32); the remaining constants are the tutorial's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CmaesConfig {
    /// Initial step size σ0.
    pub sigma0: f64,
    /// Population size λ (0: 4 + ⌊3 ln n⌋).
    pub popsize: usize,
    /// Covariance model.
    pub covariance: Covariance,
    /// Largest dimension for which `Auto` uses a full covariance.
    pub full_max_dim: usize,
    /// Sample mirrored pairs m ± σy (λ rounded up to even).
    pub mirrored: bool,
    /// Seed.
    pub seed: u64,
}

impl Default for CmaesConfig {
    fn default() -> Self {
        CmaesConfig { sigma0: 0.03, popsize: 32, covariance: Covariance::Auto, full_max_dim: 200, mirrored: false, seed: 1000 }
    }
}

/// CMA-ES state.
#[derive(Debug, Clone)]
pub struct Cmaes {
    /// Configuration.
    pub cfg: CmaesConfig,
    /// Distribution mean.
    pub mean: DVector<f64>,
    /// Step size.
    pub sigma: f64,
    full: bool,
    lambda: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    /// Full covariance C (full mode) — B D² Bᵀ.
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    /// Standard deviations along the eigenvectors (full) or axes (separable).
    d: DVector<f64>,
    /// Diagonal of C (separable mode).
    c_diag: DVector<f64>,
    generation: u64,
    rng: Rng,
    ys: Vec<DVector<f64>>,
    xs: Vec<Vec<f64>>,
    /// Best point seen and its value.
    pub best: (Vec<f64>, f64),
}

impl Cmaes {
    /// CMA-ES around `x0`.
    pub fn new(cfg: CmaesConfig, x0: &[f64]) -> Self {
        let n = x0.len();
        assert!(n > 0, "CMA-ES needs at least one dimension");
        let nf = n as f64;
        let mut lambda = if cfg.popsize == 0 { 4 + (3.0 * nf.ln()).floor() as usize } else { cfg.popsize };
        if cfg.mirrored && lambda % 2 == 1 {
            lambda += 1;
        }
        let mu = lambda / 2;
        let raw: Vec<f64> = (0..mu).map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - ((i + 1) as f64).ln()).collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let mut c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let mut c_mu = (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let full = match cfg.covariance {
            Covariance::Full => true,
            Covariance::Separable => false,
            Covariance::Auto => n <= cfg.full_max_dim,
        };
        if !full {
            // Ros & Hansen 2008: diagonal learning rates (n + 2) / 3 times larger.
            c_1 = (c_1 * (nf + 2.0) / 3.0).min(1.0);
            c_mu = (c_mu * (nf + 2.0) / 3.0).min(1.0 - c_1);
        }
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Cmaes {
            mean: DVector::from_column_slice(x0),
            sigma: cfg.sigma0,
            full,
            lambda,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            c: if full { DMatrix::identity(n, n) } else { DMatrix::zeros(0, 0) },
            b: if full { DMatrix::identity(n, n) } else { DMatrix::zeros(0, 0) },
            d: DVector::from_element(n, 1.0),
            c_diag: DVector::from_element(n, 1.0),
            generation: 0,
            rng: Rng::new(cfg.seed),
            ys: Vec::new(),
            xs: Vec::new(),
            best: (x0.to_vec(), f64::INFINITY),
            cfg,
        }
    }

    /// Population size λ.
    pub fn popsize(&self) -> usize {
        self.lambda
    }

    /// Whether the full covariance model is in use.
    pub fn is_full(&self) -> bool {
        self.full
    }

    /// Samples λ candidates.
    pub fn ask(&mut self) -> &[Vec<f64>] {
        let n = self.mean.len();
        self.ys.clear();
        self.xs.clear();
        let mut k = 0;
        while k < self.lambda {
            let z = DVector::from_fn(n, |_, _| self.rng.normal());
            let y = if self.full { &self.b * z.component_mul(&self.d) } else { z.component_mul(&self.d) };
            let signs: &[f64] = if self.cfg.mirrored { &[1.0, -1.0] } else { &[1.0] };
            for &s in signs {
                let yk = &y * s;
                let x = &self.mean + &yk * self.sigma;
                self.ys.push(yk);
                self.xs.push(x.iter().copied().collect());
                k += 1;
            }
        }
        &self.xs
    }

    /// Updates the distribution from the values (lower is better) of the last `ask`.
    pub fn tell(&mut self, fitness: &[f64]) {
        assert_eq!(fitness.len(), self.lambda, "one value per candidate");
        let n = self.mean.len();
        let nf = n as f64;
        let mut order: Vec<usize> = (0..self.lambda).collect();
        order.sort_by(|&a, &b| fitness[a].total_cmp(&fitness[b]));
        if fitness[order[0]] < self.best.1 {
            self.best = (self.xs[order[0]].clone(), fitness[order[0]]);
        }
        let mut y_w = DVector::zeros(n);
        for (w, &i) in self.weights.iter().zip(&order) {
            y_w += &self.ys[i] * *w;
        }
        self.mean += &y_w * self.sigma;
        // C^{-1/2} y_w.
        let c_inv_sqrt_yw = if self.full {
            let t = self.b.transpose() * &y_w;
            &self.b * t.component_div(&self.d)
        } else {
            y_w.component_div(&self.d)
        };
        let cs = self.c_sigma;
        self.p_sigma = &self.p_sigma * (1.0 - cs) + c_inv_sqrt_yw * (cs * (2.0 - cs) * self.mu_eff).sqrt();
        let ps_norm = self.p_sigma.norm();
        self.generation += 1;
        let h_sigma = ps_norm / (1.0 - (1.0 - cs).powi(2 * self.generation as i32)).sqrt()
            < (1.4 + 2.0 / (nf + 1.0)) * self.chi_n;
        let hs = if h_sigma { 1.0 } else { 0.0 };
        let cc = self.c_c;
        self.p_c = &self.p_c * (1.0 - cc) + &y_w * (hs * (cc * (2.0 - cc) * self.mu_eff).sqrt());
        let delta_h = (1.0 - hs) * cc * (2.0 - cc);
        let (c1, cmu) = (self.c_1, self.c_mu);
        if self.full {
            let mut rank_mu = DMatrix::zeros(n, n);
            for (w, &i) in self.weights.iter().zip(&order) {
                rank_mu.ger(*w, &self.ys[i], &self.ys[i], 1.0);
            }
            let pc = &self.p_c;
            self.c = &self.c * (1.0 - c1 - cmu) + (pc * pc.transpose() + &self.c * delta_h) * c1 + rank_mu * cmu;
            // Keep symmetric, then decompose.
            self.c = (&self.c + self.c.transpose()) * 0.5;
            let eig = SymmetricEigen::new(self.c.clone());
            self.b = eig.eigenvectors;
            self.d = eig.eigenvalues.map(|e| e.max(1e-20).sqrt());
        } else {
            for j in 0..n {
                let rank_mu: f64 = self.weights.iter().zip(&order).map(|(w, &i)| w * self.ys[i][j] * self.ys[i][j]).sum();
                let cj = self.c_diag[j];
                self.c_diag[j] = cj * (1.0 - c1 - cmu) + c1 * (self.p_c[j] * self.p_c[j] + delta_h * cj) + cmu * rank_mu;
            }
            self.d = self.c_diag.map(|c| c.max(1e-20).sqrt());
        }
        self.sigma *= ((cs / self.d_sigma) * (ps_norm / self.chi_n - 1.0)).exp();
    }

    /// Generations told so far.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The evolving state (mean, step size, paths, covariance, RNG, best point) as tensors under
    /// `prefix`, for checkpoints; the constants are rebuilt from the config on load.
    pub fn to_tensors(&self, prefix: &str, out: &mut TensorMap) {
        let v = |x: &DVector<f64>| Tensor::f64(vec![x.len()], x.as_slice().to_vec());
        let m = |x: &DMatrix<f64>| Tensor::f64(vec![x.nrows(), x.ncols()], x.as_slice().to_vec());
        out.insert(format!("{prefix}mean"), v(&self.mean));
        out.insert(format!("{prefix}p_sigma"), v(&self.p_sigma));
        out.insert(format!("{prefix}p_c"), v(&self.p_c));
        out.insert(format!("{prefix}d"), v(&self.d));
        out.insert(format!("{prefix}c_diag"), v(&self.c_diag));
        out.insert(format!("{prefix}c"), m(&self.c));
        out.insert(format!("{prefix}b"), m(&self.b));
        out.insert(format!("{prefix}best"), Tensor::f64(vec![self.best.0.len() + 1], self.best.0.iter().copied().chain([self.best.1]).collect()));
        let rng: Vec<f64> = self.rng.state().iter().flat_map(|w| [(w >> 32) as f64, (w & 0xffff_ffff) as f64]).collect();
        out.insert(format!("{prefix}scalars"), Tensor::f64(vec![2], vec![self.sigma, self.generation as f64]));
        out.insert(format!("{prefix}rng"), Tensor::f64(vec![8], rng));
    }

    /// Restores what [`Cmaes::to_tensors`] wrote into a CMA-ES made with the same config and
    /// dimension.
    pub fn load_tensors(&mut self, prefix: &str, t: &TensorMap) -> crate::Result<()> {
        let n = self.mean.len();
        let get = |name: &str, len: usize| take_f64(t, &format!("{prefix}{name}"), len);
        self.mean = DVector::from_vec(get("mean", n)?);
        self.p_sigma = DVector::from_vec(get("p_sigma", n)?);
        self.p_c = DVector::from_vec(get("p_c", n)?);
        self.d = DVector::from_vec(get("d", n)?);
        self.c_diag = DVector::from_vec(get("c_diag", n)?);
        let (rows, cols) = (self.c.nrows(), self.c.ncols());
        self.c = DMatrix::from_vec(rows, cols, get("c", rows * cols)?);
        self.b = DMatrix::from_vec(rows, cols, get("b", rows * cols)?);
        let best = get("best", n + 1)?;
        self.best = (best[..n].to_vec(), best[n]);
        let sc = get("scalars", 2)?;
        self.sigma = sc[0];
        self.generation = sc[1] as u64;
        let r = get("rng", 8)?;
        self.rng = Rng::from_state(std::array::from_fn(|k| ((r[2 * k] as u64) << 32) | r[2 * k + 1] as u64));
        Ok(())
    }

    /// One generation maximising the return of `obj` (population evaluated in parallel).
    pub fn step_policy<O: Objective>(&mut self, obj: &O) -> EsStats {
        let generation = self.generation;
        let seed = self.cfg.seed;
        let cands: Vec<Vec<f32>> = self.ask().iter().map(|x| x.iter().map(|&v| v as f32).collect()).collect();
        // Every candidate of a generation sees the same episodes (common random numbers).
        let seeds = vec![seed.wrapping_mul(100).wrapping_add(generation); cands.len()];
        let evals = evaluate_population(obj, &cands, &seeds, None);
        let f: Vec<f64> = evals.iter().map(|e| -e.ret).collect();
        self.tell(&f);
        EsStats {
            mean_return: -f.iter().sum::<f64>() / f.len() as f64,
            max_return: -f.iter().cloned().fold(f64::INFINITY, f64::min),
            steps: evals.iter().map(|e| e.steps).sum(),
        }
    }
}
