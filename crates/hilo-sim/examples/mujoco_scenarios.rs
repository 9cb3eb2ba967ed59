//! The hilo side of `tools/mujoco_compare.py`: runs the cross-check scenarios on the Go1 and
//! prints one JSON object (drop from 0.4 m, stand 5 s under PD, open-loop torques in the air).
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
    });
    println!("{out}");
}
