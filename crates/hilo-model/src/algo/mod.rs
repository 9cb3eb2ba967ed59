//! Algorithms over (model, data): one per file, named after the literature.

pub mod aba;
pub mod centroidal;
pub mod crba;
pub mod jacobian;
pub mod kinematics;
pub(crate) mod principal;
pub mod rnea;
