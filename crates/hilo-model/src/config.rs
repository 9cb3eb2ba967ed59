//! Configuration-space helpers: base pose access, integration on the floating base, sampling.

use crate::model::Model;
use crate::spatial::{Mat3, Se3, Vec3};
use nalgebra::{Quaternion, UnitQuaternion};

/// Base placement `world_M_base` from `q` (position and (w, x, y, z) quaternion, normalised).
#[inline]
pub fn base_placement(q: &[f64]) -> Se3 {
    Se3::new(base_rotation(q), Vec3::new(q[0], q[1], q[2]))
}

/// Base rotation matrix from the (w, x, y, z) quaternion in `q[3..7]`, normalised.
#[inline]
pub fn base_rotation(q: &[f64]) -> Mat3 {
    let (w, x, y, z) = (q[3], q[4], q[5], q[6]);
    let n2 = w * w + x * x + y * y + z * z;
    let s = 2.0 / n2;
    Mat3::new(
        1.0 - s * (y * y + z * z),
        s * (x * y - w * z),
        s * (x * z + w * y),
        s * (x * y + w * z),
        1.0 - s * (x * x + z * z),
        s * (y * z - w * x),
        s * (x * z - w * y),
        s * (y * z + w * x),
        1.0 - s * (x * x + y * y),
    )
}

/// Writes `q ⊕ v·dt` into `out`: base position advanced with the world-frame linear velocity,
/// orientation by the exponential of the body angular velocity, joints by Euler.
pub fn integrate(model: &Model, q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) {
    assert_eq!(q.len(), model.nq(), "integrate: q has wrong size");
    assert_eq!(v.len(), model.nv(), "integrate: v has wrong size");
    assert_eq!(out.len(), model.nq(), "integrate: out has wrong size");
    let r = base_rotation(q);
    let vl = r * Vec3::new(v[0], v[1], v[2]);
    let quat = UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[4], q[5], q[6]));
    let dq = UnitQuaternion::from_scaled_axis(Vec3::new(v[3], v[4], v[5]) * dt);
    let qn = (quat * dq).into_inner();
    for k in 0..3 {
        out[k] = q[k] + vl[k] * dt;
    }
    out[3] = qn.w;
    out[4] = qn.i;
    out[5] = qn.j;
    out[6] = qn.k;
    for j in 0..model.nj() {
        out[7 + j] = q[7 + j] + v[6 + j] * dt;
    }
}

/// A small deterministic PRNG (SplitMix64) for sampling states in tests and benchmarks.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// Generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform sample in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

/// A random configuration: base position in a unit box, uniformly random orientation, joints
/// uniform within their limits.
pub fn random_configuration(model: &Model, rng: &mut SplitMix64) -> Vec<f64> {
    let mut q = vec![0.0; model.nq()];
    for k in 0..3 {
        q[k] = rng.uniform(-1.0, 1.0);
    }
    let mut quat = [0.0; 4];
    let mut n = 0.0;
    while n < 1e-3 {
        for x in quat.iter_mut() {
            *x = rng.uniform(-1.0, 1.0);
        }
        n = quat.iter().map(|x| x * x).sum::<f64>();
    }
    let n = n.sqrt();
    for k in 0..4 {
        q[3 + k] = quat[k] / n;
    }
    for (j, joint) in model.joints.iter().enumerate() {
        let (lo, hi) = (joint.lower.max(-3.0), joint.upper.min(3.0));
        q[7 + j] = rng.uniform(lo, hi);
    }
    q
}

/// A random vector of `n` entries uniform in [-scale, scale].
pub fn random_vector(n: usize, scale: f64, rng: &mut SplitMix64) -> Vec<f64> {
    (0..n).map(|_| rng.uniform(-scale, scale)).collect()
}
