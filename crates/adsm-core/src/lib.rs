//! adsm-core: the actuated dissipative spring-mass (ADSM) walking model of
//! Li et al. (J. Biomech. 2019), its two-phase trapezoidal transcription, an SQP
//! solver on Clarabel, and the results a biomechanist compares with measured GRF.
//!
//! Modules, one concept each: [`params`] (validated inputs), [`model`] (dynamics,
//! generic over the scalar), [`transcription`] (variables, constraints, exact
//! derivatives), [`convexify`] (the PSD quadratic model of each iteration),
//! [`subproblem`] (the convex QP/SOCP solved by Clarabel), [`active_set`] (the same QP
//! solved on a guessed active set by one LDLᵀ solve), [`sqp`] (globalized SQP), [`filter`] (its line-search filter),
//! [`guess`] (initial guesses and warm starts), [`solution`] (results), [`check`]
//! (independent feasibility re-check, energy balance, re-integration), [`reference`]
//! (measured GRF files, Pearson r, template curves), [`sweep`] (Table 1 sweeps with
//! guarded continuation), [`io`] (atomic file writes), [`error`] (input errors).
#![warn(missing_docs)]

pub mod check;
pub mod convexify;
pub mod error;
pub mod guess;
pub mod io;
pub(crate) mod linalg;
pub mod model;
pub mod params;
pub(crate) mod qp;
pub mod reference;
pub mod signal;
pub mod solution;
pub mod solve;
pub mod sqp;
pub mod sweep;
pub mod transcription;

pub use error::{AdsmError, Range};
pub use params::{Mesh, Params, ParamsBuilder};
pub use solution::Solution;
pub use solve::solve;
pub use sqp::{Globalization, IterTrace, Settings, SolveInfo, Status};
