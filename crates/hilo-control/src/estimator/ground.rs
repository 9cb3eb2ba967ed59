//! Ground-orientation estimate (thesis §7.2.4, after Gehring et al.): a plane
//! z = a + b·x + c·y fitted by least squares to the world positions of the four feet where they
//! last stood, low-pass filtered; the body roll and pitch that lay the base parallel to it.
//! A small robot on bumps and potholes then leans with the ground instead of holding its trunk
//! level against it.

use crate::NUM_LEGS;
use nalgebra::{Matrix3, Vector3};

/// The estimator's state: the last stance position of each foot and the filtered slope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundPlane {
    feet: [Vector3<f64>; NUM_LEGS],
    seen: [bool; NUM_LEGS],
    slope: [f64; 2],
}

/// The least-squares plane z = a + b·x + c·y through `points` (world, m): `Some([a, b, c])`, or
/// None when the points are collinear in x–y.
pub fn fit_plane(points: &[Vector3<f64>]) -> Option<[f64; 3]> {
    let mut ata = Matrix3::zeros();
    let mut atz = Vector3::zeros();
    for p in points {
        let row = Vector3::new(1.0, p.x, p.y);
        ata += row * row.transpose();
        atz += row * p.z;
    }
    let sol = ata.try_inverse()? * atz;
    Some([sol.x, sol.y, sol.z])
}

impl Default for GroundPlane {
    fn default() -> Self {
        GroundPlane::new()
    }
}

impl GroundPlane {
    /// A level ground estimate that has seen no foot.
    pub fn new() -> Self {
        GroundPlane { feet: [Vector3::zeros(); NUM_LEGS], seen: [false; NUM_LEGS], slope: [0.0; 2] }
    }

    /// Updates with the feet in stance (`stance[l]`) at world positions `feet_world[l]`, after
    /// `dt` s, low-pass filtered with time constant `tau` s (0: no filter).
    pub fn update(&mut self, feet_world: &[Vector3<f64>; NUM_LEGS], stance: [bool; NUM_LEGS], dt: f64, tau: f64) {
        for l in 0..NUM_LEGS {
            if stance[l] {
                self.feet[l] = feet_world[l];
                self.seen[l] = true;
            }
        }
        if !self.seen.iter().all(|&s| s) {
            return;
        }
        if let Some([_, b, c]) = fit_plane(&self.feet) {
            let k = if tau > 0.0 { (dt / tau).min(1.0) } else { 1.0 };
            self.slope[0] += k * (b - self.slope[0]);
            self.slope[1] += k * (c - self.slope[1]);
        }
    }

    /// The filtered slope (∂z/∂x, ∂z/∂y), world.
    pub fn slope(&self) -> [f64; 2] {
        self.slope
    }

    /// Roll and pitch (rad, ZYX convention) that lay a base with heading `yaw` parallel to the
    /// plane: ground rising ahead pitches the nose up (negative pitch), ground rising to the
    /// left rolls the left side up (positive roll).
    pub fn roll_pitch(&self, yaw: f64) -> [f64; 2] {
        let (s, c) = yaw.sin_cos();
        let ahead = self.slope[0] * c + self.slope[1] * s;
        let left = -self.slope[0] * s + self.slope[1] * c;
        let pitch = -ahead.atan();
        // the lateral slope measured in the pitched body's y-z plane
        let roll = (left * pitch.cos()).atan();
        [roll, pitch]
    }
}
