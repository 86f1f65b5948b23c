//! Exact Hessians of J_f's residuals by their structure.
//!
//! A residual (`Physics::jf_residual`) is a weighted second difference of the leg
//! force at three samples, over v = (s, ṡ) of each sample, then T_DS:
//!
//! ```text
//! r = a·((f2 − f1)/h1 − (f1 − f0)/h0),  a = sqrt((h0 + h1)/2)·2/(h0 + h1)
//!   = Σ_i β_i(T_DS)·F(s_i, ṡ_i),         β0 = a/h0, β1 = −a/h0 − a/h1, β2 = a/h1
//! ∂²r/∂(s_i, ṡ_i)² = β_i ∇²F,   ∂²r/∂(s_i, ṡ_i)∂T_DS = β_i′ ∇F,   ∂²r/∂T_DS² = Σ β_i″ F_i
//! ```
//!
//! (no second derivative couples two samples), with the law's derivatives from
//! [`crate::model::LegLaw::jet`] and the β's (functions of T_DS alone) from
//! second-order dual numbers of one variable. num-dual's numbers over all seven
//! variables were a fifth of the Lagrangian Hessian's evaluation at alpha > 0.

use super::elements::Physics;
use super::layout::Phase;
use nalgebra::SMatrix;
use num_dual::{Dual2_64, DualNum};

impl Physics<f64> {
    /// The Hessian of [`Physics::jf_residual`] at v = (s0, ṡ0, s1, ṡ1, s2, ṡ2, T_DS).
    pub(crate) fn jf_residual_hessian(
        &self,
        v: &[f64; 7],
        g0: Phase,
        g1: Phase,
    ) -> SMatrix<f64, 7, 7> {
        let t = Dual2_64::from_re(v[6]).derivative();
        let h0 = self.h_of(g0, t);
        let h1 = self.h_of(g1, t);
        let a = ((h0 + h1) * 0.5).sqrt() * 2.0 / (h0 + h1);
        let beta = [a / h0, -(a / h0) - a / h1, a / h1];
        let mut out = SMatrix::<f64, 7, 7>::zeros();
        let mut tt = 0.0;
        for (i, b) in beta.iter().enumerate() {
            let f = self.model.law.jet(v[2 * i], v[2 * i + 1]);
            for j in 0..2 {
                for k in 0..2 {
                    out[(2 * i + j, 2 * i + k)] = b.re * f.hess[(j, k)];
                }
                out[(2 * i + j, 6)] = b.v1 * f.grad[j];
                out[(6, 2 * i + j)] = b.v1 * f.grad[j];
            }
            tt += b.v2 * f.value;
        }
        out[(6, 6)] = tt;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::transcription::problem::Transcription;
    use crate::transcription::testing::{assert_same, uniform};
    use nalgebra::SVector;
    use num_dual::hessian;

    /// The structured Hessian equals num-dual's over all seven variables, for every
    /// pair of gap phases, at forces of either sign.
    #[test]
    fn structured_hessian_equals_the_full_dual_numbers() {
        let p = Params::builder().k(5e4).c(2e4).build().expect("params");
        let tr = Transcription::new(&p);
        let ph = tr.physics();
        let mut rnd = uniform(23);
        for _ in 0..20 {
            let v: [f64; 7] = std::array::from_fn(|i| {
                if i == 6 {
                    0.1 + 0.05 * rnd()
                } else if i % 2 == 0 {
                    0.04 * rnd()
                } else {
                    rnd()
                }
            });
            for (g0, g1) in [
                (Phase::Ds, Phase::Ds),
                (Phase::Ds, Phase::Ss),
                (Phase::Ss, Phase::Ds),
                (Phase::Ss, Phase::Ss),
            ] {
                let (_, _, want) = hessian(
                    |sv: SVector<_, 7>| ph.jf_residual(&std::array::from_fn(|i| sv[i]), g0, g1),
                    &SVector::from(v),
                );
                assert_same("J_f residual", &ph.jf_residual_hessian(&v, g0, g1), &want);
            }
        }
    }
}
