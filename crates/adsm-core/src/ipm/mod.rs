//! A primal–dual interior point on the NLP itself: IPOPT's algorithm (Wächter &
//! Biegler 2006) in its basic form. Each iteration takes one Newton step on the
//! barrier problem's KKT conditions, so it costs one factorization of a system of
//! ~1550 unknowns (plus the inertia corrections, `newton.rs`), where an SQP iteration
//! solves a whole subproblem of ~10 such factorizations; a filter line search on the
//! constraint violation and the barrier objective (the SQP's [`Filter`]); μ lowered
//! by Fiacco–McCormick's rule once the barrier problem is solved to κ_ε·μ.
//!
//! The inequality rows c_I(x) ≤ 0 get slacks s ≥ 0 (c_I + s = 0), eliminated from the
//! Newton system; bounds on x are barrier terms. It stops on the SQP's own scaled KKT
//! test ([`Sqp::kkt`]), so both report the same measures. No restoration phase: where
//! the line search fails the run stops with `LineSearchFailed`.

mod newton;

use crate::linalg::Entries;
use crate::sqp::{Filter, Kkt, Method, Settings, SolveInfo, Sqp, SqpOutput, Status, Stop, Verdict};
use crate::transcription::{ConstraintEval, NormModel, Transcription};
use newton::{Diagonals, Newton};
use std::time::Instant;

/// First barrier parameter (IPOPT's `mu_init`).
const MU_INIT: f64 = 0.1;
/// The barrier problem counts as solved at error κ_ε·μ.
const KAPPA_EPS: f64 = 10.0;
/// μ ← min(κ_μ·μ, μ^θ_μ).
const KAPPA_MU: f64 = 0.2;
const THETA_MU: f64 = 1.5;
/// The last barrier parameter, relative to the KKT tolerance; a run converges only
/// there. The barrier biases J by about μ per active bound: with μ = tol/10 the
/// weight sweep's J came out 4e-8 to 7e-8 relative above the SQP's at the same optima.
const MU_MIN_REL: f64 = 1e-3;
/// μ is also lowered after this many iterations at one μ, where the constraints hold
/// to [`MU_STALL_FEAS`]: along J_f's flat direction (its norm is linear along the
/// residual) the barrier problem's Newton steps grow like 1/δ_w and it is solved
/// slowly (the 1.25 m/s Fig. 4 case at (10, 20): 496 iterations, 480 of them at
/// μ = 0.1; 50 with this rule). Cost-model set: 1445 iterations without the rule,
/// 1061 after 15 iterations, 897 after 30.
const MU_STALL_ITER: usize = 30;
const MU_STALL_FEAS: f64 = 1e-3;
/// The run stops (and the SQP takes over, `crate::solve`) when its KKT error has not
/// fallen below [`PROGRESS`] times its lowest for this many iterations: at alpha = 1
/// from the default guess the Hessian needs δ_w ≈ 0.01–1 for its inertia, and the
/// stationarity stays at ~330 for 980 iterations.
const STALL_ITER: usize = 100;
const PROGRESS: f64 = 0.99;
/// Bound push of the start (relative, and of the bounds' gap).
const BOUND_PUSH: f64 = 1e-2;
/// Bound multipliers kept within [μ/(κ_Σ·gap), κ_Σ·μ/gap].
const KAPPA_SIGMA: f64 = 1e10;
/// Halvings of the line search before it gives up.
const MAX_BACKTRACKS: usize = 40;

/// The primal–dual iterate.
struct Point {
    x: Vec<f64>,
    /// Slacks of the inequality rows.
    s: Vec<f64>,
    /// Row multipliers.
    lam: Vec<f64>,
    /// Lower and upper bound multipliers (0 where the bound is infinite or fixed).
    zl: Vec<f64>,
    zu: Vec<f64>,
    /// Multipliers of s ≥ 0.
    v: Vec<f64>,
}

/// The interior point bound to one transcription.
pub(crate) struct Ipm<'a> {
    tr: &'a Transcription,
    settings: &'a Settings,
    sqp: Sqp<'a>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    fixed: Vec<bool>,
    ne: usize,
    info: SolveInfo,
}

impl<'a> Ipm<'a> {
    pub(crate) fn new(tr: &'a Transcription, settings: &'a Settings) -> Ipm<'a> {
        let lo: Vec<f64> = tr
            .lo
            .iter()
            .zip(&tr.var_scale)
            .map(|(l, s)| l / s)
            .collect();
        let hi: Vec<f64> = tr
            .hi
            .iter()
            .zip(&tr.var_scale)
            .map(|(h, s)| h / s)
            .collect();
        let fixed = lo.iter().zip(&hi).map(|(l, h)| l == h).collect();
        Ipm {
            tr,
            settings,
            sqp: Sqp::new(tr, settings),
            lo,
            hi,
            fixed,
            ne: tr.n_eq,
            info: SolveInfo {
                solved_by: Method::InteriorPoint,
                ..SolveInfo::default()
            },
        }
    }

    /// Run from the scaled point `xs` (multipliers from `warm`: rows, net bounds).
    pub(crate) fn run(mut self, xs: Vec<f64>, warm: Option<(Vec<f64>, Vec<f64>)>) -> SqpOutput {
        let t0 = Instant::now();
        let tr = self.tr;
        let st = self.settings;
        let (n, m, ne) = (xs.len(), tr.n_rows(), self.ne);
        let mut ev = ConstraintEval::default();
        let mut p = self.start(xs, warm.as_ref(), &mut ev);
        let mut mu = if warm.is_some() { 1e-4 } else { MU_INIT };
        let mut h = Entries::default();
        let mut norm = NormModel::default();
        let mut newton: Option<Newton> = None;
        let mut grad;
        let mut filter;
        let mut iter = 0;
        let mut mu_since = 0;
        let (mut best_error, mut best_at) = (f64::INFINITY, 0);
        let mut last_kkt;
        let mut trial = ConstraintEval::default();
        self.constraints(&p.x, &mut ev, true);
        filter = Filter::new(self.theta(&ev.c, &p.s));
        let status = loop {
            // --- evaluate and test for convergence
            grad = tr.objective_gradient(&p.x);
            self.info.objective_evals += 1;
            let zb = self.net_bounds(&p, &grad, &ev);
            let kkt = self.sqp.kkt(&p.x, &grad, &ev, &p.lam, &zb);
            last_kkt = kkt;
            if st.verbose {
                eprintln!(
                    "ipm {iter:3}  f {:.8e}  feas {:.2e}  stat {:.2e}  compl {:.2e}  mu {:.1e}  barrier error {:.2e} min lam_I {:.2e}",
                    tr.objective(&p.x).0,
                    kkt.feas,
                    kkt.stat,
                    kkt.compl,
                    mu,
                    self.barrier_error(&p, &grad, &ev, mu),
                    p.lam[ne..].iter().fold(0.0f64, |a, &v| a.min(v)),
                );
            }
            let mu_min = MU_MIN_REL * st.tol;
            if kkt.feas <= st.tol && kkt.stat <= st.tol && kkt.compl <= st.tol && mu <= mu_min {
                break Status::Converged;
            }
            let error = kkt.feas.max(kkt.stat).max(kkt.compl);
            if error < PROGRESS * best_error {
                (best_error, best_at) = (error, iter);
            } else if iter - best_at >= STALL_ITER {
                break self.failure(&kkt);
            }
            if iter >= st.max_iter {
                break Status::MaxIterations;
            }
            if t0.elapsed().as_secs_f64() > st.max_time {
                break Status::MaxTime;
            }
            // --- lower μ while the barrier problem is solved
            while mu > mu_min
                && (self.barrier_error(&p, &grad, &ev, mu) <= KAPPA_EPS * mu
                    || (iter - mu_since >= MU_STALL_ITER && kkt.feas < MU_STALL_FEAS))
            {
                mu = mu_min.max((KAPPA_MU * mu).min(mu.powf(THETA_MU)));
                filter = Filter::new(self.theta(&ev.c, &p.s));
                mu_since = iter;
            }
            // --- the Newton step
            let th = Instant::now();
            tr.lagrangian_hessian(&p.x, &p.lam, false, &mut h);
            let lifted = tr.params.alpha > 0.0;
            if lifted {
                tr.jf_norm_model(&p.x, &mut norm);
            }
            self.info.hessian_evals += 1;
            self.info.times.hessian += th.elapsed().as_secs_f64();
            let ts = Instant::now();
            let nw = newton
                .get_or_insert_with(|| Newton::new(n, m, &h, lifted.then_some(&norm), &ev.jac));
            let Some(d) = self.newton_step(nw, &p, &grad, &ev, &h, lifted.then_some(&norm), mu)
            else {
                self.info.times.subproblem += ts.elapsed().as_secs_f64();
                break Status::NumericalError;
            };
            self.info.qp_iterations += 1;
            self.info.times.subproblem += ts.elapsed().as_secs_f64();
            // --- the line search
            let tl = Instant::now();
            let tau = (1.0 - mu).max(0.99);
            let a_max = self.max_step_primal(&p, &d, tau);
            let a_z = self.max_step_dual(&p, &d, tau);
            let theta0 = self.theta(&ev.c, &p.s);
            let phi0 = self.barrier(&p.x, &p.s, mu);
            let gd = self.barrier_slope(&p, &grad, &d, mu);
            let mut a = a_max;
            let mut accepted = None;
            for _ in 0..MAX_BACKTRACKS {
                let xt: Vec<f64> = p.x.iter().zip(&d.x).map(|(x, dx)| x + a * dx).collect();
                let s_t: Vec<f64> = p.s.iter().zip(&d.s).map(|(s, ds)| s + a * ds).collect();
                self.constraints(&xt, &mut trial, false);
                let tt = self.theta(&trial.c, &s_t);
                let pt = self.barrier(&xt, &s_t, mu);
                let verdict = filter.judge((theta0, phi0), gd, a, (tt, pt));
                if verdict != Verdict::Rejected {
                    accepted = Some((xt, s_t, verdict));
                    break;
                }
                a *= 0.5;
            }
            self.info.times.line_search += tl.elapsed().as_secs_f64();
            let Some((xt, s_t, verdict)) = accepted else {
                break self.failure(&last_kkt);
            };
            if verdict == Verdict::HType {
                filter.add((theta0, phi0));
            }
            if st.verbose {
                eprintln!(
                    "    step {a:.2e} of {a_max:.2e}, dual {a_z:.2e}, {verdict:?}, delta_w {:.1e}",
                    newton.as_ref().map_or(0.0, |n| n.delta_w_last)
                );
            }
            // --- take the step
            p.x = xt;
            p.s = s_t;
            p.lam
                .iter_mut()
                .zip(&d.lam)
                .for_each(|(l, dl)| *l += a * dl);
            p.zl.iter_mut()
                .zip(&d.zl)
                .for_each(|(z, dz)| *z += a_z * dz);
            p.zu.iter_mut()
                .zip(&d.zu)
                .for_each(|(z, dz)| *z += a_z * dz);
            p.v.iter_mut().zip(&d.v).for_each(|(z, dz)| *z += a_z * dz);
            self.safeguard(&mut p, mu);
            self.constraints(&p.x, &mut ev, true);
            iter += 1;
        };
        let grad = tr.objective_gradient(&p.x);
        let zb = self.net_bounds(&p, &grad, &ev);
        self.info.iterations = iter;
        self.info.constraint_violation = last_kkt.feas;
        self.info.stationarity = last_kkt.stat;
        self.info.complementarity = last_kkt.compl;
        let (_, worst) = self.sqp.viol_inf(&ev.c);
        if !ev.c.is_empty() {
            self.info.worst_constraint = tr.rows[worst].describe();
            self.info.worst_violation_unit = tr.rows[worst].unit().into();
            let c = ev.c[worst];
            let v = if worst < ne { c.abs() } else { c.max(0.0) };
            self.info.worst_violation_physical = v * tr.row_scale[worst];
        }
        self.info.inertia_tests = newton.as_ref().map_or(0, |nw| nw.factorizations);
        self.info.times.total = t0.elapsed().as_secs_f64();
        SqpOutput {
            stop: Stop::Done(status),
            xs: p.x,
            lam: p.lam,
            zb,
            info: self.info,
        }
    }

    fn constraints(&mut self, x: &[f64], out: &mut ConstraintEval, jac: bool) {
        let te = Instant::now();
        self.tr.constraints(x, jac, out);
        self.info.constraint_evals += 1;
        self.info.jacobian_evals += jac as usize;
        self.info.times.evaluation += te.elapsed().as_secs_f64();
    }

    fn finite_lo(&self, i: usize) -> bool {
        !self.fixed[i] && self.lo[i].is_finite()
    }

    fn finite_hi(&self, i: usize) -> bool {
        !self.fixed[i] && self.hi[i].is_finite()
    }

    /// The start: x pushed inside its bounds, slacks inside theirs, multipliers 1 on
    /// the bounds and from `warm` (or 0) on the rows.
    fn start(
        &mut self,
        mut x: Vec<f64>,
        warm: Option<&(Vec<f64>, Vec<f64>)>,
        ev: &mut ConstraintEval,
    ) -> Point {
        let n = x.len();
        for i in 0..n {
            if self.fixed[i] {
                x[i] = self.lo[i];
                continue;
            }
            let (l, u) = (self.lo[i], self.hi[i]);
            let gap = u - l;
            if l.is_finite() {
                let push = (BOUND_PUSH * l.abs().max(1.0)).min(BOUND_PUSH * gap);
                x[i] = x[i].max(l + push);
            }
            if u.is_finite() {
                let push = (BOUND_PUSH * u.abs().max(1.0)).min(BOUND_PUSH * gap);
                x[i] = x[i].min(u - push);
            }
        }
        self.constraints(&x, ev, false);
        let ne = self.ne;
        let s: Vec<f64> = ev.c[ne..].iter().map(|c| (-c).max(BOUND_PUSH)).collect();
        let (lam, zl, zu) = match warm {
            Some((lam, zb)) => {
                let zl = (0..n)
                    .map(|i| {
                        if self.finite_lo(i) {
                            (-zb[i]).max(1e-2)
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let zu = (0..n)
                    .map(|i| {
                        if self.finite_hi(i) {
                            zb[i].max(1e-2)
                        } else {
                            0.0
                        }
                    })
                    .collect();
                (lam.clone(), zl, zu)
            }
            None => (
                vec![0.0; ev.c.len()],
                (0..n).map(|i| self.finite_lo(i) as u8 as f64).collect(),
                (0..n).map(|i| self.finite_hi(i) as u8 as f64).collect(),
            ),
        };
        let v = match warm {
            Some((lam, _)) => lam[ne..].iter().map(|l| l.max(1e-2)).collect(),
            None => vec![1.0; s.len()],
        };
        Point {
            x,
            s,
            lam,
            zl,
            zu,
            v,
        }
    }

    /// ℓ1 violation of c_E = 0 and c_I + s = 0.
    fn theta(&self, c: &[f64], s: &[f64]) -> f64 {
        let ne = self.ne;
        c[..ne].iter().map(|v| v.abs()).sum::<f64>()
            + c[ne..]
                .iter()
                .zip(s)
                .map(|(c, s)| (c + s).abs())
                .sum::<f64>()
    }

    /// The barrier objective φ_μ.
    fn barrier(&mut self, x: &[f64], s: &[f64], mu: f64) -> f64 {
        self.info.objective_evals += 1;
        let mut phi = self.tr.objective(x).0;
        for (i, &xi) in x.iter().enumerate() {
            if self.finite_lo(i) {
                phi -= mu * (xi - self.lo[i]).ln();
            }
            if self.finite_hi(i) {
                phi -= mu * (self.hi[i] - xi).ln();
            }
        }
        phi - mu * s.iter().map(|v| v.ln()).sum::<f64>()
    }

    /// ∇φ_μ along the step.
    fn barrier_slope(&self, p: &Point, grad: &[f64], d: &Step, mu: f64) -> f64 {
        let mut g = 0.0;
        for i in 0..p.x.len() {
            if self.fixed[i] {
                continue;
            }
            let mut gi = grad[i];
            if self.finite_lo(i) {
                gi -= mu / (p.x[i] - self.lo[i]);
            }
            if self.finite_hi(i) {
                gi += mu / (self.hi[i] - p.x[i]);
            }
            g += gi * d.x[i];
        }
        g - p.s.iter().zip(&d.s).map(|(s, ds)| mu / s * ds).sum::<f64>()
    }

    /// The net bound multipliers z_U − z_L; for a fixed variable, whatever makes its
    /// stationarity hold.
    fn net_bounds(&self, p: &Point, grad: &[f64], ev: &ConstraintEval) -> Vec<f64> {
        let mut zb: Vec<f64> = p.zu.iter().zip(&p.zl).map(|(u, l)| u - l).collect();
        if self.fixed.iter().any(|&f| f) {
            let mut r = grad.to_vec();
            let j = &ev.jac;
            for ((&row, &col), &v) in j.rows.iter().zip(&j.cols).zip(&j.vals) {
                r[col] += p.lam[row] * v;
            }
            for (i, z) in zb.iter_mut().enumerate() {
                if self.fixed[i] {
                    *z = -r[i];
                }
            }
        }
        zb
    }

    /// The barrier problem's optimality error (scaled as the SQP's KKT test).
    fn barrier_error(&self, p: &Point, grad: &[f64], ev: &ConstraintEval, mu: f64) -> f64 {
        let ne = self.ne;
        let mut r = grad.to_vec();
        let j = &ev.jac;
        for ((&row, &col), &v) in j.rows.iter().zip(&j.cols).zip(&j.vals) {
            r[col] += p.lam[row] * v;
        }
        let mut stat: f64 = 0.0;
        let mut compl: f64 = 0.0;
        for i in 0..p.x.len() {
            if self.fixed[i] {
                continue;
            }
            stat = stat.max((r[i] - p.zl[i] + p.zu[i]).abs());
            if self.finite_lo(i) {
                compl = compl.max((p.zl[i] * (p.x[i] - self.lo[i]) - mu).abs());
            }
            if self.finite_hi(i) {
                compl = compl.max((p.zu[i] * (self.hi[i] - p.x[i]) - mu).abs());
            }
        }
        for (k, (&s, &v)) in p.s.iter().zip(&p.v).enumerate() {
            stat = stat.max((p.lam[ne + k] - v).abs());
            compl = compl.max((s * v - mu).abs());
        }
        let feas = ev.c[..ne]
            .iter()
            .map(|c| c.abs())
            .chain(ev.c[ne..].iter().zip(&p.s).map(|(c, s)| (c + s).abs()))
            .fold(0.0f64, f64::max);
        let z_norm: f64 = p
            .lam
            .iter()
            .chain(&p.zl)
            .chain(&p.zu)
            .chain(&p.v)
            .map(|v| v.abs())
            .sum();
        let count = p.lam.len() + p.zl.len() + p.zu.len() + p.v.len();
        let sd = (z_norm / count as f64 / 100.0).max(1.0);
        (stat / sd).max(feas).max(compl / sd)
    }

    /// The Newton step at `p` for barrier parameter `mu`.
    #[allow(clippy::too_many_arguments)]
    fn newton_step(
        &self,
        nw: &mut Newton,
        p: &Point,
        grad: &[f64],
        ev: &ConstraintEval,
        h: &Entries,
        norm: Option<&NormModel>,
        mu: f64,
    ) -> Option<Step> {
        let ne = self.ne;
        let n = p.x.len();
        let m = ev.c.len();
        let mut sigma_x = vec![0.0; n];
        for i in 0..n {
            if self.finite_lo(i) {
                sigma_x[i] += p.zl[i] / (p.x[i] - self.lo[i]);
            }
            if self.finite_hi(i) {
                sigma_x[i] += p.zu[i] / (self.hi[i] - p.x[i]);
            }
        }
        let mut d_rows = vec![0.0; m];
        for k in 0..m - ne {
            d_rows[ne + k] = p.s[k] / p.v[k];
        }
        let diag = Diagonals {
            sigma_x: &sigma_x,
            d_rows: &d_rows,
        };
        if !nw.factor(h, norm, &ev.jac, &self.fixed, &diag, mu) {
            return None;
        }
        // right-hand side
        let mut rhs = vec![0.0; nw.dim()];
        let mut r = grad.to_vec();
        let j = &ev.jac;
        for ((&row, &col), &v) in j.rows.iter().zip(&j.cols).zip(&j.vals) {
            r[col] += p.lam[row] * v;
        }
        for i in 0..n {
            if self.fixed[i] {
                continue;
            }
            let mut ri = r[i];
            if self.finite_lo(i) {
                ri -= mu / (p.x[i] - self.lo[i]);
            }
            if self.finite_hi(i) {
                ri += mu / (self.hi[i] - p.x[i]);
            }
            rhs[i] = -ri;
        }
        for row in 0..m {
            rhs[nw.row_index(row)] = if row < ne {
                -ev.c[row]
            } else {
                let k = row - ne;
                let r_s = p.lam[row] - mu / p.s[k];
                -(ev.c[row] + p.s[k]) + r_s * p.s[k] / p.v[k]
            };
        }
        let sol = nw.solve(&rhs);
        if sol.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let dx = sol[..n].to_vec();
        let dlam: Vec<f64> = (0..m).map(|r| sol[nw.row_index(r)]).collect();
        let mut ds = vec![0.0; m - ne];
        let mut dv = vec![0.0; m - ne];
        for k in 0..m - ne {
            let sig = p.v[k] / p.s[k];
            let r_s = p.lam[ne + k] - mu / p.s[k];
            ds[k] = -(r_s + dlam[ne + k]) / sig;
            dv[k] = mu / p.s[k] - p.v[k] - sig * ds[k];
        }
        let mut dzl = vec![0.0; n];
        let mut dzu = vec![0.0; n];
        for i in 0..n {
            if self.finite_lo(i) {
                let g = p.x[i] - self.lo[i];
                dzl[i] = mu / g - p.zl[i] - p.zl[i] / g * dx[i];
            }
            if self.finite_hi(i) {
                let g = self.hi[i] - p.x[i];
                dzu[i] = mu / g - p.zu[i] + p.zu[i] / g * dx[i];
            }
        }
        Some(Step {
            x: dx,
            s: ds,
            lam: dlam,
            zl: dzl,
            zu: dzu,
            v: dv,
        })
    }

    /// The largest step ≤ 1 keeping x and s a fraction τ inside their bounds.
    fn max_step_primal(&self, p: &Point, d: &Step, tau: f64) -> f64 {
        let mut a: f64 = 1.0;
        for i in 0..p.x.len() {
            if self.finite_lo(i) && d.x[i] < 0.0 {
                a = a.min(-tau * (p.x[i] - self.lo[i]) / d.x[i]);
            }
            if self.finite_hi(i) && d.x[i] > 0.0 {
                a = a.min(tau * (self.hi[i] - p.x[i]) / d.x[i]);
            }
        }
        for (s, ds) in p.s.iter().zip(&d.s) {
            if *ds < 0.0 {
                a = a.min(-tau * s / ds);
            }
        }
        a
    }

    /// The largest step ≤ 1 keeping the bound multipliers a fraction τ inside 0.
    fn max_step_dual(&self, p: &Point, d: &Step, tau: f64) -> f64 {
        let mut a: f64 = 1.0;
        let pairs =
            p.zl.iter()
                .zip(&d.zl)
                .chain(p.zu.iter().zip(&d.zu))
                .chain(p.v.iter().zip(&d.v));
        for (z, dz) in pairs {
            if *dz < 0.0 && *z > 0.0 {
                a = a.min(-tau * z / dz);
            }
        }
        a
    }

    /// Keep each bound multiplier within a factor κ_Σ of μ over its gap.
    fn safeguard(&self, p: &mut Point, mu: f64) {
        let clamp = |z: f64, gap: f64| z.clamp(mu / (KAPPA_SIGMA * gap), KAPPA_SIGMA * mu / gap);
        for i in 0..p.x.len() {
            if self.finite_lo(i) {
                p.zl[i] = clamp(p.zl[i], p.x[i] - self.lo[i]);
            }
            if self.finite_hi(i) {
                p.zu[i] = clamp(p.zu[i], self.hi[i] - p.x[i]);
            }
        }
        for (v, s) in p.v.iter_mut().zip(&p.s) {
            *v = clamp(*v, *s);
        }
    }

    fn failure(&self, kkt: &Kkt) -> Status {
        let tol = self.settings.acceptable_tol;
        if kkt.feas <= tol && kkt.stat <= tol && kkt.compl <= tol {
            Status::Acceptable
        } else {
            Status::LineSearchFailed
        }
    }
}

/// A Newton step of the whole primal–dual iterate.
struct Step {
    x: Vec<f64>,
    s: Vec<f64>,
    lam: Vec<f64>,
    zl: Vec<f64>,
    zu: Vec<f64>,
    v: Vec<f64>,
}
