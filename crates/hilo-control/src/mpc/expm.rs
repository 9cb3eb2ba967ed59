//! Matrix exponential by scaling and squaring with the degree-13 Padé approximant
//! (Higham 2005, "The scaling and squaring method for the matrix exponential revisited").
//!
//! Used to check the closed-form zero-order-hold discretisation of the MPC model
//! ([`super::srb::discretise`]); not on the hot path.

use nalgebra::DMatrix;

/// θ₁₃ of Higham 2005 (Table 2.3): ‖A‖₁ ≤ θ₁₃ keeps the degree-13 Padé error below unit roundoff.
const THETA_13: f64 = 5.371_920_351_148_152;

/// Padé coefficients b₀..b₁₃ of degree 13.
const B13: [f64; 14] = [
    64_764_752_532_480_000.0,
    32_382_376_266_240_000.0,
    7_771_770_303_897_600.0,
    1_187_353_796_428_800.0,
    129_060_195_264_000.0,
    10_559_470_521_600.0,
    670_442_572_800.0,
    33_522_128_640.0,
    1_323_241_920.0,
    40_840_800.0,
    960_960.0,
    16_380.0,
    182.0,
    1.0,
];

/// e^A of a square matrix. Returns `None` if A is not square or not finite.
pub fn expm(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    if a.ncols() != n || a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let norm1 = (0..n).map(|j| a.column(j).abs().sum()).fold(0.0, f64::max);
    let s = if norm1 > THETA_13 { (norm1 / THETA_13).log2().ceil() as i32 } else { 0 };
    let a = a / 2f64.powi(s);
    let id = DMatrix::<f64>::identity(n, n);
    let a2 = &a * &a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let b = &B13;
    // U = A[A6(b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I]
    let u_inner = &a6 * (&a6 * b[13] + &a4 * b[11] + &a2 * b[9]) + &a6 * b[7] + &a4 * b[5] + &a2 * b[3] + &id * b[1];
    let u = &a * u_inner;
    // V = A6(b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I
    let v = &a6 * (&a6 * b[12] + &a4 * b[10] + &a2 * b[8]) + &a6 * b[6] + &a4 * b[4] + &a2 * b[2] + &id * b[0];
    let mut r = (&v - &u).lu().solve(&(&v + &u))?;
    for _ in 0..s {
        r = &r * &r;
    }
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::Rng;

    /// Taylor series Σ A^k/k! with `terms` terms (an independent oracle for small ‖A‖).
    fn taylor(a: &DMatrix<f64>, terms: usize) -> DMatrix<f64> {
        let n = a.nrows();
        let mut sum = DMatrix::identity(n, n);
        let mut term = DMatrix::identity(n, n);
        for k in 1..terms {
            term = &term * a / k as f64;
            sum += &term;
        }
        sum
    }

    #[test]
    fn matches_taylor_series_on_random_matrices() {
        let mut rng = Rng::new(2);
        for scale in [0.1, 1.0, 4.0, 20.0] {
            let n = 6;
            let a = DMatrix::from_fn(n, n, |_, _| rng.range(-1.0, 1.0) * scale / n as f64);
            let e = expm(&a).unwrap();
            // Taylor on A/2^8 then square: converges for every scale used here
            let t = {
                let mut t = taylor(&(&a / 256.0), 30);
                for _ in 0..8 {
                    t = &t * &t;
                }
                t
            };
            let err = (&e - &t).abs().max() / t.abs().max();
            assert!(err < 1e-12, "scale {scale}: {err}");
            // e^A e^{−A} = I
            let id = &e * expm(&(-&a)).unwrap();
            assert!((id - DMatrix::<f64>::identity(n, n)).abs().max() < 1e-10);
        }
    }

    #[test]
    fn rotation_known_case() {
        // e^{[ω]×θ} = Rodrigues rotation
        let axis = nalgebra::Vector3::new(0.3, -0.5, 0.8).normalize();
        let theta = 2.7;
        let k = (axis * theta).cross_matrix();
        let a = DMatrix::from_column_slice(3, 3, k.as_slice());
        let e = expm(&a).unwrap();
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), theta);
        for i in 0..3 {
            for j in 0..3 {
                assert!((e[(i, j)] - r[(i, j)]).abs() < 1e-14);
            }
        }
        assert!(expm(&DMatrix::from_element(2, 3, 0.0)).is_none());
    }
}
