//! Line plots as PNG: axes with "nice" ticks, labels, a legend, any number of series.

use crate::canvas::{Canvas, Rgb};
use crate::error::VizError;
use std::path::Path;

/// The tab10 palette (matplotlib's default cycle), so plots look familiar.
pub const PALETTE: [Rgb; 10] = [
    Rgb(31, 119, 180),
    Rgb(255, 127, 14),
    Rgb(44, 160, 44),
    Rgb(214, 39, 40),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(127, 127, 127),
    Rgb(188, 189, 34),
    Rgb(23, 190, 207),
];

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Connected line.
    Line,
    /// Markers only.
    Markers,
    /// Line with markers.
    LineMarkers,
}

/// One named series of (x, y) points; non-finite points are skipped (and break the line).
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Colour; the palette's next colour when `None`.
    pub color: Option<Rgb>,
    /// Drawing style.
    pub style: Style,
}

impl Series {
    /// A line series.
    pub fn line(name: &str, points: Vec<(f64, f64)>) -> Self {
        Series { name: name.to_string(), points, color: None, style: Style::Line }
    }

    /// A line-with-markers series.
    pub fn line_markers(name: &str, points: Vec<(f64, f64)>) -> Self {
        Series { name: name.to_string(), points, color: None, style: Style::LineMarkers }
    }
}

/// A 2-D line plot.
#[derive(Clone, Debug)]
pub struct LinePlot {
    /// Title above the axes.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Series to draw.
    pub series: Vec<Series>,
    /// Image width (px).
    pub width: usize,
    /// Image height (px).
    pub height: usize,
    /// Fixed y range; from the data when `None`.
    pub y_range: Option<(f64, f64)>,
}

impl LinePlot {
    /// An empty 800 × 500 plot.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        LinePlot { title: title.into(), x_label: x_label.into(), y_label: y_label.into(), series: Vec::new(), width: 800, height: 500, y_range: None }
    }

    /// Adds a series (builder style).
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Renders the plot.
    pub fn render(&self) -> Result<Canvas, VizError> {
        let pts = || self.series.iter().flat_map(|s| s.points.iter()).filter(|(x, y)| x.is_finite() && y.is_finite());
        if pts().next().is_none() {
            return Err(VizError::Invalid(format!("plot '{}' has no finite points", self.title)));
        }
        let (mut x0, mut x1) = pts().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
        let (mut y0, mut y1) = self.y_range.unwrap_or_else(|| pts().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1))));
        widen(&mut x0, &mut x1);
        widen(&mut y0, &mut y1);
        let (xt, yt) = (ticks(x0, x1), ticks(y0, y1));
        let (x0, x1) = (x0.min(xt[0]), x1.max(*xt.last().unwrap()));
        let (y0, y1) = if self.y_range.is_some() { (y0, y1) } else { (y0.min(yt[0]), y1.max(*yt.last().unwrap())) };
        let mut c = Canvas::new(self.width, self.height, Rgb(255, 255, 255));
        let (left, right, top, bottom) = (90.0, 20.0, 40.0, 60.0);
        let pw = self.width as f64 - left - right;
        let ph = self.height as f64 - top - bottom;
        let sx = |x: f64| left + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| top + (1.0 - (y - y0) / (y1 - y0)) * ph;
        let grid = Rgb(225, 225, 225);
        let ink = Rgb(40, 40, 40);
        for &t in &xt {
            if t >= x0 && t <= x1 {
                c.line(sx(t), top, sx(t), top + ph, 1.0, grid);
                let s = fmt_tick(t, &xt);
                c.text(sx(t) as i64 - Canvas::text_width(&s, 1) / 2, (top + ph + 8.0) as i64, &s, 1, ink);
            }
        }
        for &t in &yt {
            if t >= y0 && t <= y1 {
                c.line(left, sy(t), left + pw, sy(t), 1.0, grid);
                let s = fmt_tick(t, &yt);
                c.text(left as i64 - 8 - Canvas::text_width(&s, 1), sy(t) as i64 - 4, &s, 1, ink);
            }
        }
        c.line(left, top + ph, left + pw, top + ph, 1.0, ink);
        c.line(left, top, left, top + ph, 1.0, ink);
        c.text((left + pw / 2.0) as i64 - Canvas::text_width(&self.title, 2) / 2, 10, &self.title, 2, ink);
        c.text((left + pw / 2.0) as i64 - Canvas::text_width(&self.x_label, 1) / 2, (top + ph + 30.0) as i64, &self.x_label, 1, ink);
        // y label written horizontally above the axis (bitmap text does not rotate)
        c.text(8, (top - 16.0) as i64, &self.y_label, 1, ink);
        for (k, s) in self.series.iter().enumerate() {
            let col = s.color.unwrap_or(PALETTE[k % PALETTE.len()]);
            let mut prev: Option<(f64, f64)> = None;
            for &(x, y) in &s.points {
                if !(x.is_finite() && y.is_finite()) {
                    prev = None;
                    continue;
                }
                let (px, py) = (sx(x), sy(y.clamp(y0, y1)));
                if let (true, Some((qx, qy))) = (s.style != Style::Markers, prev) {
                    c.line(qx, qy, px, py, 2.0, col);
                }
                if s.style != Style::Line {
                    c.disc(px, py, 3.5, col);
                }
                prev = Some((px, py));
            }
            // legend entry
            let ly = top as i64 + 8 + 14 * k as i64;
            let lx = (left + pw) as i64 - 10 - Canvas::text_width(&s.name, 1) - 24;
            c.rect(lx, ly + 2, 16, 4, col);
            c.text(lx + 22, ly, &s.name, 1, ink);
        }
        Ok(c)
    }

    /// Renders and writes a PNG.
    pub fn save(&self, path: &Path) -> Result<(), VizError> {
        self.render()?.save_png(path)
    }
}

fn widen(a: &mut f64, b: &mut f64) {
    if (*b - *a).abs() < 1e-12 {
        let d = if a.abs() > 1e-12 { a.abs() * 0.1 } else { 1.0 };
        *a -= d;
        *b += d;
    }
}

/// Tick positions at 1, 2 or 5 × 10^k covering [a, b] with about five intervals.
pub fn ticks(a: f64, b: f64) -> Vec<f64> {
    let raw = (b - a) / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let start = (a / step).floor() * step;
    let mut out = Vec::new();
    let mut t = start;
    while t <= b + step * 0.5 && out.len() < 50 {
        out.push(if t.abs() < step * 1e-9 { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(t: f64, all: &[f64]) -> String {
    let step = if all.len() > 1 { all[1] - all[0] } else { 1.0 };
    if t.abs() >= 1e5 || (t != 0.0 && t.abs() < 1e-3) {
        format!("{t:.1e}")
    } else {
        let decimals = if step >= 1.0 { 0 } else { (-step.log10()).ceil() as usize };
        format!("{t:.decimals$}")
    }
}
