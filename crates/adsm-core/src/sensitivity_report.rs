//! The sensitivities' report types: what [`crate::sensitivity::sensitivities`] returns and a
//! [`Solution`](crate::solution::Solution) stores. They import nothing of the solution,
//! so the solution's module depends on this one alone, not on the computation.

use serde::{Deserialize, Serialize};

/// The parameters a sensitivity is taken with respect to, in output order.
pub const SENSITIVITY_PARAMS: [&str; 5] = ["k", "c", "alpha", "speed", "step_length"];

/// Whether the sensitivities could be computed, and how far to trust them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensitivityStatus {
    /// Strict complementarity held and the KKT matrix is regular.
    Ok,
    /// Computed, but some constraint sits on its bound without a multiplier: the
    /// optimum may change its active set under a small change of a parameter, and a
    /// derivative can be one-sided.
    Degenerate,
    /// The KKT matrix on the active set is singular (no values).
    Singular,
    /// The solution did not converge (no values).
    NotConverged,
}

/// Derivatives of one solution's results with respect to one parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamSensitivity {
    /// `k`, `c`, `alpha`, `speed` or `step_length`.
    pub param: String,
    /// The parameter's value at the solution.
    pub value: f64,
    /// dJ*/dp by the envelope theorem (∂L/∂p at the solution).
    pub dj: f64,
    /// dJ*/dp by the chain rule ∂J/∂p + ∇J·dx*/dp (agrees with `dj` where the KKT
    /// solve is accurate).
    pub dj_chain: f64,
    /// dT_DS/dp (s per unit of p).
    pub dt_ds: f64,
    /// dT_stance/dp (s per unit of p).
    pub dt_stance: f64,
    /// d vgrf_101/dp (BW per unit of p), 101 values.
    pub dvgrf_101: Vec<f64>,
}

/// Sensitivities of a solution (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sensitivities {
    /// Whether they could be computed.
    pub status: SensitivityStatus,
    /// One line on the active set and the conditioning.
    pub note: String,
    /// One entry per parameter, in [`SENSITIVITY_PARAMS`] order (empty where not
    /// computed).
    pub params: Vec<ParamSensitivity>,
    /// Active inequality rows.
    pub active_inequalities: usize,
    /// Variables on active bounds (fixed ones included).
    pub active_bounds: usize,
    /// Constraints at their bound without a multiplier (those the solution moves make
    /// the status [`SensitivityStatus::Degenerate`]).
    pub weakly_active: usize,
    /// Size of the reduced KKT matrix.
    pub kkt_size: usize,
    /// Smallest over largest LU pivot of the KKT matrix (a cheap conditioning hint).
    pub pivot_ratio: f64,
    /// Largest relative residual of the linear solves.
    pub solve_residual: f64,
    /// Scaled stationarity |∇f̃ + Aᵀλ̃ + z̃|∞ at the solution.
    pub stationarity: f64,
}

impl Sensitivities {
    /// The entry of parameter `name`.
    pub fn get(&self, name: &str) -> Option<&ParamSensitivity> {
        self.params.iter().find(|p| p.param == name)
    }

    pub(super) fn failed(status: SensitivityStatus, note: String) -> Sensitivities {
        Sensitivities {
            status,
            note,
            params: Vec::new(),
            active_inequalities: 0,
            active_bounds: 0,
            weakly_active: 0,
            kkt_size: 0,
            pivot_ratio: 0.0,
            solve_residual: 0.0,
            stationarity: 0.0,
        }
    }
}
