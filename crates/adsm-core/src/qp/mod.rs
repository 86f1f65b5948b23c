//! The convex subproblems of the SQP and the solvers behind them.
//!
//! [`Subproblem`] (in `subproblem.rs`) lays one SQP iteration's QP/SOCP out in
//! Clarabel's standard form
//!
//! ```text
//! min ½xᵀPx + qᵀx   s.t.  A x + s = b,  s ∈ K
//! ```
//!
//! and hands it to a chain of [`QpSolver`]s (`solver.rs`: the trait, its status and
//! data; `working_set.rs`: active sets), the first that solves it winning: the
//! active-set solve on the previous subproblem's active set (`active_set.rs`, plain
//! variant without cone), then an interior-point method with the bound rows
//! eliminated from its linear systems (`interior_point.rs`; its Newton system in
//! `newton_system.rs`, the second-order cone's algebra in `soc.rs`), then Clarabel's
//! interior-point method (`clarabel.rs`). A
//! solver reports its own `QpStatus`; the SQP sees only the step, the multipliers
//! and whether they can be used.
//!
//! When the active-set solve is used and why: `docs/solver.md`, section Subproblems.

mod active_set;
mod chain;
mod clarabel;
mod interior_point;
mod newton_system;
mod soc;
mod solver;
mod subproblem;
mod working_set;

pub(crate) use chain::default_chain;
#[cfg(test)]
pub(crate) use clarabel::ClarabelQp;
pub(crate) use solver::SolverChain;
#[cfg(test)]
pub(crate) use solver::{QpProblem, QpSetup, QpSolution, QpSolver};
pub(crate) use subproblem::{ConeData, QpData, QpResult, Subproblem};
pub(crate) use working_set::ActiveSet;
