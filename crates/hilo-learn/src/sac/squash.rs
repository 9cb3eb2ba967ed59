//! The tanh-squashed diagonal Gaussian of SAC's actor, row by row, with its explicit backward.
//!
//! The actor MLP outputs a head `[μ (act_dim), ℓ (act_dim)]` per row. The log standard
//! deviation is `log σ = LOG_STD_MIN + ½ (LOG_STD_MAX − LOG_STD_MIN)(tanh ℓ + 1)` (CleanRL's
//! smooth bound, differentiable everywhere). With noise ε ~ N(0, I) (reparameterisation)
//! `u = μ + σ ε`, `a = tanh u` and (Haarnoja et al. 2018a, appendix C)
//!
//! `log π(a|o) = Σⱼ [−½ εⱼ² − log σⱼ − ½ log 2π − log(1 − tanh² uⱼ)]`,
//!
//! where `log(1 − tanh² u) = 2 (log 2 − u − softplus(−2u))` is computed in that form, exact and
//! finite for every u (the naive form is −∞ once tanh u rounds to ±1, near |u| ≈ 9 in f32).

/// Lower bound of log σ.
pub const LOG_STD_MIN: f32 = -5.0;
/// Upper bound of log σ.
pub const LOG_STD_MAX: f32 = 2.0;

const HALF_LOG_2PI: f32 = 0.918_938_5;

/// `softplus(x) = log(1 + eˣ)` without overflow.
#[inline]
pub fn softplus(x: f32) -> f32 {
    x.max(0.0) + (-x.abs()).exp().ln_1p()
}

/// `log(1 − tanh² u)`, computed stably as `2 (log 2 − u − softplus(−2u))`.
#[inline]
pub fn log_one_minus_tanh_sq(u: f32) -> f32 {
    2.0 * (std::f32::consts::LN_2 - u - softplus(-2.0 * u))
}

/// log σ from the raw head output ℓ (see the module docs).
#[inline]
pub fn log_std_from_raw(raw: f32) -> f32 {
    LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (raw.tanh() + 1.0)
}

/// Samples one row: from `head` (`[μ, ℓ]`, 2·act_dim) and `eps` (act_dim) writes the squashed
/// action `action` (act_dim) and returns log π(a|o).
pub fn sample_row(head: &[f32], eps: &[f32], action: &mut [f32]) -> f32 {
    let ad = action.len();
    let (mu, raw) = head[..2 * ad].split_at(ad);
    let mut logp = 0.0;
    for j in 0..ad {
        let log_std = log_std_from_raw(raw[j]);
        let u = mu[j] + log_std.exp() * eps[j];
        action[j] = u.tanh();
        logp += -0.5 * eps[j] * eps[j] - log_std - HALF_LOG_2PI - log_one_minus_tanh_sq(u);
    }
    logp
}

/// Backward of [`sample_row`] for fixed ε: given `d_action` = ∂L/∂a (act_dim) and `d_logp` =
/// ∂L/∂log π, **overwrites** `d_head` (2·act_dim) with ∂L/∂[μ, ℓ].
///
/// With `u = μ + σ ε`: ∂a/∂u = 1 − a², ∂log π/∂u = 2 tanh u, ∂u/∂log σ = σ ε, ∂log π/∂log σ
/// = −1 (explicitly), ∂log σ/∂ℓ = ½ (LOG_STD_MAX − LOG_STD_MIN)(1 − tanh² ℓ).
pub fn backward_row(head: &[f32], eps: &[f32], d_action: &[f32], d_logp: f32, d_head: &mut [f32]) {
    let ad = d_action.len();
    let (mu, raw) = head[..2 * ad].split_at(ad);
    let (d_mu, d_raw) = d_head[..2 * ad].split_at_mut(ad);
    for j in 0..ad {
        let t = raw[j].tanh();
        let log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (t + 1.0);
        let std = log_std.exp();
        let u = mu[j] + std * eps[j];
        let a = u.tanh();
        let d_u = d_action[j] * (1.0 - a * a) + d_logp * 2.0 * a;
        d_mu[j] = d_u;
        let d_log_std = d_u * std * eps[j] - d_logp;
        d_raw[j] = d_log_std * 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (1.0 - t * t);
    }
}

/// The deterministic (evaluation) action of one row: `tanh μ`.
pub fn mean_action_row(head: &[f32], action: &mut [f32]) {
    for (a, &m) in action.iter_mut().zip(head) {
        *a = m.tanh();
    }
}
