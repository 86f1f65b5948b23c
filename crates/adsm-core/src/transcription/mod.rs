//! Two-phase trapezoidal collocation of the ADSM optimal-control problem (docs/formulation.md §2–5).
//!
//! # Variables (one vector, this order)
//! - node states of the CoM and leg 1, `(x, y, ẋ, ẏ, s1, ṡ1)` at nodes `0..=N`,
//!   `N = N_DS + N_SS`; nodes `0..=N_DS` are double support, node `N_DS` is shared by
//!   both phases (continuity at `T_DS` holds by construction);
//! - leg 2 states `(s2, ṡ2)` at the double-support nodes `0..=N_DS`;
//! - interval controls `s̈1` on intervals `0..N`, `s̈2` on intervals `0..N_DS`;
//! - `T_DS`;
//! - power slacks `(P⁺, P⁻)` of leg 1 at points `0..=2N` and of leg 2 at `0..=2N_DS`
//!   (even point `2n`: node `n`; odd point `2j+1`: midpoint of interval `j`). Left out
//!   at alpha = 1, where they carry no cost.
//!
//! # Constraints
//! Equalities: collocation defects per interval, periodicity, power-slack definitions.
//! Inequalities (`≤ 0`): leg lengths `L_i − Lmax` and leg forces `−F_i`, once per
//! physical node. Bounds: `s ≤ 0`, heel-strike / toe-off values fixed at 0, `T_DS`
//! bounds, slacks `≥ 0`, and generous safety bounds on `y`.
//!
//! # Scaling
//! The solver sees `x̃ = x / σ_x` and `c̃ = c / σ_c` (see [`Scales`]); objective
//! `f̃ = f / J0`. Element functions are written in physical units, generic over the
//! scalar, and differentiated exactly with num-dual.
//!
//! Files: `problem.rs` (the [`Transcription`] with its bounds and scales),
//! `layout.rs` (variable index map, row kinds), `scaling.rs`, `elements.rs` (the
//! element functions), `constraints.rs`, `objective.rs` (J_w, J_f and J_f's norm
//! model), `hessian.rs` (the Lagrangian Hessian and its clipped variant), `mid_hessian.rs`
//! (the midpoint powers' Hessians by the chain rule), `node_hessian.rs` (the defects'
//! node terms'), `jf_residual_hessian.rs` (J_f's residuals'), `parametric.rs` (derivatives
//! with respect to the parameters k, c, T, L_step and alpha, for sensitivities).

/// Evaluate an element's values and, in Jacobian mode, its dense local Jacobian,
/// from one generic body. `$v` is bound to `&[D; M]`.
macro_rules! element {
    ($x:expr, $idx:expr, $want_jac:expr, |$v:ident| $body:expr) => {{
        let idx = $idx;
        let xl = gather(&$x, &idx);
        if $want_jac {
            let (val, jac) = jacobian(
                |sv| {
                    let a = to_arr(&sv);
                    let $v = &a;
                    SVector::from($body)
                },
                &SVector::from(xl),
            );
            (idx, val.as_slice().to_vec(), Some(jac))
        } else {
            let $v = &xl;
            let val = $body;
            (idx, val.to_vec(), None)
        }
    }};
}

mod constraints;
mod element_jacobian;
mod element_list;
mod elements;
mod generic;
mod hessian;
mod jf_residual_hessian;
mod layout;
mod mid_hessian;
mod node_hessian;
mod objective;
mod parametric;
mod problem;
mod rate_derivatives;
mod scaling;
mod shape;
#[cfg(test)]
mod testing;

pub use crate::linalg::Entries;
pub use constraints::ConstraintEval;
pub use element_list::{Element, ModelRows, Placed};
pub(crate) use elements::Physics;
pub use hessian::{clip_psd, clip_psd_dyn};
pub use layout::{Layout, Phase, RowKind};
pub use objective::NormModel;
pub(crate) use parametric::physics_at;
pub use parametric::{theta, ParamDerivatives, N_THETA};
pub use problem::{
    Transcription, DEFAULT_TDS_FRACTION, DS_CONTROL_FACTOR_MAX, DS_CONTROL_FACTOR_MIN, JF_EPS,
};
pub use scaling::Scales;
pub use shape::{theta_of, Shape};
