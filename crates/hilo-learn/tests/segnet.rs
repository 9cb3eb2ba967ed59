//! Segmentation network and speed head: same-padded conv, upsampling, ReLU, softmax
//! cross-entropy, the whole SegNet (from a logits loss and from an embedding loss) and the
//! SpeedHead against central finite differences (losses accumulated in f64); a segmentation
//! learning test that needs spatial context, and a speed-head learning test.

use hilo_learn::nn::{
    argmax_classes, mse_loss, one_hot, rect_mask, softmax_cross_entropy, Pad2d, Relu, SameConv2d, SegNet, SegNetSpec, SpeedHead, Upsample2x,
};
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

/// Checks `analytic` against central differences of `loss` over the entries `idx` of `x`
/// (error relative to 1 + |fd|).
fn check_fd_at(name: &str, x: &mut [f32], analytic: &[f32], idx: impl Iterator<Item = usize>, eps: f32, tol: f64, mut loss: impl FnMut(&[f32]) -> f64) -> usize {
    assert_eq!(x.len(), analytic.len(), "{name}");
    let mut checked = 0;
    for i in idx {
        let x0 = x[i];
        x[i] = x0 + eps;
        let lp = loss(x);
        x[i] = x0 - eps;
        let lm = loss(x);
        x[i] = x0;
        let fd = (lp - lm) / (2.0 * (eps as f64));
        let err = (analytic[i] as f64 - fd).abs() / (1.0 + fd.abs());
        assert!(err < tol, "{name}[{i}]: analytic {} vs finite difference {fd}", analytic[i]);
        checked += 1;
    }
    checked
}

/// Central differences of `loss` over every entry of a parameter block of a ReLU / max-pool
/// network, which is only piecewise smooth: a unit whose pre-activation lies within ±eps of a
/// kink makes an entry's difference wrong, so up to 10 % of the entries may miss; the others
/// must match to 1 % of the difference plus 0.2 % of the block's largest gradient. A wrong
/// backward (a dropped path, a transposed weight) misses on most entries.
fn check_fd_piecewise(name: &str, x: &mut [f32], analytic: &[f32], eps: f32, mut loss: impl FnMut(&[f32]) -> f64) {
    assert_eq!(x.len(), analytic.len(), "{name}");
    let scale = analytic.iter().fold(0.0f64, |m, &a| m.max(a.abs() as f64));
    assert!(scale > 0.0, "{name}: zero gradient");
    let mut misses = Vec::new();
    for i in 0..x.len() {
        let x0 = x[i];
        x[i] = x0 + eps;
        let lp = loss(x);
        x[i] = x0 - eps;
        let lm = loss(x);
        x[i] = x0;
        let fd = (lp - lm) / (2.0 * eps as f64);
        let a = analytic[i] as f64;
        if (a - fd).abs() > 1e-2 * fd.abs() + 2e-3 * scale {
            misses.push((i, a, fd));
        }
    }
    println!("{name}: {} of {} entries off (kinks)", misses.len(), x.len());
    assert!(misses.len() * 10 <= x.len(), "{name}: {} of {} entries differ from finite differences (block scale {scale}), e.g. (index, analytic, fd) {:?}", misses.len(), x.len(), &misses[..misses.len().min(4)]);
}

fn check_fd(name: &str, x: &mut [f32], analytic: &[f32], eps: f32, tol: f64, loss: impl FnMut(&[f32]) -> f64) {
    let n = x.len();
    assert_eq!(check_fd_at(name, x, analytic, 0..n, eps, tol, loss), n);
}

#[test]
fn segnet_pad_and_same_conv_gradients_match_finite_differences() {
    let mut rng = Rng::new(21);
    // Pad2d: zero border, crop back.
    let pad = Pad2d { pad: (1, 2) };
    let x: Vec<f32> = (0..2 * 2 * 3).map(|v| v as f32 + 1.0).collect();
    let mut y = vec![f32::NAN; 2 * 4 * 7];
    pad.forward(&x, 2, (2, 3), &mut y);
    assert_eq!(&y[7..14], &[0.0, 0.0, 1.0, 2.0, 3.0, 0.0, 0.0]);
    assert!(y[..7].iter().chain(&y[21..28]).all(|&v| v == 0.0));
    assert_eq!(y[28 + 7 + 2], 7.0);
    let mut back = vec![0.0; x.len()];
    pad.backward(&y, 2, (2, 3), &mut back);
    assert_eq!(back, x);

    let (batch, h, w) = (2, 5, 6);
    for k in [3, 1] {
        let conv = SameConv2d::new(2, 3, k, &mut rng);
        let mut ws = conv.workspace(batch, h, w);
        let mut x = randn(&mut rng, batch * 2 * h * w);
        let y = conv.forward(&x, batch, &mut ws).to_vec();
        assert_eq!(y.len(), batch * 3 * h * w);
        // Corner output (b 1, o 2, y 0, x 5) against the definition with zero padding.
        let p = &conv.conv.params;
        let (b, o, oy, ox) = (1, 2, 0, 5);
        let r = (k / 2) as isize;
        let mut want = p[3 * 2 * k * k + o] as f64;
        for ci in 0..2 {
            for i in 0..k {
                for j in 0..k {
                    let (yy, xx) = (oy as isize + i as isize - r, ox as isize + j as isize - r);
                    if yy >= 0 && yy < h as isize && xx >= 0 && xx < w as isize {
                        want += p[((o * 2 + ci) * k + i) * k + j] as f64 * x[((b * 2 + ci) * h + yy as usize) * w + xx as usize] as f64;
                    }
                }
            }
        }
        assert!((y[((b * 3 + o) * h + oy) * w + ox] as f64 - want).abs() < 1e-5, "k {k}");
        let c = randn(&mut rng, y.len());
        let mut grad = vec![0.0; p.len()];
        let mut dx = vec![0.0; x.len()];
        conv.backward(batch, &mut ws, &c, &mut grad, Some(&mut dx));
        let mut ws2 = conv.workspace(batch, h, w);
        let xc = x.clone();
        let mut params = p.clone();
        check_fd("same conv dW", &mut params, &grad, 1e-2, 1e-3, |pp| {
            let mut cv = conv.clone();
            cv.conv.params.copy_from_slice(pp);
            dot(&c, cv.forward(&xc, batch, &mut ws2))
        });
        check_fd("same conv dx", &mut x, &dx, 1e-2, 1e-3, |xx| dot(&c, conv.forward(xx, batch, &mut ws2)));
        // Without d_input the parameter gradient is the same.
        conv.forward(&x, batch, &mut ws);
        let mut g2 = vec![0.0; grad.len()];
        conv.backward(batch, &mut ws, &c, &mut g2, None);
        assert_eq!(g2, grad);
    }
}

#[test]
fn segnet_upsample_and_relu_gradients_match_finite_differences() {
    let mut rng = Rng::new(22);
    let (planes, h, w) = (3, 3, 4);
    let mut x = randn(&mut rng, planes * h * w);
    let mut y = vec![0.0; planes * 4 * h * w];
    Upsample2x.forward(&x, planes, (h, w), &mut y);
    for pl in 0..planes {
        for yy in 0..2 * h {
            for xx in 0..2 * w {
                assert_eq!(y[(pl * 2 * h + yy) * 2 * w + xx], x[(pl * h + yy / 2) * w + xx / 2]);
            }
        }
    }
    let c = randn(&mut rng, y.len());
    let mut dx = vec![0.0; x.len()];
    Upsample2x.backward(&c, planes, (h, w), &mut dx);
    let mut buf = y.clone();
    check_fd("upsample dx", &mut x, &dx, 1e-2, 1e-4, |xx| {
        Upsample2x.forward(xx, planes, (h, w), &mut buf);
        dot(&c, &buf)
    });
    // ReLU, away from the kink.
    let mut x: Vec<f32> = randn(&mut rng, 40).iter().map(|&v| if v.abs() < 0.05 { v + 0.1 } else { v }).collect();
    let c = randn(&mut rng, x.len());
    let mut y = x.clone();
    Relu.forward(&mut y);
    assert!(y.iter().zip(&x).all(|(&a, &b)| a == b.max(0.0)));
    let mut d = c.clone();
    Relu.backward(&mut d, &y);
    check_fd("relu", &mut x, &d, 1e-3, 1e-3, |xx| {
        let mut v = xx.to_vec();
        Relu.forward(&mut v);
        dot(&c, &v)
    });
}

#[test]
fn segnet_softmax_cross_entropy_is_stable_and_its_gradient_matches_finite_differences() {
    let mut rng = Rng::new(23);
    // One pixel by hand: logits (1, 2, 3), label 0.
    let mut d = vec![0.0; 3];
    let l = softmax_cross_entropy(&[1.0, 2.0, 3.0], &[0], 1, 3, 1, None, &mut d);
    let lse = (1f64.exp() + 2f64.exp() + 3f64.exp()).ln();
    assert!((l as f64 - (lse - 1.0)).abs() < 1e-6);
    assert!((d[0] as f64 - ((1.0 - lse).exp() - 1.0)).abs() < 1e-6 && (d[2] as f64 - (3.0 - lse).exp()).abs() < 1e-6);
    // Large logits stay finite (shifted by the maximum).
    let l = softmax_cross_entropy(&[1000.0, -1000.0, 999.0], &[2], 1, 3, 1, None, &mut d);
    assert!((l as f64 - (1.0 + (1.0 + (-1.0f64).exp()).ln())).abs() < 1e-5 && d.iter().all(|v| v.is_finite()));
    // Every pixel ignored: zero loss and gradient.
    assert_eq!(softmax_cross_entropy(&[1.0, 2.0, 3.0], &[7], 1, 3, 1, Some(7), &mut d), 0.0);
    assert!(d.iter().all(|&v| v == 0.0));
    // Gradient against finite differences, with ignored pixels.
    let (batch, classes, pixels, ignore) = (2, 4, 9, 255u8);
    let mut logits: Vec<f32> = randn(&mut rng, batch * classes * pixels).iter().map(|v| 2.0 * v).collect();
    let labels: Vec<u8> = (0..batch * pixels).map(|i| if i % 5 == 3 { ignore } else { rng.below(classes) as u8 }).collect();
    let mut dl = vec![0.0; logits.len()];
    softmax_cross_entropy(&logits, &labels, batch, classes, pixels, Some(ignore), &mut dl);
    for b in 0..batch {
        for p in 0..pixels {
            let g: Vec<f32> = (0..classes).map(|c| dl[(b * classes + c) * pixels + p]).collect();
            assert!(g.iter().sum::<f32>().abs() < 1e-6, "softmax gradient sums to zero per pixel");
            if labels[b * pixels + p] == ignore {
                assert!(g.iter().all(|&v| v == 0.0));
            }
        }
    }
    let mut scratch = dl.clone();
    check_fd("softmax CE", &mut logits, &dl, 1e-3, 1e-3, |z| softmax_cross_entropy(z, &labels, batch, classes, pixels, Some(ignore), &mut scratch) as f64);
    // Argmax and one-hot.
    let mut pred = vec![0u8; batch * pixels];
    argmax_classes(&logits, batch, classes, pixels, &mut pred);
    for (i, &k) in pred.iter().enumerate() {
        let (b, p) = (i / pixels, i % pixels);
        let best = (0..classes).max_by(|&a, &c| logits[(b * classes + a) * pixels + p].total_cmp(&logits[(b * classes + c) * pixels + p])).unwrap();
        assert_eq!(k as usize, best);
    }
    let mut oh = vec![0.5; batch * classes * pixels];
    one_hot(&pred, batch, classes, pixels, &mut oh);
    assert_eq!(oh.iter().sum::<f32>(), (batch * pixels) as f32);
    assert_eq!(oh[(classes + pred[pixels] as usize) * pixels], 1.0);
}

fn tiny_net(rng: &mut Rng) -> SegNet {
    // Two decoder steps: the first skip matches channels (4 = 4), the second needs a 1×1 (3 → 4).
    let spec = SegNetSpec { height: 8, width: 8, in_channels: 3, encoder: vec![3, 4, 4], embedding: 5, classes: 3 };
    let net = SegNet::new(spec, rng);
    assert!(net.skips[0].is_none() && net.skips[1].is_some());
    net
}

/// The whole network's parameter gradient — from a logits (cross-entropy) loss, from a loss on
/// the embedding alone, and from both at once — matches central finite differences in every
/// block (every parameter is probed; at most 10 % may sit at a ReLU / pool kink, 3 of 84 here).
#[test]
fn segnet_gradients_match_finite_differences() {
    let mut rng = Rng::new(32);
    let net = tiny_net(&mut rng);
    let (batch, px, e, k) = (2, 64, 5, 3);
    let images = randn(&mut rng, batch * 3 * px);
    let labels: Vec<u8> = (0..batch * px).map(|i| if i % 7 == 0 { 255 } else { rng.below(k) as u8 }).collect();
    let c = randn(&mut rng, batch * e * px);
    let mut ws = net.workspace(batch);
    let names = net.block_names();
    assert_eq!(names, ["enc0", "enc1", "enc2", "dec0", "dec1", "skip1", "head"]);
    let mut d_logits = vec![0.0; batch * k * px];
    for case in ["logits", "embedding", "both"] {
        let (use_l, use_e) = (case != "embedding", case != "logits");
        let loss = |net: &SegNet, ws: &mut hilo_learn::nn::SegNetWorkspace, d: &mut [f32]| -> f64 {
            net.forward(&images, batch, ws);
            let mut l = 0.0;
            if use_l {
                l += softmax_cross_entropy(ws.logits(batch), &labels, batch, k, px, Some(255), d) as f64;
            }
            if use_e {
                l += 0.1 * dot(&c, ws.embedding(batch));
            }
            l
        };
        loss(&net, &mut ws, &mut d_logits);
        let ce: Vec<f32> = c.iter().map(|v| 0.1 * v).collect();
        let mut grad = net.grad();
        net.backward(batch, &mut ws, use_l.then_some(&d_logits[..]), use_e.then_some(&ce[..]), &mut grad);
        assert!(grad.norm() > 0.0);
        if case == "embedding" {
            assert!(grad.blocks[names.len() - 1].iter().all(|&g| g == 0.0), "the head gets no gradient from an embedding loss");
        }
        let mut probe = net.clone();
        let mut ws2 = net.workspace(batch);
        let mut dscratch = d_logits.clone();
        for (blk, name) in names.iter().enumerate() {
            if case == "embedding" && *name == "head" {
                continue;
            }
            let mut params = net.blocks()[blk].to_vec();
            check_fd_piecewise(&format!("{case}: {name}"), &mut params, &grad.blocks[blk], 1e-3, |p| {
                probe.set_block(blk, p);
                loss(&probe, &mut ws2, &mut dscratch)
            });
            probe.set_block(blk, net.blocks()[blk]);
        }
    }
}

/// Same-padded `k × k` conv of one `[ic, h, w]` map in f64, straight from the definition.
fn ref_conv(x: &[f64], ic: usize, (h, w): (usize, usize), p: &[f32], oc: usize, k: usize) -> Vec<f64> {
    let r = (k / 2) as isize;
    let mut y = vec![0.0; oc * h * w];
    for o in 0..oc {
        for yy in 0..h {
            for xx in 0..w {
                let mut s = p[oc * ic * k * k + o] as f64;
                for ci in 0..ic {
                    for i in 0..k {
                        for j in 0..k {
                            let (sy, sx) = (yy as isize + i as isize - r, xx as isize + j as isize - r);
                            if sy >= 0 && sy < h as isize && sx >= 0 && sx < w as isize {
                                s += p[((o * ic + ci) * k + i) * k + j] as f64 * x[(ci * h + sy as usize) * w + sx as usize];
                            }
                        }
                    }
                }
                y[(o * h + yy) * w + xx] = s;
            }
        }
    }
    y
}

fn ref_relu(v: Vec<f64>) -> Vec<f64> {
    v.into_iter().map(|x| x.max(0.0)).collect()
}

fn ref_pool(x: &[f64], c: usize, (h, w): (usize, usize)) -> Vec<f64> {
    let mut y = vec![0.0; c * h * w / 4];
    for ch in 0..c {
        for yy in 0..h / 2 {
            for xx in 0..w / 2 {
                y[(ch * h / 2 + yy) * w / 2 + xx] = (0..4).map(|q| x[(ch * h + 2 * yy + q / 2) * w + 2 * xx + q % 2]).fold(f64::NEG_INFINITY, f64::max);
            }
        }
    }
    y
}

fn ref_up_add(x: &[f64], c: usize, (h, w): (usize, usize), skip: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; c * h * w * 4];
    for ch in 0..c {
        for yy in 0..2 * h {
            for xx in 0..2 * w {
                let k = (ch * 2 * h + yy) * 2 * w + xx;
                y[k] = x[(ch * h + yy / 2) * w + xx / 2] + skip[k];
            }
        }
    }
    y
}

/// The forward pass is the intended architecture: an f64 reference written from the
/// definitions (same conv + ReLU, 2×2 max pool, nearest ×2 upsampling plus the skip — through a
/// 1×1 conv where channels differ — then same conv + ReLU, 1×1 head) gives the same embedding
/// and logits.
#[test]
fn segnet_forward_matches_a_direct_reference() {
    let mut rng = Rng::new(29);
    let net = tiny_net(&mut rng);
    let (batch, hw, px) = (2, (8, 8), 64);
    let images = randn(&mut rng, batch * 3 * px);
    let mut ws = net.workspace(batch);
    net.forward(&images, batch, &mut ws);
    let (mut worst_e, mut worst_l) = (0.0f64, 0.0f64);
    for b in 0..batch {
        let x: Vec<f64> = images[b * 3 * px..(b + 1) * 3 * px].iter().map(|&v| v as f64).collect();
        let e0 = ref_relu(ref_conv(&x, 3, hw, &net.encoder[0].conv.params, 3, 3));
        let e1 = ref_relu(ref_conv(&ref_pool(&e0, 3, hw), 3, (4, 4), &net.encoder[1].conv.params, 4, 3));
        let e2 = ref_relu(ref_conv(&ref_pool(&e1, 4, (4, 4)), 4, (2, 2), &net.encoder[2].conv.params, 4, 3));
        let d0 = ref_relu(ref_conv(&ref_up_add(&e2, 4, (2, 2), &e1), 4, (4, 4), &net.decoder[0].conv.params, 4, 3));
        let skip = ref_conv(&e0, 3, hw, &net.skips[1].as_ref().expect("3 → 4 skip").params, 4, 1);
        let emb = ref_relu(ref_conv(&ref_up_add(&d0, 4, (4, 4), &skip), 4, hw, &net.decoder[1].conv.params, 5, 3));
        let logits = ref_conv(&emb, 5, hw, &net.head.params, 3, 1);
        for (r, &g) in emb.iter().zip(&ws.embedding(batch)[b * 5 * px..]) {
            worst_e = worst_e.max((r - g as f64).abs() / (1.0 + r.abs()));
        }
        for (r, &g) in logits.iter().zip(&ws.logits(batch)[b * 3 * px..]) {
            worst_l = worst_l.max((r - g as f64).abs() / (1.0 + r.abs()));
        }
    }
    assert!(worst_e < 1e-5 && worst_l < 1e-5, "embedding off by {worst_e}, logits by {worst_l}");
}

/// One image of a batch gives the same outputs alone; the checkpoint tensors restore the
/// network; spec misuse panics with a message.
#[test]
fn segnet_batches_are_independent_and_tensors_round_trip() {
    let mut rng = Rng::new(25);
    let net = SegNet::new(SegNetSpec::small(16, 24, 4), &mut rng);
    assert_eq!(net.encoder.len(), 3);
    assert_eq!(net.decoder.len(), 2);
    let px = 16 * 24;
    let images = randn(&mut rng, 2 * 3 * px);
    let mut ws = net.workspace(3);
    net.forward(&images, 2, &mut ws);
    let (emb, logits) = (ws.embedding(2).to_vec(), ws.logits(2).to_vec());
    assert_eq!((emb.len(), logits.len()), (2 * 16 * px, 2 * 4 * px));
    assert!(emb.iter().all(|&v| v >= 0.0) && emb.iter().any(|&v| v > 0.0), "the embedding is a ReLU output");
    net.forward(&images[3 * px..], 1, &mut ws);
    assert_eq!(ws.embedding(1), &emb[16 * px..]);
    assert_eq!(ws.logits(1), &logits[4 * px..]);
    let mut classes = vec![0u8; px];
    net.predict_classes(&ws, 1, &mut classes);
    assert!(classes.iter().all(|&c| c < 4));

    let tensors = net.to_tensors("seg.");
    assert!(tensors.contains_key("seg.head") && tensors.contains_key("seg.skip1"));
    let mut other = SegNet::new(SegNetSpec::small(16, 24, 4), &mut Rng::new(99));
    assert_ne!(other, net);
    other.load_tensors(&tensors, "seg.").expect("load");
    assert_eq!(other, net);
    let mut partial = tensors.clone();
    partial.remove("seg.dec1");
    let err = other.load_tensors(&partial, "seg.").unwrap_err().to_string();
    assert!(err.contains("seg.dec1"), "{err}");

    let head = SpeedHead::new(16, 20, &mut rng);
    let mut h2 = SpeedHead::new(16, 20, &mut Rng::new(1));
    h2.load_tensors(&head.to_tensors("speed."), "speed.").expect("load head");
    assert_eq!(h2, head);
}

#[test]
#[should_panic(expected = "is not divisible by 2^2 = 4")]
fn segnet_rejects_image_sizes_the_pools_cannot_halve() {
    SegNet::new(SegNetSpec::small(48, 62, 3), &mut Rng::new(0));
}

#[test]
#[should_panic(expected = "segnet: batch 3 exceeds the workspace capacity 2")]
fn segnet_rejects_a_batch_above_capacity() {
    let net = SegNet::new(SegNetSpec::small(8, 8, 2), &mut Rng::new(0));
    let mut ws = net.workspace(2);
    net.forward(&[0.0; 3 * 3 * 64], 3, &mut ws);
}

/// Speed head: parameter and feature gradients against finite differences (mask with a repeated
/// pixel; no gradient outside it), the speed map's masked mean is the forward output, MSE.
#[test]
fn segnet_speed_head_gradients_match_finite_differences() {
    let mut rng = Rng::new(26);
    let (d, hidden, batch, h, w) = (4, 5, 3, 5, 6);
    let px = h * w;
    let head = SpeedHead::new(d, hidden, &mut rng);
    let mut mask = rect_mask(h, w, 2..5, 1..4);
    assert_eq!(mask.len(), 9);
    assert_eq!(mask[0], 2 * w + 1);
    mask.push(2 * w + 1);
    let mut ws = head.workspace(batch, px, &mask);
    let mut feats = randn(&mut rng, batch * d * px);
    let c = randn(&mut rng, batch);
    let out = head.forward(&feats, batch, &mut ws).to_vec();
    assert_eq!(out.len(), batch);
    let mut grad = vec![0.0; head.num_params()];
    let mut df = vec![0.0; feats.len()];
    head.backward(batch, &mut ws, &c, &mut grad, Some(&mut df));
    for b in 0..batch {
        for ch in 0..d {
            for p in 0..px {
                if !mask.contains(&p) {
                    assert_eq!(df[(b * d + ch) * px + p], 0.0);
                }
            }
        }
    }
    let mut ws2 = head.workspace(batch, px, &mask);
    let fc = feats.clone();
    let mut params = head.params.clone();
    check_fd("speed head dθ", &mut params, &grad, 1e-3, 1e-3, |p| {
        let hh = SpeedHead { params: p.to_vec(), ..head.clone() };
        dot(&c, hh.forward(&fc, batch, &mut ws2))
    });
    check_fd("speed head d_features", &mut feats, &df, 1e-3, 1e-3, |f| dot(&c, head.forward(f, batch, &mut ws2)));
    // The map over a whole image, averaged over the mask, is the forward output.
    let mut map = vec![0.0; px];
    for b in 0..batch {
        head.speed_map(&feats[b * d * px..(b + 1) * d * px], &mut ws, &mut map);
        let mean = mask.iter().map(|&p| map[p] as f64).sum::<f64>() / mask.len() as f64;
        assert!((mean - out[b] as f64).abs() < 1e-5, "image {b}: map mean {mean} vs {}", out[b]);
    }
    // MSE and its gradient.
    let mut pred = vec![0.5f32, -1.0, 2.0];
    let target = [1.0f32, -1.0, 0.0];
    let mut dp = vec![0.0; 3];
    let l = mse_loss(&pred, &target, &mut dp);
    assert!((l - (0.25 + 4.0) / 3.0).abs() < 1e-6);
    let mut s = dp.clone();
    check_fd("mse", &mut pred, &dp, 1e-3, 1e-3, |p| mse_loss(p, &target, &mut s) as f64);
}

const COLOURS: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.5, 0.0, 0.0], [0.0, 1.5, 0.0]];

/// Synthetic scenes: background class 0 with two random rectangles of class 1 or 2; each pixel
/// is its class colour plus N(0, 0.8²) noise per channel.
fn scenes(rng: &mut Rng, n: usize, h: usize, w: usize, images: &mut [f32], labels: &mut [u8]) {
    let px = h * w;
    for b in 0..n {
        let lab = &mut labels[b * px..(b + 1) * px];
        lab.fill(0);
        for _ in 0..2 {
            let class = 1 + rng.below(2) as u8;
            let (rh, rw) = (4 + rng.below(7), 4 + rng.below(7));
            let (y0, x0) = (rng.below(h - rh + 1), rng.below(w - rw + 1));
            for y in y0..y0 + rh {
                lab[y * w + x0..y * w + x0 + rw].fill(class);
            }
        }
        for c in 0..3 {
            for p in 0..px {
                images[(b * 3 + c) * px + p] = COLOURS[lab[p] as usize][c] + 0.8 * rng.normal() as f32;
            }
        }
    }
}

/// Nearest-colour classification of each pixel on its own: what a net without spatial context
/// could reach at best (≈ 0.8 here).
fn per_pixel_accuracy(images: &[f32], labels: &[u8], n: usize, px: usize) -> f64 {
    let mut hits = 0;
    for b in 0..n {
        for p in 0..px {
            let best = (0..3)
                .min_by(|&a, &c| {
                    let dist = |k: usize| (0..3).map(|ch| (images[(b * 3 + ch) * px + p] - COLOURS[k][ch]).powi(2)).sum::<f32>();
                    dist(a).total_cmp(&dist(c))
                })
                .unwrap();
            hits += usize::from(best as u8 == labels[b * px + p]);
        }
    }
    hits as f64 / (n * px) as f64
}

/// A small SegNet trained from scratch for 300 AdamW steps of 8 fresh 16 × 16 scenes segments
/// held-out scenes with ≥ 0.9 pixel accuracy, above both chance (≈ 0.6 background) and the
/// best per-pixel colour classifier (≈ 0.8): it has to use spatial context through the
/// encoder–decoder. A wrong backward (e.g. a dropped skip or pool path) stays well below.
#[test]
fn segnet_learns_to_segment_noisy_rectangles() {
    let mut rng = Rng::new(27);
    let (h, w, batch) = (16, 16, 8);
    let px = h * w;
    let mut net = SegNet::new(SegNetSpec::small(h, w, 3), &mut rng);
    let mut ws = net.workspace(batch);
    let mut grad = net.grad();
    let mut opt = net.optimizer(3e-3, 1e-4);
    let (mut images, mut labels) = (vec![0.0; batch * 3 * px], vec![0u8; batch * px]);
    let mut d_logits = vec![0.0; batch * 3 * px];
    let start = std::time::Instant::now();
    let (mut first, mut last) = (0.0, 0.0);
    for step in 0..300 {
        scenes(&mut rng, batch, h, w, &mut images, &mut labels);
        net.forward(&images, batch, &mut ws);
        let loss = softmax_cross_entropy(ws.logits(batch), &labels, batch, 3, px, None, &mut d_logits);
        net.backward(batch, &mut ws, Some(&d_logits), None, &mut grad);
        net.apply(&mut opt, &mut grad);
        if step == 0 {
            first = loss;
        }
        last = 0.9 * last + 0.1 * loss;
    }
    let train_s = start.elapsed().as_secs_f64();
    let mut test_rng = Rng::new(1234);
    let (mut hits, mut total, mut baseline, mut background) = (0usize, 0usize, 0.0, 0usize);
    let mut pred = vec![0u8; batch * px];
    for _ in 0..4 {
        scenes(&mut test_rng, batch, h, w, &mut images, &mut labels);
        net.forward(&images, batch, &mut ws);
        net.predict_classes(&ws, batch, &mut pred);
        hits += pred.iter().zip(&labels).filter(|(a, b)| a == b).count();
        total += batch * px;
        background += labels.iter().filter(|&&l| l == 0).count();
        baseline += per_pixel_accuracy(&images, &labels, batch, px) / 4.0;
    }
    let acc = hits as f64 / total as f64;
    let chance = background as f64 / total as f64;
    println!("segnet: CE {first:.3} -> {last:.3} in {train_s:.2} s; held-out accuracy {acc:.3} (background share {chance:.3}, per-pixel colour classifier {baseline:.3})");
    assert!(baseline < 0.86, "the task must need spatial context: per-pixel accuracy {baseline}");
    assert!(acc >= 0.9, "held-out pixel accuracy {acc} (per-pixel baseline {baseline}, background {chance})");
}

/// The speed head on fixed one-hot class features learns a per-class speed from per-image
/// masked means only: held-out MSE below 1e-3 (targets spread ≈ 0.03), and its speed map
/// recovers each class's speed at every pixel.
#[test]
fn segnet_speed_head_learns_per_class_speeds() {
    let mut rng = Rng::new(28);
    let (h, w, n, classes) = (16, 16, 64, 3);
    let px = h * w;
    let speeds = [1.0f32, 0.5, 0.1];
    let mask = rect_mask(h, w, 6..16, 3..13);
    let (mut images, mut labels) = (vec![0.0; n * 3 * px], vec![0u8; n * px]);
    let mut data = |rng: &mut Rng| {
        scenes(rng, n, h, w, &mut images, &mut labels);
        let mut feats = vec![0.0; n * classes * px];
        one_hot(&labels, n, classes, px, &mut feats);
        let target: Vec<f32> = (0..n).map(|b| mask.iter().map(|&p| speeds[labels[b * px + p] as usize]).sum::<f32>() / mask.len() as f32).collect();
        (feats, target)
    };
    let (train_x, train_y) = data(&mut rng);
    let (test_x, test_y) = data(&mut rng);
    let mut head = SpeedHead::new(classes, 20, &mut rng);
    let mut ws = head.workspace(n, px, &mask);
    let mut opt = head.optimizer(1e-2, 0.0);
    let mut grad = vec![0.0; head.num_params()];
    let mut d_out = vec![0.0; n];
    let mean = test_y.iter().sum::<f32>() / n as f32;
    let spread = test_y.iter().map(|y| (y - mean).powi(2)).sum::<f32>() / n as f32;
    let before = mse_loss(head.forward(&test_x, n, &mut ws), &test_y, &mut d_out);
    for _ in 0..600 {
        let pred = head.forward(&train_x, n, &mut ws);
        mse_loss(pred, &train_y, &mut d_out);
        head.backward(n, &mut ws, &d_out, &mut grad, None);
        head.apply(&mut opt, &mut grad);
    }
    let after = mse_loss(head.forward(&test_x, n, &mut ws), &test_y, &mut d_out);
    let mut map = vec![0.0; px];
    head.speed_map(&test_x[..classes * px], &mut ws, &mut map);
    let worst = (0..px).map(|p| (map[p] - speeds[labels[p] as usize]).abs()).fold(0.0f32, f32::max);
    println!("speed head: held-out MSE {before:.4} -> {after:.6} (target variance {spread:.4}); speed map worst error {worst:.3}");
    assert!(spread > 5e-3, "targets must vary: {spread}");
    assert!(after < 1e-3 && after < 0.05 * spread, "held-out MSE {after} (variance {spread})");
    assert!(worst < 0.1, "speed map worst per-pixel error {worst}");
}

