//! What a run of either solver reports: the public status and diagnostics, the
//! per-iteration trace, and the internal stop reason and output of one run.

use super::settings::Method;
use serde::{Deserialize, Serialize};

/// Why the solver stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Status {
    /// Scaled KKT test passed at the requested tolerance.
    Converged,
    /// Passed at the looser acceptable tolerance only (no further progress possible).
    Acceptable,
    /// Iteration limit reached.
    MaxIterations,
    /// Time limit reached.
    MaxTime,
    /// The constraints could not be satisfied: the elastic subproblem stalled at a
    /// point of nonzero violation (locally infeasible).
    Infeasible,
    /// The line search could not decrease the merit function.
    LineSearchFailed,
    /// A subproblem failed, or a non-finite value appeared.
    NumericalError,
}

impl Status {
    /// Whether the result may be trusted as a (local) optimum.
    pub fn is_success(&self) -> bool {
        matches!(self, Status::Converged | Status::Acceptable)
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{self:?}")
    }
}

/// Wall time spent per phase (s).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct PhaseTimes {
    /// Constraint, objective and derivative evaluation (every counted evaluation, the
    /// line search's trials included).
    pub evaluation: f64,
    /// Hessian evaluation and convexification.
    pub hessian: f64,
    /// Subproblems: the interior-point solves (setup and solve) and the active-set
    /// attempts.
    pub subproblem: f64,
    /// The active-set attempts alone (accepted or not), part of `subproblem`.
    #[serde(default)]
    pub active_set: f64,
    /// Line search (trial evaluations).
    pub line_search: f64,
    /// Total.
    pub total: f64,
}

/// What the solver did and how good the result is.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct SolveInfo {
    /// SQP iterations.
    pub iterations: usize,
    /// Total interior-point iterations of the subproblems (of the solver that solved
    /// each: the bound-eliminating interior point, or Clarabel where it gave up).
    pub qp_iterations: u64,
    /// Subproblems solved (elastic ones included).
    pub qp_solves: usize,
    /// Elastic subproblems solved.
    pub elastic_solves: usize,
    /// Iterations whose model fell back to element-wise clipping.
    pub clipped_models: usize,
    /// Clipped models that got the secant correction along the last step.
    #[serde(default)]
    pub secant_models: usize,
    /// Subproblems solved on the previous subproblem's active set (one LDLᵀ solve
    /// each, no interior-point iterations; see `crate::qp`).
    #[serde(default)]
    pub active_set_solves: usize,
    /// LDLᵀ factorizations of those attempts (accepted or not).
    #[serde(default)]
    pub kkt_factorizations: u64,
    /// The active-set solves were stopped for the rest of the solve after successive
    /// tiny steps that did not converge (the interior point solved the remaining
    /// subproblems).
    #[serde(default)]
    pub active_set_stopped: bool,
    /// Second-order corrections tried (one extra subproblem each).
    #[serde(default)]
    pub soc_tried: usize,
    /// Second-order corrections accepted by the line search.
    #[serde(default)]
    pub soc_accepted: usize,
    /// Max scaled constraint violation.
    pub constraint_violation: f64,
    /// Worst constraint's violation in physical units.
    pub worst_violation_physical: f64,
    /// Unit of `worst_violation_physical`.
    pub worst_violation_unit: String,
    /// Which constraint is worst.
    pub worst_constraint: String,
    /// The smallest max scaled constraint violation of any iterate (and of the final
    /// point): what an infeasible solve could reach (set by [`crate::solve()`]).
    #[serde(default)]
    pub smallest_violation: f64,
    /// Scaled stationarity ‖∇L‖∞ / s_d.
    pub stationarity: f64,
    /// Scaled complementarity.
    pub complementarity: f64,
    /// Final merit penalty.
    pub penalty: f64,
    /// Constraint evaluations.
    pub constraint_evals: usize,
    /// Jacobian evaluations.
    pub jacobian_evals: usize,
    /// Objective evaluations.
    pub objective_evals: usize,
    /// Hessian evaluations.
    pub hessian_evals: usize,
    /// LDLᵀ factorizations of the inertia tests that choose the model's ρ.
    #[serde(default)]
    pub inertia_tests: usize,
    /// Time per phase.
    pub times: PhaseTimes,
    /// Restarts with the double-support controls rescaled to the current T_DS (see
    /// [`crate::solve::solve`]).
    #[serde(default)]
    pub rescales: usize,
    /// The solver whose result this is: the SQP, or the NLP interior point (where
    /// `Method::InteriorPoint` was asked for and it converged; where it did not, the
    /// SQP's result, with both solvers' counters). Files written before the field
    /// read as the SQP's.
    #[serde(default = "Method::before_field")]
    pub solved_by: Method,
    /// Whether a warm start's tangent predictor gave the result, or why not
    /// ([`Settings::predictor`](super::Settings::predictor); written only where tried).
    #[serde(default, skip_serializing_if = "Predictor::not_tried")]
    pub predictor: Predictor,
    /// Per-iteration record of the accepted steps (not written to files; the golden
    /// traces of `tests/golden.rs` compare it bit for bit).
    #[serde(skip)]
    pub trace: Trace,
}

/// How the tangent predictor of a warm re-solve was used
/// (`crate::sensitivity::predictor`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Predictor {
    /// Not tried: a cold start, or the predictor turned off.
    #[default]
    NotTried,
    /// The result is the predictor's and its corrector's: `iterations` counts the
    /// predictor's step and each corrector step. `held_bounds` bounds that the
    /// predicted point crossed were added to the active set.
    Used {
        /// Bounds added to the predictor's active set.
        held_bounds: usize,
    },
    /// Tried, or not eligible, for the reason given: the result is the warm-started
    /// solver's.
    FellBack(String),
}

impl Predictor {
    /// Whether the predictor gave the result.
    pub fn used(&self) -> bool {
        matches!(self, Predictor::Used { .. })
    }

    /// Whether it was not tried.
    pub fn not_tried(&self) -> bool {
        matches!(self, Predictor::NotTried)
    }
}

/// The per-iteration records of a run: a diagnostic of how the run went, not part of
/// its result. It is not written to files, and two [`SolveInfo`]s compare equal
/// whatever their traces, so a result read back from its file equals the one written.
#[derive(Clone, Debug, Default)]
pub struct Trace(pub Vec<IterTrace>);

impl PartialEq for Trace {
    fn eq(&self, _: &Trace) -> bool {
        true
    }
}

impl std::ops::Deref for Trace {
    type Target = Vec<IterTrace>;
    fn deref(&self) -> &Vec<IterTrace> {
        &self.0
    }
}

impl std::ops::DerefMut for Trace {
    fn deref_mut(&mut self) -> &mut Vec<IterTrace> {
        &mut self.0
    }
}

/// One accepted iteration: the values at its start point and the step it took (of
/// the SQP; of the NLP interior point with its barrier parameter μ as `penalty` and
/// one Newton step as `qp_iterations`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IterTrace {
    /// Scaled objective f̃ at the iteration's start point.
    pub f: f64,
    /// Max scaled constraint violation there.
    pub feasibility: f64,
    /// Scaled stationarity there.
    pub stationarity: f64,
    /// Merit penalty ν of the line search (the interior point: μ of the step).
    pub penalty: f64,
    /// Accepted step length t.
    pub step: f64,
    /// Subproblem (interior-point) iterations of the iteration.
    pub qp_iterations: u64,
}

impl SolveInfo {
    /// Add the counters and times of a later run of the same solve; the result
    /// measures (violation, stationarity, complementarity, penalty) are the later run's.
    pub fn extend(&mut self, later: SolveInfo) {
        let mut sum = later;
        sum.iterations += self.iterations;
        sum.qp_iterations += self.qp_iterations;
        sum.qp_solves += self.qp_solves;
        sum.elastic_solves += self.elastic_solves;
        sum.clipped_models += self.clipped_models;
        sum.secant_models += self.secant_models;
        sum.active_set_solves += self.active_set_solves;
        sum.kkt_factorizations += self.kkt_factorizations;
        sum.active_set_stopped |= self.active_set_stopped;
        sum.soc_tried += self.soc_tried;
        sum.soc_accepted += self.soc_accepted;
        sum.constraint_evals += self.constraint_evals;
        sum.jacobian_evals += self.jacobian_evals;
        sum.objective_evals += self.objective_evals;
        sum.hessian_evals += self.hessian_evals;
        sum.inertia_tests += self.inertia_tests;
        let (a, b) = (&mut sum.times, &self.times);
        a.evaluation += b.evaluation;
        a.hessian += b.hessian;
        a.subproblem += b.subproblem;
        a.active_set += b.active_set;
        a.line_search += b.line_search;
        a.total += b.total;
        sum.rescales += self.rescales;
        let mut trace = std::mem::take(&mut self.trace);
        trace.append(&mut sum.trace);
        sum.trace = trace;
        *self = sum;
    }
}

/// Why one run stopped: a public [`Status`], or a rescale stop, which is internal
/// to [`crate::solve::solve`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Stop {
    /// Finished with the status a user sees.
    Done(Status),
    /// T_DS moved far from the one the double-support controls' scale was set for:
    /// the caller rescales and resumes (see [`crate::sqp::Sqp::stop_for_rescale`]).
    Rescale,
}

impl Stop {
    /// The status a user sees (a rescale stop that is not resumed reads as an
    /// iteration limit).
    pub(crate) fn status(self) -> Status {
        match self {
            Stop::Done(s) => s,
            Stop::Rescale => Status::MaxIterations,
        }
    }
}

/// Raw output of one run of either solver: the scaled point and multipliers.
#[derive(Clone, Debug)]
pub(crate) struct NlpOutput {
    /// Why it stopped.
    pub stop: Stop,
    /// Scaled variables.
    pub xs: Vec<f64>,
    /// Scaled row multipliers.
    pub lam: Vec<f64>,
    /// Scaled net bound multipliers (upper minus lower).
    pub zb: Vec<f64>,
    /// Diagnostics.
    pub info: SolveInfo,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A result read back from its file (which has no trace) equals the one written.
    #[test]
    fn infos_that_differ_only_in_their_trace_are_equal() {
        let mut a = SolveInfo {
            iterations: 3,
            ..SolveInfo::default()
        };
        let b = a.clone();
        a.trace.push(IterTrace {
            f: 1.0,
            step: 0.5,
            ..IterTrace::default()
        });
        assert_eq!(a, b);
        let back: SolveInfo = serde_json::from_str(&serde_json::to_string(&a).unwrap()).unwrap();
        assert!(back.trace.is_empty());
        assert_eq!(back, a);
        assert_ne!(
            SolveInfo {
                iterations: 4,
                ..b.clone()
            },
            b
        );
    }
}
