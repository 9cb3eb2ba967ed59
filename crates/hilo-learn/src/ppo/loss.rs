//! The PPO loss on one minibatch and its gradient with respect to the network outputs
//! (action means, log-std, values); the networks back-propagate from there.
//!
//! `L = L_clip + c_v · L_V − c_e · H`, with (rsl_rl):
//! - `L_clip = mean(max(−A·ρ, −A·clip(ρ, 1 − ε, 1 + ε)))`, `ρ = exp(log π(a) − log π_old(a))`;
//! - `L_V = mean(max((V − R)², (V_old + clip(V − V_old, −ε, ε) − R)²))` (or `mean((V − R)²)`);
//! - `H = mean Σⱼ (log σⱼ + ½ log 2πe)`.

/// Half of log(2π).
const HALF_LOG_2PI: f32 = 0.918_938_5;

/// Inputs of the minibatch loss; arrays are row-major with `m` rows.
#[derive(Debug)]
pub struct LossInputs<'a> {
    /// Current action means `[m, a]`.
    pub mu: &'a [f32],
    /// Current log-std `[a]`.
    pub log_std: &'a [f32],
    /// Current values `[m]`.
    pub values: &'a [f32],
    /// Actions taken `[m, a]`.
    pub actions: &'a [f32],
    /// Log-probabilities of the actions under the rollout policy `[m]`.
    pub old_logp: &'a [f32],
    /// Values at rollout time `[m]`.
    pub old_values: &'a [f32],
    /// Advantages `[m]`.
    pub advantages: &'a [f32],
    /// Return targets `[m]`.
    pub returns: &'a [f32],
}

/// Loss coefficients.
#[derive(Debug, Clone, Copy)]
pub struct LossCoefs {
    /// Ratio and value clip ε.
    pub clip: f32,
    /// Value loss coefficient c_v.
    pub value_coef: f32,
    /// Entropy coefficient c_e.
    pub entropy_coef: f32,
    /// Clip the value loss around the rollout values.
    pub clipped_value_loss: bool,
}

/// Loss terms of one minibatch.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LossTerms {
    /// Clipped surrogate loss.
    pub surrogate: f32,
    /// Value loss.
    pub value: f32,
    /// Mean entropy.
    pub entropy: f32,
    /// Fraction of samples whose ratio was clipped.
    pub clip_frac: f32,
    /// Total loss.
    pub total: f32,
}

/// Log-density of `a` under N(μ, diag(exp(s))²).
pub fn gaussian_log_prob(a: &[f32], mu: &[f32], log_std: &[f32]) -> f32 {
    let mut lp = 0.0;
    for j in 0..a.len() {
        let z = (a[j] - mu[j]) * (-log_std[j]).exp();
        lp += -0.5 * z * z - log_std[j] - HALF_LOG_2PI;
    }
    lp
}

/// Computes the loss and **overwrites** `d_mu` (`[m, a]`), `d_log_std` (`[a]`), `d_values` (`[m]`)
/// with its gradient.
pub fn ppo_loss(inp: &LossInputs<'_>, c: LossCoefs, d_mu: &mut [f32], d_log_std: &mut [f32], d_values: &mut [f32]) -> LossTerms {
    let a_dim = inp.log_std.len();
    let m = inp.values.len();
    let inv_m = 1.0 / m as f32;
    // 1/σ² per action component; on the stack for up to 64 components (allocation-free).
    let mut stack = [0.0f32; 64];
    let heap: Vec<f32>;
    let inv_var: &[f32] = if a_dim <= stack.len() {
        for (v, s) in stack.iter_mut().zip(inp.log_std) {
            *v = (-2.0 * s).exp();
        }
        &stack[..a_dim]
    } else {
        heap = inp.log_std.iter().map(|s| (-2.0 * s).exp()).collect();
        &heap
    };
    d_log_std.fill(0.0);
    let mut t = LossTerms::default();
    for i in 0..m {
        let row = i * a_dim..(i + 1) * a_dim;
        let (a, mu) = (&inp.actions[row.clone()], &inp.mu[row.clone()]);
        let logp = gaussian_log_prob(a, mu, inp.log_std);
        let ratio = (logp - inp.old_logp[i]).exp();
        let adv = inp.advantages[i];
        let clipped = ratio.clamp(1.0 - c.clip, 1.0 + c.clip);
        let (s1, s2) = (-adv * ratio, -adv * clipped);
        t.surrogate += s1.max(s2);
        if (ratio - 1.0).abs() > c.clip {
            t.clip_frac += 1.0;
        }
        // ∂/∂logp of the active branch (the clipped one has no gradient).
        let g = if s1 >= s2 { -adv * ratio * inv_m } else { 0.0 };
        let dm = &mut d_mu[row];
        for j in 0..a_dim {
            let diff = a[j] - mu[j];
            dm[j] = g * diff * inv_var[j];
            d_log_std[j] += g * (diff * diff * inv_var[j] - 1.0);
        }
        // Value loss.
        let (v, v_old, r) = (inp.values[i], inp.old_values[i], inp.returns[i]);
        let l1 = (v - r) * (v - r);
        let dv = if c.clipped_value_loss {
            let vc = v_old + (v - v_old).clamp(-c.clip, c.clip);
            let l2 = (vc - r) * (vc - r);
            t.value += l1.max(l2);
            if l1 >= l2 {
                2.0 * (v - r)
            } else if (v - v_old).abs() < c.clip {
                2.0 * (vc - r)
            } else {
                0.0
            }
        } else {
            t.value += l1;
            2.0 * (v - r)
        };
        d_values[i] = c.value_coef * dv * inv_m;
    }
    t.surrogate *= inv_m;
    t.value *= inv_m;
    t.clip_frac *= inv_m;
    t.entropy = inp.log_std.iter().map(|s| s + 0.5 + HALF_LOG_2PI).sum();
    for d in d_log_std.iter_mut() {
        *d -= c.entropy_coef;
    }
    t.total = t.surrogate + c.value_coef * t.value - c.entropy_coef * t.entropy;
    t
}

/// Mean KL(π_old ‖ π) of diagonal Gaussians with per-row means and shared log-stds (rsl_rl).
pub fn mean_kl(mu_old: &[f32], log_std_old: &[f32], mu: &[f32], log_std: &[f32]) -> f32 {
    let a = log_std.len();
    let m = mu.len() / a;
    let mut kl = 0.0f64;
    for i in 0..m {
        for j in 0..a {
            let (so, s) = (log_std_old[j].exp(), log_std[j].exp());
            let d = mu_old[i * a + j] - mu[i * a + j];
            kl += ((s / so + 1e-5).ln() + (so * so + d * d) / (2.0 * s * s) - 0.5) as f64;
        }
    }
    (kl / m as f64) as f32
}
