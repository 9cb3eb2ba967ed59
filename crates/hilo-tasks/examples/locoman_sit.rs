//! Bimanual sit-up study: scripted stance phases with chosen contacts (the rear knees included);
//! prints torso, knees, CoM, contact forces. Phases from PHASES="T,dx,dz,pitch,c;..." where c is a
//! 6-char contact mask (feet FR FL RR RL, knees RR RL), pitch nose-up negative; FRONT="dx,dz"
//! moves both front feet (world offsets) in phases whose mask lifts them.
use hilo_control::locoman::commander::{Effector, Phase, PoseScript};
use hilo_control::wbc::Mode;
use hilo_tasks::locoman::sim::{LocomanSim, LocomanSimConfig};
fn main() {
    let model = hilo_model::robots::by_name("locoman").unwrap();
    let mut sim = LocomanSim::new(&model, hilo_sim::Terrain::Flat { height: 0.0 }, LocomanSimConfig::default()).unwrap();
    for _ in 0..200 { sim.tick().unwrap(); }
    let spec = std::env::var("PHASES").unwrap_or("2,-0.1,-0.06,0,111100".into());
    let front: Vec<f64> = std::env::var("FRONT").unwrap_or("0,0.1".into()).split(',').map(|x| x.parse().unwrap()).collect();
    let mut total = 0.0;
    for ph in spec.split(';') {
        let v: Vec<&str> = ph.split(',').collect();
        let t: f64 = v[0].parse().unwrap();
        let (dx, dz, p): (f64, f64, f64) = (v[1].parse().unwrap(), v[2].parse().unwrap(), v[3].parse().unwrap());
        let c: Vec<bool> = v[4].chars().map(|ch| ch == '1').collect();
        let contacts = [c[0], c[1], c[2], c[3], c[4], c[5]];
        let mut scripts = vec![(Effector::Torso, PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ([dx, 0.0, dz], [0.0, p, 0.0])], t))];
        for l in 0..2 { if !contacts[l] { scripts.push((Effector::Foot(l), PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ([front[0], 0.0, front[1]], [0.0; 3])], t))); } }
        sim.commander.push_phase(Phase { mode: Mode::Stance, duration: t, scripts, arms: vec![], contacts, capture_home: false });
        total += t;
    }
    let fr = sim.controller.layout().frames;
    let mut data = hilo_model::Data::new(&model);
    let n = ((total + 1.0) / 0.0025) as usize;
    for k in 0..n {
        if let Err(e) = sim.tick() { println!("fail at {:.2}: {e}", sim.time()); return; }
        let t_now = sim.time(); let every = if std::env::var("FINE").is_ok() && t_now > 5.4 && t_now < 6.3 { 8 } else { 40 };
        if k % every == 0 {
            let q = sim.world.q().to_vec();
            let com = hilo_model::center_of_mass(&model, &mut data, &q);
            let kn = [fr.knees[0], fr.knees[1]].map(|f| data.o_m_f[f].trans);
            let ft = [0, 1, 2, 3].map(|l| data.o_m_f[fr.feet[l]].trans);
            let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy([q[3], q[4], q[5], q[6]]);
            let mut fz = std::collections::BTreeMap::new();
            for c in sim.world.contacts() { *fz.entry(model.collisions[c.collision].name.clone()).or_insert(0.0) += c.impulse.x / 0.0005; }
            let fzs: Vec<String> = fz.iter().map(|(k, v)| format!("{}:{:.0}", k.replace("_foot", "f").replace("_knee", "k").replace("_calf", "k"), v)).collect();
            println!("t {:5.2} torso ({:.3},{:.3}) pitch {:+.2} com x {:.3} | rear feet x {:.3} knees ({:.3},{:.3}) front ft ({:.3},{:.3}) | {} | rleg {:.2?} est dz {:.3} dx {:.3}", sim.time(), q[0], q[2], rpy.y, com.x, ft[2].x, kn[0].x, kn[0].z, ft[0].x, ft[0].z, fzs.join(" "), &q[13..16], sim.controller.q_est()[2] - q[2], sim.controller.q_est()[0] - q[0]);
        }
    }
}
