//! `hilo._hilo.VecEnv`: `num_envs` environments of one registered task, stepped in parallel by
//! Rust with the GIL released. Actions are read in place from a C-contiguous float32 array;
//! every output is a fresh numpy array filled by one copy from the Rust buffers, so arrays a
//! caller keeps are never overwritten by a later step.

use crate::errors;
use hilo_learn::env::StepBuffers;
use hilo_tasks::dyn_env::DynTaskEnv;
use hilo_tasks::registry;
use hilo_tasks::task::EpisodeEnd;
use hilo_viz::animation::{Ground, RobotView};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::MutexExt;
use std::sync::Mutex;

struct Inner {
    env: Box<dyn DynTaskEnv>,
    out: StepBuffers,
    actions: Vec<f32>,
    view: Option<(usize, usize, usize, RobotView)>,
}

/// Observation group: name and shape.
type Group = (String, Vec<usize>);

/// Vector environment of a registered task (see `hilo.tasks()`).
#[pyclass(module = "hilo._hilo")]
pub struct VecEnv {
    inner: Mutex<Inner>,
    /// Task name.
    #[pyo3(get)]
    task: String,
    /// Number of environments.
    #[pyo3(get)]
    num_envs: usize,
    /// Policy observation width.
    #[pyo3(get)]
    obs_dim: usize,
    /// Critic observation width.
    #[pyo3(get)]
    critic_obs_dim: usize,
    /// Action width.
    #[pyo3(get)]
    act_dim: usize,
    /// Policy observation groups `(name, shape)`, concatenated row-major in order.
    #[pyo3(get)]
    obs_groups: Vec<Group>,
    /// Critic observation groups `(name, shape)`.
    #[pyo3(get)]
    critic_groups: Vec<Group>,
    /// Action entry names.
    #[pyo3(get)]
    action_names: Vec<String>,
    /// Nominal lower bounds of the actions.
    #[pyo3(get)]
    action_low: Vec<f32>,
    /// Nominal upper bounds of the actions.
    #[pyo3(get)]
    action_high: Vec<f32>,
    /// Reward term names (columns of `reward_terms`).
    #[pyo3(get)]
    reward_terms: Vec<String>,
    /// Metric names (columns of `metrics`).
    #[pyo3(get)]
    metrics: Vec<String>,
    /// Policy period (s).
    #[pyo3(get)]
    policy_dt: f64,
    /// Policy steps after which an episode is truncated.
    #[pyo3(get)]
    max_episode_steps: usize,
    /// Robot name.
    #[pyo3(get)]
    robot: String,
    /// The resolved run config (TOML text).
    #[pyo3(get)]
    config: String,
}

impl VecEnv {
    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        // a panic inside a step poisons the lock; the buffers are still whole arrays
        // with the GIL released while waiting: a thread stepping (GIL released, lock held) may
        // need the GIL for a Python physics engine
        Python::attach(|py| self.inner.lock_py_attached(py).unwrap_or_else(|p| p.into_inner()))
    }
}

fn rows<'py, T: Copy + numpy::Element>(
    py: Python<'py>,
    data: &[T],
    n: usize,
    d: usize,
) -> Bound<'py, PyArray2<T>> {
    Array2::from_shape_vec((n, d), data.to_vec())
        .expect("buffer of n × d")
        .into_pyarray(py)
}

#[pymethods]
impl VecEnv {
    /// `num_envs` environments of `task`, its run config from the defaults, an optional TOML
    /// file `config` and `key=value` overrides `sets` (e.g. `["task.gait=bound"]`).
    /// `first_index`: these are environments `first_index ..` of a larger set, each seeded and
    /// placed as it is there (shards stepped in separate processes reproduce the whole set).
    #[new]
    #[pyo3(signature = (task, num_envs = 1, sets = Vec::new(), config = None, first_index = 0))]
    fn new(
        py: Python<'_>,
        task: &str,
        num_envs: usize,
        sets: Vec<String>,
        config: Option<std::path::PathBuf>,
        first_index: usize,
    ) -> PyResult<Self> {
        let entry = registry::find(task).map_err(errors::task)?;
        let table = registry::resolve(entry, config.as_deref(), &sets).map_err(errors::task)?;
        let text = toml::to_string(&table).map_err(|e| errors::config(e.to_string()))?;
        // the GIL released: environments are built on rayon's threads, and a Python physics
        // backend is called from them
        let env = py.detach(|| entry.make_env(table, num_envs, first_index)).map_err(errors::task)?;
        let spec = env.spec().clone();
        let (os, acts) = (env.obs_spec(), env.action_spec());
        let groups = |g: &[hilo_tasks::task::ObsGroup]| {
            g.iter()
                .map(|g| (g.name.to_string(), g.shape.clone()))
                .collect()
        };
        Ok(VecEnv {
            task: entry.name().to_string(),
            num_envs: spec.num_envs,
            obs_dim: spec.obs_dim,
            critic_obs_dim: spec.critic_obs_dim,
            act_dim: spec.act_dim,
            obs_groups: groups(&os.policy),
            critic_groups: groups(&os.critic),
            action_names: acts.names.clone(),
            action_low: acts.low.clone(),
            action_high: acts.high.clone(),
            reward_terms: spec.reward_terms.clone(),
            metrics: spec.metrics.clone(),
            policy_dt: env.policy_dt(),
            max_episode_steps: env.max_episode_steps(),
            robot: env.model().name.clone(),
            config: text,
            inner: Mutex::new(Inner {
                out: StepBuffers::new(&spec),
                actions: vec![0.0; spec.num_envs * spec.act_dim],
                env,
                view: None,
            }),
        })
    }

    /// Resets every environment from `seed` (environment `i` draws from stream `i` of it);
    /// returns `(obs, critic_obs)`, float32 `[num_envs, obs_dim]` and `[num_envs, critic_obs_dim]`.
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
    ) -> (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f32>>) {
        let mut g = self.lock();
        let inner = &mut *g;
        py.detach(|| inner.env.reset(seed, &mut inner.out));
        (
            rows(py, &inner.out.obs, self.num_envs, self.obs_dim),
            rows(
                py,
                &inner.out.critic_obs,
                self.num_envs,
                self.critic_obs_dim,
            ),
        )
    }

    /// One policy step of every environment with `actions` (float32 `[num_envs, act_dim]`,
    /// C-contiguous). Ended episodes are reset at once (Gymnasium's same-step autoreset): their
    /// row of `obs` is the next episode's first observation and their row of `final_obs` the
    /// observation that ended the episode (zero for rows that did not end).
    ///
    /// Returns `(obs, reward, terminated, truncated, final_obs, critic_obs, reward_terms,
    /// metrics, final_critic_obs)`; `final_critic_obs` is, like `final_obs`, the critic
    /// observation that ended an episode (zero for rows that did not end).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let shape = actions.shape();
        if shape != [self.num_envs, self.act_dim] {
            return Err(errors::config(format!(
                "actions have shape {shape:?}, expected [{}, {}] (num_envs, act_dim)",
                self.num_envs, self.act_dim
            )));
        }
        let a = actions.as_slice().map_err(|_| {
            errors::config("actions must be a C-contiguous float32 array (np.ascontiguousarray)")
        })?;
        if let Some(i) = a.iter().position(|x| !x.is_finite()) {
            return Err(errors::config(format!(
                "actions[{}, {}] = {} is not finite",
                i / self.act_dim,
                i % self.act_dim,
                a[i]
            )));
        }
        let mut g = self.lock();
        let inner = &mut *g;
        inner.actions.copy_from_slice(a);
        py.detach(|| inner.env.step(&inner.actions, &mut inner.out));
        let (n, od) = (self.num_envs, self.obs_dim);
        let out = &inner.out;
        let cd = self.critic_obs_dim;
        let mut final_obs = vec![0.0f32; n * od];
        let mut final_critic = vec![0.0f32; n * cd];
        for i in (0..n).filter(|&i| out.done(i)) {
            final_obs[i * od..(i + 1) * od].copy_from_slice(inner.env.final_obs(i));
            final_critic[i * cd..(i + 1) * cd].copy_from_slice(&out.final_critic_obs[i * cd..(i + 1) * cd]);
        }
        let items: Vec<Py<PyAny>> = vec![
            rows(py, &out.obs, n, od).into_any().unbind(),
            Array1::from_vec(out.reward.clone())
                .into_pyarray(py)
                .into_any()
                .unbind(),
            Array1::from_vec(out.terminated.clone())
                .into_pyarray(py)
                .into_any()
                .unbind(),
            Array1::from_vec(out.truncated.clone())
                .into_pyarray(py)
                .into_any()
                .unbind(),
            Array2::from_shape_vec((n, od), final_obs)
                .expect("n × od")
                .into_pyarray(py)
                .into_any()
                .unbind(),
            rows(py, &out.critic_obs, n, self.critic_obs_dim)
                .into_any()
                .unbind(),
            rows(py, &out.reward_terms, n, self.reward_terms.len())
                .into_any()
                .unbind(),
            rows(py, &out.metrics, n, self.metrics.len())
                .into_any()
                .unbind(),
            Array2::from_shape_vec((n, cd), final_critic)
                .expect("n × cd")
                .into_pyarray(py)
                .into_any()
                .unbind(),
        ];
        pyo3::types::PyTuple::new(py, items)
    }

    /// Why environment `env`'s episode ended in the last step: `"truncated"`, the termination
    /// reason (`"fall"`, `"diverged"`, ...), or `None` if it goes on.
    fn end_reason(&self, env: usize) -> PyResult<Option<&'static str>> {
        self.check_env(env)?;
        Ok(match self.lock().env.episode_end(env) {
            None => None,
            Some(EpisodeEnd::Truncated) => Some("truncated"),
            Some(EpisodeEnd::Terminated(r)) => Some(r),
        })
    }

    /// Configuration of environment `env`: base position (m, world), base quaternion
    /// (w, x, y, z), joint angles (rad).
    fn q<'py>(&self, py: Python<'py>, env: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.check_env(env)?;
        Ok(PyArray1::from_slice(py, self.lock().env.q(env)))
    }

    /// Curriculum level of environment `env`'s running episode.
    fn level(&self, env: usize) -> PyResult<usize> {
        self.check_env(env)?;
        Ok(self.lock().env.level(env))
    }

    /// Episodes ended by a simulation divergence since construction, over all environments.
    fn diverged(&self) -> u64 {
        self.lock().env.diverged()
    }

    /// An RGB image (uint8 `[height, width, 3]`) of environment `env`, the camera following
    /// the robot; green feet are in contact.
    #[pyo3(signature = (env = 0, width = 640, height = 360))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        env: usize,
        width: usize,
        height: usize,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        self.check_env(env)?;
        if !(16..=4096).contains(&width) || !(16..=4096).contains(&height) {
            return Err(errors::config(format!(
                "render size {width} x {height} is outside [16, 4096] px"
            )));
        }
        let mut g = self.lock();
        let inner = &mut *g;
        if !matches!(&inner.view, Some((e, w, h, _)) if (*e, *w, *h) == (env, width, height)) {
            inner.view = Some((
                env,
                width,
                height,
                RobotView::new(inner.env.model(), width, height),
            ));
        }
        let view = &mut inner.view.as_mut().expect("view just made").3;
        let terrain = inner.env.terrain(env);
        let height_fn = |x: f64, y: f64| terrain.height(x, y);
        let ground = match terrain {
            hilo_sim::Terrain::Flat { height } if *height == 0.0 => Ground::Flat,
            _ => Ground::Heights {
                height: &height_fn,
                floor: -0.6,
                tile: 0.05,
            },
        };
        let feet = inner.env.feet_in_contact(env);
        let canvas = view
            .render(inner.env.q(env), &feet, None, &ground)
            .map_err(|e| errors::config(e.to_string()))?;
        Ok(
            Array3::from_shape_vec((canvas.height, canvas.width, 3), canvas.pixels.clone())
                .expect("RGB canvas")
                .into_pyarray(py),
        )
    }

    /// Seconds taken by each of `steps` policy steps with `actions` timed inside Rust alone
    /// (no Python conversions): the baseline of the Python step-overhead measurement
    /// (`tools/python_overhead.py`).
    fn time_rust_steps(&self, py: Python<'_>, actions: PyReadonlyArray2<'_, f32>, steps: usize) -> PyResult<Vec<f64>> {
        let a = actions.as_slice().map_err(|_| errors::config("actions must be a C-contiguous float32 array"))?;
        if a.len() != self.num_envs * self.act_dim {
            return Err(errors::config(format!("actions hold {} numbers, expected {} x {}", a.len(), self.num_envs, self.act_dim)));
        }
        let mut g = self.lock();
        let inner = &mut *g;
        inner.actions.copy_from_slice(a);
        Ok(py.detach(|| {
            (0..steps)
                .map(|_| {
                    let t = std::time::Instant::now();
                    inner.env.step(&inner.actions, &mut inner.out);
                    t.elapsed().as_secs_f64()
                })
                .collect()
        }))
    }

    fn __repr__(&self) -> String {
        format!(
            "hilo.VecEnv(task={:?}, num_envs={}, robot={:?}, obs_dim={}, act_dim={})",
            self.task, self.num_envs, self.robot, self.obs_dim, self.act_dim
        )
    }
}

impl VecEnv {
    fn check_env(&self, env: usize) -> PyResult<()> {
        if env < self.num_envs {
            Ok(())
        } else {
            Err(errors::config(format!(
                "env {env} is out of range (num_envs {})",
                self.num_envs
            )))
        }
    }
}
