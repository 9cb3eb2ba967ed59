//! Velocity-level constraint solve by projected Gauss–Seidel in velocity space.
//!
//! Rows: contacts (normal `λ_n ≥ 0` with a speculative / Baumgarte target, Coulomb friction
//! `|λ_t| ≤ μ λ_n` targeting zero slip, solved as a 1-D normal then a 2-D tangential block
//! projected onto the disk), joint limits (unilateral) and joint dry friction (box
//! `|λ| ≤ f·dt`, target zero rate). The velocity `v = v_f + M̃⁻¹ Jᵀ λ` is kept up to date, so
//! each row update costs O(nv). Impulses are warm-started from the previous step.

use crate::config::SimConfig;
use crate::contact::point_jacobian_column;
use crate::world::Workspace;
use hilo_model::spatial::{Mat3, Vec3};
use hilo_model::{Data, Model};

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
                for k in 0..nv {
                    wcol[k] += mcol[k] * jv;
                }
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
            ws.limit_target[j] = if dist >= 0.0 { -dist / dt } else { (cfg.erp * (-dist) / dt).min(cfg.max_depenetration_velocity * 10.0) };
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
                for k in 0..nv {
                    v[k] += wr[r * nv + k] * l[r];
                }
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
            for k in 0..nv {
                v[k] += mcol[k] * tot;
            }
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
                for k in 0..nv {
                    v[k] += mcol[k] * sgn * delta;
                }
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
                let mut s = 0.0;
                for k in 0..nv {
                    s += row[k] * v[k];
                }
                u[r] = s;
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
            let (a11, a12, a22) = (a[(1, 1)], a[(1, 2)], a[(2, 2)]);
            let det = a11 * a22 - a12 * a12;
            let (mut lt1, mut lt2) = if det > 1e-300 {
                (old.y - (a22 * ut1 - a12 * ut2) / det, old.z - (-a12 * ut1 + a11 * ut2) / det)
            } else {
                (old.y, old.z)
            };
            let t = (lt1 * lt1 + lt2 * lt2).sqrt();
            let lim = c.mu * ln;
            if t > lim {
                let s = if t > 0.0 { lim / t } else { 0.0 };
                lt1 *= s;
                lt2 *= s;
            }
            let delta = Vec3::new(dn, lt1 - old.y, lt2 - old.z);
            c.impulse = Vec3::new(ln, lt1, lt2);
            for r in 0..3 {
                if delta[r] != 0.0 {
                    let wcol = &wr[r * nv..(r + 1) * nv];
                    for k in 0..nv {
                        v[k] += wcol[k] * delta[r];
                    }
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
                for k in 0..nv {
                    v[k] += mcol[k] * delta;
                }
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
