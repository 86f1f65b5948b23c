//! Globalized SQP: the exact-Hessian quadratic model made convex (see
//! [`crate::convexify`]; J_f by its exact quadratic, or by the second-order cone of its
//! linearization in the clipped fallback, which at alpha = 0 gets a secant correction
//! along the last step) and the linearized constraints, solved by the solvers of
//! [`crate::qp`]; a filter line search (the ℓ1 merit where it rejects) with a
//! second-order correction; elastic mode when the linearization is inconsistent. Stops
//! on a scaled KKT test.
//!
//! One file per step of an iteration: `eval.rs` (evaluations and the KKT test),
//! `termination.rs` (stops and final diagnostics), `model.rs` (the quadratic model),
//! `step.rs` (the subproblem and taking the step), `line_search.rs` with
//! `acceptance.rs` (filter or merit) and `filter.rs`; `state.rs` holds what the
//! iterations share, `settings.rs` and `info.rs` the public types.

mod acceptance;
mod eval;
mod filter;
mod info;
mod line_search;
mod model;
mod settings;
mod state;
mod step;
mod termination;

pub use info::{IterTrace, PhaseTimes, SolveInfo, Status};
pub(crate) use info::{SqpOutput, Stop};
pub use settings::{Globalization, Settings, SettingsBuilder};

use crate::convexify::Model as HessModel;
use crate::qp::{default_chain, SolverChain};
use crate::transcription::{ConstraintEval, Transcription, JF_EPS};
use state::{Evaluation, Subproblems};
use std::time::Instant;

/// Factor by which the box shrinks after a cut step (the cut step itself is taken).
const RADIUS_CUT: f64 = 0.5;

/// Relative predicted merit decrease below which a feasible full step is taken even
/// if the merit function, at rounding level, does not decrease.
const NOISE_PRED: f64 = 1e-10;

/// Smallest step box (scaled units).
const MIN_RADIUS: f64 = 1e-6;

/// Successive tiny steps (< 1e-6) from active-set subproblems after which the rest of
/// a solve uses Clarabel alone (see the SQP loop).
const ACTIVE_SET_STALLS: usize = 3;

/// A run that may stop for a rescale does so when the double-support controls' scale
/// ratio of the current T_DS ([`Transcription::ds_control_ratio`]) differs from the
/// factor in use by more than this factor.
const RESCALE_RATIO: f64 = 2.0;

/// Iterations a run makes before it may stop for a rescale (the first iterations of
/// a cold solve move T_DS widely).
const RESCALE_MIN_ITER: usize = 10;

/// Scaled distance at which a bound or inequality counts as active.
const BOUND_ACTIVE: f64 = 1e-7;

/// The SQP solver bound to one transcription.
pub(crate) struct Sqp<'a> {
    tr: &'a Transcription,
    settings: &'a Settings,
    fixed: Vec<bool>,
    lo_s: Vec<f64>,
    hi_s: Vec<f64>,
    /// J_f residual scale (N/s^1.5): r̂ = r / jf_ref.
    jf_ref: f64,
    /// Objective weight of the cone's τ (scaled).
    cone_w: f64,
    /// √ε of J_f in the scale of r̂.
    sqrt_eps: f64,
    info: SolveInfo,
    stop_for_rescale: bool,
    /// Builds each subproblem structure's solvers.
    qp_chain: SolverChain,
}

impl<'a> Sqp<'a> {
    /// Prepare for `tr`.
    pub(crate) fn new(tr: &'a Transcription, settings: &'a Settings) -> Sqp<'a> {
        let lo_s: Vec<f64> = tr
            .lo
            .iter()
            .zip(&tr.var_scale)
            .map(|(l, s)| l / s)
            .collect();
        let hi_s: Vec<f64> = tr
            .hi
            .iter()
            .zip(&tr.var_scale)
            .map(|(h, s)| h / s)
            .collect();
        let fixed = lo_s.iter().zip(&hi_s).map(|(l, h)| l == h).collect();
        let p = &tr.params;
        let jf_ref = p.weight() / tr.step_time.powf(1.5);
        Sqp {
            tr,
            settings,
            fixed,
            lo_s,
            hi_s,
            jf_ref,
            cone_w: p.alpha * jf_ref / tr.scales.obj,
            sqrt_eps: JF_EPS.sqrt() / jf_ref,
            info: SolveInfo::default(),
            stop_for_rescale: false,
            qp_chain: default_chain,
        }
    }

    /// Let the run stop ([`Stop::Rescale`]) once T_DS has moved so far that the
    /// double-support controls' scale of [`Transcription::ds_control_factor_for`]
    /// differs from the one in use by more than 2×, after at least 10 iterations.
    pub(crate) fn stop_for_rescale(mut self, yes: bool) -> Self {
        self.stop_for_rescale = yes;
        self
    }

    /// Solve the subproblems with the solvers `chain` builds (default:
    /// [`crate::qp::default_chain`]).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) fn with_qp_chain(mut self, chain: SolverChain) -> Self {
        self.qp_chain = chain;
        self
    }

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
                break Stop::NumericalError;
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
                break Stop::NumericalError;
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
