//! Probe of the versatile-jumping controller alone (zero residual): landings, failures and the
//! preparation share per jump of the nominal episode. Args: `key=value` overrides of `[task]`
//! (e.g. `accel.prep_height=0.2`), `trace` to print the per-tick trace every 20 ms.

use hilo_tasks::task::{Task, TaskConfig};
use hilo_tasks::versatile_jump::eval::run_trial;
use hilo_tasks::versatile_jump::{VersatileJumpConfig, VersatileJumpTask};
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let trace = args.iter().any(|a| a == "trace");
    let sets: Vec<String> = args.iter().filter(|a| a.contains('=')).cloned().collect();
    let defaults = toml::Table::try_from(VersatileJumpConfig::default())?;
    let t = hilo_tasks::config::layered(&defaults, &VersatileJumpConfig::docs(), None, &sets)?;
    let cfg: VersatileJumpConfig = hilo_tasks::config::decode(t)?;
    let task = Arc::new(VersatileJumpTask::new(cfg)?);
    let t0 = std::time::Instant::now();
    let r = run_trial(&task, None, 1, true)?;
    println!("wall {:.2} s for {} policy steps; return {:.1}; failed {:?}; preparing {:.2}", t0.elapsed().as_secs_f64(), task.max_episode_steps(), r.ret, r.failed_at, r.preparing);
    if let Some(d) = &r.divergence {
        println!("divergence: {d}");
    }
    for l in &r.landings {
        println!("jump {} cmd {:?} -> achieved [{:.3} {:.3} {:.1}°] err {:.3}", l.jump, l.command, l.achieved[0], l.achieved[1], l.achieved[2].to_degrees(), l.error);
    }
    if trace {
        for row in r.trace.iter().step_by(if args.iter().any(|a| a == "fine") { 1 } else { 10 }) {
            println!("t {:.2} st {} prep {} z {:.3} x {:.3} y {:.3} roll {:.1} pitch {:.1} yaw {:.1} wy {:.2} c {:?}", row.time, row.stance as u8, row.preparing as u8, row.position[2], row.position[0], row.position[1], row.rpy[0].to_degrees(), row.rpy[1].to_degrees(), row.rpy[2].to_degrees(), row.pitch_rate, row.contacts.map(|c| c as u8));
        }
    }
    Ok(())
}
