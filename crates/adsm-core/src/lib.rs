//! adsm-core: the actuated dissipative spring-mass (ADSM) walking model of
//! Li et al. (J. Biomech. 2019), its two-phase trapezoidal transcription, an SQP
//! solver (subproblems by a bound-eliminating interior point, Clarabel behind it), and
//! the results a biomechanist compares with measured GRF.
//!
//! Public modules: [`params`] (validated inputs), [`model`] (dynamics, generic over
//! the scalar; the leg's force law), [`transcription`] (variables, constraints, exact
//! derivatives), [`convexify`] (the PSD quadratic model of each iteration), [`sqp`]
//! (globalized SQP: settings, status, diagnostics), [`solve`](mod@solve) (the entry point with
//! its rescaling restarts), [`guess`] (initial guesses and warm starts), [`solution`]
//! (results), [`summary`] (what a row or an optimum keeps of a solution), [`signal`] (resampling, peak counts), [`sensitivity`] (parametric sensitivities of an optimum), [`check`] (independent
//! feasibility re-check, energy balance, re-integration), [`reference`](mod@reference) (measured GRF
//! files, Pearson r, template curves), [`datasets`] (the bundled WBDS treadmill
//! curves), [`sweep`] (Table 1 sweeps with guarded
//! continuation), [`multistart`] and [`starts`] (the best of N starts, distinct optima),
//! [`perturb`] (seeded perturbations of a solution, the starts of a multi-start sweep's
//! perturbation stage), [`grid`] (parameter grids as chains and shards), [`io`] (atomic
//! file writes), [`error`] (input errors). Internal:
//! `nlp` (the NLP layer under both solvers: the scaled problem, counted evaluations,
//! the KKT and stop tests, the filter; the public types [`sqp`] re-exports), `ipm`
//! (the NLP interior point), `linalg` (sparse entries, patterns, cached LDLᵀ) and `qp`
//! (the subproblem and its solvers). The module map is in `docs/architecture.md`.
#![warn(missing_docs)]

pub mod check;
pub mod convexify;
pub mod datasets;
pub mod error;
pub mod fit;
pub mod grid;
pub mod guess;
pub mod io;
mod ipm;
pub(crate) mod linalg;
pub mod model;
pub mod models;
pub mod multistart;
mod nlp;
pub mod params;
pub mod perturb;
pub(crate) mod qp;
pub mod reference;
#[cfg(test)]
mod seams;
pub mod sensitivity;
pub mod sensitivity_report;
pub mod signal;
pub mod solution;
pub mod solve;
pub mod sqp;
pub mod starts;
pub mod summary;
pub mod sweep;
#[cfg(test)]
mod testing;
pub mod transcription;

pub use error::{AdsmError, Range};
pub use model::{LegLaw, ModelKind, WalkingModel, MODEL_NAMES};
pub use multistart::solve_starts;
pub use params::{Mesh, Params, ParamsBuilder, L_MAX_DEFAULT};
pub use solution::Solution;
pub use solve::{solve, solve_model};
pub use sqp::{Globalization, IterTrace, Method, Predictor, Settings, SolveInfo, Status};
pub use summary::Summary;
