//! Bimanual switcher study: stance → bimanual (the commander's stand-up), a two-gripper move,
//! → stance (sit-down); prints torso, CoM, knees, contact forces and the estimate's error every
//! 0.5 s. Environment: `SIT_HOLD=s` time sitting (default 3 s); `WALK=1` walks 3 s first;
//! `SHIFT=dx` moves the torso dx against the feet first; `BIREACH=dx,dz,dy` the grippers' move
//! (forward, up, inward; default 0.04,0.05,0) with the final errors printed; `NOSIT=1` stops
//! there; `FEET=1` prints the feet relative to the torso.
use hilo_control::locoman::commander::{Effector, PoseScript};
use hilo_control::wbc::{Mode, Side};
use hilo_tasks::locoman::sim::{LocomanSim, LocomanSimConfig};
fn main() {
    let model = hilo_model::robots::by_name("locoman").unwrap();
    let mut sim = LocomanSim::new(&model, hilo_sim::Terrain::Flat { height: 0.0 }, LocomanSimConfig::default()).unwrap();
    let hold: f64 = std::env::var("SIT_HOLD").ok().map(|v| v.parse().unwrap()).unwrap_or(3.0);
    let fr = sim.controller.layout().frames;
    let legs = sim.controller.layout().legs;
    let mut data = hilo_model::Data::new(&model);
    let mut k = 0usize;
    let mut run = |sim: &mut LocomanSim, seconds: f64| {
        let n = (seconds / 0.0025) as usize;
        for _ in 0..n {
            if let Err(e) = sim.tick() { println!("fail at {:.2}: {e}", sim.time()); std::process::exit(1); }
            k += 1;
            if k % 200 == 0 {
                let q = sim.world.q().to_vec();
                let com = hilo_model::center_of_mass(&model, &mut data, &q);
                let kn = data.o_m_f[fr.knees[0]].trans;
                let ft = data.o_m_f[fr.feet[2]].trans;
                let g = [0, 1].map(|s| data.o_m_f[fr.grippers[s]].trans);
                let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy([q[3], q[4], q[5], q[6]]);
                let mut fz = std::collections::BTreeMap::new();
                for c in sim.world.contacts() { *fz.entry(model.collisions[c.collision].name.replace("_foot", "f").replace("_knee", "k")).or_insert(0.0) += c.impulse.x / 0.0005; }
                let fzs: Vec<String> = fz.iter().filter(|(_, v)| **v > 0.5).map(|(k, v)| format!("{k}:{v:.0}")).collect();
                let est = sim.controller.q_est();
                let rl = legs[2].map(|j| (q[7 + j] * 100.0).round() / 100.0);
                if std::env::var("FEET").is_ok() {
                    let f: Vec<String> = (0..4).map(|l| { let p = data.o_m_f[fr.feet[l]].trans; format!("({:.3},{:.3})", p.x - q[0], p.y - q[1]) }).collect();
                    print!("feet {} ", f.join(""));
                }
                println!("t {:5.2} {:<22} torso ({:.3},{:.3}) pitch {:+.2} roll {:+.2} com x {:.3} | RR foot x {:.3} knee ({:.3},{:.3}) | grippers z {:.3} {:.3} | {} | RR {:?} est err ({:.3},{:.3})", sim.time(), format!("{:?}", sim.mode()), q[0], q[2], rpy.y, rpy.x, com.x, ft.x, kn.x, kn.z, g[0].z, g[1].z, fzs.join(" "), rl, est[0] - q[0], est[2] - q[2]);
            }
        }
    };
    run(&mut sim, 0.5);
    if std::env::var("WALK").is_ok() {
        sim.commander.switch_to(Mode::Locomotion).unwrap();
        sim.commander.set_walk(hilo_control::locoman::commander::WalkCommand { velocity: [0.3, 0.0, 0.0], ..Default::default() });
        run(&mut sim, 3.0);
        sim.commander.switch_to(Mode::Stance).unwrap();
        while sim.commander.switching() { run(&mut sim, 0.5); }
        run(&mut sim, 0.5);
        let q = sim.world.q().to_vec();
        let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy([q[3], q[4], q[5], q[6]]);
        let f: Vec<_> = (0..4).map(|l| { let p = sim.frame_poses(fr.feet[l]).truth.0; (p.x - q[0], p.y - q[1]) }).collect();
        println!("after walking: yaw {:.3}, feet rel torso {:.3?}", rpy.z, f);
    }
    if let Ok(v) = std::env::var("SHIFT") {
        let dx: f64 = v.parse().unwrap();
        let t = sim.time();
        sim.commander.play(Effector::Torso, PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ([dx, 0.0, 0.0], [0.0; 3])], 1.0), t);
        run(&mut sim, 1.5);
    }
    sim.commander.switch_to(Mode::Bimanual).unwrap();
    while sim.commander.switching() { run(&mut sim, 0.5); }
    run(&mut sim, 1.0);
    let t = sim.time();
    let reach: Vec<f64> = std::env::var("BIREACH").unwrap_or("0.04,0.05,0".into()).split(',').map(|x| x.parse().unwrap()).collect();
    for s in [Side::Right, Side::Left] {
        let dy = if s == Side::Right { -reach[2] } else { reach[2] };
        sim.commander.play(Effector::Gripper(s), PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ([reach[0], dy, reach[1]], [0.0, 0.0, 0.0])], 2.0), t);
    }
    run(&mut sim, hold);
    for s in [Side::Right, Side::Left] {
        let d = sim.commander.target(Effector::Gripper(s), sim.time());
        let p = sim.frame_poses(fr.grippers[s.index()]);
        println!("{s:?} gripper target {:.3?} truth {:.3?} est err {:.1} mm rot {:.3?}", d.pos.as_slice(), p.truth.0.as_slice(), (p.estimate.0 - d.pos).norm() * 1e3, hilo_model::rpy::matrix_to_rpy(&p.truth.1).as_slice());
    }
    if std::env::var("NOSIT").is_ok() { return; }
    sim.commander.switch_to(Mode::Stance).unwrap();
    while sim.commander.switching() { run(&mut sim, 0.5); }
    run(&mut sim, 1.0);
}
