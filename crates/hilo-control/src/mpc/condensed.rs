//! The condensed convex-MPC QP.
//!
//! With x_{i+1} = A_d x_i + B_d u_i, the stacked prediction is X = A_qp x0 + B_qp U, block
//! (i, k) of B_qp = P_{i−1−k} = A_d^{i−1−k} B_d. The cost Σ_{i=1..N} ‖x_i − r_i‖²_S + α‖U‖² becomes
//! ½UᵀHU + gᵀU + c with H = 2(B_qpᵀ S B_qp + αI), g = 2B_qpᵀS(A_qp x0 − X_ref). Instead of forming
//! B_qp, the blocks are
//!
//! ```text
//! H_kl = 2 P_{l−k}ᵀ G_{N−1−l} B_d (k ≤ l),  G_0 = S, G_m = S + A_dᵀ G_{m−1} A_d,
//! g_k  = 2 B_dᵀ λ_k,  λ_{N−1} = e_N, λ_k = e_{k+1} + A_dᵀ λ_{k+1},  e_i = S(A_d^i x0 − r_i),
//! ```
//!
//! all with fixed-size 13×13 / 13×12 nalgebra blocks, and only the columns of the feet planned
//! in stance at each step become variables (3 per stance foot and step, step-major, legs in
//! order). Per stance foot and step there are 5 rows: μf_z ± f_x ≥ 0, μf_z ± f_y ≥ 0 and
//! fz_min ≤ f_z ≤ fz_max (world frame).

use super::MpcConfig;
use super::srb::{self, InputMatrix, SrbModel, State, StateMatrix};
use crate::NUM_LEGS;
use crate::gait::ContactSchedule;
use crate::grf::{ClosedFormGrf, GrfConfig, GrfProblem, GrfQp};
use crate::params;
use crate::qp::{QpArg, QpProblem, QpSolver, QpStatus};
use nalgebra::{Matrix3, Vector3, Vector6};

/// Rows per stance foot and step.
const ROWS: usize = 5;

/// One MPC problem, borrowed from the caller.
#[derive(Debug, Clone, Copy)]
pub struct MpcInput<'a> {
    /// Current state x0 (see [`super::srb`]; world frame).
    pub x0: State,
    /// Reference states r_1..r_N (at least `horizon` of them).
    pub reference: &'a [State],
    /// Foot positions relative to the CoM, world frame, m (FR, FL, RR, RL), fixed over the horizon.
    pub feet: [Vector3<f64>; NUM_LEGS],
    /// Planned contacts: row k holds during step k (at least `horizon` rows).
    pub contacts: &'a ContactSchedule,
}

/// Result of an MPC solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcSolution {
    /// Status of the MPC QP.
    pub status: QpStatus,
    /// Ground force on each foot for the first step, world frame, N (from the fallback if used).
    pub forces: [Vector3<f64>; NUM_LEGS],
    /// True if the MPC QP failed and the forces come from the one-step GRF QP (or, if that also
    /// failed, the closed form).
    pub fallback_used: bool,
    /// Active-set changes of the MPC QP.
    pub iterations: usize,
    /// Number of QP variables (3 × stance feet summed over the horizon).
    pub num_vars: usize,
}

/// Convex MPC with all workspaces sized at construction for its horizon; `build`/`solve` do not
/// allocate.
#[derive(Debug, Clone)]
pub struct ConvexMpc {
    /// Configuration; `horizon` must not exceed the value given at construction.
    pub config: MpcConfig,
    /// Mass properties.
    pub model: SrbModel,
    cap: usize,
    ad: StateMatrix,
    bd: InputMatrix,
    p: Vec<InputMatrix>,
    w: Vec<InputMatrix>,
    xbar: Vec<State>,
    lam: Vec<State>,
    // variable layout
    var_off: Vec<usize>,
    slot: Vec<[usize; NUM_LEGS]>,
    n: usize,
    m: usize,
    const_cost: f64,
    // the QP
    h: Vec<f64>,
    g: Vec<f64>,
    a: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    solver: QpSolver,
    warm_tags: Vec<(usize, usize, usize)>,
    warm: Vec<usize>,
    built: bool,
    // fallback
    x0: State,
    r1: State,
    feet: [Vector3<f64>; NUM_LEGS],
    contacts0: [bool; NUM_LEGS],
    fallback: GrfQp,
}

impl ConvexMpc {
    /// An MPC for `model` with workspaces for `config.horizon` (clamped to
    /// [`params::MPC_MAX_HORIZON`]).
    pub fn new(config: MpcConfig, model: SrbModel) -> Self {
        let cap = config.horizon.clamp(1, params::MPC_MAX_HORIZON);
        let (nmax, mmax) = (3 * NUM_LEGS * cap, ROWS * NUM_LEGS * cap);
        let mut solver = QpSolver::new(nmax, 0, mmax);
        solver.settings.max_iter = config.max_iter;
        let grf = GrfConfig { mu: config.mu, fz_min: config.fz_bounds_mg[0] * model.mass * model.gravity, fz_max: config.fz_bounds_mg[1] * model.mass * model.gravity, ..GrfConfig::default() };
        ConvexMpc {
            config: MpcConfig { horizon: cap, ..config },
            model,
            cap,
            ad: StateMatrix::zeros(),
            bd: InputMatrix::zeros(),
            p: vec![InputMatrix::zeros(); cap],
            w: vec![InputMatrix::zeros(); cap],
            xbar: vec![State::zeros(); cap + 1],
            lam: vec![State::zeros(); cap],
            var_off: vec![0; cap + 1],
            slot: vec![[usize::MAX; NUM_LEGS]; cap],
            n: 0,
            m: 0,
            const_cost: 0.0,
            h: vec![0.0; nmax * nmax],
            g: vec![0.0; nmax],
            a: vec![0.0; mmax * nmax],
            lb: vec![0.0; mmax],
            ub: vec![0.0; mmax],
            solver,
            warm_tags: Vec::with_capacity(nmax),
            warm: Vec::with_capacity(nmax),
            built: false,
            x0: State::zeros(),
            r1: State::zeros(),
            feet: [Vector3::zeros(); NUM_LEGS],
            contacts0: [false; NUM_LEGS],
            fallback: GrfQp::new(grf),
        }
    }

    /// Discretise the model at the current yaw and condense the QP (H, g, constraints).
    pub fn build(&mut self, input: &MpcInput<'_>) -> Result<(), QpStatus> {
        self.built = false;
        let c = self.config;
        let nh = c.horizon;
        if nh == 0 || nh > self.cap || c.dt.is_nan() || c.dt <= 0.0 {
            return Err(QpStatus::BadInput(QpArg::N));
        }
        if input.reference.len() < nh || input.contacts.len() < nh {
            return Err(QpStatus::BadInput(QpArg::G));
        }
        if input.x0.iter().any(|v| !v.is_finite()) || input.feet.iter().any(|f| f.iter().any(|v| !v.is_finite())) {
            return Err(QpStatus::BadInput(QpArg::G));
        }
        let (ac, bc) = srb::continuous(&self.model, input.x0[2], &input.feet).ok_or(QpStatus::BadInput(QpArg::H))?;
        let (ad, bd) = srb::discretise(&ac, &bc, c.dt);
        self.ad = ad;
        self.bd = bd;
        self.x0 = input.x0;
        self.r1 = input.reference[0];
        self.feet = input.feet;
        self.contacts0 = input.contacts.rows()[0];
        let s = &c.state_weight;

        // variable layout: step-major, stance legs in order
        let mut n = 0;
        for k in 0..nh {
            self.var_off[k] = n;
            for leg in 0..NUM_LEGS {
                if input.contacts.rows()[k][leg] {
                    self.slot[k][leg] = (n - self.var_off[k]) / 3;
                    n += 3;
                } else {
                    self.slot[k][leg] = usize::MAX;
                }
            }
        }
        self.var_off[nh] = n;
        self.n = n;
        self.m = ROWS * n / 3;

        // P_d = A_d^d B_d; G_m recursion gives W_l = G_{N−1−l} B_d
        self.p[0] = bd;
        for d in 1..nh {
            self.p[d] = ad * self.p[d - 1];
        }
        let mut gm = StateMatrix::from_diagonal(&State::from_column_slice(s));
        for m in 0..nh {
            if m > 0 {
                gm = ad.transpose() * gm * ad;
                for i in 0..13 {
                    gm[(i, i)] += s[i];
                }
            }
            self.w[nh - 1 - m] = gm * bd;
        }
        // free response, e_i, λ recursion, constant cost
        self.xbar[0] = input.x0;
        self.const_cost = 0.0;
        for i in 1..=nh {
            self.xbar[i] = ad * self.xbar[i - 1];
        }
        let mut lam = State::zeros();
        for k in (0..nh).rev() {
            let mut e = self.xbar[k + 1] - input.reference[k];
            for j in 0..13 {
                self.const_cost += s[j] * e[j] * e[j];
                e[j] *= s[j];
            }
            lam = e + ad.transpose() * lam;
            self.lam[k] = lam;
        }
        if n == 0 {
            self.built = true;
            return Ok(());
        }
        // H (both triangles) and g
        let two = 2.0;
        for k in 0..nh {
            let gk = bd.transpose() * self.lam[k];
            for leg in 0..NUM_LEGS {
                let sk = self.slot[k][leg];
                if sk == usize::MAX {
                    continue;
                }
                let row0 = self.var_off[k] + 3 * sk;
                for d in 0..3 {
                    self.g[row0 + d] = two * gk[3 * leg + d];
                }
                for l in k..nh {
                    let pd = &self.p[l - k];
                    let wl = &self.w[l];
                    for leg2 in 0..NUM_LEGS {
                        let sl = self.slot[l][leg2];
                        if sl == usize::MAX {
                            continue;
                        }
                        let col0 = self.var_off[l] + 3 * sl;
                        let blk: Matrix3<f64> = pd.fixed_view::<13, 3>(0, 3 * leg).transpose() * wl.fixed_view::<13, 3>(0, 3 * leg2);
                        for cc in 0..3 {
                            for rr in 0..3 {
                                let v = two * blk[(rr, cc)];
                                self.h[(col0 + cc) * n + row0 + rr] = v;
                                self.h[(row0 + rr) * n + col0 + cc] = v;
                            }
                        }
                    }
                }
            }
        }
        for i in 0..n {
            self.h[i * n + i] += two * c.force_weight;
        }
        // constraints
        let fz_min = c.fz_bounds_mg[0] * self.model.mass * self.model.gravity;
        let fz_max = c.fz_bounds_mg[1] * self.model.mass * self.model.gravity;
        let m = self.m;
        self.a[..m * n].fill(0.0);
        for f in 0..n / 3 {
            let v = 3 * f;
            let r = ROWS * f;
            let rows: [(f64, f64, f64); ROWS] = [(-1.0, 0.0, c.mu), (1.0, 0.0, c.mu), (0.0, -1.0, c.mu), (0.0, 1.0, c.mu), (0.0, 0.0, 1.0)];
            for (j, (ax, ay, az)) in rows.iter().enumerate() {
                let base = (r + j) * n + v;
                self.a[base] = *ax;
                self.a[base + 1] = *ay;
                self.a[base + 2] = *az;
                self.lb[r + j] = if j < 4 { 0.0 } else { fz_min };
                self.ub[r + j] = if j < 4 { f64::INFINITY } else { fz_max };
            }
        }
        // warm start: previous active sides mapped by (step, leg, row)
        self.warm.clear();
        if c.warm_start {
            for &(k, leg, side) in &self.warm_tags {
                if k < nh && self.slot[k][leg] != usize::MAX {
                    let foot = (self.var_off[k] / 3) + self.slot[k][leg];
                    self.warm.push(2 * (ROWS * foot) + side);
                }
            }
        }
        self.built = true;
        Ok(())
    }

    /// Solve the built QP (factorisation + dual active set), with the fallback on failure.
    pub fn solve(&mut self) -> MpcSolution {
        if !self.built {
            return self.fallback_solution(QpStatus::BadInput(QpArg::NotFactored), 0);
        }
        self.solver.settings.max_iter = self.config.max_iter;
        let mut forces = [Vector3::zeros(); NUM_LEGS];
        if self.n == 0 {
            return MpcSolution { status: QpStatus::Solved, forces, fallback_used: false, iterations: 0, num_vars: 0 };
        }
        let (n, m) = (self.n, self.m);
        let prob = QpProblem { n, h: &self.h[..n * n], g: &self.g[..n], a_eq: &[], b_eq: &[], a_in: &self.a[..m * n], lb: &self.lb[..m], ub: &self.ub[..m] };
        let status = self.solver.solve(&prob, &self.warm);
        let iterations = self.solver.iterations();
        self.warm_tags.clear();
        if status != QpStatus::Solved {
            return self.fallback_solution(status, iterations);
        }
        // remember active sides as (step, leg, side-in-foot)
        for &side in self.solver.active_set() {
            let row = side / 2;
            let foot = row / ROWS;
            let k = (0..self.config.horizon).rev().find(|&k| self.var_off[k] / 3 <= foot).unwrap_or(0);
            let s = foot - self.var_off[k] / 3;
            if let Some(leg) = (0..NUM_LEGS).find(|&l| self.slot[k][l] == s) {
                self.warm_tags.push((k, leg, 2 * (row % ROWS) + side % 2));
            }
        }
        let x = self.solver.x();
        for leg in 0..NUM_LEGS {
            let s = self.slot[0][leg];
            if s != usize::MAX {
                forces[leg] = Vector3::new(x[3 * s], x[3 * s + 1], x[3 * s + 2]);
            }
        }
        MpcSolution { status, forces, fallback_used: false, iterations, num_vars: n }
    }

    /// `build` then `solve`; a build failure gives the fallback with the build status.
    pub fn build_and_solve(&mut self, input: &MpcInput<'_>) -> MpcSolution {
        match self.build(input) {
            Ok(()) => self.solve(),
            Err(s) => {
                self.x0 = input.x0;
                self.r1 = input.reference.first().copied().unwrap_or(input.x0);
                self.feet = input.feet;
                self.contacts0 = input.contacts.rows().first().copied().unwrap_or([false; NUM_LEGS]);
                self.fallback_solution(s, 0)
            }
        }
    }

    /// One-step GRF QP towards the first reference state: a_des = (r_1 − x0)/dt on v and ω.
    fn fallback_solution(&mut self, status: QpStatus, iterations: usize) -> MpcSolution {
        let dt = self.config.dt;
        let mut accel = Vector6::zeros();
        for d in 0..3 {
            accel[d] = (self.r1[9 + d] - self.x0[9 + d]) / dt;
            accel[3 + d] = (self.r1[6 + d] - self.x0[6 + d]) / dt;
        }
        let rz = *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), self.x0[2]).matrix();
        let p = GrfProblem {
            accel_des: accel,
            mass: self.model.mass,
            inertia: rz * self.model.inertia_body * rz.transpose(),
            feet: self.feet,
            contacts: self.contacts0,
            rot_world_frame: Matrix3::identity(),
            gravity: self.model.gravity,
        };
        let mut sol = self.fallback.solve(&p);
        if sol.status != QpStatus::Solved {
            sol = ClosedFormGrf::new(self.fallback.config).solve(&p);
        }
        MpcSolution { status, forces: sol.forces, fallback_used: true, iterations, num_vars: self.n }
    }

    /// The QP of the last `build` (variables: stance forces, step-major, legs in order).
    pub fn problem(&self) -> QpProblem<'_> {
        let (n, m) = (self.n, self.m);
        QpProblem { n, h: &self.h[..n * n], g: &self.g[..n], a_eq: &[], b_eq: &[], a_in: &self.a[..m * n], lb: &self.lb[..m], ub: &self.ub[..m] }
    }

    /// The QP solver (solution, multipliers, active set of the last solve).
    pub fn solver(&self) -> &QpSolver {
        &self.solver
    }

    /// The warm-start active set that [`ConvexMpc::solve`] passes with [`ConvexMpc::problem`]
    /// (the previous solve's active sides mapped onto the last `build`; empty when cold).
    pub fn warm_start_set(&self) -> &[crate::qp::ConstraintSide] {
        &self.warm
    }

    /// Discrete model (A_d, B_d) of the last `build`.
    pub fn discrete_model(&self) -> (&StateMatrix, &InputMatrix) {
        (&self.ad, &self.bd)
    }

    /// Constant c of the condensed cost ½UᵀHU + gᵀU + c = Σ‖x_i − r_i‖²_S + α‖U‖².
    pub fn constant_cost(&self) -> f64 {
        self.const_cost
    }

    /// Predicted states x_1..x_N for the QP variables `u` from the condensed blocks
    /// (X = A_qp x0 + B_qp U), written into `out` (length ≥ horizon).
    pub fn predict(&self, u: &[f64], out: &mut [State]) {
        let nh = self.config.horizon;
        for i in 1..=nh {
            let mut x = self.xbar[i];
            for k in 0..i {
                for leg in 0..NUM_LEGS {
                    let s = self.slot[k][leg];
                    if s == usize::MAX {
                        continue;
                    }
                    let o = self.var_off[k] + 3 * s;
                    let f = Vector3::new(u[o], u[o + 1], u[o + 2]);
                    x += self.p[i - 1 - k].fixed_view::<13, 3>(0, 3 * leg) * f;
                }
            }
            out[i - 1] = x;
        }
    }
}

/// Reference r_1..r_N from a velocity command (FE style, facts §2.1): roll = pitch = 0,
/// yaw_k = yaw + (k+1)dt·ω_z, xy_k = xy + (k+1)dt·v_xy (world), z = `height`, ω = (0, 0, ω_z),
/// v = (v_x, v_y, 0), gravity state −g₀. Writes `out.len()` states.
pub fn velocity_reference(x0: &State, vel_world_xy: [f64; 2], yaw_rate: f64, height: f64, dt: f64, gravity: f64, out: &mut [State]) {
    for (k, r) in out.iter_mut().enumerate() {
        let t = (k + 1) as f64 * dt;
        *r = srb::state(
            Vector3::new(0.0, 0.0, x0[2] + t * yaw_rate),
            Vector3::new(x0[3] + t * vel_world_xy[0], x0[4] + t * vel_world_xy[1], height),
            Vector3::new(0.0, 0.0, yaw_rate),
            Vector3::new(vel_world_xy[0], vel_world_xy[1], 0.0),
            gravity,
        );
    }
}
