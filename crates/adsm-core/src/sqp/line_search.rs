//! The backtracking line search on φ = f̃ + ν·‖c̃‖₁ with the acceptance rule of
//! [`super::acceptance`] and one second-order correction (Maratos) at the full step.

use super::acceptance::Acceptance;
use super::solver::Sqp;
use super::state::{note_qp, Evaluation, Iterate};
use crate::nlp::{ConstraintEval, Kkt};
use crate::qp::{QpData, QpResult, Subproblem};
use std::time::Instant;

/// Relative predicted merit decrease below which a feasible full step is taken even
/// if the merit function, at rounding level, does not decrease.
const NOISE_PRED: f64 = 1e-10;

/// The outcome of a line search.
pub(super) struct Trial {
    /// A trial point was accepted.
    pub accepted: bool,
    /// Its step length.
    pub t: f64,
    /// The trial point (scaled).
    pub xt: Vec<f64>,
    /// The subproblem's step d.
    pub d: Vec<f64>,
    /// f̃ at the start point.
    pub f0: f64,
    /// ‖c̃‖₁ at the start point.
    pub v0: f64,
}

/// The merit function's values at the start of a line search.
struct Start {
    v0: f64,
    f0: f64,
    phi0: f64,
    /// Model decrease of f̃ along d (directional derivative).
    model_df: f64,
    /// Predicted decrease of φ.
    pred: f64,
    nu: f64,
}

impl Sqp<'_> {
    /// The merit function and the model's predicted decrease at the iterate.
    fn merit_start(
        &mut self,
        it: &Iterate,
        e: &Evaluation,
        qp: &QpResult,
        cone: bool,
        lin_viol: f64,
    ) -> Start {
        let nu = it.nu;
        let v0 = self.nlp.viol1(&e.ev.c);
        let f0 = self.nlp.objective(&it.xs);
        let phi0 = f0 + nu * v0;
        let jf = self.jf;
        let jf0_model = if cone {
            jf.cone_w
                * (e.r_hat.iter().map(|v| v * v).sum::<f64>() + jf.sqrt_eps * jf.sqrt_eps).sqrt()
        } else {
            0.0
        };
        let model_df = if cone {
            let gd: f64 = e.grad_w.iter().zip(&qp.d).map(|(a, b)| a * b).sum();
            gd + jf.cone_w * qp.tau - jf0_model
        } else {
            e.grad_full.iter().zip(&qp.d).map(|(a, b)| a * b).sum()
        };
        let pred = -model_df + nu * (v0 - lin_viol);
        Start {
            v0,
            f0,
            phi0,
            model_df,
            pred,
            nu,
        }
    }

    /// Backtrack along the step of `qp` from the iterate; `sub` is the plain
    /// subproblem that produced it (the second-order correction re-solves it).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn line_search(
        &mut self,
        it: &Iterate,
        e: &Evaluation,
        kkt: &Kkt,
        data: &QpData,
        qp: &mut QpResult,
        lin_viol: f64,
        sub: &mut Subproblem,
        trial: &mut ConstraintEval,
        acc: &mut dyn Acceptance,
    ) -> Trial {
        let st = self.settings;
        let tl = Instant::now();
        let n = it.xs.len();
        let s0 = self.merit_start(it, e, qp, data.cone.is_some(), lin_viol);
        let (v0, f0, phi0, pred) = (s0.v0, s0.f0, s0.phi0, s0.pred);
        acc.begin(v0);
        let d = qp.d.clone();
        let mut t = 1.0;
        let mut accepted = false;
        let mut xt = vec![0.0; n];
        let mut soc_tried = false;
        for _ in 0..40 {
            for i in 0..n {
                xt[i] = (it.xs[i] + t * d[i]).clamp(self.nlp.lo[i], self.nlp.hi[i]);
            }
            self.nlp.constraints(&xt, false, trial);
            let (ft, vt) = (self.nlp.objective(&xt), self.nlp.viol1(&trial.c));
            let phit = ft + s0.nu * vt;
            if acc.judge((v0, f0), s0.model_df, t, (vt, ft)) {
                accepted = true;
                break;
            }
            // (a step whose predicted decrease is at rounding level is taken as is)
            let noise = 1e-12 * phi0.abs().max(1.0);
            // Near a solution the predicted decrease sinks below what the merit
            // function resolves: a full step then counts as accepted when it keeps
            // the iterate feasible to the tolerance (the KKT test decides).
            let resolved_out = t == 1.0
                && pred <= NOISE_PRED * phi0.abs().max(1.0)
                && self.nlp.viol_inf(&trial.c).0 <= st.tol.max(kkt.feas);
            if phit.is_finite()
                && (phit <= phi0 - st.armijo * t * pred.max(0.0)
                    || (pred <= noise && phit <= phi0 + noise)
                    || resolved_out)
            {
                accepted = true;
                break;
            }
            if t == 1.0 && !soc_tried && lin_viol == 0.0 {
                soc_tried = true;
                self.nlp.info.soc_tried += 1;
                let soc = self.second_order_correction(it, e, data, qp, &d, sub, trial, &mut xt);
                if soc.is_some_and(|q2| self.soc_accepted(&s0, trial, &xt, qp, q2, acc)) {
                    accepted = true;
                    self.nlp.info.soc_accepted += 1;
                    break;
                }
            }
            t *= 0.5;
            if t < 1e-12 {
                break;
            }
        }
        self.nlp.info.times.line_search += tl.elapsed().as_secs_f64();
        Trial {
            accepted,
            t,
            xt,
            d,
            f0,
            v0,
        }
    }

    /// Second-order correction (Maratos): shift the constraints by their curvature
    /// along d and re-solve once; the corrected full step is written into `xt` and
    /// its constraints into `trial`. None where the re-solve failed.
    #[allow(clippy::too_many_arguments)]
    fn second_order_correction(
        &mut self,
        it: &Iterate,
        e: &Evaluation,
        data: &QpData,
        qp: &QpResult,
        d: &[f64],
        sub: &mut Subproblem,
        trial: &mut ConstraintEval,
        xt: &mut [f64],
    ) -> Option<QpResult> {
        let (n, m) = (it.xs.len(), self.nlp.n_rows());
        let jac = &e.ev.jac;
        // c(x + d) − J d: the corrected step d' solves J d' = −c(x+d) + J d.
        let mut c_soc = trial.c.clone();
        let mut jd = vec![0.0; m];
        for ((&row, &col), &v) in jac.rows.iter().zip(&jac.cols).zip(&jac.vals) {
            jd[row] += v * d[col];
        }
        for i in 0..m {
            c_soc[i] -= jd[i];
        }
        let data2 = QpData { c: &c_soc, ..*data };
        let tq2 = Instant::now();
        let guess = qp
            .active
            .as_ref()
            .or(it.active.as_ref())
            .filter(|_| self.try_active(it));
        let q2 = sub.solve(&data2, 0.0, guess);
        note_qp(&mut self.nlp.info, &q2);
        self.nlp.info.times.subproblem += tq2.elapsed().as_secs_f64();
        if !q2.usable() {
            return None;
        }
        for (i, v) in xt.iter_mut().enumerate().take(n) {
            *v = (it.xs[i] + q2.d[i]).clamp(self.nlp.lo[i], self.nlp.hi[i]);
        }
        self.nlp.constraints(xt, false, trial);
        Some(q2)
    }

    /// Whether the corrected point `xt` is accepted (by the rule, or by Armijo on φ
    /// for the full step); then its multipliers and active set replace `qp`'s.
    fn soc_accepted(
        &mut self,
        s0: &Start,
        trial: &ConstraintEval,
        xt: &[f64],
        qp: &mut QpResult,
        q2: QpResult,
        acc: &mut dyn Acceptance,
    ) -> bool {
        let (ft, vt) = (self.nlp.objective(xt), self.nlp.viol1(&trial.c));
        let phit = ft + s0.nu * vt;
        let ok = acc.judge((s0.v0, s0.f0), s0.model_df, 1.0, (vt, ft))
            || (phit.is_finite() && phit <= s0.phi0 - self.settings.armijo * s0.pred.max(0.0));
        if ok {
            qp.lam = q2.lam;
            qp.z_bound = q2.z_bound;
            qp.active = q2.active;
        }
        ok
    }
}
