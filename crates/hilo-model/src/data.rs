//! Mutable evaluation state of a [`Model`]: every algorithm's outputs and workspaces, allocated
//! once in [`Data::new`] so that the algorithms themselves never allocate.

use crate::algo::crba::OriginInertia;
use crate::model::Model;
use crate::spatial::{Force, Motion, Se3};
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

/// Outputs and scratch space for the algorithms over one [`Model`].
///
/// Fields are grouped by pipeline stage; each says what writes it. Per-body arrays have one entry
/// per body (`nb = nj + 1`), per-frame arrays one per frame.
#[derive(Clone, Debug)]
pub struct Data {
    // --- position stage (forward_kinematics) ---
    /// Placement of each body in its parent (`parent_M_body`).
    pub li_m_i: Vec<Se3>,
    /// Placement of each body in the world (`world_M_body`).
    pub o_m_i: Vec<Se3>,
    /// Placement of each frame in the world (`world_M_frame`).
    pub o_m_f: Vec<Se3>,
    // --- velocity stage (forward_kinematics_velocity, rnea, aba) ---
    /// Spatial velocity of each body in its own frame.
    pub v: Vec<Motion>,
    /// Spatial acceleration of each body in its own frame, gravity included as a fictitious
    /// upward acceleration (RNEA, ABA).
    pub a: Vec<Motion>,
    /// Net spatial force on each body (RNEA: transmitted through its joint), own frame.
    pub f: Vec<Force>,
    // --- outputs ---
    /// RNEA output: generalised forces (nv).
    pub tau: DVector<f64>,
    /// CRBA output: joint-space mass matrix (nv × nv), both triangles filled.
    pub mass_matrix: DMatrix<f64>,
    /// ABA output: generalised accelerations (nv); base part is d/dt of the base-frame velocity.
    pub ddq: DVector<f64>,
    // --- workspaces ---
    /// Composite rigid-body inertias (CRBA), own frame.
    pub(crate) ycrb: Vec<OriginInertia>,
    /// Articulated-body inertias (ABA), own frame.
    pub(crate) ia: Vec<Matrix6<f64>>,
    /// Articulated bias forces (ABA), own frame.
    pub(crate) pa: Vec<Vector6<f64>>,
    /// `IA · S` per joint (ABA).
    pub(crate) u: Vec<Vector6<f64>>,
    /// `1 / (Sᵀ IA S + armature)` per joint (ABA).
    pub(crate) dinv: Vec<f64>,
    /// `τ − Sᵀ pA` per joint (ABA).
    pub(crate) uu: Vec<f64>,
    /// Velocity-product acceleration `v × S q̇` per body (ABA).
    pub(crate) c: Vec<Motion>,
}

impl Data {
    /// Allocates all outputs and workspaces for `model`.
    pub fn new(model: &Model) -> Self {
        let nb = model.bodies.len();
        let nv = model.nv();
        Self {
            li_m_i: vec![Se3::identity(); nb],
            o_m_i: vec![Se3::identity(); nb],
            o_m_f: vec![Se3::identity(); model.frames.len()],
            v: vec![Motion::zero(); nb],
            a: vec![Motion::zero(); nb],
            f: vec![Force::zero(); nb],
            tau: DVector::zeros(nv),
            mass_matrix: DMatrix::zeros(nv, nv),
            ddq: DVector::zeros(nv),
            ycrb: vec![OriginInertia::default(); nb],
            ia: vec![Matrix6::zeros(); nb],
            pa: vec![Vector6::zeros(); nb],
            u: vec![Vector6::zeros(); nb],
            dinv: vec![0.0; nb],
            uu: vec![0.0; nb],
            c: vec![Motion::zero(); nb],
        }
    }
}
