//! `--rrd FILE` on `walk`: a Rerun recording when hilo is built with `--features rerun`, a clear
//! error otherwise.

use anyhow::Result;
use hilo_model::spatial::Vec3;
use hilo_model::Model;
use std::path::Path;

/// Writes a recording if one was asked for.
pub struct Recorder<'m> {
    #[cfg(feature = "rerun")]
    inner: Option<hilo_viz::rrd::RrdRecorder<'m>>,
    #[cfg(feature = "rerun")]
    error: Option<hilo_viz::VizError>,
    #[cfg(not(feature = "rerun"))]
    _model: std::marker::PhantomData<&'m Model>,
}

impl<'m> Recorder<'m> {
    /// A recorder writing `path` (`None`: records nothing).
    #[cfg(feature = "rerun")]
    pub fn create(path: Option<&Path>, model: &'m Model) -> Result<Self> {
        use anyhow::Context;
        let inner = match path {
            Some(p) => Some(hilo_viz::rrd::RrdRecorder::create(p, model, "hilo").with_context(|| format!("cannot create {}", p.display()))?),
            None => None,
        };
        Ok(Recorder { inner, error: None })
    }

    /// A recorder writing `path` (`None`: records nothing).
    #[cfg(not(feature = "rerun"))]
    pub fn create(path: Option<&Path>, _model: &'m Model) -> Result<Self> {
        if let Some(p) = path {
            anyhow::bail!("--rrd {}: this hilo was built without Rerun support; rebuild with `cargo build --release -p hilo-cli --features rerun`", p.display());
        }
        Ok(Recorder { _model: std::marker::PhantomData })
    }

    /// Logs one sample (the first error is kept and reported by [`Recorder::finish`]).
    #[allow(unused_variables, reason = "without the rerun feature nothing is logged")]
    pub fn log(&mut self, time: f64, q: &[f64], contacts: &[bool], forces: &[Vec3], command: Vec3, velocity: Vec3) {
        #[cfg(feature = "rerun")]
        if let (Some(r), None) = (self.inner.as_mut(), &self.error) {
            let s = hilo_viz::rrd::RrdSample { time, q, contacts, contact_forces: forces, command_velocity: command, base_velocity: velocity, scalars: &[] };
            self.error = r.log(&s).err();
        }
    }

    /// Closes the file.
    pub fn finish(self) -> Result<()> {
        #[cfg(feature = "rerun")]
        {
            if let Some(e) = self.error {
                return Err(e.into());
            }
            if let Some(r) = self.inner {
                r.finish()?;
            }
        }
        Ok(())
    }
}
