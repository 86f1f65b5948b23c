//! The subproblem solver's seam: the trait, its own status, and the standard-form
//! data it solves.

use super::working_set::{ActiveSet, Layout};
use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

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
    /// Multipliers (standard-form layout) to start from where the structure has no
    /// solved subproblem yet, e.g. a warm start's.
    fn seed(&mut self, _z: &[f64]) {}
}

/// What a solver of one subproblem structure may depend on.
#[derive(Clone, Copy)]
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
