//! Animated GIF output: frames are quantised to a fixed 256-colour palette (6×6×6 colour cube,
//! 39 greys and the scene's sky colour, so the largest flat area never bands), which is fast,
//! deterministic and good enough for flat-shaded renders.

use crate::canvas::Canvas;
use crate::scene::SKY;
use crate::error::VizError;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(768);
    for r in 0..6u32 {
        for g in 0..6u32 {
            for b in 0..6u32 {
                p.extend_from_slice(&[(r * 51) as u8, (g * 51) as u8, (b * 51) as u8]);
            }
        }
    }
    for k in 0..39u32 {
        let v = (k * 255 / 38) as u8;
        p.extend_from_slice(&[v, v, v]);
    }
    p.extend_from_slice(&[SKY.0, SKY.1, SKY.2]);
    p
}

#[inline]
fn index(r: u8, g: u8, b: u8) -> u8 {
    if (r, g, b) == (SKY.0, SKY.1, SKY.2) {
        return 255;
    }
    let (mx, mn) = (r.max(g).max(b), r.min(g).min(b));
    if mx - mn < 12 {
        // near-grey: the finer grey ramp
        return 216 + ((r as u32 + g as u32 + b as u32) * 38 / (3 * 255)) as u8;
    }
    let q = |c: u8| ((c as u32 * 5 + 127) / 255) as u8;
    q(r) * 36 + q(g) * 6 + q(b)
}

/// Writes frames of one size into an animated, looping GIF.
pub struct GifWriter {
    encoder: gif::Encoder<BufWriter<File>>,
    width: usize,
    height: usize,
    delay_cs: u16,
    frames: usize,
    indices: Vec<u8>,
}

impl GifWriter {
    /// Creates `path` for `width` × `height` frames shown at `fps` frames per second (GIF delays
    /// are in 1/100 s, so 30 fps is stored as 3/100 s).
    pub fn create(path: &Path, width: usize, height: usize, fps: f64) -> Result<Self, VizError> {
        if width == 0 || height == 0 || width > u16::MAX as usize || height > u16::MAX as usize {
            return Err(VizError::Invalid(format!("GIF size {width}x{height} is out of range")));
        }
        if !(fps > 0.0 && fps <= 100.0) {
            return Err(VizError::Invalid(format!("fps {fps} is outside (0, 100]")));
        }
        let file = File::create(path).map_err(|e| VizError::Io { path: path.display().to_string(), error: e })?;
        let mut encoder = gif::Encoder::new(BufWriter::new(file), width as u16, height as u16, &palette()).map_err(|e| VizError::Gif(e.to_string()))?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(|e| VizError::Gif(e.to_string()))?;
        Ok(GifWriter { encoder, width, height, delay_cs: (100.0 / fps).round().max(1.0) as u16, frames: 0, indices: vec![0; width * height] })
    }

    /// Appends a frame (must match the GIF's size).
    pub fn add_frame(&mut self, c: &Canvas) -> Result<(), VizError> {
        if c.width != self.width || c.height != self.height {
            return Err(VizError::Invalid(format!("frame is {}x{}, GIF is {}x{}", c.width, c.height, self.width, self.height)));
        }
        for (k, p) in c.pixels.chunks_exact(3).enumerate() {
            self.indices[k] = index(p[0], p[1], p[2]);
        }
        let frame = gif::Frame { width: self.width as u16, height: self.height as u16, delay: self.delay_cs, buffer: std::borrow::Cow::Borrowed(&self.indices), ..gif::Frame::default() };
        self.encoder.write_frame(&frame).map_err(|e| VizError::Gif(e.to_string()))?;
        self.frames += 1;
        Ok(())
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Flushes and closes the file.
    pub fn finish(self) -> Result<usize, VizError> {
        let frames = self.frames;
        let mut w = self.encoder.into_inner().map_err(|e| VizError::Gif(e.to_string()))?;
        std::io::Write::flush(&mut w).map_err(|e| VizError::Io { path: "gif".into(), error: e })?;
        Ok(frames)
    }
}
