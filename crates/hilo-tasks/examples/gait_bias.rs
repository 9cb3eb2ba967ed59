//! Steady-speed tracking of the hand-tuned slow trot and fly trot when the controller uses the
//! Kalman velocity estimate (the task's default) or the simulator's true base velocity: mean
//! speed, CoT, mean s² and reward per step in the eval's 4 s window (docs/gait_transition.md).
//! `cargo run --release -p hilo-tasks --example gait_bias`
use hilo_tasks::gait_transition::eval::{hand_gaits, run_bin, Driver, EvalConfig};
use hilo_tasks::gait_transition::GaitTransitionConfig;
fn main() {
    let ec = EvalConfig::default();
    for truth in [false, true] {
        let cfg = GaitTransitionConfig { use_truth: truth, ..GaitTransitionConfig::default() };
        for (name, mut g) in hand_gaits().into_iter().skip(1).filter(|(n, _)| *n != "rapid-trot") {
            for &(v, f) in &[(0.5, 1.5), (1.5, 2.0), (2.5, 3.0)] {
                g.frequency_hz = f;
                let r = run_bin(&cfg, &ec, Driver::Fixed(g), v).unwrap();
                println!("truth {truth} {name:>10} v {v} f {f}: mean {:.3} cot {:.3} s2 {:.4} rew {:.4}", r.mean_speed, r.cot, r.speed_error, r.reward);
            }
        }
    }
}
