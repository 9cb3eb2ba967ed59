//! Test helpers: a tiny deterministic RNG (SplitMix64), so tests need no extra dependency.

/// SplitMix64 pseudo-random generator.
pub(crate) struct Rng(u64);

impl Rng {
    /// Seeded generator.
    pub(crate) fn new(seed: u64) -> Self {
        Rng(seed)
    }
    /// Next raw 64-bit value.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

impl Rng {
    /// Standard normal (Box–Muller).
    pub(crate) fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// Synthetic trotting data from hilo-model kinematics: a scripted base motion (forward speed plus
/// small oscillations of position and orientation) and feet that stand still in the world during
/// stance and move on smooth arcs in swing; joint angles by IK, rates and IMU readings by central
/// differences of the analytic trajectories.
pub(crate) mod synthetic {
    use crate::NUM_LEGS;
    use crate::io::{BaseTruth, Joints, RobotState};
    use crate::legs::Quadruped;
    use hilo_model::rpy::rpy_to_matrix;
    use nalgebra::{Matrix3, UnitQuaternion, Vector3};
    use std::f64::consts::{PI, TAU};

    /// A scripted trot.
    pub(crate) struct Scenario {
        pub(crate) robot: Quadruped,
        pub(crate) speed: f64,
        pub(crate) freq: f64,
        pub(crate) swing_ratio: f64,
        pub(crate) offsets: [f64; NUM_LEGS],
        pub(crate) height: f64,
        pub(crate) clearance: f64,
        nominal: [Vector3<f64>; NUM_LEGS],
    }

    impl Scenario {
        pub(crate) fn trot(robot: Quadruped, speed: f64) -> Self {
            let nominal = robot.standing_feet();
            Scenario { robot, speed, freq: 2.0, swing_ratio: 0.5, offsets: [0.0, PI, PI, 0.0], height: robot.standing_height, clearance: 0.08, nominal }
        }

        pub(crate) fn base_position(&self, t: f64) -> Vector3<f64> {
            Vector3::new(self.speed * t + 0.02 * (TAU * 1.3 * t).sin(), 0.015 * (TAU * 0.7 * t).sin(), self.height + 0.01 * (TAU * 2.0 * t).sin())
        }

        pub(crate) fn base_rpy(&self, t: f64) -> Vector3<f64> {
            Vector3::new(0.03 * (TAU * 1.1 * t).sin(), 0.04 * (TAU * 0.9 * t + 0.3).sin(), 0.1 * (TAU * 0.3 * t).sin())
        }

        pub(crate) fn base_rot(&self, t: f64) -> Matrix3<f64> {
            rpy_to_matrix(&self.base_rpy(t))
        }

        /// (cycle index, fraction in cycle) of leg l; convention A (swing first).
        fn cycle(&self, l: usize, t: f64) -> (f64, f64) {
            let th = (TAU * self.freq * t + self.offsets[l]) / TAU;
            let n = th.floor();
            (n, th - n)
        }

        /// Foothold of cycle n of leg l: nominal foot under the base at mid-stance, on the ground.
        fn foothold(&self, l: usize, n: f64) -> Vector3<f64> {
            let th_mid = n + self.swing_ratio + 0.5 * (1.0 - self.swing_ratio);
            let t = (th_mid * TAU - self.offsets[l]) / (TAU * self.freq);
            let p = self.base_position(t) + self.base_rot(t) * self.nominal[l];
            Vector3::new(p.x, p.y, 0.0)
        }

        /// Planned contact and progress in the current mode of leg l.
        pub(crate) fn phase(&self, l: usize, t: f64) -> (bool, f64) {
            let (_, s) = self.cycle(l, t);
            if s < self.swing_ratio { (false, s / self.swing_ratio) } else { (true, (s - self.swing_ratio) / (1.0 - self.swing_ratio)) }
        }

        pub(crate) fn foot_world(&self, l: usize, t: f64) -> Vector3<f64> {
            let (n, s) = self.cycle(l, t);
            let f1 = self.foothold(l, n);
            if s >= self.swing_ratio {
                return f1;
            }
            let f0 = self.foothold(l, n - 1.0);
            let u = s / self.swing_ratio;
            let b = u * u * (3.0 - 2.0 * u);
            let mut p = f0 + (f1 - f0) * b;
            p.z = self.clearance * (PI * u).sin().powi(2);
            p
        }

        pub(crate) fn joints(&self, t: f64) -> Joints {
            let (pb, r) = (self.base_position(t), self.base_rot(t));
            let mut q = Joints::zeros(self.robot.nj);
            for l in 0..NUM_LEGS {
                let local = r.transpose() * (self.foot_world(l, t) - pb);
                let ql = self.robot.legs[l].inverse_in_base(local).expect("scripted foot within reach");
                for k in 0..3 {
                    q[self.robot.joints[l][k]] = ql[k];
                }
            }
            q
        }

        /// Exact sensor readings at t (no noise).
        pub(crate) fn sensors(&self, t: f64) -> RobotState {
            let h = 1e-5;
            let r = self.base_rot(t);
            let rdot = (self.base_rot(t + h) - self.base_rot(t - h)) / (2.0 * h);
            let w = r.transpose() * rdot;
            let omega = Vector3::new(w[(2, 1)] - w[(1, 2)], w[(0, 2)] - w[(2, 0)], w[(1, 0)] - w[(0, 1)]) * 0.5;
            let ha = 1e-4;
            let acc = (self.base_position(t + ha) - 2.0 * self.base_position(t) + self.base_position(t - ha)) / (ha * ha);
            let g = self.robot.gravity;
            let f = r.transpose() * (acc + Vector3::new(0.0, 0.0, g));
            let (qp, qm) = (self.joints(t + h), self.joints(t - h));
            let uq = UnitQuaternion::from_matrix(&r);
            let qv = uq.quaternion();
            let v = (self.base_position(t + h) - self.base_position(t - h)) / (2.0 * h);
            let p = self.base_position(t);
            RobotState {
                time: t,
                imu_quaternion: [qv.w, qv.i, qv.j, qv.k],
                imu_gyro: [omega.x, omega.y, omega.z],
                imu_accel: [f.x, f.y, f.z],
                joint_pos: self.joints(t),
                joint_vel: Joints::from_slice(&(0..qp.len()).map(|j| (qp[j] - qm[j]) / (2.0 * h)).collect::<Vec<_>>()),
                foot_contact: std::array::from_fn(|l| self.phase(l, t).0),
                truth: Some(BaseTruth { position_world: [p.x, p.y, p.z], linear_velocity_world: [v.x, v.y, v.z] }),
            }
        }
    }

    /// Sensor noise standard deviations.
    #[derive(Clone, Copy)]
    pub(crate) struct Noise {
        pub(crate) orientation: f64,
        pub(crate) gyro: f64,
        pub(crate) accel: f64,
        pub(crate) joint_pos: f64,
        pub(crate) joint_vel: f64,
    }

    impl Noise {
        /// Typical small-quadruped sensors: orientation 0.005 rad, gyro 0.01 rad/s, accel
        /// 0.1 m/s², encoders 0.002 rad, joint rates 0.1 rad/s.
        pub(crate) const TYPICAL: Noise = Noise { orientation: 0.005, gyro: 0.01, accel: 0.1, joint_pos: 0.002, joint_vel: 0.1 };

        pub(crate) fn apply(&self, s: &mut RobotState, rng: &mut super::Rng) {
            let [w, x, y, z] = s.imu_quaternion;
            let uq = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
            let d = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * self.orientation;
            let noisy = uq * UnitQuaternion::from_scaled_axis(d);
            let qv = noisy.quaternion();
            s.imu_quaternion = [qv.w, qv.i, qv.j, qv.k];
            for k in 0..3 {
                s.imu_gyro[k] += self.gyro * rng.normal();
                s.imu_accel[k] += self.accel * rng.normal();
            }
            for j in 0..s.joint_pos.len() {
                s.joint_pos[j] += self.joint_pos * rng.normal();
                s.joint_vel[j] += self.joint_vel * rng.normal();
            }
        }
    }
}

/// KKT residuals of a primal–dual pair (x, λ_eq, λ_in) for `p`, each the worst over its rows:
/// the QP solvers' independent oracle (λ_in > 0 means the lower bound is active, < 0 the upper).
pub(crate) struct Kkt {
    /// max_i |H x + g − A_eqᵀ λ_eq − A_inᵀ λ_in|_i.
    pub(crate) stationarity: f64,
    /// max_k |A_eq x − b_eq|_k.
    pub(crate) equality: f64,
    /// max_k of the bound violation max(lb − A_in x, A_in x − ub, 0) (missing bounds are ∓∞).
    pub(crate) bounds: f64,
    /// max_k |λ_k · slack of its active side| (0 for λ_k = 0).
    pub(crate) complementarity: f64,
}

/// The [`Kkt`] residuals of `(x, l_eq, l_in)` for `p`.
pub(crate) fn kkt(p: &crate::qp::QpProblem, x: &[f64], l_eq: &[f64], l_in: &[f64]) -> Kkt {
    let n = p.n;
    let row = |a: &[f64], k: usize| -> f64 { (0..n).map(|i| a[k * n + i] * x[i]).sum() };
    let mut r = Kkt { stationarity: 0.0, equality: 0.0, bounds: 0.0, complementarity: 0.0 };
    for i in 0..n {
        let mut s = p.g[i];
        for j in 0..n {
            s += p.h[j * n + i] * x[j];
        }
        for (k, l) in l_eq.iter().enumerate() {
            s -= p.a_eq[k * n + i] * l;
        }
        for (k, l) in l_in.iter().enumerate() {
            s -= p.a_in[k * n + i] * l;
        }
        r.stationarity = r.stationarity.max(s.abs());
    }
    for k in 0..p.b_eq.len() {
        r.equality = r.equality.max((row(p.a_eq, k) - p.b_eq[k]).abs());
    }
    for (k, &l) in l_in.iter().enumerate().take(p.m_in()) {
        let ax = row(p.a_in, k);
        let lb = p.lb.get(k).copied().unwrap_or(f64::NEG_INFINITY);
        let ub = p.ub.get(k).copied().unwrap_or(f64::INFINITY);
        r.bounds = r.bounds.max(lb - ax).max(ax - ub);
        if l > 0.0 {
            r.complementarity = r.complementarity.max((l * (ax - lb)).abs());
        } else if l < 0.0 {
            r.complementarity = r.complementarity.max((l * (ub - ax)).abs());
        }
    }
    r
}
