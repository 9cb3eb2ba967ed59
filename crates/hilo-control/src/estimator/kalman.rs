//! The MIT linear Kalman filter (MIT:common/src/Controllers/PositionVelocityEstimator.cpp,
//! facts §2.6).
//!
//! State x = (p, v, p_foot,1..4) ∈ ℝ¹⁸, world axes. Process: p ← p + v dt, v ← v + a dt with
//! a = R a_imu − g; feet constant. Measurements y ∈ ℝ²⁸: per foot p − p_foot,i = −R r_i (12);
//! per foot the base velocity −R(J q̇ + ω × r) blended with the estimate by trust (12); per foot
//! the foot height, 0 on flat ground blended with the estimate by trust (4).
//!
//! Noise: Q0 = diag(dt/20·I₃, 9.8 dt/20·I₃, dt·I₁₂) scaled by (imu position, imu velocity, foot
//! process) = (0.02, 0.02, 0.002); R = (foot position 0.001, foot velocity 0.1, foot height 0.001).
//! A foot with trust t has its process noise and its velocity and height noise multiplied by
//! 1 + 100(1 − t). P0 = 100 I. The update uses a 28×28 Cholesky of S = CPCᵀ + R, all on
//! fixed-size stack matrices (no heap).

use super::{BaseEstimate, EstimatorInput};
use crate::NUM_LEGS;
use nalgebra::{SMatrix, SVector, Vector3};

type X = SVector<f64, 18>;
type P = SMatrix<f64, 18, 18>;
type Y = SVector<f64, 28>;
type C = SMatrix<f64, 28, 18>;

/// Noise settings (defaults: MIT, facts §2.6).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KalmanConfig {
    /// IMU process noise on position (scales dt/20).
    pub imu_position: f64,
    /// IMU process noise on velocity (scales 9.8 dt/20).
    pub imu_velocity: f64,
    /// Foot process noise (scales dt).
    pub foot_process: f64,
    /// Foot relative position measurement variance.
    pub foot_position: f64,
    /// Foot velocity measurement variance.
    pub foot_velocity: f64,
    /// Foot height measurement variance.
    pub foot_height: f64,
    /// Multiplier of the noise of an untrusted foot: ×(1 + suspect(1 − trust)).
    pub suspect: f64,
    /// Initial covariance P0 = p0·I.
    pub p0: f64,
    /// Height of the ground under the feet, m (flat ground).
    pub ground_height: f64,
}

impl Default for KalmanConfig {
    fn default() -> Self {
        KalmanConfig { imu_position: 0.02, imu_velocity: 0.02, foot_process: 0.002, foot_position: 0.001, foot_velocity: 0.1, foot_height: 0.001, suspect: 100.0, p0: 100.0, ground_height: 0.0 }
    }
}

/// The 18-state linear Kalman filter.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearKalmanFilter {
    /// Noise settings.
    pub config: KalmanConfig,
    x: X,
    p: P,
    c: C,
}

impl LinearKalmanFilter {
    /// A filter with base at `position` (world, m) and at rest; feet are initialised at the first
    /// update from kinematics.
    pub fn new(config: KalmanConfig, position: Vector3<f64>) -> Self {
        // fixed measurement matrix
        let mut c = C::zeros();
        for i in 0..NUM_LEGS {
            for d in 0..3 {
                c[(3 * i + d, d)] = 1.0;
                c[(3 * i + d, 6 + 3 * i + d)] = -1.0;
                c[(12 + 3 * i + d, 3 + d)] = 1.0;
            }
            c[(24 + i, 8 + 3 * i)] = 1.0;
        }
        let mut f = LinearKalmanFilter { config, x: X::zeros(), p: P::identity() * config.p0, c };
        f.reset(position, Vector3::zeros());
        f
    }

    /// Restart at a base position and velocity (world); the feet are re-initialised at the next
    /// update.
    pub fn reset(&mut self, position: Vector3<f64>, velocity: Vector3<f64>) {
        self.x = X::zeros();
        self.x.fixed_rows_mut::<3>(0).copy_from(&position);
        self.x.fixed_rows_mut::<3>(3).copy_from(&velocity);
        self.p = P::identity() * self.config.p0;
        self.x[17] = f64::NAN; // marks "feet not initialised"
    }

    /// Predict with the accelerometer, then update with the legs.
    pub fn update(&mut self, u: &EstimatorInput) {
        let cfg = self.config;
        let dt = u.dt;
        let pos = self.x.fixed_rows::<3>(0).into_owned();
        if self.x[17].is_nan() {
            for i in 0..NUM_LEGS {
                let pf = pos + u.rot * u.feet[i];
                self.x.fixed_rows_mut::<3>(6 + 3 * i).copy_from(&pf);
            }
        }
        // predict: x = A x + B a, P = A P Aᵀ + Q
        let a = u.accel_world();
        for d in 0..3 {
            self.x[d] += self.x[3 + d] * dt;
            self.x[3 + d] += a[d] * dt;
        }
        // A P Aᵀ with A = I + dt E (E maps v → p): rows/cols 0..3 gain dt × rows/cols 3..6
        for j in 0..18 {
            for d in 0..3 {
                let v = self.p[(3 + d, j)];
                self.p[(d, j)] += dt * v;
            }
        }
        for i in 0..18 {
            for d in 0..3 {
                let v = self.p[(i, 3 + d)];
                self.p[(i, d)] += dt * v;
            }
        }
        let qp = dt / 20.0 * cfg.imu_position;
        let qv = 9.8 * dt / 20.0 * cfg.imu_velocity;
        for d in 0..3 {
            self.p[(d, d)] += qp;
            self.p[(3 + d, d + 3)] += qv;
        }
        // measurements and their noise
        let mut y = Y::zeros();
        let mut r = Y::zeros();
        let v0 = self.x.fixed_rows::<3>(3).into_owned();
        let p0z = self.x[2];
        for i in 0..NUM_LEGS {
            let t = u.trust[i].clamp(0.0, 1.0);
            let k = 1.0 + cfg.suspect * (1.0 - t);
            let pf = u.rot * u.feet[i];
            let qf = dt * cfg.foot_process * k;
            for d in 0..3 {
                self.p[(6 + 3 * i + d, 6 + 3 * i + d)] += qf;
            }
            let vleg = u.leg_velocity(i);
            for d in 0..3 {
                y[3 * i + d] = -pf[d];
                r[3 * i + d] = cfg.foot_position;
                y[12 + 3 * i + d] = (1.0 - t) * v0[d] + t * vleg[d];
                r[12 + 3 * i + d] = cfg.foot_velocity * k;
            }
            y[24 + i] = (1.0 - t) * (p0z + pf.z) + t * cfg.ground_height;
            r[24 + i] = cfg.foot_height * k;
        }
        // update: S = C P Cᵀ + R, x += P Cᵀ S⁻¹ e, P −= (CP)ᵀ S⁻¹ (CP)
        let cp = self.c * self.p;
        let mut s = cp * self.c.transpose();
        for k in 0..28 {
            s[(k, k)] += r[k];
        }
        let e = y - self.c * self.x;
        let Some(ch) = s.cholesky() else {
            return;
        };
        let se = ch.solve(&e);
        self.x += cp.transpose() * se;
        let scp = ch.solve(&cp);
        self.p -= cp.transpose() * scp;
        self.p = (self.p + self.p.transpose()) * 0.5;
    }

    /// Current base estimate.
    pub fn estimate(&self) -> BaseEstimate {
        BaseEstimate { position: self.x.fixed_rows::<3>(0).into_owned(), velocity: self.x.fixed_rows::<3>(3).into_owned() }
    }

    /// Estimated world position of foot `l`, m.
    pub fn foot_position(&self, l: usize) -> Vector3<f64> {
        self.x.fixed_rows::<3>(6 + 3 * l).into_owned()
    }

    /// State covariance P (18×18).
    pub fn covariance(&self) -> &SMatrix<f64, 18, 18> {
        &self.p
    }
}
