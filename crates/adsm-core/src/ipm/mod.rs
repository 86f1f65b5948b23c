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

mod iterate;
mod line_search;
mod newton;

use crate::linalg::Entries;
use crate::sqp::{Filter, Kkt, Method, Settings, SolveInfo, Sqp, SqpOutput, Status, Stop};
use crate::transcription::{ConstraintEval, NormModel, Transcription};
use iterate::{Point, Step};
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
                && (self.barrier_error(&p, &grad_l, &ev, mu) <= KAPPA_EPS * mu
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
            let Some(d) = self.newton_step(nw, &p, &grad_l, &ev, &h, lifted.then_some(&norm), mu)
            else {
                self.info.times.subproblem += ts.elapsed().as_secs_f64();
                break Status::NumericalError;
            };
            self.info.qp_iterations += 1;
            self.info.times.subproblem += ts.elapsed().as_secs_f64();
            // --- the line search on the barrier problem, then the step
            let tl = Instant::now();
            let searched = self.line_search(&p, &d, &grad, &ev, &mut filter, mu, &mut trial);
            self.info.times.line_search += tl.elapsed().as_secs_f64();
            let Some(accepted) = searched else {
                break self.failure(&last_kkt);
            };
            if st.verbose {
                eprintln!(
                    "    step {:.2e}, dual {:.2e}, {:?}, delta_w {:.1e}",
                    accepted.a,
                    accepted.a_z,
                    accepted.verdict,
                    newton.as_ref().map_or(0.0, |n| n.delta_w_last)
                );
            }
            self.take_step(&mut p, &d, accepted, mu);
            self.constraints(&p.x, &mut ev, true);
            iter += 1;
        };
        let grad = tr.objective_gradient(&p.x);
        let zb = self.net_bounds(&p, &self.lagrangian_gradient(&p, &grad, &ev));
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

    /// The Newton step at `p` for barrier parameter `mu` (`grad_l`: ∇f + Jᵀλ at `p`).
    #[allow(clippy::too_many_arguments)]
    fn newton_step(
        &self,
        nw: &mut Newton,
        p: &Point,
        grad_l: &[f64],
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
