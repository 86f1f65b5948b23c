//! Globalized SQP: the exact-Hessian quadratic model made convex (see
//! [`crate::convexify`]; J_f by its exact quadratic, or by the second-order cone of its
//! linearization in the clipped fallback, which at alpha = 0 gets a secant correction
//! along the last step) and the linearized constraints, solved by the solvers of
//! `crate::qp`; a filter line search (the ℓ1 merit where it rejects) with a
//! second-order correction; elastic mode when the linearization is inconsistent. Stops
//! on a scaled KKT test.
//!
//! One file per step of an iteration: `eval.rs` (evaluations and the KKT test),
//! `termination.rs` (stops and final diagnostics), `model.rs` (the quadratic model),
//! `step.rs` (the subproblem and taking the step), `line_search.rs` with
//! `acceptance.rs` (filter or merit) and `filter.rs`; `solver.rs` holds the solver's
//! data, `state.rs` what the iterations share, `settings.rs` and `info.rs` the public types.
//!
//! Why each step is as it is, with the measurements: `docs/solver.md` (Globalization,
//! Convexification); what each step costs: `docs/performance.md`.

mod acceptance;
mod eval;
mod filter;
mod info;
mod line_search;
mod model;
mod settings;
mod solver;
mod state;
mod step;
mod termination;

pub(crate) use filter::{Filter, Verdict};
pub use info::{IterTrace, PhaseTimes, SolveInfo, Status, Trace};
pub(crate) use info::{SqpOutput, Stop};
pub use settings::{Globalization, Method, Settings, SettingsBuilder};
pub(crate) use solver::Sqp;
pub(crate) use state::Kkt;

use crate::convexify::Model as HessModel;
use crate::transcription::ConstraintEval;
use state::{Evaluation, Subproblems};
use std::time::Instant;

impl Sqp<'_> {
    /// Run from scaled point `xs` with optional scaled multipliers (rows, bounds).
    pub(crate) fn run(mut self, xs: Vec<f64>, warm0: Option<(Vec<f64>, Vec<f64>)>) -> SqpOutput {
        let t0 = Instant::now();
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
            let kkt = self.kkt(&it.xs, &e.grad_full, &e.ev, &it.lam, &it.zb);
            self.log_iteration(&it, &kkt);
            it.last_kkt = kkt;
            if let Some(stop) = self.check_stop(&it, &kkt, t0) {
                break stop;
            }
            it.iter += 1;
            let qp_iterations0 = self.info.qp_iterations;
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
                break self.failure_stop(&kkt, lin_viol);
            }
            // --- take the step
            it.retry_clipped = false;
            self.info.trace.push(IterTrace {
                f: ls.f0,
                feasibility: kkt.feas,
                stationarity: kkt.stat,
                penalty: it.nu,
                step: ls.t,
                qp_iterations: self.info.qp_iterations - qp_iterations0,
            });
            acc.taken((ls.v0, ls.f0));
            if let Some(stop) = self.advance(&mut it, &mut qp, &ls, &e, &qm, lin_viol) {
                break stop;
            }
        };
        self.finish(stop, it, &e, &w, t0)
    }
}
