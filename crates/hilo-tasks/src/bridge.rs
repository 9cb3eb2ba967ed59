//! Maps hilo-sim readings to the controller's [`RobotState`] and the controller's
//! [`MotorCommand`] to the simulator's — the only place the two crates meet, so the controllers
//! never see the simulator.

use hilo_control::io::{BaseTruth, Joints, MotorCommand, RobotState};
use hilo_sim::{MotorCommand as SimCommand, Sensors};

/// The controller's view of `sensors`: noisy IMU and joint readings, contact flags, and the
/// simulator's truth (used only when the controller is configured to use truth).
pub fn robot_state(sensors: &Sensors) -> RobotState {
    let mut s = RobotState {
        time: sensors.time,
        imu_quaternion: sensors.imu.quaternion,
        imu_gyro: sensors.imu.angular_velocity.into(),
        imu_accel: sensors.imu.linear_acceleration.into(),
        joint_pos: Joints::from_slice(&sensors.joint_pos_measured),
        joint_vel: Joints::from_slice(&sensors.joint_vel_measured),
        foot_contact: [false; 4],
        truth: Some(BaseTruth { position_world: sensors.base_position.into(), linear_velocity_world: sensors.base_linear_velocity_world.into() }),
    };
    for (l, c) in sensors.foot_contact.iter().take(4).enumerate() {
        s.foot_contact[l] = *c;
    }
    s
}

/// Copies the controller's command into the simulator's (the joints both have; others keep theirs).
pub fn sim_command(cmd: &MotorCommand, out: &mut SimCommand) {
    for j in 0..cmd.nj().min(out.q_des.len()) {
        out.q_des[j] = cmd.q_des[j];
        out.qd_des[j] = cmd.qd_des[j];
        out.kp[j] = cmd.kp[j];
        out.kd[j] = cmd.kd[j];
        out.tau_ff[j] = cmd.tau_ff[j];
    }
}
