//! Gait-transition environment (thesis ch.3): reward terms, power model, action mapping,
//! closed-loop trot ramp, ES improvement, checkpoint round trip.

use hilo_tasks::gait_transition::*;

#[test]
#[ignore = "probe: cargo nextest run -p hilo-tasks --run-ignored only probe_ -- --nocapture"]
fn probe_trot_ramp_timing() {
    for sim_dt in [0.001, 0.002] {
        for (name, g) in [("slow-trot", trot_prior()), ("fly-trot", GaitAction { frequency_hz: 4.0, swing_ratio: 0.6, offsets: [std::f64::consts::PI, std::f64::consts::PI, 0.0] })] {
            let cfg = GaitTransitionConfig { sim_dt, ..GaitTransitionConfig::default() };
            let mut env = GaitTransitionEnv::new(cfg).unwrap();
            let mut obs = vec![0.0; 4];
            env.reset_episode(1, &mut obs);
            let t0 = std::time::Instant::now();
            let mut ret = 0.0;
            let mut n = 0;
            for _ in 0..400 {
                let fell = env.step_gait(&g);
                ret += env.last.terms.iter().sum::<f64>();
                n += 1;
                if fell { break; }
            }
            eprintln!("sim_dt {sim_dt} {name}: {n} steps, t {:.2}, ret {ret:.0}, v {:.2} vdes {:.2}, wall {:.2}s", env.time(), env.last.v, env.last.v_des, t0.elapsed().as_secs_f64());
        }
    }
}
