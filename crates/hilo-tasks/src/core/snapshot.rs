//! The robot's state after a step, computed once from the simulator's truth: base pose and
//! velocities in the frames tasks use, projected gravity, joint state, and foot positions,
//! velocities and heights above the terrain.

use hilo_model::spatial::{Mat3, Vec3};
use hilo_model::{Data, Model, ReferenceFrame};
use hilo_sim::World;

/// State of the robot after the last reset or policy step (simulator truth).
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Simulated time, s.
    pub time: f64,
    /// Base position, world, m.
    pub position: Vec3,
    /// Base rotation, base → world.
    pub rot: Mat3,
    /// Roll, pitch, yaw, rad.
    pub rpy: Vec3,
    /// Base linear velocity, base axes, m/s.
    pub lin_vel: Vec3,
    /// Base linear velocity, world axes, m/s.
    pub lin_vel_world: Vec3,
    /// Base angular velocity, base axes, rad/s.
    pub ang_vel: Vec3,
    /// Gravity direction (unit, pointing down) in base axes: (0, 0, −1) when level.
    pub gravity_base: Vec3,
    /// Joint angles, rad (model order).
    pub joint_pos: Vec<f64>,
    /// Joint rates, rad/s.
    pub joint_vel: Vec<f64>,
    /// Motor torques of the last physics step, N·m.
    pub joint_torque: Vec<f64>,
    /// Foot positions, world, m (model leg order).
    pub feet: Vec<Vec3>,
    /// Foot velocities, world axes, m/s.
    pub feet_vel: Vec<Vec3>,
    /// Foot height above the terrain directly below it, m.
    pub feet_height: Vec<f64>,
    /// Base height above the terrain below it, m.
    pub height: f64,
}

impl Snapshot {
    /// Zeroed, sized for `nlegs` legs and `nj` joints.
    pub fn new(nlegs: usize, nj: usize) -> Self {
        let z = Vec3::zeros();
        Snapshot {
            time: 0.0,
            position: z,
            rot: Mat3::identity(),
            rpy: z,
            lin_vel: z,
            lin_vel_world: z,
            ang_vel: z,
            gravity_base: Vec3::new(0.0, 0.0, -1.0),
            joint_pos: vec![0.0; nj],
            joint_vel: vec![0.0; nj],
            joint_torque: vec![0.0; nj],
            feet: vec![z; nlegs],
            feet_vel: vec![z; nlegs],
            feet_height: vec![0.0; nlegs],
            height: 0.0,
        }
    }

    /// Fills every field from `world` (allocation-free; `data` is scratch for the kinematics).
    pub fn update(&mut self, model: &Model, data: &mut Data, world: &World) {
        let s = world.sensors();
        self.time = s.time;
        self.position = s.base_position;
        self.rot = hilo_model::config::base_rotation(world.q());
        self.rpy = hilo_model::rpy::matrix_to_rpy(&self.rot);
        self.lin_vel = s.base_linear_velocity;
        self.lin_vel_world = s.base_linear_velocity_world;
        self.ang_vel = s.base_angular_velocity;
        self.gravity_base = self.rot.transpose() * Vec3::new(0.0, 0.0, -1.0);
        self.joint_pos.copy_from_slice(&s.joint_pos);
        self.joint_vel.copy_from_slice(&s.joint_vel);
        self.joint_torque.copy_from_slice(&s.joint_torque);
        hilo_model::forward_kinematics_velocity(model, data, world.q(), world.v());
        let terrain = world.terrain();
        for (l, leg) in model.legs.iter().enumerate() {
            let p = data.o_m_f[leg.foot_frame].trans;
            self.feet[l] = p;
            self.feet_vel[l] = hilo_model::frame_velocity(model, data, leg.foot_frame, ReferenceFrame::World).lin;
            self.feet_height[l] = p.z - terrain.height(p.x, p.y);
        }
        self.height = self.position.z - terrain.height(self.position.x, self.position.y);
    }

    /// Upright measure: the z component of the base's up axis in the world (1 level, 0 on its side).
    pub fn upright(&self) -> f64 {
        self.rot[(2, 2)]
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.position.iter().chain(self.lin_vel.iter()).chain(self.ang_vel.iter()).all(|x| x.is_finite()) && self.joint_pos.iter().chain(&self.joint_vel).all(|x| x.is_finite())
    }
}
