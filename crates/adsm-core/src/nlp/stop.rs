//! When a run stops, for both solvers: the tolerance and acceptable tests on the
//! scaled KKT measures, the iteration and time limits, the verdict of a failed line
//! search, and the final diagnostics of the run's output.

use super::info::{NlpOutput, Status, Stop};
use super::kkt::Kkt;
use super::problem::ScaledProblem;
use std::time::Instant;

impl ScaledProblem<'_> {
    /// Start the run's clock (the time limit and `times.total` count from here).
    pub(crate) fn start_clock(&mut self) {
        self.t0 = Instant::now();
    }

    /// The KKT test passes at the tolerance.
    pub(crate) fn converged(&self, kkt: &Kkt) -> bool {
        kkt.within(self.settings.tol)
    }

    /// The KKT test passes at the looser acceptable tolerance.
    pub(crate) fn acceptable(&self, kkt: &Kkt) -> bool {
        kkt.within(self.settings.acceptable_tol)
    }

    /// The limit reached after `iter` iterations, if any: iterations, then time.
    pub(crate) fn limit(&self, iter: usize) -> Option<Status> {
        let st = self.settings;
        if iter >= st.max_iter {
            Some(Status::MaxIterations)
        } else if self.t0.elapsed().as_secs_f64() > st.max_time {
            Some(Status::MaxTime)
        } else {
            None
        }
    }

    /// The status after no trial point was accepted at measures `kkt`: acceptable
    /// where the KKT test passes loosely, infeasible where an elastic step left the
    /// linearized violation `elastic_violation` (> 0) and the point is not feasible to
    /// the acceptable tolerance, else a failed line search.
    pub(crate) fn failure(&self, kkt: &Kkt, elastic_violation: f64) -> Status {
        if self.acceptable(kkt) {
            Status::Acceptable
        } else if elastic_violation > 0.0 && kkt.feas > self.settings.acceptable_tol {
            Status::Infeasible
        } else {
            Status::LineSearchFailed
        }
    }

    /// The run's output at the point `xs` with multipliers `lam` and `zb` (net
    /// bounds): the final diagnostics from its measures `kkt`, its constraint values
    /// `c` (the worst row in physical units) and the `iterations` made.
    pub(crate) fn finish(
        mut self,
        stop: Stop,
        (xs, lam, zb): (Vec<f64>, Vec<f64>, Vec<f64>),
        kkt: &Kkt,
        c: &[f64],
        iterations: usize,
    ) -> NlpOutput {
        let (_, worst) = self.viol_inf(c);
        self.info.iterations = iterations;
        self.info.constraint_violation = kkt.feas;
        self.info.stationarity = kkt.stat;
        self.info.complementarity = kkt.compl;
        if !c.is_empty() {
            let v = if worst < self.n_eq {
                c[worst].abs()
            } else {
                c[worst].max(0.0)
            };
            let (row, unit, physical) = self.describe_row(worst, v);
            self.info.worst_constraint = row;
            self.info.worst_violation_unit = unit;
            self.info.worst_violation_physical = physical;
        }
        self.info.times.total = self.t0.elapsed().as_secs_f64();
        NlpOutput {
            stop,
            xs,
            lam,
            zb,
            info: self.info,
        }
    }
}
