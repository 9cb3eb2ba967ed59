//! Fast paths for joint rotations about a coordinate axis (every Go1/A1 joint): rotating a
//! symmetric tensor or a vector by such a matrix needs a third of the general flops.

use crate::model::Model;
use crate::spatial::{is_identity, rotate_symmetric, Mat3, Vec3};

/// Structure of the rotation part of `parent_M_body` for body `i`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RotKind {
    /// Rotation about x.
    X,
    /// Rotation about y.
    Y,
    /// Rotation about z.
    Z,
    /// Anything else.
    General,
}

/// The structure of body `i`'s joint rotation: principal when the joint frame is not rotated
/// in its parent and the axis is ±x, ±y or ±z.
#[inline]
pub(crate) fn rot_kind(model: &Model, i: usize) -> RotKind {
    if !is_identity(&model.bodies[i].placement.rot) {
        return RotKind::General;
    }
    let a = model.joints[i - 1].axis;
    if a.y == 0.0 && a.z == 0.0 {
        RotKind::X
    } else if a.x == 0.0 && a.z == 0.0 {
        RotKind::Y
    } else if a.x == 0.0 && a.y == 0.0 {
        RotKind::Z
    } else {
        RotKind::General
    }
}

/// `r · m · rᵀ` for symmetric `m`, with `r` of structure `kind`.
#[inline]
pub(crate) fn rot_sym(kind: RotKind, r: &Mat3, m: &Mat3) -> Mat3 {
    let sym = |a, b, c, d, e, f| Mat3::new(a, b, c, b, d, e, c, e, f);
    match kind {
        RotKind::X => {
            let (c, s) = (r[(1, 1)], r[(2, 1)]);
            let (m11, m12, m22) = (m[(1, 1)], m[(1, 2)], m[(2, 2)]);
            let (cc, ss, cs) = (c * c, s * s, c * s);
            sym(
                m[(0, 0)],
                c * m[(0, 1)] - s * m[(0, 2)],
                s * m[(0, 1)] + c * m[(0, 2)],
                cc * m11 - 2.0 * cs * m12 + ss * m22,
                cs * (m11 - m22) + (cc - ss) * m12,
                ss * m11 + 2.0 * cs * m12 + cc * m22,
            )
        }
        RotKind::Y => {
            let (c, s) = (r[(0, 0)], r[(0, 2)]);
            let (m00, m02, m22) = (m[(0, 0)], m[(0, 2)], m[(2, 2)]);
            let (cc, ss, cs) = (c * c, s * s, c * s);
            sym(
                cc * m00 + 2.0 * cs * m02 + ss * m22,
                c * m[(0, 1)] + s * m[(1, 2)],
                -cs * m00 + (cc - ss) * m02 + cs * m22,
                m[(1, 1)],
                -s * m[(0, 1)] + c * m[(1, 2)],
                ss * m00 - 2.0 * cs * m02 + cc * m22,
            )
        }
        RotKind::Z => {
            let (c, s) = (r[(0, 0)], r[(1, 0)]);
            let (m00, m01, m11) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
            let (cc, ss, cs) = (c * c, s * s, c * s);
            sym(
                cc * m00 - 2.0 * cs * m01 + ss * m11,
                cs * (m00 - m11) + (cc - ss) * m01,
                c * m[(0, 2)] - s * m[(1, 2)],
                ss * m00 + 2.0 * cs * m01 + cc * m11,
                s * m[(0, 2)] + c * m[(1, 2)],
                m[(2, 2)],
            )
        }
        RotKind::General => rotate_symmetric(r, m),
    }
}

/// `r · v` with `r` of structure `kind`.
#[inline]
pub(crate) fn rot_vec(kind: RotKind, r: &Mat3, v: &Vec3) -> Vec3 {
    match kind {
        RotKind::X => {
            let (c, s) = (r[(1, 1)], r[(2, 1)]);
            Vec3::new(v.x, c * v.y - s * v.z, s * v.y + c * v.z)
        }
        RotKind::Y => {
            let (c, s) = (r[(0, 0)], r[(0, 2)]);
            Vec3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z)
        }
        RotKind::Z => {
            let (c, s) = (r[(0, 0)], r[(1, 0)]);
            Vec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
        }
        RotKind::General => r * v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics_joint_rotation_for_tests as jr;

    #[test]
    fn fast_paths_match_dense_products() {
        let m = Mat3::new(0.3, 0.01, -0.02, 0.01, 0.4, 0.03, -0.02, 0.03, 0.5);
        let v = Vec3::new(0.3, -1.2, 0.7);
        for (kind, axis) in [(RotKind::X, Vec3::x()), (RotKind::Y, Vec3::y()), (RotKind::Z, Vec3::z()), (RotKind::X, -Vec3::x())] {
            for angle in [-2.1, -0.3, 0.0, 0.8, 3.0] {
                let r = jr(&axis, angle);
                assert!((rot_sym(kind, &r, &m) - r * m * r.transpose()).amax() < 1e-15);
                assert!((rot_vec(kind, &r, &v) - r * v).amax() < 1e-15);
            }
        }
    }
}
