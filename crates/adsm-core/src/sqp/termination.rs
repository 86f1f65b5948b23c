//! When an SQP run stops: the KKT test (on the first point only where started warm)
//! and the limits of `crate::nlp`, the rescale test, and the final diagnostics.

use super::solver::Sqp;
use super::state::{Evaluation, Iterate, Workspace};
use crate::nlp::{Kkt, NlpOutput, Status, Stop};

/// A run that may stop for a rescale does so when the double-support controls' scale
/// ratio of the current T_DS ([`Transcription::ds_control_ratio`]) differs from the
/// factor in use by more than this factor.
///
/// [`Transcription::ds_control_ratio`]: crate::transcription::Transcription::ds_control_ratio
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
                self.nlp.objective_uncounted(&it.xs),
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
    pub(super) fn check_stop(&self, it: &Iterate, kkt: &Kkt) -> Option<Stop> {
        if (it.iter > 0 || it.warm) && self.nlp.converged(kkt) {
            return Some(Stop::Done(Status::Converged));
        }
        if let Some(status) = self.nlp.limit(it.iter) {
            return Some(Stop::Done(status));
        }
        if self.stop_for_rescale && it.iter >= RESCALE_MIN_ITER {
            let (r, f) = self.nlp.ds_control_ratios(&it.xs);
            if r > RESCALE_RATIO * f || r * RESCALE_RATIO < f {
                return Some(Stop::Rescale);
            }
        }
        None
    }

    /// The output with the final diagnostics at the iterate.
    pub(super) fn finish(
        mut self,
        stop: Stop,
        it: Iterate,
        e: &Evaluation,
        w: &Workspace,
    ) -> NlpOutput {
        self.nlp.info.penalty = it.nu;
        self.nlp.info.inertia_tests = w.convex.as_ref().map_or(0, |c| c.factorizations);
        let kkt = it.last_kkt;
        self.nlp
            .finish(stop, (it.xs, it.lam, it.zb), &kkt, &e.ev.c, it.iter)
    }
}
