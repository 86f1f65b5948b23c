//! The scaled KKT measures both solvers stop on, and the violation measures.

use super::problem::ScaledProblem;
use crate::transcription::ConstraintEval;

/// KKT measures at a point.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Kkt {
    /// Max scaled constraint violation.
    pub feas: f64,
    /// Scaled stationarity (wrong-signed inequality multipliers included).
    pub stat: f64,
    /// Scaled complementarity.
    pub compl: f64,
}

impl Kkt {
    /// The measures before any point is evaluated.
    pub(crate) const UNKNOWN: Kkt = Kkt {
        feas: f64::INFINITY,
        stat: f64::INFINITY,
        compl: f64::INFINITY,
    };

    /// All three measures at most `tol`.
    pub(crate) fn within(&self, tol: f64) -> bool {
        self.feas <= tol && self.stat <= tol && self.compl <= tol
    }

    /// The largest of the three.
    pub(crate) fn error(&self) -> f64 {
        self.feas.max(self.stat).max(self.compl)
    }
}

impl ScaledProblem<'_> {
    /// ℓ1 violation of c_E = 0 and c_I ≤ 0.
    pub(crate) fn viol1(&self, c: &[f64]) -> f64 {
        let ne = self.n_eq;
        c[..ne].iter().map(|v| v.abs()).sum::<f64>()
            + c[ne..].iter().map(|v| v.max(0.0)).sum::<f64>()
    }

    /// The largest violation and its row (the first of equals).
    pub(crate) fn viol_inf(&self, c: &[f64]) -> (f64, usize) {
        let ne = self.n_eq;
        let mut worst = (0.0, 0);
        for (i, &v) in c.iter().enumerate() {
            let a = if i < ne { v.abs() } else { v.max(0.0) };
            if a > worst.0 || (i == 0 && a >= worst.0) {
                worst = (a, i);
            }
        }
        worst
    }

    /// The scaled KKT measures at `xs` with objective gradient `grad`, constraints
    /// and Jacobian `ev`, row multipliers `lam` and net bound multipliers `zb`.
    pub(crate) fn kkt(
        &self,
        xs: &[f64],
        grad: &[f64],
        ev: &ConstraintEval,
        lam: &[f64],
        zb: &[f64],
    ) -> Kkt {
        let ne = self.n_eq;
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
            if zb[i] > 0.0 && self.hi[i].is_finite() {
                compl = compl.max(zb[i] * (self.hi[i] - xs[i]));
            } else if zb[i] < 0.0 && self.lo[i].is_finite() {
                compl = compl.max(-zb[i] * (xs[i] - self.lo[i]));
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
