//! The NLP layer under both solvers, the SQP (`crate::sqp`) and the interior point
//! (`crate::ipm`): the transcription seen as a scaled NLP, and what a run of either
//! needs around its own iteration.
//!
//! - `problem.rs`: [`ScaledProblem`], the scaled view (bounds divided by the variable
//!   scales, fixed variables, equality rows first), with the counted and timed
//!   evaluations (constraints, Jacobian, objective, gradients, Hessian) and the run's
//!   counters. Every call a solver makes to the transcription goes through it.
//! - `kkt.rs`: the scaled KKT measures ([`Kkt`]) and the violation measures, the one
//!   test both solvers stop on.
//! - `stop.rs`: the stop tests (tolerance, acceptable, limits, a failed line search's
//!   verdict) and the final diagnostics into the run's [`NlpOutput`].
//! - `filter.rs`: the line-search filter both use (IPOPT's rules).
//! - `info.rs` and `settings.rs`: the public output and settings types
//!   ([`Status`], [`SolveInfo`], [`Settings`], …; their public path is `crate::sqp`).

mod filter;
mod info;
mod kkt;
mod problem;
mod settings;
mod stop;

/// The evaluations' output types (of the transcription), as the solvers name them.
pub(crate) use crate::transcription::{ConstraintEval, NormModel};
pub(crate) use filter::{Filter, Verdict};
pub use info::{IterTrace, PhaseTimes, Predictor, SolveInfo, Status, Trace};
pub(crate) use info::{NlpOutput, Stop};
pub(crate) use kkt::Kkt;
pub(crate) use problem::{JfScales, ScaledProblem};
pub use settings::{Globalization, Method, Settings, SettingsBuilder};
