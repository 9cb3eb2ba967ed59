//! Hand-tuned gaits (thesis Table 3.1) on the A1 with the joints as built and undamped: the CoT
//! per speed of each gait, best of its frequency ±0.5 Hz (docs/gait_transition.md).
//! `cargo run --release -p hilo-tasks --example gait_dissipation`
use hilo_tasks::gait_transition::eval::{hand_gaits, run_bin, Driver, EvalConfig};
use hilo_tasks::gait_transition::GaitTransitionConfig;
fn main() {
    let ec = EvalConfig::default();
    for d in [1.0, 0.0] {
        let cfg = GaitTransitionConfig { joint_dissipation: d, ..GaitTransitionConfig::default() };
        for (name, g) in hand_gaits() {
            let mut line = format!("diss {d} {name:>10}:");
            for &v in &[0.3, 0.7, 1.1, 1.5, 2.1] {
                let mut best = (f64::NAN, 0.0);
                for df in [-0.5, 0.0, 0.5] {
                    let mut gg = g;
                    gg.frequency_hz = (g.frequency_hz + df).clamp(1.0, 4.0);
                    let r = run_bin(&cfg, &ec, Driver::Fixed(gg), v).unwrap();
                    if !r.fell && (best.0.is_nan() || r.cot < best.0) {
                        best = (r.cot, gg.frequency_hz);
                    }
                }
                line += &format!(" {v}:{:.2}@{}", best.0, best.1);
            }
            println!("{line}");
        }
    }
}
