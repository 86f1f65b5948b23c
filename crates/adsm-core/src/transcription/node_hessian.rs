//! Exact Hessians of the collocation defects' node terms by their structure.
//!
//! A defect's node term is φ(v) = −(h(T_DS)/2)·λᵀf(z, u) over v = (z, u, T_DS): 11
//! variables in double support, 8 in single support. Dual numbers of second order
//! over all of v cost O(11²) per operation and copy ~1 KB per intermediate value;
//! these elements were most of what remained of the Lagrangian Hessian's evaluation
//! after the midpoint powers (`mid_hessian.rs`). But f is linear in everything except
//! the CoM acceleration, and each leg's share of that sees only (x, y, s, ṡ):
//!
//! ```text
//! G = λᵀf = Σ_lin λ_k v_k + Σ_legs g_leg(x, y, s, ṡ),  g_leg = (λ_ẍ F e_x + λ_ÿ F e_y)/M
//! ∇²φ over (z, u) = −(h/2)·Σ_legs ∇²g_leg,   ∂²φ/∂T_DS ∂v = −(h′/2)·∂G/∂v,   ∂²φ/∂T_DS² = 0
//! ```
//!
//! (h is linear in T_DS), with each g_leg's gradient and Hessian over its four
//! variables from the force components' hand-derived jets
//! ([`crate::model::Model::leg_force_xy_jet`]).

use super::elements::Physics;
use super::layout::Phase;
use super::problem::Transcription;
use crate::model::leg_state;
use nalgebra::SMatrix;

/// The Hessian of φ over v (`N` variables, T_DS last) for the dynamics' linear part
/// `lin` ((variable, λ_k) pairs: f_k = v_variable) and its legs ((s, ṡ) variables and
/// the foot's x each); λ_ẍ, λ_ÿ = `lam_acc`; x and y are variables 0 and 1.
fn node_hessian<const N: usize>(
    ph: &Physics<f64>,
    phase: Phase,
    v: &[f64; N],
    lin: &[(usize, f64)],
    legs: &[((usize, usize), f64)],
    lam_acc: (f64, f64),
) -> SMatrix<f64, N, N> {
    let t = N - 1;
    let mut grad = [0.0; N];
    let mut hg = SMatrix::<f64, N, N>::zeros();
    for &(i, l) in lin {
        grad[i] += l;
    }
    for &((is, isd), foot) in legs {
        let idx = [0, 1, is, isd];
        let [jx, jy] = ph.model.leg_force_xy_jet(v[0], v[1], v[is], v[isd], foot);
        let g = (jx.grad * lam_acc.0 + jy.grad * lam_acc.1) / ph.model.mass;
        let h = (jx.hess * lam_acc.0 + jy.hess * lam_acc.1) / ph.model.mass;
        for (a, &ia) in idx.iter().enumerate() {
            grad[ia] += g[a];
            for (b, &ib) in idx.iter().enumerate() {
                hg[(ia, ib)] += h[(a, b)];
            }
        }
    }
    // h(T_DS) and its (constant) derivative
    let h = ph.h_of(phase, v[t]);
    let dh = match phase {
        Phase::Ds => 1.0 / ph.n_ds as f64,
        Phase::Ss => -1.0 / ph.n_ss as f64,
    };
    let mut out = hg * (-0.5 * h);
    for (i, &gi) in grad.iter().enumerate().take(t) {
        out[(i, t)] = -0.5 * dh * gi;
        out[(t, i)] = -0.5 * dh * gi;
    }
    out[(t, t)] = 0.0;
    out
}

impl Transcription {
    /// Exact Hessian of [`Physics::defect_ds_node_phi`] at v = (z(8), u1, u2, T_DS).
    pub(super) fn defect_ds_node_hessian(
        &self,
        v: &[f64; 11],
        lam: &[f64; 8],
    ) -> SMatrix<f64, 11, 11> {
        let ph = self.physics();
        // f = (ẋ, ẏ, ẍ, ÿ, ṡ1, u1, ṡ2, u2) over z = (x, y, ẋ, ẏ, s1, ṡ1, s2, ṡ2)
        let lin = [
            (2, lam[0]),
            (3, lam[1]),
            (5, lam[4]),
            (8, lam[5]),
            (7, lam[6]),
            (9, lam[7]),
        ];
        let legs = [1, 2].map(|leg| (leg_state(leg), ph.model.foot_x(leg)));
        node_hessian(&ph, Phase::Ds, v, &lin, &legs, (lam[2], lam[3]))
    }

    /// Exact Hessian of [`Physics::defect_ss_node_phi`] at v = (z(6), u1, T_DS).
    pub(super) fn defect_ss_node_hessian(
        &self,
        v: &[f64; 8],
        lam: &[f64; 6],
    ) -> SMatrix<f64, 8, 8> {
        let ph = self.physics();
        // f = (ẋ, ẏ, ẍ, ÿ, ṡ1, u1) over z = (x, y, ẋ, ẏ, s1, ṡ1)
        let lin = [(2, lam[0]), (3, lam[1]), (5, lam[4]), (6, lam[5])];
        let legs = [(leg_state(1), ph.model.foot_x(1))];
        node_hessian(&ph, Phase::Ss, v, &lin, &legs, (lam[2], lam[3]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::transcription::testing::{assert_same, ds_node_state, uniform};
    use nalgebra::SVector;
    use num_dual::hessian;

    /// Both structured Hessians equal num-dual's over all of the element's variables,
    /// at states off the trajectory (legs compressed and extended, either sign of ṡ)
    /// and random multipliers.
    #[test]
    fn structured_hessians_equal_the_full_dual_numbers() {
        let p = Params::builder().k(5e4).c(2e4).build().expect("params");
        let tr = Transcription::new(&p);
        let ph = tr.physics();
        let mut rnd = uniform(11);
        for _ in 0..20 {
            let z = ds_node_state(&mut rnd);
            let (u1, u2, tds) = (20.0 * rnd(), 20.0 * rnd(), 0.1 + 0.05 * rnd());
            let v: [f64; 11] = [z[0], z[1], z[2], z[3], z[4], z[5], z[6], z[7], u1, u2, tds];
            let lam: [f64; 8] = std::array::from_fn(|_| 100.0 * rnd());
            let (_, _, want) = hessian(
                |sv: SVector<_, 11>| ph.defect_ds_node_phi(&std::array::from_fn(|i| sv[i]), &lam),
                &SVector::from(v),
            );
            assert_same("DS", &tr.defect_ds_node_hessian(&v, &lam), &want);
            let w: [f64; 8] = [v[0], v[1], v[2], v[3], v[4], v[5], v[8], v[10]];
            let lam6: [f64; 6] = std::array::from_fn(|k| lam[k]);
            let (_, _, want) = hessian(
                |sv: SVector<_, 8>| ph.defect_ss_node_phi(&std::array::from_fn(|i| sv[i]), &lam6),
                &SVector::from(w),
            );
            assert_same("SS", &tr.defect_ss_node_hessian(&w, &lam6), &want);
        }
    }
}
