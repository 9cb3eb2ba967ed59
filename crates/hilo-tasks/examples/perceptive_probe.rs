//! How perceptive-jumping episodes on the terrain grid go (docs/perceptive_jumping.md): runs a
//! checkpoint's policy with the evaluation's settings (exact QP, no perturbation, no height
//! bias) on one terrain type and level, and prints each episode's end, jumps and distance, and
//! per jump the base's x, y (world), yaw, roll, height above the terrain, pitch and the
//! commanded frequency and v_x; with `trace` = N, the last N policy steps with every contact.
//!
//! `cargo run --release -p hilo-tasks --example perceptive_probe -- [checkpoint] [stairs|stepping_stones|gap|pit|pyramid:RISE:RUN:RINGS] [level] [episodes] [trace]`
use hilo_control::stance::StanceSolver;
use hilo_tasks::perceptive_jump::{grid::TYPES, PerceptiveJumpConfig, PerceptiveJumpTask};
use hilo_tasks::run::{load_policy, PolicyRunner};
use hilo_tasks::task::Task;
use hilo_tasks::vec_env::Slot;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let ckpt = args.get(1).map(String::as_str).unwrap_or("checkpoints/perceptive_jumping/motion_terrain_height");
    let kind = args.get(2).map(String::as_str).unwrap_or("stairs");
    let level: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0);
    let episodes: u64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(4);
    // with a 5th argument, every policy step of the last `trace` steps: the contacts' body, x, normal
    let trace: usize = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(0);
    // `pyramid:RISE:RUN:RINGS` runs a course of pyramid stairs from the centre instead of the grid
    let course = kind.strip_prefix("pyramid:").map(|spec| {
        let v: Vec<f64> = spec.split(':').map(|x| x.parse().expect("pyramid:RISE:RUN:RINGS")).collect();
        hilo_sim::Terrain::PyramidStairs { step_height: v[0], step_depth: v[1], platform: 1.75, num_steps: v[2] as usize }
    });
    let column = if course.is_some() { 0 } else { TYPES.iter().position(|t| *t == kind).unwrap_or_else(|| panic!("terrain {kind}: one of {TYPES:?} or pyramid:RISE:RUN:RINGS")) };
    let p = load_policy::<PerceptiveJumpTask>(std::path::Path::new(ckpt)).unwrap_or_else(|e| panic!("{e}"));
    let cfg = PerceptiveJumpConfig { solver: StanceSolver::Qp, pitch_torque: 0.0, height_bias: [0.0; 2], ..p.config.task.clone() };
    let task = match course {
        Some(t) => PerceptiveJumpTask::with_course(cfg, t),
        None => PerceptiveJumpTask::new(cfg),
    }
    .expect("task");
    let mut runner = PolicyRunner::new(&p.policy, 1);
    for e in 0..episodes {
        let seed = 1000 + (column * 1000 + level * 10) as u64 + e;
        let mut slot = Slot::new(&task, 0, seed).expect("slot");
        slot.state.column = column;
        slot.level = level;
        slot.reset_with(&task, seed).expect("reset");
        let mut last_jump = 0;
        let mut lines = Vec::new();
        let mut steps: std::collections::VecDeque<String> = std::collections::VecDeque::new();
        for step in 0..task.config().max_policy_steps() {
            let act = runner.act_checked(slot.obs(), 1, step).expect("finite").to_vec();
            slot.step(&task, &act);
            let w = slot.core.world();
            let s = w.sensors();
            let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy(s.base_quaternion);
            if slot.state.jumps > last_jump || slot.end.is_some() {
                last_jump = slot.state.jumps;
                let ground = w.terrain().height(s.base_position.x, s.base_position.y);
                let (f, vx) = slot.state.last_command.as_ref().map_or((0.0, 0.0), |c| (c.frequency, c.velocity[0]));
                lines.push(format!("    jump {:>2} t {:5.2} s  x {:6.2}  y {:6.2}  yaw {:5.2}  z-ground {:5.2}  roll {:5.2}  pitch {:6.2}  f {:4.2} Hz  v_x cmd {:5.2}", slot.state.jumps, w.time(), s.base_position.x, s.base_position.y, rpy.z, s.base_position.z - ground, rpy.x, rpy.y, f, vx));
            }
            if trace > 0 {
                let mut l = format!("      t {:5.3} x {:5.2} z {:5.2} pitch {:5.2} |", w.time(), s.base_position.x, s.base_position.z, rpy.y);
                for c in w.contacts() {
                    let n = c.frame.row(0);
                    l += &format!(" {}@{:.2},{:.2} n({:.1},{:.1})", w.model().collisions[c.collision].name, c.position.x, c.position.z, n[0], n[2]);
                }
                steps.push_back(l);
                if steps.len() > trace {
                    steps.pop_front();
                }
            }
            if slot.end.is_some() {
                break;
            }
        }
        lines.extend(steps);
        let b = slot.core.world().sensors().base_position;
        println!("{kind} level {level} episode {e}: {:?}, {} jumps, travelled {:.2} m, start ({:.2}, {:.2}), terrain {:?}", slot.state.end, slot.state.jumps, slot.state.travelled([b.x, b.y, b.z]), slot.state.start[0], slot.state.start[1], slot.core.world().terrain());
        for l in lines {
            println!("{l}");
        }
    }
}
