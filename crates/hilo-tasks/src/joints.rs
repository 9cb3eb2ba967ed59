//! Task-level variants of a robot's joint model. hilo's built-in Go1 and A1 carry the MuJoCo
//! Menagerie joint damping (2 N·m·s/rad on thigh and calf) and dry friction (0.2 N·m) on top of
//! the linear torque–speed derating; the thesis's reference tasks ran in Isaac Gym (CAJun) and
//! PyBullet (gait transitions) with URDF joints that have neither. At the 10–20 rad/s of jumping
//! and fast swing legs that damping alone takes 20–40 N·m, so the tasks choose the scale.

use hilo_model::Model;

/// Multiplies every joint's viscous damping and dry friction by `scale` (0 = ideal joints as in
/// the reference simulators, 1 = the model as built).
pub fn scale_dissipation(model: &mut Model, scale: f64) {
    for j in &mut model.joints {
        j.damping *= scale;
        j.friction *= scale;
    }
}

/// Checks a dissipation scale read from a config (`field` names it in the error).
pub fn check_dissipation(field: &str, scale: f64) -> Result<(), String> {
    if (0.0..=1.0).contains(&scale) {
        Ok(())
    } else {
        Err(format!("{field} {scale} is outside [0, 1]"))
    }
}
