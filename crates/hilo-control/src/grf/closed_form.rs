//! CAJun closed-form clipped least-squares GRF (Yang et al. 2023, arXiv 2306.09557; facts §2.3,
//! CJ:src/controllers/qp_torque_optimizer.py).
//!
//! f* = (MᵀQM + w_f I)⁻¹ MᵀQ (g + a_des), computed through the push-through identity
//! (MᵀQM + w_f I)⁻¹MᵀQ = Mᵀ(MMᵀ + w_f Q⁻¹)⁻¹, so only a 6×6 Cholesky is needed. Then per stance
//! foot, in the world frame: f_z is clipped to [fz_min, fz_max], and if ‖f_xy‖ + 0.001 > μ·max(f_z, 0)
//! the tangential part is scaled to μ f_z (a circular cone, an inner approximation of the pyramid).

use super::{GrfConfig, GrfProblem, GrfSolution, evaluate, foot_block, target};
use crate::NUM_LEGS;
use crate::qp::QpStatus;
use nalgebra::{Matrix3, Matrix6, Vector3};

/// The CAJun closed-form GRF solver (stateless apart from its configuration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedFormGrf {
    /// Weights and bounds.
    pub config: GrfConfig,
}

impl ClosedFormGrf {
    /// A solver with the given configuration.
    pub fn new(config: GrfConfig) -> Self {
        ClosedFormGrf { config }
    }

    /// The unclipped least-squares forces f* (frame F); `None` if the inertia is singular or a
    /// weight is not positive.
    pub fn unclipped(&self, p: &GrfProblem) -> Option<[Vector3<f64>; NUM_LEGS]> {
        let inv = p.inertia.try_inverse()?;
        let c = &self.config;
        if c.force_reg <= 0.0 || c.acc_weight.iter().any(|q| *q <= 0.0) {
            return None;
        }
        let mut blocks = [nalgebra::Matrix6x3::zeros(); NUM_LEGS];
        // K = M Mᵀ + w_f Q⁻¹ (6×6)
        let mut k = Matrix6::zeros();
        for i in 0..NUM_LEGS {
            if p.contacts[i] {
                blocks[i] = foot_block(p.mass, &inv, &p.feet[i]);
                k += blocks[i] * blocks[i].transpose();
            }
        }
        for j in 0..6 {
            k[(j, j)] += c.force_reg / c.acc_weight[j];
        }
        let y = k.cholesky()?.solve(&target(p));
        Some(std::array::from_fn(|i| blocks[i].transpose() * y))
    }

    /// Clipped forces with achieved acceleration, residual and clipped-leg count. A singular
    /// inertia or non-positive weight gives zero forces and status `BadInput`.
    pub fn solve(&self, p: &GrfProblem) -> GrfSolution {
        let c = &self.config;
        let Some(mut forces) = self.unclipped(p) else {
            let z = [Vector3::zeros(); NUM_LEGS];
            let (accel, cost) = evaluate(p, &c.acc_weight, &z);
            return GrfSolution { forces: z, accel, cost, clipped_legs: 0, status: QpStatus::BadInput(crate::qp::QpArg::H) };
        };
        let r: &Matrix3<f64> = &p.rot_world_frame;
        let mut clipped = 0;
        for i in 0..NUM_LEGS {
            if !p.contacts[i] {
                continue;
            }
            let mut fw = r * forces[i];
            let mut changed = false;
            let fz = fw.z.clamp(c.fz_min, c.fz_max);
            if fz != fw.z {
                fw.z = fz;
                changed = true;
            }
            let fxy = fw.x.hypot(fw.y);
            let limit = c.mu * fw.z.max(0.0);
            if fxy + 0.001 > limit && fxy > 0.0 {
                let s = limit / fxy;
                fw.x *= s;
                fw.y *= s;
                changed = true;
            }
            if changed {
                clipped += 1;
                forces[i] = r.transpose() * fw;
            }
        }
        let (accel, cost) = evaluate(p, &c.acc_weight, &forces);
        GrfSolution { forces, accel, cost, clipped_legs: clipped, status: QpStatus::Solved }
    }
}
