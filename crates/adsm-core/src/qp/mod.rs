//! The convex subproblems of the SQP and the solvers behind them.
//!
//! [`Subproblem`] (in `subproblem.rs`) lays one SQP iteration's QP/SOCP out in
//! Clarabel's standard form
//!
//! ```text
//! min ½xᵀPx + qᵀx   s.t.  A x + s = b,  s ∈ K
//! ```
//!
//! and hands it to a chain of [`QpSolver`]s, the first that solves it winning: the
//! active-set solve on the previous subproblem's active set (`active_set.rs`, plain
//! variant without cone), then Clarabel's interior-point method (`clarabel.rs`). A
//! solver reports its own [`QpStatus`]; the SQP sees only the step, the multipliers
//! and whether they can be used.

mod active_set;
mod clarabel;
mod subproblem;

pub(crate) use active_set::{ActiveSet, ActiveSetQp, Layout};
pub(crate) use clarabel::ClarabelQp;
pub(crate) use subproblem::{ConeData, QpData, QpResult, Subproblem};

use ::clarabel::algebra::CscMatrix;
use ::clarabel::solver::SupportedConeT;

/// How a subproblem solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum QpStatus {
    /// Solved to the requested tolerance.
    Solved,
    /// Solved to a reduced tolerance.
    AlmostSolved,
    /// No attempt made, or no working set passed the KKT test (active set): the
    /// next solver of the chain takes over.
    NotFound,
    /// Primal or dual infeasible (also "almost").
    Infeasible,
    /// Iteration or time limit.
    Limit,
    /// Setup failed, or the iteration broke down numerically.
    NumericalError,
    /// Any other outcome (insufficient progress, unsolved).
    Failed,
}

impl QpStatus {
    /// Whether the solution may be used as the step.
    pub(crate) fn is_solved(self) -> bool {
        matches!(self, QpStatus::Solved | QpStatus::AlmostSolved)
    }
}

/// One QP in Clarabel's standard form; the cones K are the structure's and known to
/// the solvers from [`QpSetup`].
pub(crate) struct QpProblem<'a> {
    /// P, upper triangle.
    pub p: &'a CscMatrix<f64>,
    /// q (a `Vec`: Clarabel's update takes one).
    pub q: &'a Vec<f64>,
    /// A.
    pub a: &'a CscMatrix<f64>,
    /// b.
    pub b: &'a Vec<f64>,
}

/// What a solver returns, in the standard form's layout.
pub(crate) struct QpSolution {
    /// Outcome.
    pub status: QpStatus,
    /// Primal x.
    pub x: Vec<f64>,
    /// Row multipliers z.
    pub z: Vec<f64>,
    /// Slacks s (empty where the solver has none to report).
    pub s: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
    /// The working set of an active-set solution.
    pub active: Option<ActiveSet>,
    /// LDLᵀ factorizations of an active-set attempt.
    pub kkt_factorizations: u32,
}

impl QpSolution {
    /// A solution that is not one (nothing tried, nothing found).
    pub(crate) fn not_found(kkt_factorizations: u32) -> QpSolution {
        QpSolution {
            status: QpStatus::NotFound,
            x: Vec::new(),
            z: Vec::new(),
            s: Vec::new(),
            iterations: 0,
            active: None,
            kkt_factorizations,
        }
    }
}

/// A solver of the subproblems of one structure.
pub(crate) trait QpSolver: Send {
    /// Solve `qp`; `guess`: the previous subproblem's active set, where there is one.
    fn solve(&mut self, qp: &QpProblem, guess: Option<&ActiveSet>) -> QpSolution;
    /// Whether this is the active-set solve (its time and solves are counted apart).
    fn is_active_set(&self) -> bool {
        false
    }
}

/// What a solver of one subproblem structure may depend on.
pub(crate) struct QpSetup<'a> {
    /// The cones K (zero, nonnegative, second-order), in row order.
    pub cones: &'a [SupportedConeT<f64>],
    /// Where the rows sit, for the active-set solve (plain variant without cone).
    pub layout: Option<&'a Layout>,
    /// Clarabel's tolerance.
    pub tol: f64,
    /// Clarabel's iteration limit.
    pub max_iter: u32,
    /// Working sets the active-set solve tries (0: none).
    pub active_set_rounds: usize,
}

/// Builds the solver chain of one subproblem structure.
pub(crate) type SolverChain = fn(&QpSetup) -> Vec<Box<dyn QpSolver>>;

/// The chain in use: the active-set solve where the structure allows it and rounds
/// are set, then Clarabel.
pub(crate) fn default_chain(setup: &QpSetup) -> Vec<Box<dyn QpSolver>> {
    let mut chain: Vec<Box<dyn QpSolver>> = Vec::new();
    if let (Some(lay), true) = (setup.layout, setup.active_set_rounds > 0) {
        chain.push(Box::new(ActiveSetQp::new(
            lay.clone(),
            setup.active_set_rounds,
        )));
    }
    chain.push(Box::new(ClarabelQp::new(setup)));
    chain
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guess::default_guess;
    use crate::params::Params;
    use crate::sqp::{Settings, Sqp};
    use crate::transcription::Transcription;

    /// A second solver behind the seam: every subproblem to Clarabel, never the
    /// active set.
    struct ClarabelOnly(ClarabelQp);

    impl QpSolver for ClarabelOnly {
        fn solve(&mut self, qp: &QpProblem, _guess: Option<&ActiveSet>) -> QpSolution {
            self.0.solve(qp, None)
        }
    }

    fn clarabel_only(setup: &QpSetup) -> Vec<Box<dyn QpSolver>> {
        vec![Box::new(ClarabelOnly(ClarabelQp::new(setup)))]
    }

    /// The SQP reaches the same optimum with the active-set solve and without it.
    #[test]
    fn a_second_qp_solver_reaches_the_same_optimum() {
        let p = Params::builder().mesh(10, 20).build().unwrap();
        let st = Settings::default();
        let tr = Transcription::new(&p);
        let run = |chain: SolverChain| {
            let xs = tr.scale(&default_guess(&tr));
            Sqp::new(&tr, &st).with_qp_chain(chain).run(xs, None)
        };
        let (a, b) = (run(default_chain), run(clarabel_only));
        assert!(a.stop.status().is_success() && b.stop.status().is_success());
        assert!(a.info.active_set_solves > 0);
        assert_eq!(b.info.active_set_solves, 0);
        let (fa, fb) = (tr.objective(&a.xs).0, tr.objective(&b.xs).0);
        assert!((fa - fb).abs() <= 1e-6 * fa.abs(), "{fa} vs {fb}");
        let dx =
            a.xs.iter()
                .zip(&b.xs)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(dx < 1e-3, "points differ by {dx}");
    }
}
