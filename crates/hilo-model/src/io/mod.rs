//! Model file formats: URDF import and export, MJCF export.
