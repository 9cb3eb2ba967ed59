//! Where a gait-transition checkpoint's ramp return comes from (docs/gait_transition.md):
//! - how rugged the return is around the checkpoint (8 Gaussian perturbations per σ);
//! - the return per desired-speed segment of the 15 s ramp (and the 5 s hold), next to a
//!   speed-scheduled hand-tuned gait: the eval's per-bin best hand gait (slow trot 1.5 / 2 /
//!   2.5 Hz below 1 / 1.6 / 2 m/s, fly trot 3 Hz above), switched as v̄ crosses the thresholds.
//!
//! `cargo run --release -p hilo-tasks --example gait_probe -- checkpoints/gait_transition`
use hilo_learn::rng::Rng;
use hilo_tasks::gait_transition::{run_episode, GaitAction, GaitTransitionEnv, GaitTransitionTask};
use hilo_tasks::run::{load_policy, Policy};
use std::f64::consts::PI;

/// Segments of 0.2 m/s of v̄ on the ramp, then the hold.
const SEGMENTS: usize = 14;

fn schedule(v: f64) -> GaitAction {
    let (f, s) = if v < 1.0 { (1.5, 0.5) } else if v < 1.6 { (2.0, 0.5) } else if v < 2.0 { (2.5, 0.5) } else { (3.0, 0.6) };
    GaitAction { frequency_hz: f, swing_ratio: s, offsets: [PI, PI, 0.0] }
}

fn segment(e: &GaitTransitionEnv) -> usize {
    if e.time() > e.cfg().profile.ramp_seconds + 1e-9 { SEGMENTS - 1 } else { ((e.last().v_des / 0.2) as usize).min(SEGMENTS - 2) }
}

fn main() {
    let dir = std::env::args().nth(1).unwrap_or("checkpoints/gait_transition".into());
    let p = load_policy::<GaitTransitionTask>(std::path::Path::new(&dir)).unwrap_or_else(|e| panic!("{e}"));
    let Policy::Es { shape, params, norm } = &p.policy else { panic!("{dir}: not an ES checkpoint") };
    let mut env = GaitTransitionEnv::new(p.config.task.clone()).expect("checkpoint env");
    let mut seg_l = [0.0f64; SEGMENTS];
    let s = run_episode(&mut env, &p.policy, 7, |e, _| {
        seg_l[segment(e)] += e.last().terms.iter().sum::<f64>();
    })
    .expect("episode");
    println!("checkpoint ramp return {:.1} (alive {:.1}, speed {:.1}, energy {:.1})", s.ret, s.terms[0], s.terms[1], s.terms[2]);
    let mut rng = Rng::new(3);
    for sigma in [0.001f32, 0.003, 0.01] {
        let r: Vec<f64> = (0..8)
            .map(|_| {
                let q: Vec<f32> = params.iter().map(|x| x + sigma * rng.normal() as f32).collect();
                let perturbed = Policy::Es { shape: shape.clone(), params: q, norm: norm.clone() };
                run_episode(&mut env, &perturbed, 7, |_, _| {}).expect("episode").ret
            })
            .collect();
        let m = r.iter().sum::<f64>() / 8.0;
        let sd = (r.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 7.0).sqrt();
        println!("perturbation σ {sigma}: return mean {m:.1} sd {sd:.1}");
    }
    env.reset_episode(7).expect("reset");
    let (mut seg_s, mut total, mut fell) = ([0.0f64; SEGMENTS], 0.0, false);
    for _ in 0..env.cfg().episode_steps {
        let g = schedule(env.state().desired_speed(env.cfg(), env.time()));
        fell = env.step_gait(&g);
        let r: f64 = env.last().terms.iter().sum();
        seg_s[segment(&env)] += r;
        total += r;
        if fell {
            break;
        }
    }
    println!("scheduled hand gait ramp return {total:.1}{}", if fell { " (fell)" } else { "" });
    println!("segment (v̄ m/s)  checkpoint  schedule  difference");
    for k in 0..SEGMENTS {
        let name = if k == SEGMENTS - 1 { "hold 2.5".to_string() } else { format!("{:.1}-{:.1}", k as f64 * 0.2, k as f64 * 0.2 + 0.2) };
        println!("{name:>9} {:>16.1} {:>9.1} {:>+11.1}", seg_l[k], seg_s[k], seg_l[k] - seg_s[k]);
    }
}
