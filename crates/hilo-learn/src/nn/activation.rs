//! Activation functions, applied fused with the bias add, with derivatives from the output.

use serde::{Deserialize, Serialize};

/// exp(x) for x ≤ 0 (inputs below −87 give ≈ 0), branch-free so loops vectorise: x = n·ln 2 + r
/// with |r| ≤ ln 2 / 2, exp(r) by its degree-6 Taylor polynomial (relative error < 2e-7),
/// 2ⁿ by building the exponent bits.
#[inline(always)]
pub fn exp_nonpositive(x: f32) -> f32 {
    let x = x.clamp(-87.0, 0.0);
    // Round to nearest with the 1.5·2²³ trick: the low mantissa bits of `t` then hold n, so no
    // float-to-int conversion is needed (keeps the loop vectorised on baseline x86-64).
    let t = x * std::f32::consts::LOG2_E + 12_582_912.0;
    let n = t - 12_582_912.0;
    let r = x - n * std::f32::consts::LN_2;
    let p = 1.0 + r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    let n_bits = t.to_bits().wrapping_sub(12_582_912.0f32.to_bits());
    let scale = f32::from_bits(n_bits.wrapping_add(127) << 23);
    p * scale
}

/// An element-wise activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// ELU with α = 1 (Clevert et al. 2016), rsl_rl's default.
    Elu,
    /// Hyperbolic tangent.
    Tanh,
    /// Rectified linear unit.
    Relu,
    /// No activation (linear output).
    Identity,
}

impl Activation {
    /// y = f(z).
    #[inline(always)]
    pub fn apply(self, z: f32) -> f32 {
        match self {
            Activation::Elu => {
                let e = exp_nonpositive(z) - 1.0;
                if z > 0.0 { z } else { e }
            }
            Activation::Tanh => {
                // tanh z = sign(z)·(1 − e)/(1 + e) with e = exp(−2|z|).
                let e = exp_nonpositive(-2.0 * z.abs());
                ((1.0 - e) / (1.0 + e)).copysign(z)
            }
            Activation::Relu => z.max(0.0),
            Activation::Identity => z,
        }
    }

    /// f'(z) expressed through the output y = f(z).
    #[inline(always)]
    pub fn derivative_from_output(self, y: f32) -> f32 {
        match self {
            Activation::Elu => {
                if y > 0.0 {
                    1.0
                } else {
                    y + 1.0
                }
            }
            Activation::Tanh => 1.0 - y * y,
            Activation::Relu => {
                if y > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            Activation::Identity => 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_activations_match_std() {
        for k in -20000..=20000 {
            let z = k as f32 * 0.001;
            let elu = if z > 0.0 { z as f64 } else { (z as f64).exp_m1() };
            assert!((Activation::Elu.apply(z) as f64 - elu).abs() < 3e-7, "elu({z})");
            assert!((Activation::Tanh.apply(z) as f64 - (z as f64).tanh()).abs() < 3e-7, "tanh({z})");
        }
        for z in [-100.0f32, -88.0, -87.0, -50.0] {
            assert!((Activation::Elu.apply(z) + 1.0).abs() < 1e-7);
            assert_eq!(Activation::Tanh.apply(z), -1.0);
        }
        assert_eq!(Activation::Tanh.apply(0.0), 0.0);
        let rel = (exp_nonpositive(-10.0) as f64 / (-10.0f64).exp() - 1.0).abs();
        assert!(rel < 5e-7, "{rel}");
    }
}
