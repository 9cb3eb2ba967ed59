//! MLP forward against a naive f64 reference; backward against central finite differences of
//! that reference (f64, so the only error is the f32 arithmetic of the network under test).

use hilo_learn::nn::{Activation, Mlp, MlpSpec};
use hilo_learn::rng::Rng;

/// Relative tolerance of an f32 gradient against an f64 finite difference.
const GRAD_RTOL: f64 = 2e-3;
/// Absolute floor of that comparison.
const GRAD_ATOL: f64 = 2e-4;

fn act64(a: Activation, z: f64) -> f64 {
    match a {
        Activation::Elu => if z > 0.0 { z } else { z.exp_m1() },
        Activation::Tanh => z.tanh(),
        Activation::Relu => z.max(0.0),
        Activation::Identity => z,
    }
}

fn forward64(spec: &MlpSpec, p: &[f64], x: &[f64], batch: usize) -> Vec<f64> {
    let mut cur = x.to_vec();
    for l in 0..spec.num_layers() {
        let (i, o) = (spec.sizes[l], spec.sizes[l + 1]);
        let (wo, bo) = spec.offsets(l);
        let act = if l + 1 == spec.num_layers() { spec.output } else { spec.hidden };
        let mut next = vec![0.0; batch * o];
        for r in 0..batch {
            for j in 0..o {
                let mut z = p[bo + j];
                for k in 0..i {
                    z += cur[r * i + k] * p[wo + k * o + j];
                }
                next[r * o + j] = act64(act, z);
            }
        }
        cur = next;
    }
    cur
}

fn loss64(spec: &MlpSpec, p: &[f64], x: &[f64], c: &[f64], batch: usize) -> f64 {
    forward64(spec, p, x, batch).iter().zip(c).map(|(y, c)| y * c).sum()
}

fn check(hidden: Activation, output: Activation, seed: u64) {
    let spec = MlpSpec { sizes: vec![3, 6, 5, 2], hidden, output };
    let mut rng = Rng::new(seed);
    let mlp = Mlp::new(spec.clone(), &mut rng);
    let batch = 4;
    let mut x = vec![0.0f32; batch * 3];
    rng.fill_normal_f32(&mut x);
    let mut c = vec![0.0f32; batch * 2];
    rng.fill_normal_f32(&mut c);
    let p64: Vec<f64> = mlp.params.iter().map(|&v| v as f64).collect();
    let x64: Vec<f64> = x.iter().map(|&v| v as f64).collect();
    let c64: Vec<f64> = c.iter().map(|&v| v as f64).collect();

    let mut ws = mlp.workspace(batch);
    let y = mlp.forward(&x, batch, &mut ws).to_vec();
    let y64 = forward64(&spec, &p64, &x64, batch);
    for (a, b) in y.iter().zip(&y64) {
        assert!((*a as f64 - b).abs() < 1e-5, "forward {a} vs {b}");
    }
    let mut grad = vec![f32::NAN; mlp.params.len()];
    let mut dx = vec![f32::NAN; batch * 3];
    mlp.backward(&x, batch, &mut ws, &c, &mut grad, Some(&mut dx));

    let h = 1e-6;
    let close = |an: f32, fd: f64| (an as f64 - fd).abs() <= GRAD_ATOL + GRAD_RTOL * fd.abs();
    let mut max_abs = 0.0f64;
    for k in 0..p64.len() {
        let mut pp = p64.clone();
        pp[k] += h;
        let lp = loss64(&spec, &pp, &x64, &c64, batch);
        pp[k] -= 2.0 * h;
        let lm = loss64(&spec, &pp, &x64, &c64, batch);
        let fd = (lp - lm) / (2.0 * h);
        max_abs = max_abs.max(fd.abs());
        assert!(close(grad[k], fd), "{hidden:?}/{output:?} param {k}: analytic {} vs fd {fd}", grad[k]);
    }
    assert!(max_abs > 1e-2, "gradients implausibly small: {max_abs}");
    for k in 0..x64.len() {
        let mut xp = x64.clone();
        xp[k] += h;
        let lp = loss64(&spec, &p64, &xp, &c64, batch);
        xp[k] -= 2.0 * h;
        let lm = loss64(&spec, &p64, &xp, &c64, batch);
        let fd = (lp - lm) / (2.0 * h);
        assert!(close(dx[k], fd), "input {k}: analytic {} vs fd {fd}", dx[k]);
    }
}

#[test]
fn elu_gradients_match_finite_differences() {
    check(Activation::Elu, Activation::Identity, 1);
    check(Activation::Elu, Activation::Tanh, 2);
}

#[test]
fn tanh_gradients_match_finite_differences() {
    check(Activation::Tanh, Activation::Identity, 3);
    check(Activation::Tanh, Activation::Elu, 4);
}

#[test]
fn large_batch_parallel_paths_match_small_batches() {
    // Above the element-wise parallel threshold the result must equal row-by-row evaluation.
    let spec = MlpSpec::new(8, &[64, 32], 3, Activation::Elu);
    let mut rng = Rng::new(5);
    let mlp = Mlp::new(spec, &mut rng);
    let batch = 2100;
    let mut x = vec![0.0f32; batch * 8];
    rng.fill_normal_f32(&mut x);
    let mut ws = mlp.workspace(batch);
    let y = mlp.forward(&x, batch, &mut ws).to_vec();
    let mut ws1 = mlp.workspace(1);
    for r in [0, 777, 2099] {
        let y1 = mlp.forward(&x[r * 8..r * 8 + 8], 1, &mut ws1);
        for j in 0..3 {
            assert!((y[r * 3 + j] - y1[j]).abs() < 1e-5);
        }
    }
    // Gradient of the sum over the batch equals the sum of per-row gradients.
    let ones = vec![1.0f32; batch * 3];
    let mut g = vec![0.0; mlp.params.len()];
    mlp.backward(&x, batch, &mut ws, &ones, &mut g, None);
    let mut acc = vec![0.0f64; mlp.params.len()];
    let mut g1 = vec![0.0; mlp.params.len()];
    for r in 0..batch {
        mlp.forward(&x[r * 8..r * 8 + 8], 1, &mut ws1);
        mlp.backward(&x[r * 8..r * 8 + 8], 1, &mut ws1, &ones[..3], &mut g1, None);
        acc.iter_mut().zip(&g1).for_each(|(a, &b)| *a += b as f64);
    }
    for (a, b) in g.iter().zip(&acc) {
        assert!((*a as f64 - b).abs() <= 1e-3 * (1.0 + b.abs()), "{a} vs {b}");
    }
}
