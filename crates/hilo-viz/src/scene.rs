//! A tiny CPU 3-D renderer: perspective camera, flat-shaded triangles with a depth buffer, and
//! the primitives a legged-robot view needs (boxes, spheres, capsules, ground tiles, arrows).

use crate::canvas::{Canvas, Rgb};
use hilo_model::spatial::{Se3, Vec3};

/// A pinhole camera looking from `eye` at `target`, world z up.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// Eye position (m, world).
    pub eye: Vec3,
    /// Look-at point (m, world).
    pub target: Vec3,
    /// Vertical field of view (rad).
    pub fov_y: f64,
}

impl Camera {
    /// A camera `distance` m from `target`, at `azimuth` (rad, from +x, counter-clockwise) and
    /// `elevation` (rad above the horizon).
    pub fn orbit(target: Vec3, distance: f64, azimuth: f64, elevation: f64) -> Self {
        let dir = Vec3::new(elevation.cos() * azimuth.cos(), elevation.cos() * azimuth.sin(), elevation.sin());
        Camera { eye: target + dir * distance, target, fov_y: 0.8 }
    }
}

/// A canvas, a camera and a light: draw primitives into it, then take `canvas`.
pub struct Scene {
    /// The image being drawn.
    pub canvas: Canvas,
    /// The camera.
    pub camera: Camera,
    /// Direction towards the light (unit, world).
    pub light: Vec3,
    right: Vec3,
    up: Vec3,
    fwd: Vec3,
    focal: f64,
}

const NEAR: f64 = 0.05;

/// Background colour of 3-D scenes.
pub const SKY: Rgb = Rgb(214, 228, 240);

impl Scene {
    /// A scene of `width` × `height` px with a sky background.
    pub fn new(width: usize, height: usize, camera: Camera) -> Self {
        let mut s = Scene {
            canvas: Canvas::new(width, height, SKY),
            camera,
            light: Vec3::new(0.4, 0.3, 1.0).normalize(),
            right: Vec3::x(),
            up: Vec3::z(),
            fwd: Vec3::y(),
            focal: 1.0,
        };
        s.set_camera(camera);
        s
    }

    /// Moves the camera (e.g. to follow the robot) and clears the image.
    pub fn set_camera(&mut self, camera: Camera) {
        self.camera = camera;
        self.fwd = (camera.target - camera.eye).normalize();
        let r = self.fwd.cross(&Vec3::z());
        self.right = if r.norm() < 1e-9 { Vec3::x() } else { r.normalize() };
        self.up = self.right.cross(&self.fwd);
        self.focal = (self.canvas.height as f64 / 2.0) / (camera.fov_y / 2.0).tan();
        self.canvas.clear(SKY);
    }

    /// Pixel coordinates and depth of a world point; `None` behind the near plane.
    pub fn project(&self, p: &Vec3) -> Option<[f64; 3]> {
        let d = p - self.camera.eye;
        let z = d.dot(&self.fwd);
        if z < NEAR {
            return None;
        }
        let w = self.canvas.width as f64;
        let h = self.canvas.height as f64;
        Some([w / 2.0 + self.focal * d.dot(&self.right) / z, h / 2.0 - self.focal * d.dot(&self.up) / z, z])
    }

    /// A flat-shaded world triangle (two-sided).
    pub fn triangle(&mut self, a: &Vec3, b: &Vec3, c: &Vec3, color: Rgb) {
        let (Some(pa), Some(pb), Some(pc)) = (self.project(a), self.project(b), self.project(c)) else { return };
        let mut n = (b - a).cross(&(c - a));
        if n.norm() < 1e-15 {
            return;
        }
        n.normalize_mut();
        if n.dot(&(self.camera.eye - a)) < 0.0 {
            n = -n;
        }
        let k = 0.45 + 0.55 * n.dot(&self.light).max(0.0);
        self.canvas.triangle(pa, pb, pc, color.shade(k));
    }

    /// A box of full side lengths `size` placed at `pose` (world).
    pub fn draw_box(&mut self, pose: &Se3, size: &Vec3, color: Rgb) {
        let h = size * 0.5;
        let corner = |i: usize| pose.act_point(&Vec3::new(if i & 1 == 0 { -h.x } else { h.x }, if i & 2 == 0 { -h.y } else { h.y }, if i & 4 == 0 { -h.z } else { h.z }));
        let v: Vec<Vec3> = (0..8).map(corner).collect();
        const FACES: [[usize; 4]; 6] = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]];
        for f in FACES {
            self.triangle(&v[f[0]], &v[f[1]], &v[f[2]], color);
            self.triangle(&v[f[0]], &v[f[2]], &v[f[3]], color);
        }
    }

    /// A sphere (UV-tessellated, 10 × 6).
    pub fn draw_sphere(&mut self, center: &Vec3, r: f64, color: Rgb) {
        let (nu, nv) = (10, 6);
        let pt = |i: usize, j: usize| {
            let th = std::f64::consts::TAU * i as f64 / nu as f64;
            let ph = std::f64::consts::PI * j as f64 / nv as f64;
            center + Vec3::new(ph.sin() * th.cos(), ph.sin() * th.sin(), ph.cos()) * r
        };
        for i in 0..nu {
            for j in 0..nv {
                let (a, b, c, d) = (pt(i, j), pt(i + 1, j), pt(i + 1, j + 1), pt(i, j + 1));
                self.triangle(&a, &b, &c, color);
                self.triangle(&a, &c, &d, color);
            }
        }
    }

    /// A capsule of radius `r` between `a` and `b`.
    pub fn draw_capsule(&mut self, a: &Vec3, b: &Vec3, r: f64, color: Rgb) {
        let axis = b - a;
        if axis.norm() > 1e-9 {
            let d = axis.normalize();
            let helper = if d.z.abs() < 0.9 { Vec3::z() } else { Vec3::x() };
            let u = d.cross(&helper).normalize();
            let w = d.cross(&u);
            let n = 10;
            let ring = |k: usize, base: &Vec3| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                base + (u * t.cos() + w * t.sin()) * r
            };
            for k in 0..n {
                let (p0, p1, q0, q1) = (ring(k, a), ring(k + 1, a), ring(k, b), ring(k + 1, b));
                self.triangle(&p0, &p1, &q1, color);
                self.triangle(&p0, &q1, &q0, color);
            }
        }
        self.draw_sphere(a, r, color);
        self.draw_sphere(b, r, color);
    }

    /// Checkerboard ground tiles of `tile` m at height `z`, covering ±`extent` m around `center`.
    pub fn draw_ground(&mut self, center: &Vec3, extent: f64, tile: f64, z: f64) {
        let n = (extent / tile).ceil() as i64;
        let (cx, cy) = ((center.x / tile).floor() as i64, (center.y / tile).floor() as i64);
        for i in -n..n {
            for j in -n..n {
                let (x0, y0) = ((cx + i) as f64 * tile, (cy + j) as f64 * tile);
                let col = if (cx + i + cy + j).rem_euclid(2) == 0 { Rgb(200, 200, 195) } else { Rgb(170, 170, 165) };
                let p = [Vec3::new(x0, y0, z), Vec3::new(x0 + tile, y0, z), Vec3::new(x0 + tile, y0 + tile, z), Vec3::new(x0, y0 + tile, z)];
                self.triangle(&p[0], &p[1], &p[2], col);
                self.triangle(&p[0], &p[2], &p[3], col);
            }
        }
    }

    /// Terrain as flat checkerboard tiles of `tile` m whose height is `height(x, y)` at the tile
    /// centre, with vertical faces where neighbours differ (stairs, stones and gaps read well).
    /// Heights below `floor` (m) are drawn as dark pits at `floor`.
    pub fn draw_height_tiles(&mut self, center: &Vec3, extent: f64, tile: f64, floor: f64, height: &dyn Fn(f64, f64) -> f64) {
        let n = (extent / tile).ceil() as i64;
        let (cx, cy) = ((center.x / tile).floor() as i64, (center.y / tile).floor() as i64);
        let h = |i: i64, j: i64| {
            let z = height((i as f64 + 0.5) * tile, (j as f64 + 0.5) * tile);
            if z.is_finite() { z.max(floor) } else { floor }
        };
        for i in cx - n..cx + n {
            for j in cy - n..cy + n {
                let z = h(i, j);
                let (x0, y0) = (i as f64 * tile, j as f64 * tile);
                let base = if (i + j).rem_euclid(2) == 0 { Rgb(200, 200, 195) } else { Rgb(170, 170, 165) };
                let col = if z <= floor + 1e-9 && floor < -0.05 { Rgb(70, 60, 55) } else { base };
                let p = [Vec3::new(x0, y0, z), Vec3::new(x0 + tile, y0, z), Vec3::new(x0 + tile, y0 + tile, z), Vec3::new(x0, y0 + tile, z)];
                self.triangle(&p[0], &p[1], &p[2], col);
                self.triangle(&p[0], &p[2], &p[3], col);
                // side faces towards lower neighbours in +x and +y (and −x, −y)
                for (di, dj, a, b) in [(1, 0, 1, 2), (-1, 0, 3, 0), (0, 1, 2, 3), (0, -1, 0, 1)] {
                    let zn = h(i + di, j + dj);
                    if zn < z - 1e-6 {
                        let (pa, pb) = (p[a], p[b]);
                        let (qa, qb) = (Vec3::new(pa.x, pa.y, zn), Vec3::new(pb.x, pb.y, zn));
                        let side = Rgb(140, 135, 125);
                        self.triangle(&pa, &pb, &qb, side);
                        self.triangle(&pa, &qb, &qa, side);
                    }
                }
            }
        }
    }

    /// An arrow from `from` to `to` (shaft capsule and a fat tip).
    pub fn draw_arrow(&mut self, from: &Vec3, to: &Vec3, radius: f64, color: Rgb) {
        let d = to - from;
        if d.norm() < 1e-6 {
            return;
        }
        let head = to - d * 0.2;
        self.draw_capsule(from, &head, radius, color);
        self.draw_capsule(&head, to, radius * 2.2, color);
    }
}
