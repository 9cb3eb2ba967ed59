//! Analytic kinematics of a 3-DoF quadruped leg (hip abduction about x, hip pitch and knee
//! about y), the Unitree Go1/A1 layout.
//!
//! Positions are foot positions relative to the hip-abduction joint origin in base-frame axes
//! ("hip frame"), or in the base frame. The inverse picks the branch of the robots' nominal
//! posture: knee bent backwards (knee angle < 0) and the foot below the hip in the leg plane.

use crate::error::IkError;
use crate::model::{FrameKind, Model};
use crate::spatial::{Mat3, Vec3};

/// Lengths and offsets of one leg, read off a [`Model`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegGeometry {
    /// Hip-abduction joint origin in the base frame (m).
    pub hip_offset: Vec3,
    /// Signed lateral offset of the thigh joint from the abduction axis (m; negative on the right).
    pub l_hip: f64,
    /// Thigh length, hip pitch to knee (m).
    pub l_up: f64,
    /// Calf length, knee to foot frame (m).
    pub l_low: f64,
}

fn close(a: &Vec3, b: &Vec3) -> bool {
    (a - b).norm() < 1e-12
}

impl LegGeometry {
    /// Geometry of leg `leg` of `model`, checking that the chain has the analytic layout.
    pub fn from_model(model: &Model, leg: usize) -> Result<Self, IkError> {
        let l = &model.legs[leg];
        let unsupported = |reason: &str| IkError::UnsupportedLeg { leg: l.name.clone(), reason: reason.to_string() };
        let [h, t, c] = l.joints;
        let (bh, bt, bc) = (&model.bodies[h + 1], &model.bodies[t + 1], &model.bodies[c + 1]);
        if bh.parent != 0 || bt.parent != h + 1 || bc.parent != t + 1 {
            return Err(unsupported("joints do not form a chain from the base"));
        }
        if !close(&model.joints[h].axis, &Vec3::x()) || !close(&model.joints[t].axis, &Vec3::y()) || !close(&model.joints[c].axis, &Vec3::y()) {
            return Err(unsupported("axes must be x, y, y"));
        }
        for b in [bh, bt, bc] {
            if (b.placement.rot - Mat3::identity()).norm() > 1e-12 {
                return Err(unsupported("joint placements must not rotate"));
            }
        }
        let tt = bt.placement.trans;
        let tc = bc.placement.trans;
        let foot = &model.frames[l.foot_frame];
        if foot.body != c + 1 || foot.kind != FrameKind::Foot {
            return Err(unsupported("foot frame must sit on the calf"));
        }
        let tf = foot.placement.trans;
        if tt.x.abs() > 1e-12 || tt.z.abs() > 1e-12 || tc.x.abs() > 1e-12 || tc.y.abs() > 1e-12 || tf.x.abs() > 1e-12 || tf.y.abs() > 1e-12 {
            return Err(unsupported("offsets must be purely lateral (thigh) and vertical (knee, foot)"));
        }
        Ok(Self { hip_offset: bh.placement.trans, l_hip: tt.y, l_up: -tc.z, l_low: -tf.z })
    }

    /// Foot position in the hip frame at joint angles `q` = (abduction, thigh, knee).
    pub fn foot_position_in_hip(&self, q: [f64; 3]) -> Vec3 {
        let (sa, ca) = q[0].sin_cos();
        let (s1, c1) = q[1].sin_cos();
        let (s12, c12) = (q[1] + q[2]).sin_cos();
        let x = -self.l_up * s1 - self.l_low * s12;
        let zc = -self.l_up * c1 - self.l_low * c12;
        Vec3::new(x, ca * self.l_hip - sa * zc, sa * self.l_hip + ca * zc)
    }

    /// Foot position in the base frame at joint angles `q`.
    pub fn foot_position_in_base(&self, q: [f64; 3]) -> Vec3 {
        self.hip_offset + self.foot_position_in_hip(q)
    }

    /// Jacobian d(foot position in hip/base frame)/dq (3×3; columns abduction, thigh, knee).
    pub fn jacobian(&self, q: [f64; 3]) -> Mat3 {
        let (sa, ca) = q[0].sin_cos();
        let (s1, c1) = q[1].sin_cos();
        let (s12, c12) = (q[1] + q[2]).sin_cos();
        let zc = -self.l_up * c1 - self.l_low * c12;
        // in-plane derivatives of (x, zc) w.r.t. thigh and knee
        let dx1 = -self.l_up * c1 - self.l_low * c12;
        let dz1 = self.l_up * s1 + self.l_low * s12;
        let dx2 = -self.l_low * c12;
        let dz2 = self.l_low * s12;
        Mat3::new(
            0.0,
            dx1,
            dx2,
            -sa * self.l_hip - ca * zc,
            -sa * dz1,
            -sa * dz2,
            ca * self.l_hip - sa * zc,
            ca * dz1,
            ca * dz2,
        )
    }

    /// Smallest and largest reachable distance of the foot from the hip origin (m).
    pub fn reach(&self) -> (f64, f64) {
        let h2 = self.l_hip * self.l_hip;
        ((h2 + (self.l_up - self.l_low).powi(2)).sqrt(), (h2 + (self.l_up + self.l_low).powi(2)).sqrt())
    }

    /// Joint angles placing the foot at `p` (hip frame). Knee-backward branch, foot below the
    /// hip in the leg plane; joint limits are not applied (see [`LegGeometry::clamp_to_limits`]).
    pub fn inverse_in_hip(&self, p: Vec3) -> Result<[f64; 3], IkError> {
        if !p.iter().all(|x| x.is_finite()) {
            return Err(IkError::NotFinite);
        }
        let (min, max) = self.reach();
        let r2 = p.norm_squared();
        let out_of_reach = || IkError::OutOfReach { distance: r2.sqrt(), min, max };
        let ck = (r2 - self.l_hip * self.l_hip - self.l_up * self.l_up - self.l_low * self.l_low) / (2.0 * self.l_up * self.l_low);
        if !(-1.0..=1.0).contains(&ck) {
            return Err(out_of_reach());
        }
        let yz2 = p.y * p.y + p.z * p.z - self.l_hip * self.l_hip;
        if yz2 < 0.0 {
            return Err(out_of_reach());
        }
        let knee = -ck.acos();
        let zc = -yz2.sqrt();
        let abduction = p.z.atan2(p.y) - zc.atan2(self.l_hip);
        let eff = (-p.x).atan2(-zc);
        let beta = (self.l_low * knee.sin()).atan2(self.l_up + self.l_low * knee.cos());
        let abduction = wrap_angle(abduction);
        Ok([abduction, eff - beta, knee])
    }

    /// [`LegGeometry::inverse_in_hip`] for a foot position in the base frame.
    pub fn inverse_in_base(&self, p: Vec3) -> Result<[f64; 3], IkError> {
        self.inverse_in_hip(p - self.hip_offset)
    }

    /// Joint velocities producing foot velocity `v` (hip/base frame) at `q`: `J(q)⁻¹ v`.
    pub fn joint_velocities(&self, q: [f64; 3], v: Vec3) -> Result<Vec3, IkError> {
        let j = self.jacobian(q);
        let det = j.determinant();
        if det.abs() < 1e-9 {
            return Err(IkError::Singular { det });
        }
        j.try_inverse().map(|ji| ji * v).ok_or(IkError::Singular { det })
    }

    /// Joint angles clamped into the limits of `model`'s leg `leg`.
    pub fn clamp_to_limits(model: &Model, leg: usize, q: [f64; 3]) -> [f64; 3] {
        let js = model.legs[leg].joints;
        std::array::from_fn(|k| q[k].clamp(model.joints[js[k]].lower, model.joints[js[k]].upper))
    }
}

fn wrap_angle(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let mut a = a % tau;
    if a > std::f64::consts::PI {
        a -= tau;
    } else if a < -std::f64::consts::PI {
        a += tau;
    }
    a
}
