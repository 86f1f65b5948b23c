//! What the interior point carries from one iteration to the next ([`State`]), and
//! the start: a warm point that already passes the KKT test, the point pushed inside
//! its bounds, a cold start's least-squares row multipliers.

use super::barrier_update::BarrierUpdate;
use super::iterate::Point;
use super::newton::{Diagonals, Newton};
use super::Ipm;
use crate::linalg::Entries;
use crate::nlp::{ConstraintEval, Filter, Kkt, NormModel};

/// The barrier parameter before the first oracle (it sets only the first
/// factorization's δ_c; IPOPT's `mu_init`).
const MU_INIT: f64 = 0.1;
/// The last barrier parameter, relative to the KKT tolerance (both modes' floor); a
/// run converges only there. The barrier biases J by about μ per active bound: with μ = tol/10 the
/// weight sweep's J came out 4e-8 to 7e-8 relative above the SQP's at the same optima.
const MU_MIN_REL: f64 = 1e-3;
/// Least-squares multipliers of the start larger than this are not used (IPOPT's
/// `constr_mult_init_max`).
const LAMBDA_INIT_MAX: f64 = 1e3;

/// The interior point's state: the iterate and what its iterations share.
pub(super) struct State {
    /// The primal–dual iterate.
    pub p: Point,
    /// Constraints and Jacobian at `p`.
    pub ev: ConstraintEval,
    /// The line search's trial constraints.
    pub trial: ConstraintEval,
    /// The barrier parameter μ, and the iteration it was last set at in the fixed mode.
    pub mu: f64,
    pub mu_since: usize,
    /// The rule that chooses μ.
    pub bu: BarrierUpdate,
    /// The line search's filter (a new one with each μ).
    pub filter: Filter,
    /// The Lagrangian Hessian and J_f's model at `p`.
    pub h: Entries,
    pub norm: NormModel,
    /// The Newton system (built at its first use).
    pub newton: Option<Newton>,
    /// Iterations made.
    pub iter: usize,
    /// The lowest KKT error and its iteration (the stall test).
    pub best_error: f64,
    pub best_at: usize,
    /// The KKT measures at `p`.
    pub kkt: Kkt,
    /// The objective f̃ at `p.x`, where the line search evaluated it there.
    pub f: Option<f64>,
}

/// The derivatives at the iterate, evaluated at the start of an iteration.
pub(super) struct Measures {
    /// ∇f.
    pub grad: Vec<f64>,
    /// ∇f + Jᵀλ.
    pub grad_l: Vec<f64>,
}

impl Ipm<'_> {
    /// The KKT measures at a warm start `xs` (constraints into `ev`) where they pass
    /// the KKT test already: then it is the answer, as in the SQP (the barrier's push
    /// off the bounds would only move it away).
    pub(super) fn warm_converged(
        &mut self,
        xs: &[f64],
        warm: Option<&(Vec<f64>, Vec<f64>)>,
        ev: &mut ConstraintEval,
    ) -> Option<Kkt> {
        let (lam, zb) = warm?;
        self.nlp.constraints(xs, true, ev);
        let grad = self.nlp.gradient(xs);
        let kkt = self.nlp.kkt(xs, &grad, ev, lam, zb);
        self.nlp.converged(&kkt).then_some(kkt)
    }

    /// The state at the start from `xs` (see [`Ipm::start`]), its constraints in `ev`;
    /// a cold start's row multipliers by least squares, as IPOPT's.
    pub(super) fn begin(
        &mut self,
        xs: Vec<f64>,
        warm: Option<&(Vec<f64>, Vec<f64>)>,
        mut ev: ConstraintEval,
    ) -> State {
        let (n, m) = (xs.len(), self.nlp.n_rows());
        let mut p = self.start(xs, warm, &mut ev);
        let mut h = Entries::default();
        let mut norm = NormModel::default();
        let mut newton: Option<Newton> = None;
        self.nlp.constraints(&p.x, true, &mut ev);
        if warm.is_none() {
            self.nlp.hessian_uncounted(&p.x, &p.lam, &mut h, &mut norm);
            let lifted = self.nlp.alpha() > 0.0;
            let grad = self.nlp.gradient_uncounted(&p.x);
            let nw = newton
                .get_or_insert_with(|| Newton::new(n, m, &h, lifted.then_some(&norm), &ev.jac));
            let norm_used = lifted.then_some(&norm);
            if let Some(lam) = self.least_squares_multipliers(nw, &p, &grad, &ev, &h, norm_used) {
                p.lam = lam;
            }
        }
        let filter = Filter::new(self.theta(&ev.c, &p.s));
        State {
            p,
            ev,
            trial: ConstraintEval::default(),
            mu: MU_INIT,
            mu_since: 0,
            bu: BarrierUpdate::new(MU_MIN_REL * self.settings.tol),
            filter,
            h,
            norm,
            newton,
            iter: 0,
            best_error: f64::INFINITY,
            best_at: 0,
            kkt: Kkt::UNKNOWN,
            f: None,
        }
    }

    /// The row multipliers minimizing ‖∇f − z_L + z_U + Jᵀλ‖² + ‖λ_I − v‖² at `p`
    /// (IPOPT's start), by the Newton system with the identity for the Hessian; `None`
    /// where it is singular or its largest entry exceeds [`LAMBDA_INIT_MAX`].
    pub(super) fn least_squares_multipliers(
        &self,
        nw: &mut Newton,
        p: &Point,
        grad: &[f64],
        ev: &ConstraintEval,
        h: &Entries,
        norm: Option<&NormModel>,
    ) -> Option<Vec<f64>> {
        let (ne, n, m) = (self.nlp.n_eq, p.x.len(), ev.c.len());
        let fixed = &self.nlp.fixed;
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
        if !nw.factor_as_is(&h0, norm0.as_ref(), &ev.jac, fixed, &diag, 1.0, 1e-8) {
            if self.settings.verbose {
                eprintln!("least-squares multipliers: singular");
            }
            return None;
        }
        let mut rhs = vec![0.0; nw.dim()];
        for i in 0..n {
            if !fixed[i] {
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guess::default_guess;
    use crate::nlp::Settings;
    use crate::params::Params;
    use crate::transcription::Transcription;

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
            ipm.nlp.constraints(&pt.x, true, &mut ev);
            let mut h = Entries::default();
            let mut norm = NormModel::default();
            ipm.nlp.hessian_uncounted(&pt.x, &pt.lam, &mut h, &mut norm);
            let lifted = alpha > 0.0;
            let (n, m, ne) = (pt.x.len(), ev.c.len(), ipm.nlp.n_eq);
            let norm_ref = lifted.then_some(&norm);
            let mut nw = Newton::new(n, m, &h, norm_ref, &ev.jac);
            let grad = ipm.nlp.gradient_uncounted(&pt.x);
            let lam = ipm
                .least_squares_multipliers(&mut nw, &pt, &grad, &ev, &h, norm_ref)
                .expect("regular");
            let mut r: Vec<f64> = (0..n)
                .map(|i| {
                    if ipm.nlp.fixed[i] {
                        0.0
                    } else {
                        grad[i] - pt.zl[i] + pt.zu[i]
                    }
                })
                .collect();
            let j = &ev.jac;
            for ((&row, &col), &v) in j.rows.iter().zip(&j.cols).zip(&j.vals) {
                if !ipm.nlp.fixed[col] {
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
