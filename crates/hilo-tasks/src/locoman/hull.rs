//! Volume of the convex hull of a 3-D point set (incremental hull: each point outside the current
//! hull replaces the faces it sees by a fan from their horizon). Used by the Fig. 8.4 workspace
//! study to test whether the thesis measured its volumes as hulls rather than occupied voxels.
//! O(points × faces): meant for tens of thousands of points in general position, not millions.

use hilo_model::spatial::Vec3;
use std::collections::HashSet;

/// Volume of the convex hull of `points` (m³ for points in m); 0 when they span less than 3-D.
pub fn convex_hull_volume(points: &[Vec3]) -> f64 {
    let Some(seed) = initial_tetrahedron(points) else { return 0.0 };
    let scale = points.iter().fold(0.0f64, |m, p| m.max(p.norm())).max(1e-12);
    let eps = 1e-12 * scale;
    let [a, b, c, d] = seed;
    let mut faces: Vec<[usize; 3]> = vec![[a, b, c], [a, c, d], [a, d, b], [b, d, c]];
    // orient every face outwards (away from the tetrahedron's centroid)
    let centre = (points[a] + points[b] + points[c] + points[d]) / 4.0;
    for f in faces.iter_mut() {
        if normal(points, f).dot(&(points[f[0]] - centre)) < 0.0 {
            f.swap(1, 2);
        }
    }
    let mut visible = Vec::new();
    let mut edges: HashSet<(usize, usize)> = HashSet::new();
    for (i, p) in points.iter().enumerate() {
        if seed.contains(&i) {
            continue;
        }
        visible.clear();
        visible.extend((0..faces.len()).filter(|&k| normal(points, &faces[k]).dot(&(p - points[faces[k][0]])) > eps));
        if visible.is_empty() {
            continue;
        }
        edges.clear();
        for &k in &visible {
            let f = faces[k];
            for e in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                edges.insert(e);
            }
        }
        // horizon: directed edges of visible faces whose reverse belongs to no visible face
        let horizon: Vec<(usize, usize)> = edges.iter().copied().filter(|&(u, v)| !edges.contains(&(v, u))).collect();
        for &k in visible.iter().rev() {
            faces.swap_remove(k);
        }
        faces.extend(horizon.into_iter().map(|(u, v)| [u, v, i]));
    }
    faces.iter().map(|f| points[f[0]].dot(&points[f[1]].cross(&points[f[2]]))).sum::<f64>() / 6.0
}

/// Unnormalised outward normal of a face (right-hand order).
fn normal(points: &[Vec3], f: &[usize; 3]) -> Vec3 {
    (points[f[1]] - points[f[0]]).cross(&(points[f[2]] - points[f[0]]))
}

/// Four points spanning a tetrahedron of non-negligible volume: the extreme points in x, the
/// point farthest from their line and the point farthest from their plane.
fn initial_tetrahedron(points: &[Vec3]) -> Option<[usize; 4]> {
    if points.len() < 4 {
        return None;
    }
    let by = |key: &dyn Fn(&Vec3) -> f64| (0..points.len()).max_by(|&i, &j| key(&points[i]).total_cmp(&key(&points[j]))).unwrap();
    let a = by(&|p| -p.x);
    let b = by(&|p| p.x);
    let ab = points[b] - points[a];
    if ab.norm() == 0.0 {
        return None;
    }
    let c = by(&|p| ab.cross(&(p - points[a])).norm());
    let n = ab.cross(&(points[c] - points[a]));
    if n.norm() <= 1e-12 * ab.norm_squared() {
        return None;
    }
    let d = by(&|p| n.dot(&(p - points[a])).abs());
    if n.dot(&(points[d] - points[a])).abs() <= 1e-12 * n.norm() * ab.norm() {
        return None;
    }
    Some([a, b, c, d])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(s: &mut u64) -> f64 {
        *s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*s >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn hull_volumes_of_a_box_a_tetrahedron_and_a_ball() {
        // a box's corners with random points inside: exactly the box
        let mut s = 7u64;
        let mut pts: Vec<Vec3> = (0..8).map(|k| Vec3::new((k & 1) as f64 * 0.3, ((k >> 1) & 1) as f64 * 0.2, ((k >> 2) & 1) as f64 * 0.1)).collect();
        pts.extend((0..2000).map(|_| Vec3::new(0.3 * lcg(&mut s), 0.2 * lcg(&mut s), 0.1 * lcg(&mut s))));
        assert!((convex_hull_volume(&pts) - 0.006).abs() < 1e-15);
        // a unit right tetrahedron: 1/6
        let t = [Vec3::zeros(), Vec3::x(), Vec3::y(), Vec3::z()];
        assert!((convex_hull_volume(&t) - 1.0 / 6.0).abs() < 1e-15);
        // points on a sphere of radius 0.5: the inscribed polytope approaches 4/3 π r³ from below
        let pts: Vec<Vec3> = (0..4000)
            .map(|_| loop {
                let v = Vec3::new(2.0 * lcg(&mut s) - 1.0, 2.0 * lcg(&mut s) - 1.0, 2.0 * lcg(&mut s) - 1.0);
                if v.norm() > 0.1 && v.norm() <= 1.0 {
                    break v.normalize() * 0.5;
                }
            })
            .collect();
        let ball = 4.0 / 3.0 * std::f64::consts::PI * 0.125;
        let v = convex_hull_volume(&pts);
        assert!(v < ball && v > 0.99 * ball, "{v} vs {ball}");
        // coplanar points span no volume
        assert_eq!(convex_hull_volume(&[Vec3::zeros(), Vec3::x(), Vec3::y(), Vec3::new(1.0, 1.0, 0.0)]), 0.0);
    }
}
