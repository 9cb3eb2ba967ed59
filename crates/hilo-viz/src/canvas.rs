//! An RGB raster with a depth buffer: lines, discs, depth-tested triangles and bitmap text.

use crate::error::VizError;
use std::io::BufWriter;
use std::path::Path;

/// An 8-bit RGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// Colour scaled by `k` (clamped), for shading.
    pub fn shade(self, k: f64) -> Rgb {
        let f = |c: u8| (c as f64 * k).clamp(0.0, 255.0) as u8;
        Rgb(f(self.0), f(self.1), f(self.2))
    }
}

/// A width × height RGB image (row-major, top row first) with a depth buffer for 3-D drawing.
#[derive(Clone, Debug)]
pub struct Canvas {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// RGB bytes, 3 per pixel.
    pub pixels: Vec<u8>,
    depth: Vec<f32>,
}

impl Canvas {
    /// A canvas filled with `bg`.
    pub fn new(width: usize, height: usize, bg: Rgb) -> Self {
        let mut c = Canvas { width, height, pixels: vec![0; width * height * 3], depth: vec![f32::INFINITY; width * height] };
        c.clear(bg);
        c
    }

    /// Fills with `bg` and resets the depth buffer.
    pub fn clear(&mut self, bg: Rgb) {
        for p in self.pixels.chunks_exact_mut(3) {
            p.copy_from_slice(&[bg.0, bg.1, bg.2]);
        }
        self.depth.fill(f32::INFINITY);
    }

    /// Colour at (x, y).
    pub fn get(&self, x: usize, y: usize) -> Rgb {
        let i = 3 * (y * self.width + x);
        Rgb(self.pixels[i], self.pixels[i + 1], self.pixels[i + 2])
    }

    /// Sets pixel (x, y) if inside the canvas.
    #[inline]
    pub fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = 3 * (y as usize * self.width + x as usize);
            self.pixels[i] = c.0;
            self.pixels[i + 1] = c.1;
            self.pixels[i + 2] = c.2;
        }
    }

    /// Sets pixel (x, y) if it is nearer than what is there (depth `z`, larger is farther).
    #[inline]
    pub fn put_depth(&mut self, x: i64, y: i64, z: f32, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let k = y as usize * self.width + x as usize;
            if z < self.depth[k] {
                self.depth[k] = z;
                self.put(x, y, c);
            }
        }
    }

    /// A line of `thickness` px from (x0, y0) to (x1, y1) (no depth test).
    pub fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, thickness: f64, c: Rgb) {
        let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
        let r = (thickness / 2.0).max(0.5);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            if r <= 0.5 {
                self.put(x.round() as i64, y.round() as i64, c);
            } else {
                self.disc(x, y, r, c);
            }
        }
    }

    /// A filled disc (no depth test).
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        let (x0, x1) = ((cx - r).floor() as i64, (cx + r).ceil() as i64);
        let (y0, y1) = ((cy - r).floor() as i64, (cy + r).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                if dx * dx + dy * dy <= r * r {
                    self.put(x, y, c);
                }
            }
        }
    }

    /// A filled axis-aligned rectangle (no depth test).
    pub fn rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb) {
        for yy in y..y + h {
            for xx in x..x + w {
                self.put(xx, yy, c);
            }
        }
    }

    /// A depth-tested filled triangle; vertices are (x, y, depth) in pixels.
    pub fn triangle(&mut self, a: [f64; 3], b: [f64; 3], c: [f64; 3], col: Rgb) {
        let min_x = a[0].min(b[0]).min(c[0]).floor().max(0.0) as i64;
        let max_x = a[0].max(b[0]).max(c[0]).ceil().min(self.width as f64 - 1.0) as i64;
        let min_y = a[1].min(b[1]).min(c[1]).floor().max(0.0) as i64;
        let max_y = a[1].max(b[1]).max(c[1]).ceil().min(self.height as f64 - 1.0) as i64;
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if area.abs() < 1e-12 {
            return;
        }
        for y in min_y..=max_y {
            for x in min_x..=max_x {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let w0 = ((b[0] - px) * (c[1] - py) - (b[1] - py) * (c[0] - px)) / area;
                let w1 = ((c[0] - px) * (a[1] - py) - (c[1] - py) * (a[0] - px)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                    let z = w0 * a[2] + w1 * b[2] + w2 * c[2];
                    self.put_depth(x, y, z as f32, col);
                }
            }
        }
    }

    /// Text in the 8×8 public-domain font8x8 glyphs, scaled by `scale`, top-left at (x, y).
    pub fn text(&mut self, x: i64, y: i64, s: &str, scale: i64, c: Rgb) {
        let mut cx = x;
        for ch in s.chars() {
            let code = ch as usize;
            let glyph = if code < 128 { font8x8::legacy::BASIC_LEGACY[code] } else { font8x8::legacy::BASIC_LEGACY[b'?' as usize] };
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits >> col & 1 == 1 {
                        self.rect(cx + col * scale, y + row as i64 * scale, scale, scale, c);
                    }
                }
            }
            cx += 8 * scale;
        }
    }

    /// Width in pixels of `s` drawn by [`Canvas::text`] at `scale`.
    pub fn text_width(s: &str, scale: i64) -> i64 {
        s.chars().count() as i64 * 8 * scale
    }

    /// Draws a grayscale image (`rows` × `cols` values in [0, 1], row-major) at (`x`, `y`) with
    /// `scale` pixels per value, framed in white.
    pub fn gray_image(&mut self, x: i64, y: i64, rows: usize, cols: usize, values: &[f32], scale: i64) {
        self.rect(x - 1, y - 1, cols as i64 * scale + 2, rows as i64 * scale + 2, Rgb(255, 255, 255));
        for r in 0..rows {
            for c in 0..cols {
                let g = (values.get(r * cols + c).copied().unwrap_or(0.0).clamp(0.0, 1.0) * 255.0) as u8;
                self.rect(x + c as i64 * scale, y + r as i64 * scale, scale, scale, Rgb(g, g, g));
            }
        }
    }

    /// Draws curves of `series` (each evenly spaced along x, values in `range`) into a framed
    /// `w` × `h` box at (`x`, `y`).
    pub fn curves(&mut self, x: i64, y: i64, w: i64, h: i64, range: (f64, f64), series: &[(&[f64], Rgb)]) {
        self.rect(x, y, w, h, Rgb(250, 250, 250));
        let (lo, hi) = range;
        for (v, c) in series {
            if v.len() < 2 {
                continue;
            }
            let px = |k: usize| x as f64 + (w - 1) as f64 * k as f64 / (v.len() - 1) as f64;
            let py = |z: f64| y as f64 + (h - 1) as f64 * (1.0 - ((z - lo) / (hi - lo)).clamp(0.0, 1.0));
            for k in 1..v.len() {
                self.line(px(k - 1), py(v[k - 1]), px(k), py(v[k]), 1.5, *c);
            }
        }
    }

    /// Writes the canvas as an 8-bit RGB PNG.
    pub fn save_png(&self, path: &Path) -> Result<(), VizError> {
        let file = std::fs::File::create(path).map_err(|e| VizError::Io { path: path.display().to_string(), error: e })?;
        let mut enc = png::Encoder::new(BufWriter::new(file), self.width as u32, self.height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| VizError::Png(e.to_string()))?;
        w.write_image_data(&self.pixels).map_err(|e| VizError::Png(e.to_string()))?;
        w.finish().map_err(|e| VizError::Png(e.to_string()))
    }
}
