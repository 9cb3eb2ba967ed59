//! Collision detection of the model's geometry against the terrain, and contact Jacobians.
//!
//! Each collision geometry contributes fixed candidate points: a sphere its centre (the contact
//! point is the sphere's deepest point along the terrain normal) plus, on terrain with vertical
//! faces, one face/edge test in each of ±x, ±y (closest point of the raised step to the centre),
//! a box its 8 corners, a cylinder 8 points on each cap rim. A candidate closer to the terrain than the contact
//! margin becomes a [`Contact`] with a frame (normal, two tangents). A point that has crossed a
//! step's vertical face (below the top at its (x, y), the face nearer than the top) is pushed out
//! through the face: measured straight down, a trunk corner that touches a stone's side would be
//! as deep as the stone is high, which the divergence guard reads as a blow-up.

use crate::terrain::Terrain;
use hilo_model::spatial::{Mat3, Se3, Vec3};
use hilo_model::{Data, Model, Shape, BASE};

/// One active contact (velocity-level constraint) of this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Flat index of the candidate point (stable across steps; used for warm starting).
    pub point: usize,
    /// Index into `Model::collisions`.
    pub collision: usize,
    /// Body carrying the geometry.
    pub body: usize,
    /// Contact point on the body, world coordinates (m).
    pub position: Vec3,
    /// Rows: unit normal (out of the terrain), tangent 1, tangent 2; world axes.
    pub frame: Mat3,
    /// Signed distance along the normal (m), negative when penetrating.
    pub distance: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// Impulse in the contact frame (normal, t1, t2) of this step (N·s).
    pub impulse: Vec3,
}

/// Number of candidate points of a shape.
pub(crate) fn candidate_count(shape: &Shape) -> usize {
    match shape {
        Shape::Sphere { .. } => 5,
        Shape::Box { .. } => 8,
        Shape::Cylinder { .. } => 16,
    }
}

/// Contact frame with `n` as first row; tangents chosen deterministically.
#[inline]
pub(crate) fn contact_frame(n: &Vec3) -> Mat3 {
    let a = if n.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
    let t1 = (a - n * n.dot(&a)).normalize();
    let t2 = n.cross(&t1);
    Mat3::from_rows(&[n.transpose(), t1.transpose(), t2.transpose()])
}

/// Candidate point `k` of `shape` in world coordinates, and the sphere radius to subtract
/// along the normal (0 for corner points).
#[inline]
fn candidate(x: &Se3, shape: &Shape, k: usize) -> (Vec3, f64) {
    match shape {
        Shape::Sphere { radius } => (x.trans, *radius),
        Shape::Box { size } => {
            let h = size * 0.5;
            let s = |b: usize| if k & b != 0 { 1.0 } else { -1.0 };
            (x.act_point(&Vec3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z)), 0.0)
        }
        Shape::Cylinder { radius, length } => {
            let ang = (k % 8) as f64 * std::f64::consts::FRAC_PI_4;
            let z = if k < 8 { -0.5 * length } else { 0.5 * length };
            (x.act_point(&Vec3::new(radius * ang.cos(), radius * ang.sin(), z)), 0.0)
        }
    }
}

/// Finds active contacts (distance < `margin`) into `out` (cleared first; capacity is the total
/// number of candidates, so this never allocates). Needs forward kinematics in `data`. The
/// friction coefficient is `mu`, or on terrain with materials the material's times
/// `friction_scale` (the randomisation's scale, already in `mu`).
#[allow(clippy::too_many_arguments, reason = "the step's contact inputs, passed without a struct per step")]
pub(crate) fn detect(model: &Model, data: &Data, terrain: &Terrain, offsets: &[usize], margin: f64, mu: f64, friction_scale: f64, out: &mut Vec<Contact>) {
    out.clear();
    let mu_at = |p: &Vec3| terrain.surface_properties(p.x, p.y).map_or(mu, |s| s.friction * friction_scale);
    for (ci, c) in model.collisions.iter().enumerate() {
        let x = data.o_m_i[c.body].compose(&c.placement);
        for k in 0..candidate_count(&c.shape) {
            if let Shape::Sphere { radius } = c.shape
                && k > 0
            {
                if terrain.has_steps()
                    && let Some((_, n, d)) = sphere_face(terrain, &x.trans, radius, margin, k)
                {
                    out.push(Contact {
                        point: offsets[ci] + k,
                        collision: ci,
                        body: c.body,
                        position: x.trans - n * radius,
                        frame: contact_frame(&n),
                        distance: d,
                        mu: mu_at(&x.trans),
                        impulse: Vec3::zeros(),
                    });
                }
                continue;
            }
            let (p, r) = candidate(&x, &c.shape, k);
            let (h, mut n) = terrain.height_normal(p.x, p.y);
            let mut d = (p.z - h) * n.z - r;
            // a point that has crossed a vertical face of a step sits below the step's top; it
            // leaves the solid through the nearer of the top and the face
            if p.z < h
                && terrain.has_steps()
                && let Some((e, t)) = face_exit(terrain, &p, h)
            {
                (n, d) = (e, -t - r);
            }
            if d < margin {
                out.push(Contact {
                    point: offsets[ci] + k,
                    collision: ci,
                    body: c.body,
                    position: p - n * r,
                    frame: contact_frame(&n),
                    distance: d,
                    mu: mu_at(&p),
                    impulse: Vec3::zeros(),
                });
            }
        }
    }
}

/// Adds to the generalised force `force` the drag of the terrain's material layers (grass, mud;
/// [`crate::material`]) on every collision sphere: `F = −drag · s · |v| v` at the sphere centre,
/// `s` the immersed fraction of the layer below the sphere's bottom, `v` the centre's world
/// velocity; `chains[body]` lists the velocity indices that move `body`.
pub(crate) fn add_layer_drag(model: &Model, data: &Data, terrain: &Terrain, chains: &[Vec<usize>], v: &[f64], force: &mut [f64]) {
    for c in &model.collisions {
        let Shape::Sphere { radius } = c.shape else { continue };
        let p = data.o_m_i[c.body].act_point(&c.placement.trans);
        let Some(s) = terrain.surface_properties(p.x, p.y).filter(|s| s.drag > 0.0 && s.layer > 0.0) else { continue };
        let immersed = ((terrain.height(p.x, p.y) + s.layer - (p.z - radius)) / s.layer).clamp(0.0, 1.0);
        if immersed == 0.0 {
            continue;
        }
        let chain = &chains[c.body];
        let mut vp = Vec3::zeros();
        for &d in chain {
            vp += point_jacobian_column(model, data, &p, d) * v[d];
        }
        let f = vp * (-s.drag * immersed * vp.norm());
        for &d in chain {
            force[d] += point_jacobian_column(model, data, &p, d).dot(&f);
        }
    }
}

/// Face/edge contact of a sphere (centre `c`, radius `r`) with a raised step in direction
/// `k` (1: +x, 2: −x, 3: +y, 4: −y) of piecewise-flat terrain: the face is located by bisection
/// on the height jump; the closest point of the step solid is on the face, at the step top or
/// at the centre's height. Returns (closest point, unit normal towards the centre, distance).
fn sphere_face(terrain: &Terrain, c: &Vec3, r: f64, margin: f64, k: usize) -> Option<(Vec3, Vec3, f64)> {
    let e = match k {
        1 => Vec3::x(),
        2 => -Vec3::x(),
        3 => Vec3::y(),
        _ => -Vec3::y(),
    };
    let reach = r + margin;
    let hc = terrain.height(c.x, c.y);
    let higher = |t: f64| terrain.height(c.x + e.x * t, c.y + e.y * t) > hc + 1e-9;
    if !higher(reach) {
        return None;
    }
    let (mut lo, mut hi) = (0.0, reach);
    for _ in 0..24 {
        let mid = 0.5 * (lo + hi);
        if higher(mid) { hi = mid } else { lo = mid }
    }
    let p_face = c + e * hi;
    let top = terrain.height(p_face.x, p_face.y);
    let q = Vec3::new(p_face.x, p_face.y, c.z.min(top));
    let dv = c - q;
    let dist = dv.norm();
    if dist < 1e-12 || dist - r >= margin {
        return None;
    }
    Some((q, dv / dist, dist - r))
}

/// The nearest way out of the step solid horizontally for a point `p` below the terrain's top
/// `h` at its (x, y) (piecewise-flat terrain): the direction among ±x, ±y in which the ground
/// drops below `h` within `h − p.z` (the vertical way out), located by bisection on the height
/// jump, and the distance to that face. `None` when the top is the nearer way out. The ground
/// beyond the face may still be above `p` (a corner resting on the lower ground sits a little
/// into it): that is the lower ground's own contact.
fn face_exit(terrain: &Terrain, p: &Vec3, h: f64) -> Option<(Vec3, f64)> {
    let depth = h - p.z;
    let outside = |e: &Vec3, t: f64| terrain.height(p.x + e.x * t, p.y + e.y * t) < h - 1e-9;
    let mut best: Option<(Vec3, f64)> = None;
    for e in [Vec3::x(), -Vec3::x(), Vec3::y(), -Vec3::y()] {
        let reach = best.map_or(depth, |b| b.1);
        if !outside(&e, reach) {
            continue;
        }
        let (mut lo, mut hi) = (0.0, reach);
        for _ in 0..24 {
            let mid = 0.5 * (lo + hi);
            if outside(&e, mid) { hi = mid } else { lo = mid }
        }
        if hi < reach {
            best = Some((e, hi));
        }
    }
    best
}

/// Velocity indices that move `body` (the 6 base dofs, then the joint dofs of its chain from
/// the root), one list per body. Built once per model.
pub(crate) fn dof_chains(model: &Model) -> Vec<Vec<usize>> {
    (0..model.bodies.len())
        .map(|b| {
            let mut chain = Vec::new();
            let mut k = b;
            while k != BASE {
                chain.push(5 + k);
                k = model.bodies[k].parent;
            }
            chain.extend(0..6);
            chain.reverse();
            chain
        })
        .collect()
}

/// World linear Jacobian column `dof` of a point `p` (world) on `body`: `∂ṗ/∂v_dof`.
/// Same formula as [`hilo_model::point_jacobian_world`], for any body point.
#[inline]
pub(crate) fn point_jacobian_column(model: &Model, data: &Data, p: &Vec3, dof: usize) -> Vec3 {
    let m0 = &data.o_m_i[BASE];
    if dof < 3 {
        m0.rot.column(dof).into_owned()
    } else if dof < 6 {
        // v = R (ω_b × r_b) → column = R e_k × (p − p0)
        m0.rot.column(dof - 3).into_owned().cross(&(p - m0.trans))
    } else {
        let body = dof - 5;
        let m = &data.o_m_i[body];
        (m.rot * model.joints[body - 1].axis).cross(&(p - m.trans))
    }
}
