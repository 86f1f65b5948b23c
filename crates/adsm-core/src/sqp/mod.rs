//! Globalized SQP: the exact-Hessian quadratic model made convex (see
//! [`crate::convexify`]; J_f by its exact quadratic, or by the second-order cone of its
//! linearization in the clipped fallback, which at alpha = 0 gets a secant correction
//! along the last step) and the linearized constraints, solved by the solvers of
//! `crate::qp`; a filter line search (the ℓ1 merit where it rejects) with a
//! second-order correction; elastic mode when the linearization is inconsistent. Stops
//! on a scaled KKT test.
//!
//! One file per step of an iteration: `eval.rs` (the evaluations at the iterate),
//! `termination.rs` (the SQP's stops), `model.rs` (the quadratic model), `step.rs`
//! (the subproblem and taking the step), `line_search.rs` with `acceptance.rs`
//! (filter or merit); `solver.rs` holds the solver's data, `state.rs` what the
//! iterations share. The KKT test, the counted evaluations, the stop tests, the final
//! diagnostics, the filter and the public types are the NLP layer's (`crate::nlp`),
//! shared with the interior point; the types' public path is this module.
//!
//! Why each step is as it is, with the measurements: `docs/solver.md` (Globalization,
//! Convexification); what each step costs: `docs/performance.md`.

mod acceptance;
mod eval;
mod line_search;
mod model;
mod solver;
mod state;
mod step;
mod termination;

pub use crate::nlp::{
    Globalization, IterTrace, Method, PhaseTimes, Predictor, Settings, SettingsBuilder, SolveInfo,
    Status, Trace,
};
pub(crate) use solver::Sqp;

use crate::convexify::Model as HessModel;
use crate::nlp::{ConstraintEval, NlpOutput, Stop};
use state::{Evaluation, Subproblems};

impl Sqp<'_> {
    /// Run from scaled point `xs` with optional scaled multipliers (rows, bounds).
    pub(crate) fn run(mut self, xs: Vec<f64>, warm0: Option<(Vec<f64>, Vec<f64>)>) -> NlpOutput {
        self.nlp.start_clock();
        let mut it = self.start(xs, warm0);
        let mut e = Evaluation::default();
        let mut w = self.workspace(it.xs.len());
        let mut subs = Subproblems::default();
        let mut trial = ConstraintEval::default();
        let mut acc = acceptance::for_globalization(self.settings.globalization);
        let stop = loop {
            // --- evaluate, test for convergence and the limits
            if !self.evaluate(&it.xs, &mut e) {
                break Stop::Done(Status::NumericalError);
            }
            let kkt = self.nlp.kkt(&it.xs, &e.grad_full, &e.ev, &it.lam, &it.zb);
            self.log_iteration(&it, &kkt);
            it.last_kkt = kkt;
            if let Some(stop) = self.check_stop(&it, &kkt) {
                break stop;
            }
            it.iter += 1;
            let qp_iterations0 = self.nlp.info.qp_iterations;
            // --- quadratic model and subproblem
            let qm = self.quadratic_model(&it, &e, &mut w);
            let (dlo, dhi) = self.step_box(&it);
            let kind = self.qp_kind(&qm);
            let data = self.qp_data(&qm, &e, &w, &dlo, &dhi);
            let lift_cols = self.lift_cols(&qm, &w);
            let (mut qp, lin_viol) =
                self.solve_subproblem(&mut it, &mut subs, kind, &data, lift_cols);
            // the exact model's subproblem or step failed: retry this iterate once with
            // the convexified fallback model before giving up
            let retry = qm.model != HessModel::Clipped && !it.retry_clipped;
            if !qp.usable() {
                if retry {
                    it.retry_clipped = true;
                    continue;
                }
                break Stop::Done(Status::NumericalError);
            }
            self.unaugment(&mut qp, &qm, &e.ev.jac);
            step::update_penalty(&mut it.nu, &qp.lam);
            // --- line search
            let sub = subs.slot(kind, false).as_mut().expect("solved above");
            let ls = self.line_search(
                &it, &e, &kkt, &data, &mut qp, lin_viol, sub, &mut trial, &mut *acc,
            );
            if !ls.accepted {
                if retry {
                    it.retry_clipped = true;
                    continue;
                }
                break Stop::Done(self.nlp.failure(&kkt, lin_viol));
            }
            // --- take the step
            it.retry_clipped = false;
            self.nlp.info.trace.push(IterTrace {
                f: ls.f0,
                feasibility: kkt.feas,
                stationarity: kkt.stat,
                penalty: it.nu,
                step: ls.t,
                qp_iterations: self.nlp.info.qp_iterations - qp_iterations0,
            });
            acc.taken((ls.v0, ls.f0));
            if let Some(stop) = self.advance(&mut it, &mut qp, &ls, &e, &qm, lin_viol) {
                break stop;
            }
        };
        self.finish(stop, it, &e, &w)
    }
}
