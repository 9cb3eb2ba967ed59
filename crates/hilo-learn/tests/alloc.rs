//! Hot paths allocate nothing: a global allocator counts the allocations made on the current
//! thread while armed (pattern of `crates/hilo-model/tests/alloc_counter.rs`).

use hilo_learn::env::EnvSpec;
use hilo_learn::nn::{clip_global_norm, Activation, Adam, Conv2d, Conv2dSpec, Gru, LeakyRelu, MaxPool2d, Mlp, MlpSpec};
use hilo_learn::policy::{ActorCritic, ActorCriticConfig, PolicyInference};
use hilo_learn::ppo::{Ppo, PpoConfig};
use hilo_learn::rng::Rng;

use hilo_testkit::allocations;

fn actor_critic(rng: &mut Rng) -> ActorCritic {
    let cfg = ActorCriticConfig { actor_hidden: vec![512, 256, 128], critic_hidden: vec![64, 64], ..ActorCriticConfig::default() };
    ActorCritic::new(&cfg, 48, 48, 12, rng)
}

#[test]
fn the_counter_sees_allocations() {
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);
}

#[test]
fn batched_policy_inference_allocates_nothing() {
    let mut rng = Rng::new(3);
    let ac = actor_critic(&mut rng);
    let mut obs = vec![0.0f32; 1024 * 48];
    rng.fill_normal_f32(&mut obs);
    // Sizes that leave edge tiles and span several gemm row blocks, and batch 1.
    for batch in [1024, 333, 1] {
        let mut inf = PolicyInference::new(&ac, batch);
        let n = allocations(|| {
            for _ in 0..3 {
                std::hint::black_box(inf.act(&ac, &obs, batch));
            }
        });
        assert_eq!(n, 0, "batch {batch}: {n} allocations in policy inference");
    }
}

#[test]
fn mlp_forward_backward_adam_step_allocates_nothing() {
    let mut rng = Rng::new(4);
    for act in [Activation::Elu, Activation::Tanh] {
        let mut mlp = Mlp::new(MlpSpec::new(48, &[256, 128], 12, act), &mut rng);
        let batch = 4096; // large enough that the parallel mode would use rayon
        let mut ws = mlp.workspace(batch).sequential();
        let mut x = vec![0.0f32; batch * 48];
        let mut d_out = vec![0.0f32; batch * 12];
        rng.fill_normal_f32(&mut x);
        rng.fill_normal_f32(&mut d_out);
        let mut grad = vec![0.0f32; mlp.params.len()];
        let mut d_in = vec![0.0f32; batch * 48];
        let mut adam = Adam::new(mlp.params.len());
        let mut step = |mlp: &mut Mlp| {
            std::hint::black_box(mlp.forward(&x, batch, &mut ws));
            mlp.backward(&x, batch, &mut ws, &d_out, &mut grad, Some(&mut d_in));
            clip_global_norm(&mut [&mut grad], 1.0);
            adam.step(&mut mlp.params, &grad, 1e-3);
        };
        let n = allocations(|| {
            step(&mut mlp);
            step(&mut mlp);
        });
        assert_eq!(n, 0, "{act:?}: {n} allocations in forward + backward + clip + Adam");
    }
}

/// The parallel mode inside a rayon pool: the code itself allocates nothing on the thread that
/// drives the step (work stolen by the other workers runs the same allocation-free code).
#[test]
fn parallel_mlp_step_inside_a_rayon_pool_allocates_nothing_on_the_driving_thread() {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("pool");
    let mut rng = Rng::new(5);
    let mut mlp = Mlp::new(MlpSpec::new(48, &[256, 128], 12, Activation::Elu), &mut rng);
    let batch = 8192;
    let mut x = vec![0.0f32; batch * 48];
    let mut d_out = vec![0.0f32; batch * 12];
    rng.fill_normal_f32(&mut x);
    rng.fill_normal_f32(&mut d_out);
    let mut grad = vec![0.0f32; mlp.params.len()];
    let mut adam = Adam::new(mlp.params.len());
    let n = pool.install(|| {
        let mut ws = mlp.workspace(batch);
        let mut step = |mlp: &mut Mlp| {
            std::hint::black_box(mlp.forward(&x, batch, &mut ws));
            mlp.backward(&x, batch, &mut ws, &d_out, &mut grad, None);
            adam.step(&mut mlp.params, &grad, 1e-3);
        };
        step(&mut mlp); // warm-up: rayon's per-worker queues and packing buffers reach size
        allocations(|| {
            for _ in 0..3 {
                step(&mut mlp);
            }
        })
    });
    assert_eq!(n, 0, "{n} allocations in a parallel MLP step on the driving worker");
}

/// A whole PPO update (gather, forward, loss, backward, clip, Adam; epochs × minibatches) at a
/// size where nothing is dispatched to rayon allocates nothing either.
#[test]
fn small_ppo_update_allocates_nothing() {
    let spec = EnvSpec { num_envs: 512, obs_dim: 8, critic_obs_dim: 8, act_dim: 2, reward_terms: vec![], metrics: vec![] };
    let ac_cfg = ActorCriticConfig { actor_hidden: vec![32, 32], critic_hidden: vec![32, 32], ..ActorCriticConfig::default() };
    let cfg = PpoConfig { num_steps_per_env: 1, num_learning_epochs: 2, num_mini_batches: 4, ..PpoConfig::default() };
    let mut ppo = Ppo::new(&spec, &ac_cfg, cfg, 0).expect("ppo");
    let fill = |ppo: &mut Ppo, rng: &mut Rng| {
        let s = &mut ppo.storage;
        rng.fill_normal_f32(&mut s.obs);
        s.critic_obs.copy_from_slice(&s.obs);
        rng.fill_normal_f32(&mut s.actions);
        rng.fill_normal_f32(&mut s.advantages);
        rng.fill_normal_f32(&mut s.returns);
        s.log_std.copy_from_slice(&ppo.ac.log_std);
        s.step = s.num_steps;
    };
    let mut rng = Rng::new(1);
    fill(&mut ppo, &mut rng);
    ppo.update();
    fill(&mut ppo, &mut rng);
    let n = allocations(|| {
        std::hint::black_box(ppo.update());
    });
    println!("PPO update (2 epochs × 4 minibatches of 128): {n} allocations");
    assert_eq!(n, 0, "PPO update allocated {n} times");
}


#[test]
fn conv_pool_and_gru_forward_backward_allocate_nothing() {
    let mut rng = Rng::new(6);
    let batch = 4;
    let conv = Conv2d::new(Conv2dSpec::new(1, 2, 5), &mut rng);
    let mut cws = conv.workspace(batch, 16, 48);
    let pool = MaxPool2d::new(2, 2);
    let mut pws = pool.workspace(batch, 2, 12, 44);
    let act = LeakyRelu::default();
    let gru = Gru::new(32, 64, &mut rng);
    let mut gws = gru.workspace(batch, 8);
    let mut x = vec![0.0f32; batch * 16 * 48];
    rng.fill_normal_f32(&mut x);
    let mut xs = vec![0.0f32; 8 * batch * 32];
    rng.fill_normal_f32(&mut xs);
    let h0 = vec![0.0f32; batch * 64];
    let d_pool = vec![1.0f32; batch * 2 * 6 * 22];
    let d_hs = vec![1.0f32; 8 * batch * 64];
    let mut y = vec![0.0f32; batch * 2 * 12 * 44];
    let mut dy = vec![0.0f32; y.len()];
    let mut dx = vec![0.0f32; x.len()];
    let mut g_conv = vec![0.0f32; conv.params.len()];
    let mut g_gru = vec![0.0f32; gru.num_params()];
    let mut dxs = vec![0.0f32; xs.len()];
    let mut dh0 = vec![0.0f32; h0.len()];
    let n = allocations(|| {
        y.copy_from_slice(conv.forward(&x, batch, &mut cws));
        act.forward(&mut y);
        std::hint::black_box(pool.forward(&y, batch, &mut pws));
        pool.backward(batch, &pws, &d_pool, &mut dy);
        act.backward(&mut dy, &y);
        conv.backward(batch, &mut cws, &dy, &mut g_conv, Some(&mut dx));
        std::hint::black_box(gru.forward(&xs, &h0, 8, batch, &mut gws));
        gru.backward(&xs, 8, batch, &mut gws, &d_hs, &mut g_gru, Some(&mut dxs), Some(&mut dh0));
    });
    assert_eq!(n, 0, "{n} allocations in conv/pool/GRU forward + backward");
}

/// The heightmap predictor's training step (sequence forward, masked-MSE BPTT, clip + AdamW) and
/// its inference step allocate nothing once the workspace exists.
#[test]
fn conv_gru_training_and_inference_steps_do_not_allocate() {
    use hilo_learn::nn::{ConvGruRegressor, ConvGruSpec};
    let mut rng = Rng::new(3);
    let mut net = ConvGruRegressor::new(ConvGruSpec::heightmap((48, 16), 16, 30), &mut rng);
    let (t, b) = (6, 2);
    let mut images = vec![0.0f32; t * b * 48 * 16];
    let mut vectors = vec![0.0f32; t * b * 16];
    let mut targets = vec![0.0f32; t * b * 30];
    rng.fill_normal_f32(&mut images);
    rng.fill_normal_f32(&mut vectors);
    rng.fill_normal_f32(&mut targets);
    let mask = vec![1.0f32; t * b];
    let mut ws = net.workspace(t, b);
    let mut one = net.workspace(1, 1);
    let mut opt = net.optimizer(1e-3, 0.01);
    let mut h = vec![0.0f32; 256];
    let mut step = |net: &mut ConvGruRegressor| {
        net.forward(&images, &vectors, t, b, &mut ws);
        std::hint::black_box(net.loss_and_grad(&targets, &mask, t, b, &mut ws));
        net.apply(&mut opt, &mut ws);
        std::hint::black_box(net.step(&images[..48 * 16], &vectors[..16], &mut h, 1, &mut one));
    };
    step(&mut net);
    let n = allocations(|| {
        step(&mut net);
        step(&mut net);
    });
    assert_eq!(n, 0, "{n} allocations in a predictor training + inference step");
}

/// A SegNet training step (forward, softmax cross-entropy, backward from the logits and the
/// embedding, AdamW) and a SpeedHead step on its embedding (forward, MSE, backward with the
/// feature gradient, AdamW, speed map) allocate nothing once the workspaces exist.
#[test]
fn segnet_and_speed_head_steps_allocate_nothing() {
    use hilo_learn::nn::{mse_loss, rect_mask, softmax_cross_entropy, SegNet, SegNetSpec, SpeedHead};
    let mut rng = Rng::new(7);
    let (h, w, batch) = (48, 64, 2);
    let px = h * w;
    let mut net = SegNet::new(SegNetSpec::small(h, w, 3), &mut rng);
    let mut head = SpeedHead::new(16, 20, &mut rng);
    let mut ws = net.workspace(batch);
    let mut hws = head.workspace(batch, px, &rect_mask(h, w, 24..48, 16..48));
    let mut grad = net.grad();
    let mut g_head = vec![0.0f32; head.num_params()];
    let (mut opt, mut opt_head) = (net.optimizer(1e-3, 1e-4), head.optimizer(1e-3, 0.0));
    opt.max_grad_norm = 1.0;
    let mut images = vec![0.0f32; batch * 3 * px];
    rng.fill_normal_f32(&mut images);
    let labels: Vec<u8> = (0..batch * px).map(|i| (i % 4) as u8).collect();
    let target = vec![0.5f32; batch];
    let mut d_logits = vec![0.0f32; batch * 3 * px];
    let mut d_emb = vec![0.0f32; batch * 16 * px];
    let mut d_speed = vec![0.0f32; batch];
    let mut map = vec![0.0f32; px];
    let mut pred = vec![0u8; batch * px];
    let mut step = |net: &mut SegNet, head: &mut SpeedHead| {
        net.forward(&images, batch, &mut ws);
        std::hint::black_box(softmax_cross_entropy(ws.logits(batch), &labels, batch, 3, px, Some(3), &mut d_logits));
        let speed = head.forward(ws.embedding(batch), batch, &mut hws);
        std::hint::black_box(mse_loss(speed, &target, &mut d_speed));
        head.backward(batch, &mut hws, &d_speed, &mut g_head, Some(&mut d_emb));
        net.backward(batch, &mut ws, Some(&d_logits), Some(&d_emb), &mut grad);
        net.apply(&mut opt, &mut grad);
        head.apply(&mut opt_head, &mut g_head);
        head.speed_map(&ws.embedding(1)[..16 * px], &mut hws, &mut map);
        net.predict_classes(&ws, batch, &mut pred);
    };
    step(&mut net, &mut head);
    let n = allocations(|| {
        step(&mut net, &mut head);
        step(&mut net, &mut head);
    });
    assert_eq!(n, 0, "{n} allocations in a SegNet + SpeedHead training step");
}
