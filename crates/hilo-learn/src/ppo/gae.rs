//! Generalised advantage estimation (Schulman et al. 2016) with rsl_rl's conventions.
//!
//! With `done_t = terminated_t || truncated_t` and rewards of time-outs already bootstrapped
//! (`r_t += γ V(s_T)`), going backwards over t:
//! `δ_t = r_t + γ (1 − done_t) V_{t+1} − V_t`, `A_t = δ_t + γ λ (1 − done_t) A_{t+1}`,
//! `R_t = A_t + V_t`, where `V_T` is the value of the observation after the last step.

/// Computes advantages and returns in place. All step arrays are `[T, N]` (step-major);
/// `last_values` is `[N]`.
pub fn compute_gae(
    rewards: &[f32],
    values: &[f32],
    dones: &[bool],
    last_values: &[f32],
    gamma: f32,
    lambda: f32,
    advantages: &mut [f32],
    returns: &mut [f32],
) {
    let n = last_values.len();
    assert!(n > 0 && rewards.len().is_multiple_of(n), "rewards: [T, N]");
    let t_len = rewards.len() / n;
    for a in [values.len(), dones.len(), advantages.len(), returns.len()] {
        assert_eq!(a, t_len * n, "GAE arrays must all be [T, N]");
    }
    for i in 0..n {
        let mut adv = 0.0f32;
        for t in (0..t_len).rev() {
            let k = t * n + i;
            let next_value = if t + 1 == t_len { last_values[i] } else { values[k + n] };
            let not_done = if dones[k] { 0.0 } else { 1.0 };
            let delta = rewards[k] + not_done * gamma * next_value - values[k];
            adv = delta + not_done * gamma * lambda * adv;
            advantages[k] = adv;
            returns[k] = adv + values[k];
        }
    }
}
