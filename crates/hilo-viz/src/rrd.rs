//! Rerun recordings (`.rrd`, feature `rerun`): robot link transforms, a leg skeleton with feet
//! coloured by contact, joint angles, commanded vs actual base velocity, contact forces and any
//! named scalars (reward terms) over simulated time. Open with `rerun out.rrd`.

use crate::error::VizError;
use hilo_model::spatial::Vec3;
use hilo_model::{Data, FrameKind, Model};
use std::path::Path;

/// One sample of a run, in world coordinates.
#[derive(Debug, Clone, Copy)]
pub struct RrdSample<'a> {
    /// Simulated time (s).
    pub time: f64,
    /// Configuration (model convention).
    pub q: &'a [f64],
    /// Foot contact flags, leg order.
    pub contacts: &'a [bool],
    /// Foot contact forces (N, world), leg order; may be empty.
    pub contact_forces: &'a [Vec3],
    /// Commanded base velocity (m/s, world).
    pub command_velocity: Vec3,
    /// Actual base velocity (m/s, world).
    pub base_velocity: Vec3,
    /// Named scalars (e.g. reward terms) logged under `scalars/<name>`.
    pub scalars: &'a [(&'a str, f64)],
}

/// A `.rrd` file being written.
pub struct RrdRecorder<'m> {
    rec: rerun::RecordingStream,
    model: &'m Model,
    data: Data,
}

fn err(e: impl std::fmt::Display) -> VizError {
    VizError::Invalid(format!("rerun: {e}"))
}

impl<'m> RrdRecorder<'m> {
    /// Creates `path` for runs of `model` under application id `app`.
    pub fn create(path: &Path, model: &'m Model, app: &str) -> Result<Self, VizError> {
        let rec = rerun::RecordingStreamBuilder::new(app).save(path).map_err(err)?;
        Ok(RrdRecorder { rec, model, data: Data::new(model) })
    }

    /// Logs one sample.
    pub fn log(&mut self, s: &RrdSample) -> Result<(), VizError> {
        if s.q.len() != self.model.nq() || s.q.iter().any(|x| !x.is_finite()) {
            return Err(VizError::Invalid(format!("configuration must hold {} finite numbers", self.model.nq())));
        }
        hilo_model::forward_kinematics(self.model, &mut self.data, s.q);
        let rec = &self.rec;
        rec.set_time_secs("sim_time", s.time);
        let f32v = |v: &Vec3| [v.x as f32, v.y as f32, v.z as f32];
        for (i, b) in self.model.bodies.iter().enumerate() {
            let m = &self.data.o_m_i[i];
            let q = m.quaternion();
            let qv = q.quaternion();
            let t = rerun::Transform3D::from_translation_rotation(f32v(&m.trans), rerun::Quaternion::from_xyzw([qv.i as f32, qv.j as f32, qv.k as f32, qv.w as f32]));
            rec.log(format!("robot/links/{}", b.name), &t).map_err(err)?;
        }
        // skeleton: parent joint origin → child joint origin, and calf → foot
        let mut strips: Vec<Vec<[f32; 3]>> = Vec::new();
        for (i, b) in self.model.bodies.iter().enumerate().skip(1) {
            strips.push(vec![f32v(&self.data.o_m_i[b.parent].trans), f32v(&self.data.o_m_i[i].trans)]);
        }
        let mut feet = Vec::new();
        let mut colors = Vec::new();
        for (l, leg) in self.model.legs.iter().enumerate() {
            let f = &self.model.frames[leg.foot_frame];
            if f.kind == FrameKind::Foot {
                let p = self.data.o_m_f[leg.foot_frame].trans;
                strips.push(vec![f32v(&self.data.o_m_i[f.body].trans), f32v(&p)]);
                feet.push(f32v(&p));
                let c = s.contacts.get(l).copied().unwrap_or(false);
                colors.push(if c { rerun::Color::from_rgb(40, 190, 60) } else { rerun::Color::from_rgb(220, 50, 50) });
            }
        }
        rec.log("robot/skeleton", &rerun::LineStrips3D::new(strips)).map_err(err)?;
        rec.log("robot/feet", &rerun::Points3D::new(feet.clone()).with_colors(colors).with_radii([0.025f32])).map_err(err)?;
        if !s.contact_forces.is_empty() {
            let vectors: Vec<[f32; 3]> = s.contact_forces.iter().map(|f| f32v(&(f * 0.002))).collect();
            rec.log("robot/contact_forces", &rerun::Arrows3D::from_vectors(vectors).with_origins(feet)).map_err(err)?;
        }
        for (j, joint) in self.model.joints.iter().enumerate() {
            rec.log(format!("joints/{}", joint.name), &rerun::Scalars::single(s.q[7 + j])).map_err(err)?;
        }
        for (axis, k) in [("x", 0), ("y", 1)] {
            rec.log(format!("velocity/commanded/{axis}"), &rerun::Scalars::single(s.command_velocity[k])).map_err(err)?;
            rec.log(format!("velocity/actual/{axis}"), &rerun::Scalars::single(s.base_velocity[k])).map_err(err)?;
        }
        for (l, f) in s.contact_forces.iter().enumerate() {
            rec.log(format!("contact_force_z/{}", self.model.legs.get(l).map(|g| g.name.as_str()).unwrap_or("?")), &rerun::Scalars::single(f.z)).map_err(err)?;
        }
        for (name, v) in s.scalars {
            rec.log(format!("scalars/{name}"), &rerun::Scalars::single(*v)).map_err(err)?;
        }
        Ok(())
    }

    /// Flushes and closes the file.
    pub fn finish(self) -> Result<(), VizError> {
        self.rec.flush_blocking().map_err(err)
    }
}
