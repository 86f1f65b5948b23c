//! Evaluations at a point, counted: constraints, objective and its derivatives, the
//! violation measures and the scaled KKT test.

use super::solver::Sqp;
use super::state::{Evaluation, Kkt};
use crate::transcription::ConstraintEval;
use std::time::Instant;

impl Sqp<'_> {
    /// Constraints with their Jacobian, the objective's gradients and J_f's scaled
    /// residuals at `xs`; false where a value is not finite.
    pub(super) fn evaluate(&mut self, xs: &[f64], e: &mut Evaluation) -> bool {
        let te = Instant::now();
        let tr = self.tr;
        let n = xs.len();
        self.constraints(xs, &mut e.ev, true);
        e.grad_w = {
            let mut g = vec![0.0; n];
            tr.work_objective(xs, Some(&mut g));
            g
        };
        e.r_hat = if tr.params.alpha > 0.0 {
            let r = tr.jf_residuals(xs, Some(&mut e.jr));
            e.jr.vals.iter_mut().for_each(|v| *v /= self.jf_ref);
            r.iter().map(|v| v / self.jf_ref).collect()
        } else {
            Vec::new()
        };
        e.grad_full = tr.objective_gradient(xs);
        self.info.objective_evals += 1;
        self.info.times.evaluation += te.elapsed().as_secs_f64();
        !(e.ev.c.iter().any(|v| !v.is_finite()) || e.grad_full.iter().any(|v| !v.is_finite()))
    }

    pub(super) fn viol1(&self, c: &[f64]) -> f64 {
        let ne = self.tr.n_eq;
        c[..ne].iter().map(|v| v.abs()).sum::<f64>()
            + c[ne..].iter().map(|v| v.max(0.0)).sum::<f64>()
    }

    pub(crate) fn viol_inf(&self, c: &[f64]) -> (f64, usize) {
        let ne = self.tr.n_eq;
        let mut worst = (0.0, 0);
        for (i, &v) in c.iter().enumerate() {
            let a = if i < ne { v.abs() } else { v.max(0.0) };
            if a > worst.0 || (i == 0 && a >= worst.0) {
                worst = (a, i);
            }
        }
        worst
    }

    /// Scaled objective f̃ (one evaluation).
    pub(super) fn objective(&mut self, xs: &[f64]) -> f64 {
        self.info.objective_evals += 1;
        self.tr.objective(xs).0
    }

    pub(super) fn constraints(&mut self, xs: &[f64], out: &mut ConstraintEval, jac: bool) {
        if jac {
            self.info.jacobian_evals += 1;
        }
        self.info.constraint_evals += 1;
        self.tr.constraints(xs, jac, out);
    }

    pub(crate) fn kkt(
        &self,
        xs: &[f64],
        grad: &[f64],
        ev: &ConstraintEval,
        lam: &[f64],
        zb: &[f64],
    ) -> Kkt {
        let ne = self.tr.n_eq;
        let mut r = grad.to_vec();
        for ((&row, &col), &v) in ev.jac.rows.iter().zip(&ev.jac.cols).zip(&ev.jac.vals) {
            r[col] += lam[row] * v;
        }
        let mut compl: f64 = 0.0;
        for (i, ri) in r.iter_mut().enumerate() {
            if self.fixed[i] {
                *ri = 0.0;
                continue;
            }
            *ri += zb[i];
            // bound complementarity: z_upper·(hi − x), z_lower·(x − lo)
            if zb[i] > 0.0 && self.hi_s[i].is_finite() {
                compl = compl.max(zb[i] * (self.hi_s[i] - xs[i]));
            } else if zb[i] < 0.0 && self.lo_s[i].is_finite() {
                compl = compl.max(-zb[i] * (xs[i] - self.lo_s[i]));
            }
        }
        for (l, c) in lam[ne..].iter().zip(&ev.c[ne..]) {
            compl = compl.max((l * c).abs());
            // wrong-signed inequality multipliers count as stationarity error
        }
        let lam_norm: f64 =
            lam.iter().map(|v| v.abs()).sum::<f64>() + zb.iter().map(|v| v.abs()).sum::<f64>();
        let s_max = 100.0;
        let sd = ((lam_norm / (lam.len() + zb.len()) as f64) / s_max).max(1.0);
        let stat = r.iter().fold(0.0f64, |a, v| a.max(v.abs())) / sd;
        let dual_infeas = lam[ne..].iter().fold(0.0f64, |a, &v| a.max(-v));
        Kkt {
            feas: self.viol_inf(&ev.c).0,
            stat: stat.max(dual_infeas),
            compl: compl / sd,
        }
    }
}
