//! The Newton step of one iteration: the Hessian, the Newton system factored at the
//! iterate, and the step at μ (fixed mode) or at the μ the quality function picks
//! (free mode: two solves with one factorization), with its fraction to the boundary.

use super::barrier_update::{BarrierUpdate, Quality, Rule};
use super::iterate::{Point, Step};
use super::newton::{Diagonals, Newton};
use super::state::{Measures, State};
use super::Ipm;
use crate::linalg::Entries;
use crate::nlp::{ConstraintEval, Filter, NormModel};
use std::time::Instant;

/// Smallest fraction to the boundary (IPOPT's `tau_min`); the fraction is
/// max(τ_min, 1 − μ) in the fixed mode and max(τ_min, 1 − NLP error) in the free one.
const TAU_MIN: f64 = 0.99;

impl Ipm<'_> {
    /// The step at the iterate and its fraction to the boundary τ; `None` where the
    /// Newton system could not be factored or solved. In the free mode the step's μ
    /// becomes the state's (with a new filter).
    pub(super) fn direction(
        &mut self,
        s: &mut State,
        at: &Measures,
        rule: &Rule,
    ) -> Option<(Step, f64)> {
        self.nlp.hessian(&s.p.x, &s.p.lam, &mut s.h, &mut s.norm);
        let ts = Instant::now();
        let (n, m) = (s.p.x.len(), s.ev.c.len());
        let lifted = self.nlp.alpha() > 0.0;
        let nw = s
            .newton
            .get_or_insert_with(|| Newton::new(n, m, &s.h, lifted.then_some(&s.norm), &s.ev.jac));
        let norm_used = lifted.then_some(&s.norm);
        if !self.factor_newton(nw, &s.p, &s.ev, &s.h, norm_used, s.mu) {
            self.nlp.info.times.subproblem += ts.elapsed().as_secs_f64();
            return None;
        }
        let (step, tau) = if rule.fixed {
            let d = self.newton_solve(nw, &s.p, &at.grad_l, &s.ev, s.mu);
            (d, (1.0 - s.mu).max(TAU_MIN))
        } else {
            let tau = (1.0 - rule.error).max(TAU_MIN);
            let free = self.free_step(
                nw,
                &s.bu,
                &s.p,
                &at.grad_l,
                &s.ev,
                &rule.quality,
                rule.avg,
                tau,
            );
            let d = free.map(|(d, mu_free)| {
                s.mu = mu_free;
                s.filter = Filter::new(self.theta(&s.ev.c, &s.p.s));
                d
            });
            (d, tau)
        };
        self.nlp.info.times.subproblem += ts.elapsed().as_secs_f64();
        let d = step?;
        self.nlp.info.qp_iterations += 1;
        Some((d, tau))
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
        let ne = self.nlp.n_eq;
        let n = p.x.len();
        let m = ev.c.len();
        let mut sigma_x = vec![0.0; n];
        for i in 0..n {
            if self.finite_lo(i) {
                sigma_x[i] += p.zl[i] / (p.x[i] - self.nlp.lo[i]);
            }
            if self.finite_hi(i) {
                sigma_x[i] += p.zu[i] / (self.nlp.hi[i] - p.x[i]);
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
        nw.factor(h, norm, &ev.jac, &self.nlp.fixed, &diag, mu)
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
        let ne = self.nlp.n_eq;
        let n = p.x.len();
        let m = ev.c.len();
        // right-hand side
        let mut rhs = vec![0.0; nw.dim()];
        let r = grad_l;
        for i in 0..n {
            if self.nlp.fixed[i] {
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
                let g = p.x[i] - self.nlp.lo[i];
                dzl[i] = mu / g - p.zl[i] - p.zl[i] / g * dx[i];
            }
            if self.finite_hi(i) {
                let g = self.nlp.hi[i] - p.x[i];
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
}
