//! A primal–dual interior point on the NLP itself: IPOPT's algorithm (Wächter &
//! Biegler 2006) in its basic form. Each iteration takes one Newton step on the
//! barrier problem's KKT conditions, so it costs one factorization of a system of
//! ~1550 unknowns (plus the inertia corrections, `newton.rs`), where an SQP iteration
//! solves a whole subproblem of ~10 such factorizations; a filter line search on the
//! constraint violation and the barrier objective (the SQP's [`Filter`]); μ chosen
//! each iteration by IPOPT's adaptive rule (`barrier_update.rs`: a quality function
//! of the step, with Fiacco–McCormick's monotone rule where that makes no progress).
//! A cold start's row multipliers are IPOPT's least-squares estimate.
//!
//! The inequality rows c_I(x) ≤ 0 get slacks s ≥ 0 (c_I + s = 0), eliminated from the
//! Newton system; bounds on x are barrier terms. It stops on the SQP's own scaled KKT
//! test ([`Sqp::kkt`]), so both report the same measures. No restoration phase: where
//! the line search fails the run stops with `LineSearchFailed`.

mod barrier_update;
mod iterate;
mod line_search;
mod newton;

use crate::linalg::Entries;
use crate::sqp::{
    Filter, IterTrace, Kkt, Method, Settings, SolveInfo, Sqp, SqpOutput, Status, Stop,
};
use crate::transcription::{ConstraintEval, NormModel, Transcription};
use barrier_update::{BarrierUpdate, Mode, Quality};
use iterate::{Point, Step};
use newton::{Diagonals, Newton};
use std::time::Instant;

/// The barrier parameter before the first oracle (it sets only the first
/// factorization's δ_c; IPOPT's `mu_init`).
const MU_INIT: f64 = 0.1;
/// The barrier problem counts as solved at error κ_ε·μ (fixed mode).
const KAPPA_EPS: f64 = 10.0;
/// μ ← min(κ_μ·μ, μ^θ_μ) (fixed mode).
const KAPPA_MU: f64 = 0.2;
const THETA_MU: f64 = 1.5;
/// The last barrier parameter, relative to the KKT tolerance (both modes' floor); a
/// run converges only there. The barrier biases J by about μ per active bound: with μ = tol/10 the
/// weight sweep's J came out 4e-8 to 7e-8 relative above the SQP's at the same optima.
const MU_MIN_REL: f64 = 1e-3;
/// In the fixed mode μ is also lowered after this many iterations at one μ, where the
/// constraints hold to [`MU_STALL_FEAS`]: along J_f's flat direction (its norm is linear along the
/// residual) the barrier problem's Newton steps grow like 1/δ_w and it is solved
/// slowly (the 1.25 m/s Fig. 4 case at (10, 20): 496 iterations, 480 of them at
/// μ = 0.1; 50 with this rule; measured with the monotone rule alone, before the
/// adaptive one). Cost-model set then: 1445 iterations without the rule, 1061 after
/// 15 iterations, 897 after 30.
const MU_STALL_ITER: usize = 30;
const MU_STALL_FEAS: f64 = 1e-3;
/// The run stops (and the SQP takes over, `crate::solve`) when its KKT error has not
/// fallen below [`PROGRESS`] times its lowest for this many iterations: at alpha = 1
/// from the default guess the Hessian needs δ_w ≈ 0.01–1 for its inertia, and the
/// stationarity stays at ~330 for 980 iterations.
const STALL_ITER: usize = 100;
const PROGRESS: f64 = 0.99;
/// Least-squares multipliers of the start larger than this are not used (IPOPT's
/// `constr_mult_init_max`).
const LAMBDA_INIT_MAX: f64 = 1e3;
/// Smallest fraction to the boundary (IPOPT's `tau_min`); the fraction is
/// max(τ_min, 1 − μ) in the fixed mode and max(τ_min, 1 − NLP error) in the free one.
const TAU_MIN: f64 = 0.99;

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
        // the scaled bounds and fixed variables the SQP's KKT test uses
        let sqp = Sqp::new(tr, settings);
        let (lo, hi, fixed) = (sqp.lo_s.clone(), sqp.hi_s.clone(), sqp.fixed.clone());
        Ipm {
            tr,
            settings,
            sqp,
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
        if let Some((lam, zb)) = &warm {
            // a warm start that passes the KKT test already is the answer, as in the
            // SQP (the barrier's push off the bounds would only move it away)
            self.constraints(&xs, &mut ev, true);
            let grad = tr.objective_gradient(&xs);
            self.info.objective_evals += 1;
            let kkt = self.sqp.kkt(&xs, &grad, &ev, lam, zb);
            if kkt.feas <= st.tol && kkt.stat <= st.tol && kkt.compl <= st.tol {
                let (lam, zb) = (lam.clone(), zb.clone());
                return self.finish(Status::Converged, xs, lam, zb, &kkt, &ev, 0, 0, t0);
            }
        }
        let mut p = self.start(xs, warm.as_ref(), &mut ev);
        let mut mu = MU_INIT;
        let mu_min = MU_MIN_REL * st.tol;
        let mut bu = BarrierUpdate::new(mu_min);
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
        if warm.is_none() {
            // the row multipliers of a cold start by least squares, as IPOPT's
            tr.lagrangian_hessian(&p.x, &p.lam, false, &mut h);
            let lifted = tr.params.alpha > 0.0;
            if lifted {
                tr.jf_norm_model(&p.x, &mut norm);
            }
            let grad = tr.objective_gradient(&p.x);
            let nw = newton
                .get_or_insert_with(|| Newton::new(n, m, &h, lifted.then_some(&norm), &ev.jac));
            let norm_used = lifted.then_some(&norm);
            if let Some(lam) = self.least_squares_multipliers(nw, &p, &grad, &ev, &h, norm_used) {
                p.lam = lam;
            }
        }
        filter = Filter::new(self.theta(&ev.c, &p.s));
        let status = loop {
            // --- evaluate and test for convergence
            grad = tr.objective_gradient(&p.x);
            self.info.objective_evals += 1;
            let grad_l = self.lagrangian_gradient(&p, &grad, &ev);
            let zb = self.net_bounds(&p, &grad_l);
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
                    self.barrier_error(&p, &grad_l, &ev, mu),
                    p.lam[ne..].iter().fold(0.0f64, |a, &v| a.min(v)),
                );
            }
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
            // --- the barrier parameter's rule: free (adaptive) or fixed
            let f = tr.objective(&p.x).0;
            let error = self.barrier_error(&p, &grad_l, &ev, 0.0);
            let avg = self.avg_compl(&p);
            let quality = Quality::new(&self, &p, &grad_l, &ev);
            let pd = quality.pd_error(&self, &p);
            if let Some(m) = bu.update_mode(f, self.theta(&ev.c, &p.s), error, avg, pd) {
                (mu, mu_since) = (m, iter);
                filter = Filter::new(self.theta(&ev.c, &p.s));
            }
            let fixed_mode = bu.mode == Mode::Fixed;
            // --- in the fixed mode, lower μ while the barrier problem is solved
            while fixed_mode
                && mu > mu_min
                && (self.barrier_error(&p, &grad_l, &ev, mu) <= KAPPA_EPS * mu
                    || (iter - mu_since >= MU_STALL_ITER && kkt.feas < MU_STALL_FEAS))
            {
                mu = mu_min.max((KAPPA_MU * mu).min(mu.powf(THETA_MU)));
                filter = Filter::new(self.theta(&ev.c, &p.s));
                mu_since = iter;
            }
            // --- the Newton system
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
            let norm_used = lifted.then_some(&norm);
            if !self.factor_newton(nw, &p, &ev, &h, norm_used, mu) {
                self.info.times.subproblem += ts.elapsed().as_secs_f64();
                break Status::NumericalError;
            }
            // --- the step: at μ (fixed mode), or at the μ the quality function picks
            // with τ from the NLP error (free mode)
            let (step, tau) = if fixed_mode {
                let d = self.newton_solve(nw, &p, &grad_l, &ev, mu);
                (d, (1.0 - mu).max(TAU_MIN))
            } else {
                let tau = (1.0 - error).max(TAU_MIN);
                let free = self.free_step(nw, &bu, &p, &grad_l, &ev, &quality, avg, tau);
                let d = free.map(|(d, mu_free)| {
                    mu = mu_free;
                    filter = Filter::new(self.theta(&ev.c, &p.s));
                    d
                });
                (d, tau)
            };
            self.info.times.subproblem += ts.elapsed().as_secs_f64();
            let Some(d) = step else {
                break Status::NumericalError;
            };
            self.info.qp_iterations += 1;
            // --- the line search on the barrier problem, then the step
            let tl = Instant::now();
            let searched = self.line_search(&p, &d, &grad, &ev, &mut filter, mu, tau, &mut trial);
            self.info.times.line_search += tl.elapsed().as_secs_f64();
            let Some(accepted) = searched else {
                break self.failure(&last_kkt);
            };
            if st.verbose {
                eprintln!(
                    "    step {:.2e} of {:.2e}, dual {:.2e}, {:?}, delta_w {:.1e}, mu {:.1e} {}",
                    accepted.a,
                    accepted.a_max,
                    accepted.a_z,
                    accepted.verdict,
                    newton.as_ref().map_or(0.0, |n| n.delta_w_last),
                    mu,
                    if fixed_mode { "fixed" } else { "free" }
                );
            }
            self.info.trace.push(IterTrace {
                f,
                feasibility: kkt.feas,
                stationarity: kkt.stat,
                penalty: mu,
                step: accepted.a,
                qp_iterations: 1,
            });
            self.take_step(&mut p, &d, accepted, mu);
            self.constraints(&p.x, &mut ev, true);
            iter += 1;
        };
        let grad = tr.objective_gradient(&p.x);
        let zb = self.net_bounds(&p, &self.lagrangian_gradient(&p, &grad, &ev));
        let factorizations = newton.as_ref().map_or(0, |nw| nw.factorizations);
        self.finish(
            status,
            p.x,
            p.lam,
            zb,
            &last_kkt,
            &ev,
            iter,
            factorizations,
            t0,
        )
    }

    /// The run's output at `xs` with multipliers `lam` and `zb` (net bounds): its
    /// measures from `kkt` and the constraints `ev` there.
    #[allow(clippy::too_many_arguments)]
    fn finish(
        mut self,
        status: Status,
        xs: Vec<f64>,
        lam: Vec<f64>,
        zb: Vec<f64>,
        kkt: &Kkt,
        ev: &ConstraintEval,
        iterations: usize,
        factorizations: usize,
        t0: Instant,
    ) -> SqpOutput {
        let tr = self.tr;
        self.info.iterations = iterations;
        self.info.constraint_violation = kkt.feas;
        self.info.stationarity = kkt.stat;
        self.info.complementarity = kkt.compl;
        let (_, worst) = self.sqp.viol_inf(&ev.c);
        if !ev.c.is_empty() {
            self.info.worst_constraint = tr.rows[worst].describe();
            self.info.worst_violation_unit = tr.rows[worst].unit().into();
            let c = ev.c[worst];
            let v = if worst < self.ne { c.abs() } else { c.max(0.0) };
            self.info.worst_violation_physical = v * tr.row_scale[worst];
        }
        self.info.inertia_tests = factorizations;
        self.info.times.total = t0.elapsed().as_secs_f64();
        SqpOutput {
            stop: Stop::Done(status),
            xs,
            lam,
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

    /// The row multipliers minimizing ‖∇f − z_L + z_U + Jᵀλ‖² + ‖λ_I − v‖² at `p`
    /// (IPOPT's start), by the Newton system with the identity for the Hessian; `None`
    /// where it is singular or its largest entry exceeds [`LAMBDA_INIT_MAX`].
    #[allow(clippy::too_many_arguments)]
    fn least_squares_multipliers(
        &self,
        nw: &mut Newton,
        p: &Point,
        grad: &[f64],
        ev: &ConstraintEval,
        h: &Entries,
        norm: Option<&NormModel>,
    ) -> Option<Vec<f64>> {
        let (ne, n, m) = (self.ne, p.x.len(), ev.c.len());
        let mut h0 = h.clone();
        h0.vals.iter_mut().for_each(|v| *v = 0.0);
        let norm0 = norm.map(|nm| {
            let mut nm = nm.clone();
            // no curvature, and the lift decoupled from x
            nm.curvature.vals.iter_mut().for_each(|v| *v = 0.0);
            nm.lift_row.iter_mut().for_each(|v| *v = 0.0);
            nm
        });
        let sigma_x = vec![0.0; n];
        let d_rows: Vec<f64> = (0..m).map(|r| (r >= ne) as u8 as f64).collect();
        let diag = Diagonals {
            sigma_x: &sigma_x,
            d_rows: &d_rows,
        };
        if !nw.factor_as_is(&h0, norm0.as_ref(), &ev.jac, &self.fixed, &diag, 1.0, 1e-8) {
            if self.settings.verbose {
                eprintln!("least-squares multipliers: singular");
            }
            return None;
        }
        let mut rhs = vec![0.0; nw.dim()];
        for i in 0..n {
            if !self.fixed[i] {
                rhs[i] = -(grad[i] - p.zl[i] + p.zu[i]);
            }
        }
        for k in 0..m - ne {
            rhs[nw.row_index(ne + k)] = -p.v[k];
        }
        let sol = nw.solve(&rhs);
        let lam: Vec<f64> = (0..m).map(|r| sol[nw.row_index(r)]).collect();
        let max = lam.iter().fold(0.0f64, |a, l| a.max(l.abs()));
        if self.settings.verbose {
            eprintln!("least-squares multipliers: largest {max:.3e}");
        }
        (max.is_finite() && max <= LAMBDA_INIT_MAX).then_some(lam)
    }

    /// The free mode's step and μ: the affine-scaling step and the step at μ = `avg`
    /// (two solves with the factors of [`Ipm::factor_newton`]), combined as the
    /// quality function picks.
    #[allow(clippy::too_many_arguments)]
    fn free_step(
        &self,
        nw: &mut Newton,
        bu: &BarrierUpdate,
        p: &Point,
        grad_l: &[f64],
        ev: &ConstraintEval,
        quality: &Quality,
        avg: f64,
        tau: f64,
    ) -> Option<(Step, f64)> {
        let aff = self.newton_solve(nw, p, grad_l, ev, 0.0)?;
        let at_avg = self.newton_solve(nw, p, grad_l, ev, avg)?;
        // the step's change per unit σ (μ = σ·avg)
        let cen = at_avg.plus(-1.0, &aff);
        let (sigma, mu) = bu.oracle(self, p, quality, &aff, &cen, avg, tau);
        Some((aff.plus(sigma, &cen), mu))
    }

    /// Factor the Newton system at `p` (`mu` sets the δ_c of a zero pivot).
    fn factor_newton(
        &self,
        nw: &mut Newton,
        p: &Point,
        ev: &ConstraintEval,
        h: &Entries,
        norm: Option<&NormModel>,
        mu: f64,
    ) -> bool {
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
        nw.factor(h, norm, &ev.jac, &self.fixed, &diag, mu)
    }

    /// The Newton step at `p` for barrier parameter `mu`, with the factors of
    /// [`Ipm::factor_newton`] (`grad_l`: ∇f + Jᵀλ at `p`). It is affine in `mu`.
    fn newton_solve(
        &self,
        nw: &mut Newton,
        p: &Point,
        grad_l: &[f64],
        ev: &ConstraintEval,
        mu: f64,
    ) -> Option<Step> {
        let ne = self.ne;
        let n = p.x.len();
        let m = ev.c.len();
        // right-hand side
        let mut rhs = vec![0.0; nw.dim()];
        let r = grad_l;
        for i in 0..n {
            if self.fixed[i] {
                continue;
            }
            rhs[i] = -self.with_barrier(&p.x, i, r[i], mu);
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

    fn failure(&self, kkt: &Kkt) -> Status {
        let tol = self.settings.acceptable_tol;
        if kkt.feas <= tol && kkt.stat <= tol && kkt.compl <= tol {
            Status::Acceptable
        } else {
            Status::LineSearchFailed
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guess::default_guess;
    use crate::params::Params;

    /// The start's least-squares multipliers satisfy their normal equations
    /// J·(g + Jᵀλ) + E_I·(λ_I − v) = 0 (g = ∇f − z_L + z_U), so no λ gives a smaller
    /// dual infeasibility; with and without J_f's lift.
    #[test]
    fn the_least_squares_multipliers_solve_their_normal_equations() {
        for alpha in [2.2e-4, 0.0] {
            let p = Params::builder()
                .speed(1.25)
                .k(5e4)
                .c(2e4)
                .alpha(alpha)
                .mesh(4, 8)
                .build()
                .unwrap();
            let tr = Transcription::new(&p);
            let st = Settings::default();
            let mut ipm = Ipm::new(&tr, &st);
            let mut ev = ConstraintEval::default();
            let xs = tr.scale(&default_guess(&tr));
            let pt = ipm.start(xs, None, &mut ev);
            tr.constraints(&pt.x, true, &mut ev);
            let mut h = Entries::default();
            tr.lagrangian_hessian(&pt.x, &pt.lam, false, &mut h);
            let mut norm = NormModel::default();
            let lifted = alpha > 0.0;
            if lifted {
                tr.jf_norm_model(&pt.x, &mut norm);
            }
            let (n, m, ne) = (pt.x.len(), ev.c.len(), ipm.ne);
            let norm_ref = lifted.then_some(&norm);
            let mut nw = Newton::new(n, m, &h, norm_ref, &ev.jac);
            let grad = tr.objective_gradient(&pt.x);
            let lam = ipm
                .least_squares_multipliers(&mut nw, &pt, &grad, &ev, &h, norm_ref)
                .expect("regular");
            let mut r: Vec<f64> = (0..n)
                .map(|i| {
                    if ipm.fixed[i] {
                        0.0
                    } else {
                        grad[i] - pt.zl[i] + pt.zu[i]
                    }
                })
                .collect();
            let j = &ev.jac;
            for ((&row, &col), &v) in j.rows.iter().zip(&j.cols).zip(&j.vals) {
                if !ipm.fixed[col] {
                    r[col] += lam[row] * v;
                }
            }
            let mut normal = vec![0.0; m];
            for ((&row, &col), &v) in j.rows.iter().zip(&j.cols).zip(&j.vals) {
                normal[row] += v * r[col];
            }
            for k in 0..m - ne {
                normal[ne + k] += lam[ne + k] - pt.v[k];
            }
            let scale = r.iter().fold(1.0f64, |a, v| a.max(v.abs()));
            let worst = normal.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            assert!(
                worst <= 1e-6 * scale,
                "alpha {alpha}: {worst:e} (scale {scale:e})"
            );
        }
    }
}
