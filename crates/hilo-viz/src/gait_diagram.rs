//! Gait diagrams: a horizontal bar per leg where the foot is in contact (the standard footfall
//! plot of legged locomotion papers).

use crate::canvas::{Canvas, Rgb};
use crate::error::VizError;
use crate::plot::ticks;
use std::path::Path;

/// Contact timeline of several legs sampled every `dt` seconds.
#[derive(Clone, Debug)]
pub struct GaitDiagram {
    /// Title.
    pub title: String,
    /// Leg names, top to bottom.
    pub legs: Vec<String>,
    /// Sample period (s).
    pub dt: f64,
    /// `contacts[t][leg]`.
    pub contacts: Vec<Vec<bool>>,
}

impl GaitDiagram {
    /// Renders the diagram (900 × 60 + 40 per leg px).
    pub fn render(&self) -> Result<Canvas, VizError> {
        if self.contacts.is_empty() || self.legs.is_empty() {
            return Err(VizError::Invalid("gait diagram needs at least one sample and one leg".into()));
        }
        if let Some(bad) = self.contacts.iter().position(|c| c.len() != self.legs.len()) {
            return Err(VizError::Invalid(format!("sample {bad} has {} legs, expected {}", self.contacts[bad].len(), self.legs.len())));
        }
        let (w, lane) = (900usize, 40usize);
        let h = 100 + lane * self.legs.len();
        let mut c = Canvas::new(w, h, Rgb(255, 255, 255));
        let ink = Rgb(40, 40, 40);
        let (left, top) = (60.0, 40.0);
        let pw = w as f64 - left - 20.0;
        let t_end = self.contacts.len() as f64 * self.dt;
        let sx = |t: f64| left + t / t_end * pw;
        c.text((w as i64) / 2 - Canvas::text_width(&self.title, 2) / 2, 10, &self.title, 2, ink);
        for (l, name) in self.legs.iter().enumerate() {
            let y = top + (l * lane) as f64;
            c.text(10, y as i64 + lane as i64 / 2 - 4, name, 1, ink);
            c.rect(left as i64, y as i64 + lane as i64 - 2, pw as i64, 1, Rgb(220, 220, 220));
            for (k, s) in self.contacts.iter().enumerate() {
                if s[l] {
                    let x0 = sx(k as f64 * self.dt);
                    let x1 = sx((k + 1) as f64 * self.dt);
                    c.rect(x0 as i64, y as i64 + 8, (x1 - x0).ceil().max(1.0) as i64, lane as i64 - 16, Rgb(50, 50, 50));
                }
            }
        }
        let axis_y = top + (self.legs.len() * lane) as f64 + 6.0;
        for t in ticks(0.0, t_end) {
            if t <= t_end {
                c.line(sx(t), axis_y, sx(t), axis_y + 5.0, 1.0, ink);
                let s = format!("{t:.2}");
                c.text(sx(t) as i64 - Canvas::text_width(&s, 1) / 2, axis_y as i64 + 9, &s, 1, ink);
            }
        }
        c.text((w as i64) / 2 - 30, axis_y as i64 + 26, "time [s]", 1, ink);
        Ok(c)
    }

    /// Renders and writes a PNG.
    pub fn save(&self, path: &Path) -> Result<(), VizError> {
        self.render()?.save_png(path)
    }
}
