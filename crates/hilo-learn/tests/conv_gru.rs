//! Conv2d, MaxPool2d, LeakyRelu and GRU: gradients against central finite differences (loss
//! accumulated in f64), shapes of the heightmap-predictor stack, and a GRU learning test.

use hilo_learn::nn::{Activation, Adam, Conv2d, Conv2dSpec, Gru, LeakyRelu, MaxPool2d, Mlp, MlpSpec};
use hilo_learn::rng::Rng;

fn randn(rng: &mut Rng, n: usize) -> Vec<f32> {
    let mut v = vec![0.0; n];
    rng.fill_normal_f32(&mut v);
    v
}

/// L = Σ c_i y_i in f64.
fn dot(c: &[f32], y: &[f32]) -> f64 {
    c.iter().zip(y).map(|(&a, &b)| a as f64 * b as f64).sum()
}

/// Checks `analytic` against central differences of `loss` over every entry of `x`.
fn check_fd(name: &str, x: &mut [f32], analytic: &[f32], eps: f32, tol: f64, mut loss: impl FnMut(&[f32]) -> f64) {
    assert_eq!(x.len(), analytic.len());
    let mut worst = 0.0f64;
    for i in 0..x.len() {
        let x0 = x[i];
        x[i] = x0 + eps;
        let lp = loss(x);
        x[i] = x0 - eps;
        let lm = loss(x);
        x[i] = x0;
        let fd = (lp - lm) / (2.0 * (eps as f64));
        let err = (analytic[i] as f64 - fd).abs() / (1.0 + fd.abs());
        worst = worst.max(err);
        assert!(err < tol, "{name}[{i}]: analytic {} vs finite difference {fd}", analytic[i]);
    }
    assert!(worst.is_finite(), "{name}");
}

#[test]
fn conv2d_gradients_match_finite_differences() {
    let mut rng = Rng::new(11);
    let spec = Conv2dSpec { in_channels: 2, out_channels: 3, kernel: (3, 2), stride: (2, 1) };
    let conv = Conv2d::new(spec, &mut rng);
    let (batch, h, w) = (2, 7, 6);
    let mut ws = conv.workspace(batch, h, w);
    assert_eq!(ws.out_hw(), (3, 5));
    let mut x = randn(&mut rng, batch * 2 * h * w);
    let n_out = batch * 3 * 3 * 5;
    let c = randn(&mut rng, n_out);
    let y = conv.forward(&x, batch, &mut ws).to_vec();
    assert_eq!(y.len(), n_out);
    // Spot-check one output against the definition.
    let (o, oy, ox) = (1, 2, 3);
    let mut want = conv.params[3 * 12 + o] as f64;
    for ci in 0..2 {
        for i in 0..3 {
            for j in 0..2 {
                want += conv.params[((o * 2 + ci) * 3 + i) * 2 + j] as f64 * x[(ci * h + oy * 2 + i) * w + ox + j] as f64;
            }
        }
    }
    assert!((y[(o * 3 + oy) * 5 + ox] as f64 - want).abs() < 1e-5);
    let mut grad = vec![0.0; spec.num_params()];
    let mut dx = vec![0.0; x.len()];
    conv.backward(batch, &mut ws, &c, &mut grad, Some(&mut dx));
    let mut ws2 = conv.workspace(batch, h, w);
    let xc = x.clone();
    let mut params = conv.params.clone();
    check_fd("conv dW", &mut params, &grad, 1e-2, 1e-3, |p| {
        let cv = Conv2d { spec, params: p.to_vec() };
        dot(&c, cv.forward(&xc, batch, &mut ws2))
    });
    check_fd("conv dx", &mut x, &dx, 1e-2, 1e-3, |xx| dot(&c, conv.forward(xx, batch, &mut ws2)));
}

#[test]
fn maxpool_and_leaky_relu_gradients_match_finite_differences() {
    let mut rng = Rng::new(12);
    let (batch, ch, h, w) = (2, 2, 6, 7);
    let n = batch * ch * h * w;
    // Distinct values spaced ≥ 0.05 apart so that ±eps never changes a window's argmax, and
    // none closer than 0.025 to zero (the leaky-ReLU kink).
    let mut perm: Vec<usize> = (0..n).collect();
    rng.shuffle(&mut perm);
    let mut x: Vec<f32> = perm.iter().map(|&k| (k as f32 - n as f32 / 2.0) * 0.05 + 0.025).collect();
    for pool in [MaxPool2d::new(2, 2), MaxPool2d { kernel: (3, 2), stride: (1, 2) }, MaxPool2d::new(1, 1)] {
        let mut ws = pool.workspace(batch, ch, h, w);
        let (oh, ow) = ws.out_hw();
        let c = randn(&mut rng, batch * ch * oh * ow);
        pool.forward(&x, batch, &mut ws);
        let mut dx = vec![0.0; n];
        pool.backward(batch, &ws, &c, &mut dx);
        let mut ws2 = pool.workspace(batch, ch, h, w);
        check_fd("pool dx", &mut x, &dx, 1e-3, 1e-3, |xx| dot(&c, pool.forward(xx, batch, &mut ws2)));
    }
    let act = LeakyRelu { slope: 0.1 };
    let c = randn(&mut rng, n);
    let mut y = x.clone();
    act.forward(&mut y);
    let mut d = c.clone();
    act.backward(&mut d, &y);
    check_fd("leaky relu", &mut x, &d, 1e-3, 1e-3, |xx| {
        let mut v = xx.to_vec();
        act.forward(&mut v);
        dot(&c, &v)
    });
}

#[test]
fn gru_bptt_gradients_match_finite_differences() {
    let mut rng = Rng::new(13);
    let (ni, nh, t, batch) = (3, 4, 5, 2);
    let gru = Gru::new(ni, nh, &mut rng);
    assert_eq!(gru.num_params(), 3 * nh * (ni + nh) + 6 * nh);
    let mut ws = gru.workspace(batch, t);
    let mut xs = randn(&mut rng, t * batch * ni);
    let mut h0: Vec<f32> = randn(&mut rng, batch * nh).iter().map(|v| 0.5 * v).collect();
    let c = randn(&mut rng, t * batch * nh);
    gru.forward(&xs, &h0, t, batch, &mut ws);
    let mut grad = vec![0.0; gru.num_params()];
    let (mut dxs, mut dh0) = (vec![0.0; xs.len()], vec![0.0; h0.len()]);
    gru.backward(&xs, t, batch, &mut ws, &c, &mut grad, Some(&mut dxs), Some(&mut dh0));
    let mut ws2 = gru.workspace(batch, t);
    let (xs_c, h0_c) = (xs.clone(), h0.clone());
    let mut params = gru.params.clone();
    let (eps, tol) = (2e-3, 3e-3);
    check_fd("gru dθ", &mut params, &grad, eps, tol, |p| {
        let g = Gru { input: ni, hidden: nh, params: p.to_vec() };
        dot(&c, g.forward(&xs_c, &h0_c, t, batch, &mut ws2))
    });
    check_fd("gru dxs", &mut xs, &dxs, eps, tol, |xx| dot(&c, gru.forward(xx, &h0_c, t, batch, &mut ws2)));
    check_fd("gru dh0", &mut h0, &dh0, eps, tol, |hh| dot(&c, gru.forward(&xs_c, hh, t, batch, &mut ws2)));
    // A step-by-step run (t = 1, state carried by the caller) gives the same states.
    let full = gru.forward(&xs_c, &h0_c, t, batch, &mut ws2).to_vec();
    let mut ws1 = gru.workspace(batch, 1);
    let mut h = h0_c.clone();
    for s in 0..t {
        h = gru.forward(&xs_c[s * batch * ni..], &h, 1, batch, &mut ws1).to_vec();
        assert_eq!(&h[..], &full[s * batch * nh..(s + 1) * batch * nh]);
    }
}

/// PyTorch's GRU equations on one hand-computed case (gate order r, z, n; r inside the n gate).
#[test]
fn gru_follows_pytorch_gate_convention() {
    let (ni, nh) = (1, 1);
    // weight_ih = [w_ir, w_iz, w_in], weight_hh = [w_hr, w_hz, w_hn], bias_ih, bias_hh.
    let params = vec![0.5, -0.3, 0.8, 0.2, 0.4, -0.6, 0.1, 0.0, -0.2, 0.05, 0.1, 0.3];
    let gru = Gru { input: ni, hidden: nh, params };
    let mut ws = gru.workspace(1, 1);
    let (x, h) = (0.7f64, -0.4f64);
    let sig = |v: f64| 1.0 / (1.0 + (-v).exp());
    let r = sig(0.5 * x + 0.1 + 0.2 * h + 0.05);
    let z = sig(-0.3 * x + 0.0 + 0.4 * h + 0.1);
    let n = (0.8 * x - 0.2 + r * (-0.6 * h + 0.3)).tanh();
    let want = (1.0 - z) * n + z * h;
    let got = gru.forward(&[x as f32], &[h as f32], 1, 1, &mut ws)[0];
    assert!((got as f64 - want).abs() < 1e-6, "{got} vs {want}");
}

/// The depth-image stack of the heightmap predictor (thesis ch. 6): 16 × 48 → conv 5 (2 ch),
/// pool 2 → conv 4 (4 ch), pool 1 → conv 3 (8 ch), pool 1 → 136 features (+16 extra inputs →
/// GRU 256 → MLP 3 × 256 ELU → 30); forward and backward run end to end.
#[test]
fn heightmap_predictor_stack_shapes() {
    let mut rng = Rng::new(14);
    let batch = 3;
    let convs = [Conv2dSpec::new(1, 2, 5), Conv2dSpec::new(2, 4, 4), Conv2dSpec::new(4, 8, 3)];
    let pools = [MaxPool2d::new(2, 2), MaxPool2d::new(1, 1), MaxPool2d::new(1, 1)];
    let act = LeakyRelu::default();
    let (mut h, mut w, mut c) = (16, 48, 1);
    let mut x = randn(&mut rng, batch * h * w);
    let mut layers = Vec::new();
    for (spec, pool) in convs.iter().zip(&pools) {
        let conv = Conv2d::new(*spec, &mut rng);
        let mut cws = conv.workspace(batch, h, w);
        let mut y = conv.forward(&x, batch, &mut cws).to_vec();
        act.forward(&mut y);
        let (oh, ow) = cws.out_hw();
        let mut pws = pool.workspace(batch, spec.out_channels, oh, ow);
        let z = pool.forward(&y, batch, &mut pws).to_vec();
        (h, w) = pws.out_hw();
        c = spec.out_channels;
        layers.push((conv, cws, y, pws));
        x = z;
    }
    assert_eq!((c, h, w), (8, 1, 17));
    let feat = c * h * w;
    assert_eq!(feat, 136);
    let gru = Gru::new(feat + 16, 256, &mut rng);
    let head = Mlp::new(MlpSpec::new(256, &[256, 256, 256], 30, Activation::Elu), &mut rng);
    let mut gin = vec![0.0; batch * (feat + 16)];
    for b in 0..batch {
        gin[b * (feat + 16)..b * (feat + 16) + feat].copy_from_slice(&x[b * feat..(b + 1) * feat]);
    }
    let mut gws = gru.workspace(batch, 1);
    let hstate = gru.forward(&gin, &vec![0.0; batch * 256], 1, batch, &mut gws).to_vec();
    let mut hws = head.workspace(batch);
    let out = head.forward(&hstate, batch, &mut hws).to_vec();
    assert_eq!(out.len(), batch * 30);
    // Backward from the output to the depth image.
    let mut g_head = vec![0.0; head.params.len()];
    let mut d_h = vec![0.0; batch * 256];
    head.backward(&hstate, batch, &mut hws, &vec![1.0; batch * 30], &mut g_head, Some(&mut d_h));
    let mut g_gru = vec![0.0; gru.num_params()];
    let mut d_gin = vec![0.0; gin.len()];
    gru.backward(&gin, 1, batch, &mut gws, &d_h, &mut g_gru, Some(&mut d_gin), None);
    let mut d = vec![0.0; batch * feat];
    for b in 0..batch {
        d[b * feat..(b + 1) * feat].copy_from_slice(&d_gin[b * (feat + 16)..b * (feat + 16) + feat]);
    }
    let mut cin = 1;
    let mut hw_in = vec![(16, 48)];
    for spec in &convs[..2] {
        let (hh, ww) = *hw_in.last().unwrap();
        let (oh, ow) = spec.out_hw(hh, ww);
        hw_in.push(pools[hw_in.len() - 1].out_hw(oh, ow));
    }
    for (l, (conv, cws, y, pws)) in layers.iter_mut().enumerate().rev() {
        let (oh, ow) = cws.out_hw();
        let mut dy = vec![0.0; batch * conv.spec.out_channels * oh * ow];
        pools[l].backward(batch, pws, &d, &mut dy);
        act.backward(&mut dy, y);
        let mut g = vec![0.0; conv.spec.num_params()];
        let (hh, ww) = hw_in[l];
        let mut dx = vec![0.0; batch * conv.spec.in_channels * hh * ww];
        conv.backward(batch, cws, &dy, &mut g, Some(&mut dx));
        assert!(g.iter().all(|v| v.is_finite()) && g.iter().any(|&v| v != 0.0), "conv {l} gradient");
        cin = conv.spec.in_channels;
        d = dx;
    }
    assert_eq!((cin, d.len()), (1, batch * 16 * 48));
    assert!(d.iter().any(|&v| v != 0.0));
}

/// A GRU with a linear read-out learns to output its input delayed by two steps: the mean
/// squared error falls from ≈ 1 (what any memoryless predictor gets) to below 2e-3 (1e-4
/// measured). Cutting the gradient through the recurrent products (keeping only the direct
/// z ⊙ h path) left 5.5e-3 in the same 600 steps, so the bound needs correct BPTT.
#[test]
fn gru_learns_a_delayed_copy() {
    let mut rng = Rng::new(15);
    let (t, batch, nh, delay) = (12, 32, 16, 2);
    let mut gru = Gru::new(1, nh, &mut rng);
    let mut head = Mlp::new(MlpSpec { sizes: vec![nh, 1], hidden: Activation::Identity, output: Activation::Identity }, &mut rng);
    let mut gws = gru.workspace(batch, t);
    let mut hws = head.workspace(t * batch);
    let (mut opt_g, mut opt_h) = (Adam::new(gru.num_params()), Adam::new(head.params.len()));
    let (mut g_gru, mut g_head) = (vec![0.0; gru.num_params()], vec![0.0; head.params.len()]);
    let mut d_hs = vec![0.0; t * batch * nh];
    let mut d_y = vec![0.0; t * batch];
    let h0 = vec![0.0; batch * nh];
    let counted = ((t - delay) * batch) as f32;
    let mut run = |gru: &mut Gru, head: &mut Mlp, rng: &mut Rng, train: bool| -> f32 {
        let xs = randn(rng, t * batch);
        let hs = gru.forward(&xs, &h0, t, batch, &mut gws).to_vec();
        let y = head.forward(&hs, t * batch, &mut hws);
        let mut loss = 0.0;
        for s in 0..t {
            for b in 0..batch {
                let k = s * batch + b;
                d_y[k] = if s >= delay {
                    let e = y[k] - xs[(s - delay) * batch + b];
                    loss += e * e / counted;
                    2.0 * e / counted
                } else {
                    0.0
                };
            }
        }
        if train {
            head.backward(&hs, t * batch, &mut hws, &d_y, &mut g_head, Some(&mut d_hs));
            gru.backward(&xs, t, batch, &mut gws, &d_hs, &mut g_gru, None, None);
            opt_h.step(&mut head.params, &g_head, 1e-2);
            opt_g.step(&mut gru.params, &g_gru, 1e-2);
        }
        loss
    };
    let before = run(&mut gru, &mut head, &mut rng, false);
    for _ in 0..600 {
        run(&mut gru, &mut head, &mut rng, true);
    }
    let after: f32 = (0..4).map(|_| run(&mut gru, &mut head, &mut rng, false)).sum::<f32>() / 4.0;
    println!("delayed copy: MSE {before:.3} before, {after:.4} after 600 steps");
    assert!(before > 0.5, "{before}");
    assert!(after < 2e-3, "GRU did not learn the delayed copy: MSE {after}");
}
