//! The CoM rates' derivatives over one node's state, for the hand-derived element
//! derivatives (`element_jacobian.rs`, `mid_hessian.rs`).
//!
//! A node's rate f(z) = (ẋ, ẏ, ẍ, ÿ, …) is linear in z except the CoM acceleration,
//! and each leg's share of that sees only (x, y, s, ṡ): (ẍ, ÿ) = Σ_legs F e / M − (0, g),
//! with each share's gradient and Hessian from the force components' jets
//! ([`crate::model::Model::leg_force_xy_jet`]).

use super::elements::Physics;
use crate::model::leg_state;
use nalgebra::SMatrix;

/// The first four rates' Jacobian over a node's state (`NS` variables) and ẍ's and ÿ's
/// Hessians.
pub(super) struct ComRates<const NS: usize> {
    /// ∂(ẋ, ẏ, ẍ, ÿ)/∂z.
    pub jf: [[f64; NS]; 4],
    /// ∂²ẍ/∂z², ∂²ÿ/∂z².
    pub hf: [SMatrix<f64, NS, NS>; 2],
}

/// [`ComRates`] at state `z` with `legs` on the ground.
pub(super) fn com_rates<const NS: usize>(
    ph: &Physics<f64>,
    z: &[f64; NS],
    legs: &[usize],
) -> ComRates<NS> {
    let mut jf = [[0.0; NS]; 4];
    jf[0][2] = 1.0;
    jf[1][3] = 1.0;
    let mut hf = [SMatrix::<f64, NS, NS>::zeros(); 2];
    for &leg in legs {
        let (is, isd) = leg_state(leg);
        let idx = [0, 1, is, isd];
        let jets = ph
            .model
            .leg_force_xy_jet(z[0], z[1], z[is], z[isd], ph.model.foot_x(leg));
        for (r, f) in jets.iter().enumerate() {
            let g = f.grad / ph.model.mass;
            let hh = f.hess / ph.model.mass;
            for a in 0..4 {
                jf[2 + r][idx[a]] += g[a];
                for b in 0..4 {
                    hf[r][(idx[a], idx[b])] += hh[(a, b)];
                }
            }
        }
    }
    ComRates { jf, hf }
}
