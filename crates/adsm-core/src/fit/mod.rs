//! Identification of the leg law's k, c and the objective weight alpha from a measured
//! vertical GRF curve (`adsm fit`).
//!
//! The fit maximizes the match (Pearson r, or minimizes the RMSE) between the optimal
//! gait's vGRF at 0, 1, …, 100 % stance and the reference, over the chosen parameters
//! within their bounds. Each evaluation is one inner solve ([`crate::solve`]); the
//! outer loop is argmin's Nelder–Mead over transformed coordinates, run from a small
//! deterministic set of starts:
//!
//! - `spec.rs`: [`FitParam`], [`Bounds`], [`Metric`], [`FitSpec`] and its validation,
//!   the bounded transform of each parameter;
//! - `run.rs`: [`fit`]: the evaluations (warm starts from the nearest point already
//!   solved, a cold solve where the warm one fails), the starts, the best local
//!   optimum kept, the uncertainty of each parameter at the optimum;
//! - `scan.rs`: the cold grid around the best point after the starts;
//! - `linearized.rs`: [`SensitivityUncertainty`]: the uncertainty and identifiability
//!   from the fitted optimum's parametric sensitivities (r linearized in the
//!   parameters, correlations included);
//! - `result.rs`: [`FitResult`], [`Evaluation`], [`Uncertainty`], `fit.json` and
//!   `history.csv`.
//!
//! The design and its reasons are in `docs/fit.md`.

mod linearized;
mod result;
mod run;
mod scan;
mod spec;

pub use linearized::{
    linearized_uncertainty, LinearizedUncertainty, SensitivityUncertainty, R_LOSS,
};
pub use result::{EvalKind, Evaluation, FitResult, FitStatus, Uncertainty};
pub use run::fit;
pub use spec::{
    reference_stance_time, reference_stance_time_of, Bounds, FitParam, FitSpec, Metric,
    DEFAULT_BOUNDS,
};
