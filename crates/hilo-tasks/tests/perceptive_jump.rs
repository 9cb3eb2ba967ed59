//! Perceptive jumping (thesis ch. 6): the height samples by hand on a step, the goal, the CoM
//! shift, the `qp_cost` and feedback ablations, and the vector-env contract on the grid.

use hilo_learn::env::{StepBuffers, VecEnv};
use hilo_sim::Terrain;
use hilo_tasks::perceptive_jump::*;
use hilo_tasks::task::Task;
use hilo_tasks::vec_env::{Slot, TaskVecEnv};
use std::sync::Arc;

fn quiet() -> PerceptiveJumpConfig {
    PerceptiveJumpConfig { pitch_torque: 0.0, height_bias: [0.0; 2], ..PerceptiveJumpConfig::default() }
}

/// On a 0.2 m step 0.5 m ahead, the 30 samples at x = −0.4 … 0.8 m read (h − z_base)/3 with h =
/// 0.2 m beyond the riser and 0 before it; the goal is 1 m ahead at 0.268 m above the ground
/// there.
#[test]
fn height_samples_and_goal_by_hand_on_a_step() {
    let task = PerceptiveJumpTask::with_course(quiet(), Terrain::StepUp { start_x: 0.5, height: 0.2 }).unwrap();
    let slot = Slot::new(&task, 0, 3).unwrap();
    let p = slot.core.world().sensors().base_position;
    let obs = slot.obs();
    assert_eq!(obs.len(), OBS_DIM);
    for k in 0..NUM_HEIGHTS {
        let x = -0.4 + 1.2 * k as f64 / 29.0;
        let h = if p.x + x >= 0.5 { 0.2 } else { 0.0 };
        let want = ((h - p.z) / 3.0) as f32;
        assert!((obs[41 + k] - want).abs() < 1e-4, "sample {k} at x {x}: {} vs {want}", obs[41 + k]);
    }
    let g = slot.state.goal;
    assert!((g[0] - (p.x + 1.0)).abs() < 1e-6 && (g[2] - (0.268 + 0.2)).abs() < 1e-12, "{g:?}");
    // goal (x, y) in the yaw frame is the task block's first entry: 1 m of ±2
    assert!((obs[0] - 0.5).abs() < 1e-3, "{}", obs[0]);
}

/// The shifted dynamics move the trunk CoM 4.6 cm back in the simulated model only.
#[test]
fn com_shift_moves_the_simulated_trunk_com() {
    let base = Slot::new(&PerceptiveJumpTask::new(quiet()).unwrap(), 0, 1).unwrap();
    let shifted = Slot::new(&PerceptiveJumpTask::new(PerceptiveJumpConfig { com_shift_x: -0.046, ..quiet() }).unwrap(), 0, 1).unwrap();
    let (a, b) = (base.core.world().model().bodies[0].inertia.com, shifted.core.world().model().bodies[0].inertia.com);
    assert!(((b - a).x + 0.046).abs() < 1e-12 && (b - a).y.abs() < 1e-12, "{a:?} -> {b:?}");
}

fn rollout(cfg: PerceptiveJumpConfig, steps: usize) -> (Vec<Vec<f32>>, Vec<f64>) {
    let task = PerceptiveJumpTask::with_course(cfg, Terrain::Flat { height: 0.0 }).unwrap();
    let names = {
        let mut n = Vec::new();
        let mut sink = hilo_tasks::task::RewardSink::recording(&mut n);
        let slot = Slot::new(&task, 0, 5).unwrap();
        task.rewards(&slot.core, &slot.state, &mut sink);
        n
    };
    assert_eq!(names, REWARD_TERMS.to_vec());
    let mut slot = Slot::new(&task, 0, 5).unwrap();
    let mut terms = Vec::new();
    let mut xs = Vec::new();
    // a hop in place: mid frequency, a little v_z
    let mut a = [0.0f32; ACT_DIM];
    a[0] = -0.3;
    a[4] = 0.1;
    for _ in 0..steps {
        slot.step(&task, &a);
        terms.push(slot.terms().to_vec());
        xs.push(slot.core.world().sensors().base_position.z);
        if slot.end.is_some() {
            break;
        }
    }
    (terms, xs)
}

/// `qp_cost_weight = 0` (No LL Reward) zeroes the `qp_cost` term and nothing else; the term is
/// negative with the default weight (a hop cannot be tracked exactly by the stance feet); the
/// feedback ablation changes the motion.
#[test]
fn qp_cost_and_feedback_ablations_act_where_they_should() {
    let (with, z1) = rollout(quiet(), 40);
    let (without, z2) = rollout(PerceptiveJumpConfig { qp_cost_weight: 0.0, ..quiet() }, 40);
    assert_eq!(z1, z2, "the reward weight must not change the motion");
    let q = NUM_TERMS - 1;
    assert!(with.iter().all(|t| t[q] <= 0.0) && with.iter().map(|t| t[q]).sum::<f32>() < -1e-3);
    for (a, b) in with.iter().zip(&without) {
        assert_eq!(b[q], 0.0);
        assert_eq!(a[..q], b[..q]);
    }
    let (_, z3) = rollout(PerceptiveJumpConfig { velocity_feedback: false, ..quiet() }, 40);
    assert!(z1.iter().zip(&z3).any(|(a, b)| (a - b).abs() > 1e-4), "feedback off changed nothing");
}

/// The grid vector env: 71-dim observations, reward = sum of the 12 terms, terrain levels within
/// range, and each type in its share of the environments.
#[test]
fn vector_env_on_the_grid() {
    let task = Arc::new(PerceptiveJumpTask::new(PerceptiveJumpConfig::default()).unwrap());
    let mut env = TaskVecEnv::new(task.clone(), 10).unwrap();
    let spec = env.spec().clone();
    assert_eq!((spec.obs_dim, spec.act_dim, spec.reward_terms.len()), (71, 16, NUM_TERMS));
    let mut buf = StepBuffers::new(&spec);
    env.reset(2, &mut buf);
    let actions = vec![0.0f32; 10 * 16];
    for _ in 0..30 {
        env.step(&actions, &mut buf);
        assert!(buf.obs.iter().all(|x| x.is_finite()));
        for i in 0..10 {
            let r: f32 = buf.reward_terms[i * NUM_TERMS..(i + 1) * NUM_TERMS].iter().sum();
            assert!((r - buf.reward[i]).abs() < 1e-5);
        }
    }
    let cols: Vec<usize> = env.slots().iter().map(|s| s.state.column).collect();
    assert_eq!(cols.iter().filter(|c| **c == 0).count(), 4, "{cols:?}");
    assert!(env.slots().iter().all(|s| s.level < 10));
}

/// DAgger's parts on a tiny budget: a collection with a (random) policy records one image,
/// proprioception and true-height row per step, the heights match the task's, and fitting on
/// the collected trajectories cuts the masked MSE; with the predictor in the loop the policy
/// reads the predictor's heights (its observation differs from the ground-truth one).
#[test]
fn dagger_collects_and_fits_on_a_tiny_budget() {
    use hilo_learn::nn::{ConvGruRegressor, ConvGruSpec};
    use hilo_learn::policy::{ActorCritic, ActorCriticConfig};
    use hilo_learn::rng::Rng;
    use hilo_tasks::perceptive_jump::predictor::*;
    let task = PerceptiveJumpTask::new(quiet()).unwrap();
    let mut rng = Rng::new(4);
    let ac = ActorCritic::new(&ActorCriticConfig::default(), OBS_DIM, OBS_DIM, ACT_DIM, &mut rng);
    let policy = hilo_tasks::run::Policy::Ppo(ac);
    let cam = hilo_sim::DepthCameraConfig::default();
    let spec = ConvGruSpec::heightmap((cam.height, cam.width), VECTOR_DIM, NUM_HEIGHTS);
    let mut predictor = HeightmapPredictor { kind: StudentKind::Heights, net: ConvGruRegressor::new(spec, &mut rng), camera: cam, camera_every: 2, delay_frames: [4, 6] };
    let cfg = PredictorConfig { teacher: "unused".into(), envs: 2, episode_steps: 40, ..PredictorConfig::default() };
    let (data, rmse, _) = collect(&task, &policy, &predictor, false, &cfg, &mut rng).unwrap();
    assert!(rmse.is_nan(), "no predictions are scored in a teacher collection");
    assert_eq!(data.len(), 2);
    for t in &data {
        assert!(t.len > 5 && t.images.len() == t.len * 48 * 16 && t.vectors.len() == t.len * VECTOR_DIM && t.targets.len() == t.len * NUM_HEIGHTS);
        assert!(t.images.iter().all(|x| (0.0..=1.0).contains(x)));
        // standing at the start on its platform: every height is about −(standing height)
        assert!(t.targets[..NUM_HEIGHTS].iter().all(|h| (-0.45..-0.15).contains(h)), "{:?}", &t.targets[..NUM_HEIGHTS]);
    }
    let mut ws = predictor.net.workspace(40, 2);
    let mut opt = predictor.net.optimizer(1e-3, 0.01);
    let first = fit(&mut predictor.net, &mut opt, &mut ws, &data, 1, 2, &mut rng);
    let later = fit(&mut predictor.net, &mut opt, &mut ws, &data, 60, 2, &mut rng);
    let last = fit(&mut predictor.net, &mut opt, &mut ws, &data, 1, 2, &mut rng);
    assert!(last < 0.2 * first, "masked MSE {first} -> {later} (mean) -> {last}");
    let (_, rmse, _) = collect(&task, &policy, &predictor, true, &cfg, &mut rng).unwrap();
    assert!(rmse.is_finite() && rmse < 0.5, "rollout RMSE with the predictor in the loop: {rmse}");
}

/// The completion rows on the committed policy, two levels and two episodes each: a level's
/// success share counts the episodes past the promotion distance, the early-end share counts
/// the terminations, and the end reasons add up to those terminations.
#[test]
fn completion_rows_count_successes_and_terminations() {
    use hilo_tasks::perceptive_jump::eval::{completion, EvalConfig};
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../checkpoints/perceptive_jumping/motion_continued");
    let mut p = hilo_tasks::run::load_policy::<PerceptiveJumpTask>(&dir).unwrap();
    p.config.task.terrain.levels = 2;
    let ec = EvalConfig { episodes: 2, solver: hilo_control::stance::StanceSolver::ClosedForm, ..EvalConfig::default() };
    let rows = completion(&p, &ec, 0.0).unwrap();
    assert_eq!(rows.len(), 4);
    for r in &rows {
        assert_eq!((r.success_per_level.len(), r.ended_early_per_level.len(), r.travelled_per_level.len()), (2, 2, 2));
        let ends: usize = r.end_reasons.values().sum();
        let early: f64 = r.ended_early_per_level.iter().map(|s| s * 2.0).sum();
        assert_eq!(ends as f64, early, "{r:?}");
        assert!(r.success_per_level.iter().all(|s| [0.0, 0.5, 1.0].contains(s)), "{r:?}");
        let passed = r.success_per_level.iter().take_while(|s| **s >= 0.5).count();
        assert_eq!(r.completion, passed as f64 / 2.0);
    }
    // on the flat first row of the gap column (its gap is 1 cm wide) the policy passes
    let gap = rows.iter().find(|r| r.terrain == "gap").unwrap();
    assert!(gap.success_per_level[0] > 0.0 && gap.travelled_per_level[0] > 4.5, "{gap:?}");
}

/// The base heights above the ground of a hop with the swing feet's z residual at its top (0.4
/// m), on flat ground at `ground` m.
fn hop_on_plateau(cfg: PerceptiveJumpConfig, ground: f64, steps: usize) -> Vec<f64> {
    let task = PerceptiveJumpTask::with_course(cfg, Terrain::Flat { height: ground }).unwrap();
    let mut slot = Slot::new(&task, 0, 5).unwrap();
    let mut a = [0.0f32; ACT_DIM];
    a[0] = -0.3;
    a[4] = 0.1;
    a[12] = 1.0;
    a[15] = 1.0;
    let mut zs = Vec::new();
    for _ in 0..steps {
        slot.step(&task, &a);
        zs.push(slot.core.world().sensors().base_position.z - ground);
        if slot.end.is_some() {
            break;
        }
    }
    zs
}

/// The swing landing is planned from the base height above the terrain (JC's `base_position`),
/// so a hop on ground 0.3 m up is the hop on ground at 0, shifted; planned from the world z (the
/// checkpoints before the fix, `height_above_terrain = false`) the raised ground pins the
/// landing at the reach clamp and the hop differs.
#[test]
fn swing_landing_is_planned_from_the_height_above_the_terrain() {
    let low = hop_on_plateau(quiet(), 0.0, 40);
    let high = hop_on_plateau(quiet(), 0.3, 40);
    assert_eq!(low.len(), high.len());
    let d = low.iter().zip(&high).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(d < 1e-6, "a raised flat ground changed the hop by {d} m");
    let world = PerceptiveJumpConfig { height_above_terrain: false, ..quiet() };
    let (wl, wh) = (hop_on_plateau(world.clone(), 0.0, 40), hop_on_plateau(world, 0.3, 40));
    assert_eq!(wl, low, "on ground at 0 the two references agree");
    assert!(wl.iter().zip(&wh).any(|(a, b)| (a - b).abs() > 1e-3), "the world-z reference did not depend on the ground height");
    // a checkpoint config without the key keeps the world reference
    let old: PerceptiveJumpConfig = toml::from_str("max_jumps = 10").unwrap();
    assert!(!old.height_above_terrain && PerceptiveJumpConfig::default().height_above_terrain);
}
