//! Cross-check of the hand-written MLP against candle's autograd (forward outputs, parameter and
//! input gradients). Only with the non-default feature:
//! `cargo nextest run -p hilo-learn --features candle-check --test candle_check`.
#![cfg(feature = "candle-check")]

use candle_core::{Device, Tensor, Var};
use hilo_learn::nn::{Activation, Mlp, MlpSpec};
use hilo_learn::rng::Rng;

type R<T> = candle_core::Result<T>;

/// Output, ∂L/∂θ (our flat layout) and ∂L/∂X of L = Σ c ⊙ MLP(X), computed by candle.
fn candle_reference(spec: &MlpSpec, params: &[f32], x: &[f32], batch: usize, c: &[f32]) -> R<(Vec<f32>, Vec<f32>, Vec<f32>)> {
    let dev = Device::Cpu;
    let xv = Var::from_slice(&x[..batch * spec.input()], (batch, spec.input()), &dev)?;
    let mut vars = Vec::new();
    let mut h = xv.as_tensor().clone();
    for l in 0..spec.num_layers() {
        let (i, o) = (spec.sizes[l], spec.sizes[l + 1]);
        let (wo, bo) = spec.offsets(l);
        let w = Var::from_slice(&params[wo..bo], (i, o), &dev)?;
        let b = Var::from_slice(&params[bo..bo + o], o, &dev)?;
        h = h.matmul(w.as_tensor())?.broadcast_add(b.as_tensor())?;
        let act = if l + 1 == spec.num_layers() { spec.output } else { spec.hidden };
        h = match act {
            Activation::Elu => h.elu(1.0)?,
            Activation::Tanh => h.tanh()?,
            Activation::Relu => h.relu()?,
            Activation::Identity => h,
        };
        vars.push((w, b));
    }
    let ct = Tensor::from_slice(c, (batch, spec.output_dim()), &dev)?;
    let loss = (&h * &ct)?.sum_all()?;
    let grads = loss.backward()?;
    let mut g = Vec::with_capacity(params.len());
    for (w, b) in &vars {
        g.extend(grads.get(w.as_tensor()).expect("dW").flatten_all()?.to_vec1::<f32>()?);
        g.extend(grads.get(b.as_tensor()).expect("db").to_vec1::<f32>()?);
    }
    let dx = grads.get(xv.as_tensor()).expect("dX").flatten_all()?.to_vec1::<f32>()?;
    Ok((h.flatten_all()?.to_vec1::<f32>()?, g, dx))
}

/// max |a − b| / max |b| (errors relative to the scale of the reference).
fn rel_err(a: &[f32], b: &[f32]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().map(|v| v.abs() as f64).fold(1e-12, f64::max);
    a.iter().zip(b).map(|(&x, &y)| (x as f64 - y as f64).abs()).fold(0.0, f64::max) / scale
}

#[test]
fn mlp_forward_and_backward_match_candle() -> R<()> {
    let mut rng = Rng::new(21);
    let cases = [
        (MlpSpec::new(48, &[64, 32], 12, Activation::Elu), 37, false),
        (MlpSpec { sizes: vec![10, 33, 17, 3], hidden: Activation::Tanh, output: Activation::Tanh }, 5, false),
        (MlpSpec { sizes: vec![48, 256, 128, 12], hidden: Activation::Elu, output: Activation::Elu }, 4096, true),
    ];
    for (spec, batch, parallel) in cases {
        let mlp = Mlp::new(spec.clone(), &mut rng);
        let mut x = vec![0.0f32; batch * spec.input()];
        let mut c = vec![0.0f32; batch * spec.output_dim()];
        rng.fill_normal_f32(&mut x);
        rng.fill_normal_f32(&mut c);
        let ws = mlp.workspace(batch);
        let mut ws = if parallel { ws } else { ws.sequential() };
        let y = mlp.forward(&x, batch, &mut ws).to_vec();
        let mut grad = vec![0.0f32; mlp.params.len()];
        let mut dx = vec![0.0f32; x.len()];
        mlp.backward(&x, batch, &mut ws, &c, &mut grad, Some(&mut dx));
        let (y_ref, g_ref, dx_ref) = candle_reference(&spec, &mlp.params, &x, batch, &c)?;
        let (ey, eg, ex) = (rel_err(&y, &y_ref), rel_err(&grad, &g_ref), rel_err(&dx, &dx_ref));
        println!("{:?} batch {batch}: relative error output {ey:.2e}, dθ {eg:.2e}, dX {ex:.2e}", spec.sizes);
        assert!(ey < 1e-5 && eg < 1e-5 && ex < 1e-5, "{:?}: {ey:e} {eg:e} {ex:e}", spec.sizes);
    }
    Ok(())
}
