//! Scripted (constant) CAJun actions: what jump distance the leg controller reaches without a
//! policy. `cargo run --release -p hilo-tasks --example cajun_scripted -- pronk`
use hilo_sim::Terrain;
use hilo_control::stance::StanceSolver;
use hilo_tasks::cajun::{ActionMap, CajunConfig, CajunEnv, Gait, ACT_DIM};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let gait = Gait::by_name(args.get(1).map(|s| s.as_str()).unwrap_or("pronk")).expect("gait");
    let solver = if args.iter().any(|a| a == "--qp") { StanceSolver::Qp } else { StanceSolver::ClosedForm };
    let map = ActionMap::new(gait);
    let diss: f64 = std::env::var("DISS").ok().and_then(|v| v.parse().ok()).unwrap_or(1.0);
    println!("f vx vz pr rz | jumps end | per-jump distances | air");
    for &f in &[1.5, 2.0, 2.5] {
        for &vx in &[1.0, 2.0, 3.0] {
            for &vz in &[0.0, 1.0, 2.0, 3.0] {
                for &pr in &[0.0] {
                    for &rz in &[0.05, 0.15] {
                        let cfg = CajunConfig { gait, solver, distance_schedule: vec![1.0], max_jumps: 7, joint_dissipation: diss, ..CajunConfig::for_gait(gait) };
                        let mut env = CajunEnv::new(cfg, Terrain::Flat { height: 0.0 }, 1).unwrap();
                        let mut x = [0.0; ACT_DIM];
                        x[0] = f;
                        x[2] = vx;
                        x[4] = vz;
                        x[7] = pr;
                        x[11] = rz;
                        x[14] = rz;
                        let a = map.normalize(&x);
                        let mut last_x = env.world().sensors().base_position.x;
                        let mut d = Vec::new();
                        let mut air = 0.0;
                        let mut end = None;
                        for _ in 0..2000 {
                            let before = env.jumps();
                            let o = *env.step_policy(&a);
                            let s = env.world().sensors();
                            if s.foot_contact.iter().all(|c| !c) {
                                air += 0.01;
                            }
                            if o.end.is_some() {
                                end = o.end;
                                break;
                            }
                            if env.jumps() > before {
                                d.push(s.base_position.x - last_x);
                                last_x = s.base_position.x;
                                if d.len() >= 6 {
                                    break;
                                }
                            }
                        }
                        let ds: Vec<String> = d.iter().map(|v| format!("{v:.2}")).collect();
                        println!("{f} {vx} {vz} {pr} {rz} | {} {:?} | {} | {:.2}", d.len(), end, ds.join(" "), air / d.len().max(1) as f64);
                    }
                }
            }
        }
    }
}
