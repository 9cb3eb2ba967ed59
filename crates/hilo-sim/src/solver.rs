//! Velocity-level constraint solve by projected Gauss–Seidel in velocity space.
//!
//! Rows: contacts (normal `λ_n ≥ 0` with a speculative / Baumgarte target, Coulomb friction
//! `|λ_t| ≤ μ λ_n` targeting zero slip, solved as a 1-D normal then a 2-D tangential block
//! projected onto the disk), joint limits (unilateral) and joint dry friction (box
//! `|λ| ≤ f·dt`, target zero rate). The velocity `v = v_f + M̃⁻¹ Jᵀ λ` is kept up to date, so
//! each row update costs O(nv). Impulses are warm-started from the previous step.

use crate::config::SimConfig;
use crate::contact::point_jacobian_column;
use crate::linalg::{axpy, dot};
use crate::world::Workspace;
use hilo_model::spatial::{Mat3, Vec3};
use hilo_model::{Data, Model};

/// Cap of the joint-limit violation recovery rate (rad/s).
const MAX_LIMIT_RECOVERY_RATE: f64 = 10.0;

/// Solves all constraints of this step into `ws.v_new` (which holds the free velocity on entry);
/// returns the number of sweeps done.
pub(crate) fn solve(model: &Model, data: &Data, cfg: &SimConfig, chains: &[Vec<usize>], q: &[f64], ws: &mut Workspace) -> usize {
    let nv = model.nv();
    let nj = model.nj();
    let dt = cfg.dt;
    let minv = &ws.minv;

    // contact Jacobian rows (contact frame) and W = M̃⁻¹ Jᵀ columns, Delassus blocks
    for (i, c) in ws.contacts.iter().enumerate() {
        let chain = &chains[c.body];
        let jr = &mut ws.jac[3 * i * nv..3 * (i + 1) * nv];
        jr.iter_mut().for_each(|x| *x = 0.0);
        for &d in chain {
            let col = point_jacobian_column(model, data, &c.position, d);
            let row = c.frame * col;
            for r in 0..3 {
                jr[r * nv + d] = row[r];
            }
        }
        let wr = &mut ws.w[3 * i * nv..3 * (i + 1) * nv];
        wr.iter_mut().for_each(|x| *x = 0.0);
        for r in 0..3 {
            for &d in chain {
                let jv = jr[r * nv + d];
                let mcol = &minv[d * nv..(d + 1) * nv];
                let wcol = &mut wr[r * nv..(r + 1) * nv];
                axpy(jv, mcol, wcol);
            }
        }
        let mut a = Mat3::zeros();
        for r in 0..3 {
            for s in 0..3 {
                let mut sum = 0.0;
                for &d in chain {
                    sum += jr[r * nv + d] * wr[s * nv + d];
                }
                a[(r, s)] = sum;
            }
        }
        ws.blocks[i] = a;
    }

    // joint limit rows (speculative within a small angular margin)
    for j in 0..nj {
        ws.limit_side[j] = 0;
        if !cfg.joint_limits {
            continue;
        }
        let joint = &model.joints[j];
        let (qj, qd) = (q[7 + j], ws.v_new[6 + j]);
        let margin = 0.01 + qd.abs() * dt;
        let (dl, du) = (qj - joint.lower, joint.upper - qj);
        let (side, dist) = if dl < du { (1i8, dl) } else { (-1i8, du) };
        if dist < margin {
            ws.limit_side[j] = side;
            ws.limit_target[j] = if dist >= 0.0 { -dist / dt } else { (cfg.erp * (-dist) / dt).min(MAX_LIMIT_RECOVERY_RATE) };
        } else {
            ws.limit_impulse[j] = 0.0;
        }
    }

    // warm start
    let v = &mut ws.v_new;
    for (i, c) in ws.contacts.iter_mut().enumerate() {
        let mut l = ws.warm[c.point];
        l.x = l.x.max(0.0);
        let t = (l.y * l.y + l.z * l.z).sqrt();
        let lim = c.mu * l.x;
        if t > lim {
            let s = if t > 0.0 { lim / t } else { 0.0 };
            l.y *= s;
            l.z *= s;
        }
        c.impulse = l;
        let wr = &ws.w[3 * i * nv..3 * (i + 1) * nv];
        for r in 0..3 {
            if l[r] != 0.0 {
                axpy(l[r], &wr[r * nv..(r + 1) * nv], v);
            }
        }
    }
    for j in 0..nj {
        let d = 6 + j;
        let fmax = model.joints[j].friction * dt;
        let lf = ws.friction_impulse[j].clamp(-fmax, fmax);
        ws.friction_impulse[j] = lf;
        let ll = if ws.limit_side[j] != 0 { ws.limit_impulse[j].max(0.0) * ws.limit_side[j] as f64 } else { 0.0 };
        let tot = lf + ll;
        if tot != 0.0 {
            let mcol = &minv[d * nv..(d + 1) * nv];
            axpy(tot, mcol, v);
        }
    }

    // Gauss–Seidel sweeps
    let mut sweeps = 0;
    let has_rows = !ws.contacts.is_empty() || nj > 0;
    while has_rows && sweeps < cfg.iterations {
        sweeps += 1;
        let mut max_change: f64 = 0.0;
        // joint limits
        for j in 0..nj {
            let side = ws.limit_side[j];
            if side == 0 {
                continue;
            }
            let d = 6 + j;
            let sgn = side as f64;
            let a = minv[d * nv + d];
            let u = sgn * v[d];
            let old = ws.limit_impulse[j];
            let new = (old - (u - ws.limit_target[j]) / a).max(0.0);
            let delta = new - old;
            if delta != 0.0 {
                ws.limit_impulse[j] = new;
                let mcol = &minv[d * nv..(d + 1) * nv];
                axpy(sgn * delta, mcol, v);
                max_change = max_change.max(delta.abs());
            }
        }
        // contacts
        for (i, c) in ws.contacts.iter_mut().enumerate() {
            let jr = &ws.jac[3 * i * nv..3 * (i + 1) * nv];
            let wr = &ws.w[3 * i * nv..3 * (i + 1) * nv];
            let a = &ws.blocks[i];
            let mut u = Vec3::zeros();
            for r in 0..3 {
                let row = &jr[r * nv..(r + 1) * nv];
                u[r] = dot(row, v);
            }
            let target = if c.distance >= 0.0 {
                -c.distance / dt
            } else {
                (cfg.erp * (-c.distance - cfg.slop).max(0.0) / dt).min(cfg.max_depenetration_velocity)
            };
            let old = c.impulse;
            let ln = (old.x - (u.x - target) / a[(0, 0)]).max(0.0);
            let dn = ln - old.x;
            // tangential 2 × 2 solve after the normal update, projected onto the disk
            let ut1 = u.y + a[(1, 0)] * dn;
            let ut2 = u.z + a[(2, 0)] * dn;
            // minimise ½ xᵀ A_tt x + bᵀ x over the friction disk, b = u_t − A_tt λ_t
            let (a11, a12, a22) = (a[(1, 1)], a[(1, 2)], a[(2, 2)]);
            let b1 = ut1 - a11 * old.y - a12 * old.z;
            let b2 = ut2 - a12 * old.y - a22 * old.z;
            let (lt1, lt2) = disk_qp(a11, a12, a22, b1, b2, c.mu * ln);
            let delta = Vec3::new(dn, lt1 - old.y, lt2 - old.z);
            c.impulse = Vec3::new(ln, lt1, lt2);
            for r in 0..3 {
                if delta[r] != 0.0 {
                    let wcol = &wr[r * nv..(r + 1) * nv];
                    axpy(delta[r], wcol, v);
                }
            }
            max_change = max_change.max(delta.amax());
        }
        // joint dry friction
        for j in 0..nj {
            let fmax = model.joints[j].friction * dt;
            if fmax <= 0.0 {
                continue;
            }
            let d = 6 + j;
            let a = minv[d * nv + d];
            let old = ws.friction_impulse[j];
            let new = (old - v[d] / a).clamp(-fmax, fmax);
            let delta = new - old;
            if delta != 0.0 {
                ws.friction_impulse[j] = new;
                let mcol = &minv[d * nv..(d + 1) * nv];
                axpy(delta, mcol, v);
                max_change = max_change.max(delta.abs());
            }
        }
        if max_change < cfg.tolerance {
            break;
        }
    }

    // keep impulses for the next step's warm start
    ws.warm.iter_mut().for_each(|w| *w = Vec3::zeros());
    for c in &ws.contacts {
        ws.warm[c.point] = c.impulse;
    }
    sweeps
}

/// Minimiser of `½ xᵀ A x + bᵀ x` over the disk `|x| ≤ r` for SPD 2 × 2 `A = [a11 a12; a12 a22]`
/// (the exact per-contact friction update in the Delassus metric, i.e. maximal dissipation;
/// a Euclidean projection would waste friction on spurious sideways forces). On the boundary
/// `x = −(A + γI)⁻¹ b` with `γ ≥ 0` from Newton's method on `1/|x(γ)| = 1/r` (Moré–Sorensen).
#[inline]
fn disk_qp(a11: f64, a12: f64, a22: f64, b1: f64, b2: f64, r: f64) -> (f64, f64) {
    if r <= 0.0 {
        return (0.0, 0.0);
    }
    let solve = |g: f64| {
        let (p, q, s) = (a11 + g, a12, a22 + g);
        let det = p * s - q * q;
        if det <= 1e-300 {
            return None;
        }
        Some(((-s * b1 + q * b2) / det, (q * b1 - p * b2) / det, p, q, s, det))
    };
    let Some((x1, x2, ..)) = solve(0.0) else { return (0.0, 0.0) };
    if x1 * x1 + x2 * x2 <= r * r {
        return (x1, x2);
    }
    let mut g = 0.0;
    let (mut y1, mut y2) = (x1, x2);
    for _ in 0..20 {
        let Some((z1, z2, p, q, s, det)) = solve(g) else { break };
        (y1, y2) = (z1, z2);
        let n = (z1 * z1 + z2 * z2).sqrt();
        if (n - r).abs() <= 1e-12 * r {
            break;
        }
        // w = (A + γI)⁻¹ x; dφ/dγ of φ = 1/r − 1/|x| is −xᵀw / |x|³
        let w1 = (s * z1 - q * z2) / det;
        let w2 = (-q * z1 + p * z2) / det;
        let xw = z1 * w1 + z2 * w2;
        if !(xw > 0.0) {
            break;
        }
        g = (g + (n / r - 1.0) * n * n / xw).max(0.0);
    }
    // guard: land exactly on the disk
    let n = (y1 * y1 + y2 * y2).sqrt();
    if n > r { (y1 * r / n, y2 * r / n) } else { (y1, y2) }
}
