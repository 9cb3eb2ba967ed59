//! CAJun's cheap velocity filter (CJ:src/robots/robot_state_estimator.py, facts §2.6).
//!
//! State (v_x, v_y, v_z, h), world axes; the covariance stays diagonal, so it is four scalar
//! Kalman filters: predict v += (R a_imu − g) dt, h += v_z dt; update v with the trust-weighted
//! mean of the stance legs' −R(J q̇ + ω × r) and h with the mean of −(R r)_z (flat ground).
//! Process noise is per 2 ms step in CJ and is scaled here by dt / 2 ms.

use super::{BaseEstimate, EstimatorInput};
use crate::NUM_LEGS;
use nalgebra::Vector3;

/// Noise settings (defaults: facts §2.6, CJ).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VelocityFilterConfig {
    /// Process noise variance per 2 ms step of (v_x, v_y, v_z, h).
    pub process_var: [f64; 4],
    /// Measurement variance of (v_x, v_y, v_z, h).
    pub measurement_var: [f64; 4],
    /// Initial variance P0.
    pub initial_var: f64,
    /// Initial height, m.
    pub initial_height: f64,
    /// Total trust below which no measurement update is made.
    pub min_trust: f64,
}

impl Default for VelocityFilterConfig {
    /// CJ: Q (1.42e-5, 1.58e-5, 8.75e-5, 2e-5), R (0.337, 0.149, 0.684, 0.68)×0.03, P0 0.1, h0 0.26.
    fn default() -> Self {
        VelocityFilterConfig {
            process_var: [1.42e-5, 1.58e-5, 8.75e-5, 2e-5],
            measurement_var: [0.337 * 0.03, 0.149 * 0.03, 0.684 * 0.03, 0.68 * 0.03],
            initial_var: 0.1,
            initial_height: 0.26,
            min_trust: 0.5,
        }
    }
}

/// The cheap filter. `Copy`, no heap: a batch of them is a plain array.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityFilter {
    /// Noise settings.
    pub config: VelocityFilterConfig,
    x: [f64; 4],
    p: [f64; 4],
    xy: [f64; 2],
}

impl VelocityFilter {
    /// A filter at rest at the configured initial height.
    pub fn new(config: VelocityFilterConfig) -> Self {
        let mut f = VelocityFilter { config, x: [0.0; 4], p: [0.0; 4], xy: [0.0; 2] };
        f.reset(Vector3::new(0.0, 0.0, config.initial_height), Vector3::zeros());
        f
    }

    /// Restart from a position (x, y integrate; z is the height) and a velocity.
    pub fn reset(&mut self, position: Vector3<f64>, velocity: Vector3<f64>) {
        self.x = [velocity.x, velocity.y, velocity.z, position.z];
        self.p = [self.config.initial_var; 4];
        self.xy = [position.x, position.y];
    }

    /// Predict with the accelerometer and update with the stance legs.
    pub fn update(&mut self, u: &EstimatorInput) {
        let dt = u.dt;
        let a = u.accel_world();
        let scale = dt / 0.002;
        // predict
        for k in 0..3 {
            self.x[k] += a[k] * dt;
        }
        self.x[3] += self.x[2] * dt;
        for k in 0..4 {
            self.p[k] += self.config.process_var[k] * scale;
        }
        // measurement: trust-weighted mean over stance legs
        let mut wsum = 0.0;
        let mut v = Vector3::zeros();
        let mut h = 0.0;
        for l in 0..NUM_LEGS {
            let w = u.trust[l];
            if w > 0.0 {
                wsum += w;
                v += u.leg_velocity(l) * w;
                h += -(u.rot * u.feet[l]).z * w;
            }
        }
        if wsum >= self.config.min_trust {
            let z = [v.x / wsum, v.y / wsum, v.z / wsum, h / wsum];
            for k in 0..4 {
                let gain = self.p[k] / (self.p[k] + self.config.measurement_var[k]);
                self.x[k] += gain * (z[k] - self.x[k]);
                self.p[k] *= 1.0 - gain;
            }
        }
        self.xy[0] += self.x[0] * dt;
        self.xy[1] += self.x[1] * dt;
    }

    /// Current estimate.
    pub fn estimate(&self) -> BaseEstimate {
        BaseEstimate { position: Vector3::new(self.xy[0], self.xy[1], self.x[3]), velocity: Vector3::new(self.x[0], self.x[1], self.x[2]) }
    }
}
