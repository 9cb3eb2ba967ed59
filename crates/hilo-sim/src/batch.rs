//! [`BatchSim`]: N independent worlds stepped in parallel (rayon), observations exported into
//! one contiguous `f32` buffer, per-world status and reset. Batching sits above the physics:
//! a world never knows it is in a batch (Brax's wrapper habit).

use crate::error::SimError;
use crate::motor::MotorCommand;
use crate::world::World;
use rayon::prelude::*;

/// Observation layout of one world (f32): base position (3, world), base quaternion (4, w x y
/// z), base linear velocity (3, base), base angular velocity (3, base), joint angles (nj),
/// joint rates (nj), joint torques (nj), foot contact flags (nlegs, 0 or 1).
pub fn observation_dim(nj: usize, nlegs: usize) -> usize {
    13 + 3 * nj + nlegs
}

/// Writes the observation of `w` into `out` (length [`observation_dim`]).
pub fn write_observation(w: &World, out: &mut [f32]) {
    let s = w.sensors();
    let nj = s.joint_pos.len();
    let mut k = 0;
    let mut put = |x: f64| {
        out[k] = x as f32;
        k += 1;
    };
    s.base_position.iter().for_each(|&x| put(x));
    s.base_quaternion.iter().for_each(|&x| put(x));
    s.base_linear_velocity.iter().for_each(|&x| put(x));
    s.base_angular_velocity.iter().for_each(|&x| put(x));
    (0..nj).for_each(|j| put(s.joint_pos[j]));
    (0..nj).for_each(|j| put(s.joint_vel[j]));
    (0..nj).for_each(|j| put(s.joint_torque[j]));
    s.foot_contact.iter().for_each(|&c| put(if c { 1.0 } else { 0.0 }));
}

/// Many worlds of the same robot.
#[derive(Debug)]
pub struct BatchSim {
    worlds: Vec<World>,
    obs: Vec<f32>,
    obs_dim: usize,
    status: Vec<Option<SimError>>,
    pool: Option<rayon::ThreadPool>,
}

impl BatchSim {
    /// `n` copies of `world`; `threads` = size of an owned rayon pool (`None`: the global pool).
    pub fn new(world: World, n: usize, threads: Option<usize>) -> Result<Self, SimError> {
        if world.has_external_physics() {
            // its clones would all drive the one engine
            return Err(SimError::Config { field: "world".into(), reason: "a world stepped by an external physics engine cannot be batched".into() });
        }
        let obs_dim = observation_dim(world.model().nj(), world.model().legs.len());
        let pool = match threads {
            Some(t) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t.max(1))
                    .build()
                    .map_err(|e| SimError::Config { field: "threads".into(), reason: e.to_string() })?,
            ),
            None => None,
        };
        let mut b = Self { worlds: vec![world; n], obs: vec![0.0; n * obs_dim], obs_dim, status: vec![None; n], pool };
        for i in 0..n {
            write_observation(&b.worlds[i], &mut b.obs[i * obs_dim..(i + 1) * obs_dim]);
        }
        Ok(b)
    }

    /// Number of worlds.
    pub fn len(&self) -> usize {
        self.worlds.len()
    }

    /// True when the batch is empty.
    pub fn is_empty(&self) -> bool {
        self.worlds.is_empty()
    }

    /// Observation size per world.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// All observations, world-major (`len() × obs_dim()`), as of the last step or reset.
    pub fn observations(&self) -> &[f32] {
        &self.obs
    }

    /// World `i`.
    pub fn world(&self, i: usize) -> &World {
        &self.worlds[i]
    }

    /// World `i`, mutable (for randomisation, pushes, reading energy).
    pub fn world_mut(&mut self, i: usize) -> &mut World {
        &mut self.worlds[i]
    }

    /// Divergence (or other step error) of world `i` since its last reset.
    pub fn status(&self, i: usize) -> Option<&SimError> {
        self.status[i].as_ref()
    }

    /// Sets world `i`'s command.
    pub fn set_command(&mut self, i: usize, c: &MotorCommand) -> Result<(), SimError> {
        let len = self.worlds.len();
        self.worlds.get_mut(i).ok_or(SimError::WorldIndex { index: i, len })?.set_command(c)
    }

    /// Resets world `i` to `(q, v)` and clears its status.
    pub fn reset(&mut self, i: usize, q: &[f64], v: &[f64]) -> Result<(), SimError> {
        let len = self.worlds.len();
        let w = self.worlds.get_mut(i).ok_or(SimError::WorldIndex { index: i, len })?;
        w.reset(q, v)?;
        self.status[i] = None;
        write_observation(w, &mut self.obs[i * self.obs_dim..(i + 1) * self.obs_dim]);
        Ok(())
    }

    /// Steps every healthy world `n` times in parallel (diverged worlds are skipped), then
    /// writes the observations. Returns the number of worlds with an error status.
    pub fn step_n(&mut self, n: usize) -> usize {
        let dim = self.obs_dim;
        let run = |((w, o), s): ((&mut World, &mut [f32]), &mut Option<SimError>)| {
            if s.is_none() {
                for _ in 0..n {
                    if let Err(e) = w.step() {
                        *s = Some(e);
                        break;
                    }
                }
            }
            write_observation(w, o);
        };
        let (worlds, obs, status) = (&mut self.worlds, &mut self.obs, &mut self.status);
        let mut work = || worlds.par_iter_mut().zip(obs.par_chunks_mut(dim)).zip(status.par_iter_mut()).for_each(run);
        match &self.pool {
            Some(p) => p.install(work),
            None => work(),
        }
        self.status.iter().filter(|s| s.is_some()).count()
    }

    /// Steps every healthy world once; see [`BatchSim::step_n`].
    pub fn step(&mut self) -> usize {
        self.step_n(1)
    }

    /// Runs `f(index, world)` on every world in parallel (e.g. a per-world controller loop).
    pub fn par_for_each_world<F: Fn(usize, &mut World) + Sync + Send>(&mut self, f: F) {
        let worlds = &mut self.worlds;
        let mut work = || worlds.par_iter_mut().enumerate().for_each(|(i, w)| f(i, w));
        match &self.pool {
            Some(p) => p.install(work),
            None => work(),
        }
        for i in 0..self.worlds.len() {
            self.status[i] = self.worlds[i].divergence().cloned();
            write_observation(&self.worlds[i], &mut self.obs[i * self.obs_dim..(i + 1) * self.obs_dim]);
        }
    }
}
