//! Times the default small SegNet ([`SegNetSpec::small`]) on one 48 × 64 RGB image on the
//! calling thread (every product is `Par::Seq`): forward alone, and forward + cross-entropy +
//! backward + AdamW step. `cargo run --release -p hilo-learn --example bench_segnet`.

use hilo_learn::nn::{softmax_cross_entropy, SegNet, SegNetSpec};
use hilo_learn::rng::Rng;
use std::time::Instant;

fn main() {
    let (h, w, classes) = (48, 64, 3);
    let px = h * w;
    let mut rng = Rng::new(0);
    let mut net = SegNet::new(SegNetSpec::small(h, w, classes), &mut rng);
    println!("params: {}, gemm kernel: {}", net.num_params(), hilo_learn::nn::gemm::kernel_name());
    for batch in [1usize, 8] {
        let mut ws = net.workspace(batch);
        let mut grad = net.grad();
        let mut opt = net.optimizer(1e-3, 0.0);
        let mut images = vec![0.0f32; batch * 3 * px];
        rng.fill_normal_f32(&mut images);
        let labels: Vec<u8> = (0..batch * px).map(|i| (i % classes) as u8).collect();
        let mut d_logits = vec![0.0f32; batch * classes * px];
        let reps = 200 / batch;
        for _ in 0..10 {
            net.forward(&images, batch, &mut ws);
        }
        let t = Instant::now();
        for _ in 0..reps {
            net.forward(&images, batch, &mut ws);
            std::hint::black_box(ws.logits(batch));
        }
        let fwd = t.elapsed().as_secs_f64() / (reps * batch) as f64;
        let t = Instant::now();
        for _ in 0..reps {
            net.forward(&images, batch, &mut ws);
            softmax_cross_entropy(ws.logits(batch), &labels, batch, classes, px, None, &mut d_logits);
            net.backward(batch, &mut ws, Some(&d_logits), None, &mut grad);
            net.apply(&mut opt, &mut grad);
        }
        let step = t.elapsed().as_secs_f64() / (reps * batch) as f64;
        println!("batch {batch}: forward {:.3} ms/image, forward + CE + backward + AdamW {:.3} ms/image", fwd * 1e3, step * 1e3);
    }
}
