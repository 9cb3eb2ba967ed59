//! Model file formats: URDF import and export, MJCF export.
//!
//! hilo-specific data that URDF cannot hold (armature, gear ratio, torque–speed curve, default
//! pose, standing height) travels in elements of the `hilo` XML namespace, which other URDF
//! parsers (urdfdom, Pinocchio) ignore.

mod mesh;
mod mjcf_export;
mod urdf_export;
mod urdf_import;

pub use mjcf_export::{to_mjcf, MjcfCone, MjcfOptions};
pub use urdf_export::to_urdf;
pub use urdf_import::{from_urdf_file, from_urdf_str, UrdfImport};

/// XML namespace of hilo's URDF extension elements.
pub const HILO_NS: &str = "https://github.com/hilo-robotics/hilo/urdf";

/// Shortest round-trip text of an f64 (Rust's `Display` is exact for parsing back).
pub(crate) fn num(x: f64) -> String {
    if x == 0.0 { "0".to_string() } else { format!("{x}") }
}

/// Three numbers separated by spaces.
pub(crate) fn vec3(v: &crate::spatial::Vec3) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}
