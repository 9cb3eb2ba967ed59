//! The hilo side of `tools/mujoco_compare.py`: runs the cross-check scenarios on the Go1 and
//! prints one JSON object (drop from 0.4 m, stand 5 s under PD, open-loop torques in the air,
//! and the rough ground of the `trot_rough` bench scenario as a MuJoCo height field).
//! `cargo run --release -p hilo-sim --example mujoco_scenarios -- [dt]`
use hilo_sim::{MotorCommand, SimConfig, Terrain, World};
use serde_json::json;

const KP: f64 = 100.0;
const KD: f64 = 2.0;

fn pd_run(dt: f64, z0: f64, seconds: f64) -> serde_json::Value {
    let model = hilo_model::robots::go1();
    let mut w = World::new(model.clone(), Terrain::default(), SimConfig { dt, ..Default::default() }).unwrap();
    w.set_command(&MotorCommand::pd(&model.default_joint_pos, KP, KD)).unwrap();
    w.reset_standing(z0).unwrap();
    let every = (0.01 / dt).round() as usize;
    let (mut t, mut z) = (vec![], vec![]);
    let n = (seconds / dt).round() as usize;
    for k in 0..n {
        w.step().unwrap();
        if (k + 1) % every == 0 {
            t.push(w.time());
            z.push(w.q()[2]);
        }
    }
    let s = w.sensors();
    json!({ "t": t, "z": z, "final_z": s.base_position.z, "final_q": w.q(), "tau": s.joint_torque,
            "foot_fz": s.foot_force.iter().map(|f| f.z).collect::<Vec<_>>() })
}

fn open_loop(dt: f64, seconds: f64) -> serde_json::Value {
    let model = hilo_model::robots::go1();
    let nj = model.nj();
    let mut w = World::new(model.clone(), Terrain::default(), SimConfig { dt, ..Default::default() }).unwrap();
    w.reset_standing(2.0).unwrap();
    let every = (0.01 / dt).round() as usize;
    let (mut t, mut q) = (vec![], vec![]);
    let mut tau = vec![0.0; nj];
    for k in 0..(seconds / dt).round() as usize {
        let time = k as f64 * dt;
        for (j, x) in tau.iter_mut().enumerate() {
            *x = 2.0 * (std::f64::consts::TAU * 3.0 * time + j as f64).sin();
        }
        w.set_command(&MotorCommand::torque(&tau)).unwrap();
        w.step().unwrap();
        if (k + 1) % every == 0 {
            t.push(w.time());
            q.push(w.q().to_vec());
        }
    }
    json!({ "t": t, "q": q })
}

/// The `trot_rough` ground sampled at its lattice vertices over [-10, 10]² m (0.2 m cells: the
/// vertices carry the terrain's values exactly; between them hilo interpolates bilinearly and
/// MuJoCo over two triangles), rows along +y, columns along +x, plus probe heights.
fn rough_hfield() -> serde_json::Value {
    let terrain = hilo_sim::scenario_terrain(hilo_sim::Scenario::TrotRough);
    let (half, n) = (10.0, 101);
    let cell = 2.0 * half / (n - 1) as f64;
    let mut data = Vec::with_capacity(n * n);
    for r in 0..n {
        for c in 0..n {
            data.push(terrain.height(-half + c as f64 * cell, -half + r as f64 * cell));
        }
    }
    let probes: Vec<[f64; 3]> = [(0.1, 0.3), (-0.55, 0.2), (0.4, -0.7), (1.2, 1.5)].iter().map(|&(x, y)| [x, y, terrain.height(x, y)]).collect();
    json!({ "half_size": half, "nrow": n, "ncol": n, "amplitude": hilo_sim::ROUGH_AMPLITUDE, "heights": data, "probes": probes })
}

fn main() {
    let dt: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(0.001);
    let model = hilo_model::robots::go1();
    let out = json!({
        "dt": dt,
        "kp": KP,
        "kd": KD,
        "standing_height": model.standing_height,
        "default_pose": model.default_joint_pos,
        "effort": model.joints.iter().map(|j| j.motor.effort).collect::<Vec<_>>(),
        "velocity": model.joints.iter().map(|j| j.motor.velocity).collect::<Vec<_>>(),
        "drop": pd_run(dt, 0.4, 3.0),
        "stand": pd_run(dt, model.standing_height, 5.0),
        "open_loop": open_loop(dt, 0.5),
        "rough": rough_hfield(),
    });
    println!("{out}");
}
