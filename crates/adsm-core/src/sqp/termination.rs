//! When a run stops: the KKT test, the limits, the rescale test, the verdict of a
//! failed line search, and the final diagnostics.

use super::info::{SqpOutput, Status, Stop};
use super::solver::Sqp;
use super::state::{Evaluation, Iterate, Kkt, Workspace};
use std::time::Instant;

/// A run that may stop for a rescale does so when the double-support controls' scale
/// ratio of the current T_DS ([`Transcription::ds_control_ratio`]) differs from the
/// factor in use by more than this factor.
const RESCALE_RATIO: f64 = 2.0;
/// Iterations a run makes before it may stop for a rescale (the first iterations of
/// a cold solve move T_DS widely).
const RESCALE_MIN_ITER: usize = 10;

impl Sqp<'_> {
    /// Print the iteration's line (verbose).
    pub(super) fn log_iteration(&self, it: &Iterate, kkt: &Kkt) {
        if self.settings.verbose {
            eprintln!(
                "iter {:3}  f {:.8e}  feas {:.2e}  stat {:.2e}  compl {:.2e}  nu {:.1e}",
                it.iter,
                self.tr.objective(&it.xs).0,
                kkt.feas,
                kkt.stat,
                kkt.compl,
                it.nu
            );
        }
    }

    /// The stop at the evaluated iterate, if any: converged, a limit, or T_DS so far
    /// from the one the double-support controls' scale was set for that the caller
    /// should rescale.
    pub(super) fn check_stop(&self, it: &Iterate, kkt: &Kkt, t0: Instant) -> Option<Stop> {
        let st = self.settings;
        let tr = self.tr;
        if (it.iter > 0 || it.warm)
            && kkt.feas <= st.tol
            && kkt.stat <= st.tol
            && kkt.compl <= st.tol
        {
            return Some(Stop::Done(Status::Converged));
        }
        if it.iter >= st.max_iter {
            return Some(Stop::Done(Status::MaxIterations));
        }
        if t0.elapsed().as_secs_f64() > st.max_time {
            return Some(Stop::Done(Status::MaxTime));
        }
        if self.stop_for_rescale && it.iter >= RESCALE_MIN_ITER {
            let l = &tr.layout;
            let r = tr.ds_control_ratio(it.xs[l.tds] * tr.var_scale[l.tds]);
            let f = tr.ds_control_factor();
            if r > RESCALE_RATIO * f || r * RESCALE_RATIO < f {
                return Some(Stop::Rescale);
            }
        }
        None
    }

    /// The stop after no trial point was accepted: acceptable where the KKT test
    /// passes loosely, infeasible where the elastic step left a violation.
    pub(super) fn failure_stop(&self, kkt: &Kkt, lin_viol: f64) -> Stop {
        let st = self.settings;
        if kkt.feas <= st.acceptable_tol
            && kkt.stat <= st.acceptable_tol
            && kkt.compl <= st.acceptable_tol
        {
            Stop::Done(Status::Acceptable)
        } else if lin_viol > 0.0 && kkt.feas > st.acceptable_tol {
            Stop::Done(Status::Infeasible)
        } else {
            Stop::Done(Status::LineSearchFailed)
        }
    }

    /// The output with the final diagnostics at the iterate.
    pub(super) fn finish(
        mut self,
        stop: Stop,
        it: Iterate,
        e: &Evaluation,
        w: &Workspace,
        t0: Instant,
    ) -> SqpOutput {
        let tr = self.tr;
        let c = &e.ev.c;
        let (_, worst) = self.viol_inf(c);
        self.info.iterations = it.iter;
        self.info.constraint_violation = it.last_kkt.feas;
        self.info.stationarity = it.last_kkt.stat;
        self.info.complementarity = it.last_kkt.compl;
        if !c.is_empty() {
            self.info.worst_constraint = tr.rows[worst].describe();
            self.info.worst_violation_unit = tr.rows[worst].unit().into();
            let v = if worst < tr.n_eq {
                c[worst].abs()
            } else {
                c[worst].max(0.0)
            };
            self.info.worst_violation_physical = v * tr.row_scale[worst];
        }
        self.info.penalty = it.nu;
        self.info.inertia_tests = w.convex.as_ref().map_or(0, |c| c.factorizations);
        self.info.times.total = t0.elapsed().as_secs_f64();
        SqpOutput {
            stop,
            xs: it.xs,
            lam: it.lam,
            zb: it.zb,
            info: self.info,
        }
    }
}
