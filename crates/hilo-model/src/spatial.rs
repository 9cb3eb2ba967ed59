//! Spatial algebra: rigid transforms, 6-D motion and force vectors and rigid-body inertias.
//!
//! Conventions follow Pinocchio: 6-D vectors are ordered (linear, angular); a [`Se3`] `a_m_b`
//! maps coordinates in frame `b` to frame `a` (`p_a = rot · p_b + trans`).

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

/// 3-vector of f64.
pub type Vec3 = Vector3<f64>;
/// 3×3 matrix of f64.
pub type Mat3 = Matrix3<f64>;

/// Skew-symmetric cross-product matrix: `skew(a) * b == a × b`.
#[inline]
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Exact test for the identity matrix (cheaper than `==`, which iterates generically).
#[inline]
pub fn is_identity(r: &Mat3) -> bool {
    let s = r.as_slice();
    s[0] == 1.0 && s[4] == 1.0 && s[8] == 1.0 && s[1] == 0.0 && s[2] == 0.0 && s[3] == 0.0 && s[5] == 0.0 && s[6] == 0.0 && s[7] == 0.0
}

/// `r · m · rᵀ` for a symmetric `m` (rotating an inertia tensor), computing the six distinct
/// entries only.
#[inline]
pub fn rotate_symmetric(r: &Mat3, m: &Mat3) -> Mat3 {
    let t = m * r.transpose();
    let e = |i: usize, j: usize| r[(i, 0)] * t[(0, j)] + r[(i, 1)] * t[(1, j)] + r[(i, 2)] * t[(2, j)];
    let (a, b, c, d, f, g) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Mat3::new(a, b, c, b, d, f, c, f, g)
}

/// Rotation matrix of angle `angle` (rad) about the unit axis `axis`.
#[inline]
pub fn axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let k = skew(axis);
    Mat3::identity() + k * s + k * k * (1.0 - c)
}

/// Rigid transform `a_m_b`: rotation and translation of frame `b` expressed in frame `a`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    /// Rotation from `b` to `a` coordinates.
    pub rot: Mat3,
    /// Origin of `b` in `a` coordinates (m).
    pub trans: Vec3,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// The identity transform.
    pub fn identity() -> Self {
        Self { rot: Mat3::identity(), trans: Vec3::zeros() }
    }

    /// A transform from its rotation and translation.
    pub fn new(rot: Mat3, trans: Vec3) -> Self {
        Self { rot, trans }
    }

    /// A pure translation.
    pub fn from_translation(trans: Vec3) -> Self {
        Self { rot: Mat3::identity(), trans }
    }

    /// A transform from URDF-style roll-pitch-yaw (fixed axes X, Y, Z: R = Rz·Ry·Rx) and xyz.
    pub fn from_rpy_xyz(rpy: Vec3, xyz: Vec3) -> Self {
        Self { rot: crate::rpy::rpy_to_matrix(&rpy), trans: xyz }
    }

    /// Composition `self * other` (`a_m_b * b_m_c = a_m_c`).
    #[inline]
    pub fn compose(&self, other: &Se3) -> Se3 {
        Se3 { rot: self.rot * other.rot, trans: self.trans + self.rot * other.trans }
    }

    /// Inverse transform (`b_m_a`).
    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rot.transpose();
        Se3 { rot: rt, trans: -(rt * self.trans) }
    }

    /// Maps a point from `b` to `a` coordinates.
    #[inline]
    pub fn act_point(&self, p: &Vec3) -> Vec3 {
        self.rot * p + self.trans
    }

    /// Maps a point from `a` to `b` coordinates.
    #[inline]
    pub fn inv_act_point(&self, p: &Vec3) -> Vec3 {
        self.rot.tr_mul(&(p - self.trans))
    }

    /// Motion vector in `b` coordinates expressed in `a` coordinates.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let ang = self.rot * m.ang;
        Motion { lin: self.rot * m.lin + self.trans.cross(&ang), ang }
    }

    /// Motion vector in `a` coordinates expressed in `b` coordinates.
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))),
            ang: self.rot.tr_mul(&m.ang),
        }
    }

    /// Force vector in `b` coordinates expressed in `a` coordinates.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rot * f.lin;
        Force { lin, ang: self.rot * f.ang + self.trans.cross(&lin) }
    }

    /// Force vector in `a` coordinates expressed in `b` coordinates.
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        Force {
            lin: self.rot.tr_mul(&f.lin),
            ang: self.rot.tr_mul(&(f.ang - self.trans.cross(&f.lin))),
        }
    }

    /// Rotation as a unit quaternion.
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_matrix(&self.rot)
    }
}

/// Spatial motion vector (twist or spatial acceleration): linear part (m/s) and angular part
/// (rad/s), both expressed in one frame and taken at that frame's origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Linear velocity of the point at the frame origin.
    pub lin: Vec3,
    /// Angular velocity.
    pub ang: Vec3,
}

impl Motion {
    /// The zero motion.
    pub fn zero() -> Self {
        Self::default()
    }

    /// Motion from linear and angular parts.
    pub fn new(lin: Vec3, ang: Vec3) -> Self {
        Self { lin, ang }
    }

    /// Spatial cross product `self × m` (motion on motion).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
            ang: self.ang.cross(&m.ang),
        }
    }

    /// Dual cross product `self ×* f` (motion on force).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            lin: self.ang.cross(&f.lin),
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
        }
    }

    /// As a 6-vector (linear, angular).
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z)
    }

    /// From a 6-vector (linear, angular).
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self { lin: Vec3::new(v[0], v[1], v[2]), ang: Vec3::new(v[3], v[4], v[5]) }
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    fn add(self, o: Motion) -> Motion {
        Motion { lin: self.lin + o.lin, ang: self.ang + o.ang }
    }
}

impl std::ops::Mul<f64> for Motion {
    type Output = Motion;
    fn mul(self, s: f64) -> Motion {
        Motion { lin: self.lin * s, ang: self.ang * s }
    }
}

/// Spatial force vector (wrench): force (N) and moment (N·m) about the frame origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Force.
    pub lin: Vec3,
    /// Moment about the frame origin.
    pub ang: Vec3,
}

impl Force {
    /// The zero wrench.
    pub fn zero() -> Self {
        Self::default()
    }

    /// Power pairing `f · m`.
    #[inline]
    pub fn dot(&self, m: &Motion) -> f64 {
        self.lin.dot(&m.lin) + self.ang.dot(&m.ang)
    }

    /// As a 6-vector (force, moment).
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z)
    }

    /// From a 6-vector (force, moment).
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self { lin: Vec3::new(v[0], v[1], v[2]), ang: Vec3::new(v[3], v[4], v[5]) }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    fn add(self, o: Force) -> Force {
        Force { lin: self.lin + o.lin, ang: self.ang + o.ang }
    }
}

impl std::ops::AddAssign for Force {
    fn add_assign(&mut self, o: Force) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}

impl std::ops::Sub for Force {
    type Output = Force;
    fn sub(self, o: Force) -> Force {
        Force { lin: self.lin - o.lin, ang: self.ang - o.ang }
    }
}

/// Rigid-body inertia: mass (kg), centre of mass (m) in the body frame, and the rotational
/// inertia about the centre of mass (kg·m²) in body-frame axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: Vec3,
    /// Rotational inertia about the centre of mass, body-frame axes (kg·m²).
    pub inertia: Mat3,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// A massless inertia.
    pub fn zero() -> Self {
        Self { mass: 0.0, com: Vec3::zeros(), inertia: Mat3::zeros() }
    }

    /// Inertia from mass, CoM and the six URDF moments (ixx, ixy, ixz, iyy, iyz, izz) about the CoM.
    pub fn from_urdf(mass: f64, com: Vec3, ixx: f64, ixy: f64, ixz: f64, iyy: f64, iyz: f64, izz: f64) -> Self {
        Self { mass, com, inertia: Mat3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz) }
    }

    /// Spatial momentum (or `I·a` force) `I * v` of this inertia moving with motion `v`
    /// (both in the body frame).
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        let lin = (v.lin - self.com.cross(&v.ang)) * self.mass;
        Force { lin, ang: self.inertia * v.ang + self.com.cross(&lin) }
    }

    /// Expressed in the parent frame of `m` (`m` maps this inertia's frame to the target frame).
    #[inline]
    pub fn transformed(&self, m: &Se3) -> Inertia {
        Inertia {
            mass: self.mass,
            com: m.act_point(&self.com),
            inertia: m.rot * self.inertia * m.rot.transpose(),
        }
    }

    /// Sum of two inertias expressed in the same frame (parallel-axis theorem).
    pub fn add(&self, o: &Inertia) -> Inertia {
        // massless parts change nothing (and must not perturb the CoM by rounding)
        if o.mass == 0.0 && o.inertia == Mat3::zeros() {
            return *self;
        }
        if self.mass == 0.0 && self.inertia == Mat3::zeros() {
            return *o;
        }
        let mass = self.mass + o.mass;
        if mass <= 0.0 {
            return Inertia::zero();
        }
        let com = (self.com * self.mass + o.com * o.mass) / mass;
        let d1 = self.com - com;
        let d2 = o.com - com;
        let shift = |d: &Vec3, m: f64| (Mat3::identity() * d.norm_squared() - d * d.transpose()) * m;
        Inertia { mass, com, inertia: self.inertia + o.inertia + shift(&d1, self.mass) + shift(&d2, o.mass) }
    }

    /// Rotational inertia about the frame origin (not the CoM).
    pub fn inertia_about_origin(&self) -> Mat3 {
        // parallel axis: I_c + m(|c|² I − c cᵀ)
        let c = &self.com;
        self.inertia + (Mat3::from_diagonal_element(c.norm_squared()) - c * c.transpose()) * self.mass
    }

    /// The 6×6 spatial inertia matrix, (linear, angular) ordering, about the frame origin.
    pub fn matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let c = skew(&self.com);
        let mc = c * self.mass;
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Mat3::identity() * self.mass));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-mc));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&mc);
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.inertia_about_origin());
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_se3() -> Se3 {
        Se3::new(axis_angle(&Vec3::new(1.0, 2.0, -0.5).normalize(), 0.7), Vec3::new(0.3, -0.2, 0.9))
    }

    #[test]
    fn motion_and_force_actions_are_dual() {
        let m = sample_se3();
        let v = Motion::new(Vec3::new(0.1, 0.2, 0.3), Vec3::new(-1.0, 0.5, 2.0));
        let f = Force { lin: Vec3::new(3.0, -1.0, 0.4), ang: Vec3::new(0.2, 0.1, -0.7) };
        // power is frame invariant
        let p_b = f.dot(&v);
        let p_a = m.act_force(&f).dot(&m.act_motion(&v));
        assert!((p_a - p_b).abs() < 1e-12);
        let back = m.inv_act_motion(&m.act_motion(&v));
        assert!((back.to_vector() - v.to_vector()).norm() < 1e-12);
        let backf = m.inv_act_force(&m.act_force(&f));
        assert!((backf.to_vector() - f.to_vector()).norm() < 1e-12);
    }

    #[test]
    fn inertia_matrix_matches_mul_motion() {
        let i = Inertia::from_urdf(2.0, Vec3::new(0.1, -0.05, 0.2), 0.3, 0.01, -0.02, 0.4, 0.03, 0.5);
        let v = Motion::new(Vec3::new(0.1, 0.2, 0.3), Vec3::new(-1.0, 0.5, 2.0));
        let a = i.matrix() * v.to_vector();
        let b = i.mul_motion(&v).to_vector();
        assert!((a - b).norm() < 1e-12);
        // transforming and multiplying commutes with transforming the motion
        let m = sample_se3();
        let lhs = i.transformed(&m).mul_motion(&m.act_motion(&v));
        let rhs = m.act_force(&i.mul_motion(&v));
        assert!((lhs.to_vector() - rhs.to_vector()).norm() < 1e-12);
    }

    #[test]
    fn rotate_symmetric_matches_dense_product() {
        let r = sample_se3().rot;
        let m = Mat3::new(0.3, 0.01, -0.02, 0.01, 0.4, 0.03, -0.02, 0.03, 0.5);
        assert!((rotate_symmetric(&r, &m) - r * m * r.transpose()).amax() < 1e-15);
    }

    #[test]
    fn inertia_sum_matches_matrix_sum() {
        let a = Inertia::from_urdf(2.0, Vec3::new(0.1, -0.05, 0.2), 0.3, 0.01, -0.02, 0.4, 0.03, 0.5);
        let b = Inertia::from_urdf(0.5, Vec3::new(-0.3, 0.1, 0.0), 0.01, 0.0, 0.0, 0.02, 0.0, 0.03);
        let s = a.add(&b);
        assert!((s.matrix() - (a.matrix() + b.matrix())).norm() < 1e-12);
    }
}
