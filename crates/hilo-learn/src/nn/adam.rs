//! Adam (Kingma & Ba 2015) over a flat parameter vector, with global gradient-norm clipping.

/// Adam moments and step count for one flat parameter vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Adam {
    /// First moment, same length as the parameters.
    pub m: Vec<f32>,
    /// Second moment, same length as the parameters.
    pub v: Vec<f32>,
    /// Steps taken.
    pub t: u64,
    /// First-moment decay.
    pub beta1: f32,
    /// Second-moment decay.
    pub beta2: f32,
    /// Denominator offset.
    pub eps: f32,
}

impl Adam {
    /// Zeroed moments for `n` parameters with PyTorch's defaults (0.9, 0.999, 1e-8).
    pub fn new(n: usize) -> Self {
        Adam { m: vec![0.0; n], v: vec![0.0; n], t: 0, beta1: 0.9, beta2: 0.999, eps: 1e-8 }
    }

    /// One update `params -= lr · m̂ / (sqrt(v̂) + eps)`.
    pub fn step(&mut self, params: &mut [f32], grad: &[f32], lr: f32) {
        assert_eq!(params.len(), self.m.len(), "Adam: parameter count");
        assert_eq!(grad.len(), self.m.len(), "Adam: gradient length");
        self.t += 1;
        let bc1 = 1.0 - self.beta1.powi(self.t as i32);
        let bc2 = 1.0 - self.beta2.powi(self.t as i32);
        let step = lr / bc1;
        let inv_bc2_sqrt = 1.0 / bc2.sqrt();
        let (b1, b2, eps) = (self.beta1, self.beta2, self.eps);
        for ((p, g), (m, v)) in params.iter_mut().zip(grad).zip(self.m.iter_mut().zip(self.v.iter_mut())) {
            *m = b1 * *m + (1.0 - b1) * g;
            *v = b2 * *v + (1.0 - b2) * g * g;
            *p -= step * *m / (v.sqrt() * inv_bc2_sqrt + eps);
        }
    }
}

/// Euclidean norm of several gradient slices taken together (accumulated in f64).
pub fn global_norm(grads: &[&[f32]]) -> f32 {
    grads.iter().flat_map(|g| g.iter()).map(|&x| (x as f64) * (x as f64)).sum::<f64>().sqrt() as f32
}

/// Scales all gradients so their joint norm is at most `max_norm`; returns the norm before.
pub fn clip_global_norm<G: AsRef<[f32]> + AsMut<[f32]>>(grads: &mut [G], max_norm: f32) -> f32 {
    // No intermediate Vec of slices: this runs in every gradient step (allocation-free); the
    // blocks are slices or owned vectors alike.
    let norm = grads.iter().flat_map(|g| g.as_ref().iter()).map(|&x| (x as f64) * (x as f64)).sum::<f64>().sqrt() as f32;
    if norm > max_norm && norm.is_finite() {
        let s = max_norm / (norm + 1e-6);
        for g in grads.iter_mut() {
            g.as_mut().iter_mut().for_each(|x| *x *= s);
        }
    }
    norm
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adam_minimises_quadratic_and_first_step_is_lr() {
        let mut p = vec![3.0f32, -2.0];
        let mut opt = Adam::new(2);
        let g = vec![2.0 * p[0], 2.0 * p[1]];
        opt.step(&mut p, &g, 0.1);
        // First Adam step moves each coordinate by lr against the gradient sign.
        assert!((p[0] - 2.9).abs() < 1e-5 && (p[1] + 1.9).abs() < 1e-5);
        for _ in 0..2000 {
            let g = vec![2.0 * p[0], 2.0 * p[1]];
            opt.step(&mut p, &g, 0.05);
        }
        assert!(p[0].abs() < 1e-2 && p[1].abs() < 1e-2, "{p:?}");
    }

    #[test]
    fn clipping_scales_to_max_norm() {
        let mut a = vec![3.0f32];
        let mut b = vec![4.0f32];
        let n = clip_global_norm(&mut [&mut a, &mut b], 1.0);
        assert!((n - 5.0).abs() < 1e-6);
        assert!((global_norm(&[&a, &b]) - 1.0).abs() < 1e-5);
    }
}
