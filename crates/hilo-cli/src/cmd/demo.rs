//! `hilo demo`: what the dynamics layer computes, on a built-in robot, in a few seconds.
//!
//! 1. Standing: the ground forces and joint torques that hold the robot still in its default
//!    pose (quasi-static: gravity torques balanced by minimum-norm foot forces).
//! 2. Free-floating swing: gravity off, legs driven by joint PD along sinusoids, integrated with
//!    RK4 on ABA; the centroidal momentum must stay constant since only internal forces act.

use anyhow::{bail, Result};
use clap::Args;
use hilo_model::config::base_rotation;
use hilo_model::spatial::Vec3;
use hilo_model::{aba, centroidal, gravity_torques, point_jacobian_world, Data, Model};
use nalgebra::{DMatrix, DVector, Matrix3xX};
use std::time::Instant;

/// Arguments of `hilo demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    #[command(flatten)]
    robot: super::RobotArgs,
    /// Duration of the free-floating swing (s).
    #[arg(long, default_value_t = 2.0)]
    seconds: f64,
    /// Integration step (s).
    #[arg(long, default_value_t = 0.001)]
    dt: f64,
}

/// Runs the demo.
pub fn run(a: &DemoArgs) -> Result<()> {
    if !(a.dt > 0.0 && a.dt <= 0.01) {
        bail!("--dt {} is outside (0, 0.01] s", a.dt);
    }
    if !(a.seconds > 0.0 && a.seconds <= 600.0) {
        bail!("--seconds {} is outside (0, 600]", a.seconds);
    }
    let model = a.robot.model()?;
    println!("{}: {:.3} kg, {} joints, standing height {:.4} m", model.name, model.total_mass(), model.nj(), model.standing_height);
    standing(&model);
    swing(&model, a.seconds, a.dt)
}

fn standing(model: &Model) {
    let mut data = Data::new(model);
    let q = model.standing_configuration();
    let g = gravity_torques(model, &mut data, &q).clone();
    let nv = model.nv();
    let nf = model.legs.len();
    let mut jc = DMatrix::zeros(3 * nf, nv);
    let mut jp = Matrix3xX::zeros(nv);
    for (l, leg) in model.legs.iter().enumerate() {
        point_jacobian_world(model, &data, leg.foot_frame, &mut jp);
        jc.view_mut((3 * l, 0), (3, nv)).copy_from(&jp);
    }
    // base rows: g_base = J_baseᵀ f  →  minimum-norm f; then τ = g_joints − J_jointsᵀ f
    let jb_t = jc.columns(0, 6).transpose();
    let f = jb_t.clone().pseudo_inverse(1e-12).map(|p| p * g.rows(0, 6)).unwrap_or_else(|_| DVector::zeros(3 * nf));
    let tau = g.rows(6, model.nj()) - jc.columns(6, model.nj()).transpose() * &f;
    println!("\nstanding in the default pose (quasi-static):");
    println!("  {:<4} {:>9} {:>10} {:>10} {:>10}", "leg", "f_z [N]", "τ_hip", "τ_thigh", "τ_calf");
    let mut fz = 0.0;
    for (l, leg) in model.legs.iter().enumerate() {
        let t: Vec<f64> = leg.joints.iter().map(|&j| tau[j]).collect();
        fz += f[3 * l + 2];
        println!("  {:<4} {:>9.3} {:>10.3} {:>10.3} {:>10.3}", leg.name, f[3 * l + 2], t[0], t[1], t[2]);
    }
    println!("  sum of f_z = {:.4} N, m·g = {:.4} N", fz, model.total_mass() * -model.gravity.z);
}

/// d/dt of (q, v): q̇ = (R v_lin, ½ q ⊗ (0, ω), q̇_joints), v̇ = ABA.
fn derivative(model: &Model, data: &mut Data, q: &[f64], v: &[f64], tau: &[f64], dq: &mut [f64], dv: &mut [f64]) -> Result<()> {
    let r = base_rotation(q);
    let pdot = r * Vec3::new(v[0], v[1], v[2]);
    let (w, x, y, z) = (q[3], q[4], q[5], q[6]);
    let (wx, wy, wz) = (v[3], v[4], v[5]);
    dq[0..3].copy_from_slice(pdot.as_slice());
    dq[3] = 0.5 * (-x * wx - y * wy - z * wz);
    dq[4] = 0.5 * (w * wx + y * wz - z * wy);
    dq[5] = 0.5 * (w * wy + z * wx - x * wz);
    dq[6] = 0.5 * (w * wz + x * wy - y * wx);
    dq[7..].copy_from_slice(&v[6..]);
    match aba(model, data, q, v, tau) {
        Some(a) => dv.copy_from_slice(a.as_slice()),
        None => bail!("forward dynamics failed (non-finite state)"),
    }
    Ok(())
}

/// (qs, vs) = (q, v) + h·(kq, kv).
fn offset(q: &[f64], v: &[f64], kq: &[f64], kv: &[f64], h: f64, qs: &mut [f64], vs: &mut [f64]) {
    for i in 0..q.len() {
        qs[i] = q[i] + h * kq[i];
    }
    for i in 0..v.len() {
        vs[i] = v[i] + h * kv[i];
    }
}

fn swing(model: &Model, seconds: f64, dt: f64) -> Result<()> {
    let mut m = model.clone();
    m.gravity = Vec3::zeros();
    let model = &m;
    let (nq, nv, nj) = (model.nq(), model.nv(), model.nj());
    let mut data = Data::new(model);
    let mut q = model.standing_configuration();
    let mut v = vec![0.0; nv];
    let c0 = centroidal(model, &mut data, &q, &v);
    let steps = (seconds / dt).round() as usize;
    let (kp, kd) = (30.0, 1.0);
    let mut tau = vec![0.0; nv];
    let (mut k1q, mut k2q, mut k3q, mut k4q) = (vec![0.0; nq], vec![0.0; nq], vec![0.0; nq], vec![0.0; nq]);
    let (mut k1v, mut k2v, mut k3v, mut k4v) = (vec![0.0; nv], vec![0.0; nv], vec![0.0; nv], vec![0.0; nv]);
    let (mut qs, mut vs) = (vec![0.0; nq], vec![0.0; nv]);
    let t0 = Instant::now();
    let mut max_dl: f64 = 0.0;
    let mut max_dh: f64 = 0.0;
    for s in 0..steps {
        let t = s as f64 * dt;
        for j in 0..nj {
            let target = model.default_joint_pos[j] + 0.4 * (2.0 * std::f64::consts::PI * (1.0 + 0.3 * j as f64) * t).sin();
            tau[6 + j] = (kp * (target - q[7 + j]) - kd * v[6 + j]).clamp(-model.joints[j].motor.effort, model.joints[j].motor.effort);
        }
        derivative(model, &mut data, &q, &v, &tau, &mut k1q, &mut k1v)?;
        offset(&q, &v, &k1q, &k1v, 0.5 * dt, &mut qs, &mut vs);
        derivative(model, &mut data, &qs, &vs, &tau, &mut k2q, &mut k2v)?;
        offset(&q, &v, &k2q, &k2v, 0.5 * dt, &mut qs, &mut vs);
        derivative(model, &mut data, &qs, &vs, &tau, &mut k3q, &mut k3v)?;
        offset(&q, &v, &k3q, &k3v, dt, &mut qs, &mut vs);
        derivative(model, &mut data, &qs, &vs, &tau, &mut k4q, &mut k4v)?;
        for i in 0..nq {
            q[i] += dt / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
        }
        for i in 0..nv {
            v[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        let n = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
        for x in &mut q[3..7] {
            *x /= n;
        }
        if s % 10 == 0 {
            let c = centroidal(model, &mut data, &q, &v);
            max_dl = max_dl.max((c.linear_momentum - c0.linear_momentum).norm());
            max_dh = max_dh.max((c.angular_momentum - c0.angular_momentum).norm());
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let c = centroidal(model, &mut data, &q, &v);
    println!("\nfree-floating swing, gravity off, joint PD kp {kp} kd {kd}, RK4 dt {dt} s, {seconds} s:");
    println!("  CoM moved {:.3e} m; base rotated to rpy {:?} rad", (c.com - c0.com).norm(), hilo_model::rpy::quaternion_wxyz_to_rpy([q[3], q[4], q[5], q[6]]).map(|x| (x * 1000.0).round() / 1000.0).as_slice());
    println!("  max |Δ linear momentum|  = {max_dl:.3e} kg·m/s");
    println!("  max |Δ angular momentum| = {max_dh:.3e} kg·m²/s");
    println!("  {} steps ({} ABA calls) in {:.3} s = {:.0} steps/s", steps, 4 * steps, wall, steps as f64 / wall);
    Ok(())
}
