//! The element functions, in physical units and generic over the scalar: collocation
//! defects, periodicity, powers, J_f's residuals.

use super::layout::Phase;
use super::problem::Transcription;
use crate::model::{hermite_mid, leg_state, Model, Param, Scalar, ScalarOver};
use nalgebra::SVector;

pub(super) fn gather<const M: usize>(x: &[f64], idx: &[usize; M]) -> [f64; M] {
    std::array::from_fn(|i| x[idx[i]])
}

pub(super) fn to_arr<D: Copy, const M: usize>(sv: &SVector<D, M>) -> [D; M] {
    std::array::from_fn(|i| sv[i])
}

/// What the element functions read of the problem: the model, the step time and the
/// mesh. `P` is the parameters' type: `f64` for every solve ([`Transcription::physics`]),
/// a dual number where [`crate::sensitivity`] differentiates by k, c, T and the step
/// length.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Physics<P> {
    /// Model constants (the force law's k, c and the step length of type `P`).
    pub model: Model<P>,
    /// Step time T (s).
    pub step_time: P,
    /// Double-support intervals.
    pub n_ds: usize,
    /// Single-support intervals.
    pub n_ss: usize,
}

impl<P: Param> Physics<P> {
    /// Interval length of a phase for a given T_DS (as [`Transcription::h_of`]).
    pub(crate) fn h_of<D: ScalarOver<P>>(&self, phase: Phase, tds: D) -> D {
        match phase {
            Phase::Ds => tds / self.n_ds as f64,
            Phase::Ss => (-tds + self.step_time) / self.n_ss as f64,
        }
    }

    pub(crate) fn defect_ds<D: ScalarOver<P>>(&self, v: &[D; 19]) -> [D; 8] {
        let za: [D; 8] = std::array::from_fn(|i| v[i]);
        let zb: [D; 8] = std::array::from_fn(|i| v[8 + i]);
        let h = self.h_of(Phase::Ds, v[18]);
        let fa = self.model.rhs_ds(&za, v[16], v[17]);
        let fb = self.model.rhs_ds(&zb, v[16], v[17]);
        std::array::from_fn(|k| zb[k] - za[k] - h * 0.5 * (fa[k] + fb[k]))
    }

    pub(crate) fn defect_ss<D: ScalarOver<P>>(&self, v: &[D; 14]) -> [D; 6] {
        let za: [D; 6] = std::array::from_fn(|i| v[i]);
        let zb: [D; 6] = std::array::from_fn(|i| v[6 + i]);
        let h = self.h_of(Phase::Ss, v[13]);
        let fa = self.model.rhs_ss(&za, v[12]);
        let fb = self.model.rhs_ss(&zb, v[12]);
        std::array::from_fn(|k| zb[k] - za[k] - h * 0.5 * (fa[k] + fb[k]))
    }

    /// −(h/2)·λᵀ f(z, u) for one node of a DS interval: v = (z(8), u1, u2, T_DS). Its
    /// Hessian is taken by its structure (`node_hessian.rs`), tested against this.
    #[cfg(test)]
    pub(crate) fn defect_ds_node_phi<D: ScalarOver<P>>(&self, v: &[D; 11], lam: &[f64; 8]) -> D {
        let z: [D; 8] = std::array::from_fn(|i| v[i]);
        let f = self.model.rhs_ds(&z, v[8], v[9]);
        let h = self.h_of(Phase::Ds, v[10]);
        let mut acc = D::from(0.0);
        for k in 0..8 {
            acc += f[k] * lam[k];
        }
        -h * 0.5 * acc
    }

    /// −(h/2)·λᵀ f(z, u) for one node of an SS interval: v = (z(6), u1, T_DS).
    #[cfg(test)]
    pub(crate) fn defect_ss_node_phi<D: ScalarOver<P>>(&self, v: &[D; 8], lam: &[f64; 6]) -> D {
        let z: [D; 6] = std::array::from_fn(|i| v[i]);
        let f = self.model.rhs_ss(&z, v[6]);
        let h = self.h_of(Phase::Ss, v[7]);
        let mut acc = D::from(0.0);
        for k in 0..6 {
            acc += f[k] * lam[k];
        }
        -h * 0.5 * acc
    }

    pub(crate) fn periodic<D: ScalarOver<P>>(&self, v: &[D; 12]) -> [D; 6] {
        let mut c: [D; 6] = std::array::from_fn(|k| v[6 + k] - v[k]);
        c[0] = c[0] - self.model.step_length;
        c
    }

    /// Power of a leg at a node: v = (x, y, ẋ, ẏ, s, ṡ).
    pub(crate) fn power_node<D: ScalarOver<P>>(&self, v: &[D; 6], foot: P) -> D {
        self.model
            .leg_power(&[v[0], v[1], v[2], v[3]], v[4], v[5], foot)
    }

    /// Power of leg `leg` at the midpoint of a DS interval: v = (z_j(8), z_{j+1}(8), T_DS).
    pub(crate) fn power_mid_ds<D: ScalarOver<P>>(&self, v: &[D; 17], leg: usize) -> D {
        let za: [D; 8] = std::array::from_fn(|i| v[i]);
        let zb: [D; 8] = std::array::from_fn(|i| v[8 + i]);
        let m = self.mid_ds(&za, &zb, v[16], leg);
        self.mid_power(&m, self.model.foot_x(leg))
    }

    /// Power of leg 1 at the midpoint of an SS interval: v = (z_j(6), z_{j+1}(6), T_DS).
    pub(crate) fn power_mid_ss<D: ScalarOver<P>>(&self, v: &[D; 13]) -> D {
        let za: [D; 6] = std::array::from_fn(|i| v[i]);
        let zb: [D; 6] = std::array::from_fn(|i| v[6 + i]);
        let m = self.mid_ss(&za, &zb, v[12]);
        self.mid_power(&m, self.model.foot_x(1))
    }

    /// What a leg's midpoint power sees in a DS interval: the interpolant's
    /// (x, y, ẋ, ẏ, s, ṡ) of leg `leg` at the midpoint, from both nodes' states and T_DS.
    pub(crate) fn mid_ds<D: ScalarOver<P>>(
        &self,
        za: &[D; 8],
        zb: &[D; 8],
        tds: D,
        leg: usize,
    ) -> [D; 6] {
        let h = self.h_of(Phase::Ds, tds);
        let (fa, fb) = (self.rate_ds(za), self.rate_ds(zb));
        let (is, isd) = leg_state(leg);
        Self::mid_values(za, zb, &fa, &fb, h, is, isd)
    }

    /// The state's rate in a DS interval without the controls (they enter no
    /// midpoint): `rhs_ds(z, 0, 0)`.
    pub(crate) fn rate_ds<D: ScalarOver<P>>(&self, z: &[D; 8]) -> [D; 8] {
        let zero = D::from(0.0);
        self.model.rhs_ds(z, zero, zero)
    }

    /// The same for leg 1 in an SS interval.
    pub(crate) fn mid_ss<D: ScalarOver<P>>(&self, za: &[D; 6], zb: &[D; 6], tds: D) -> [D; 6] {
        let h = self.h_of(Phase::Ss, tds);
        let (fa, fb) = (self.rate_ss(za), self.rate_ss(zb));
        Self::mid_values(za, zb, &fa, &fb, h, 4, 5)
    }

    /// The state's rate in an SS interval without the control: `rhs_ss(z, 0)`.
    pub(crate) fn rate_ss<D: ScalarOver<P>>(&self, z: &[D; 6]) -> [D; 6] {
        self.model.rhs_ss(z, D::from(0.0))
    }

    /// Hermite midpoints of the CoM state and of the leg's s (whose rate is ṡ), and ṡ's
    /// trapezoidal midpoint.
    fn mid_values<D: ScalarOver<P>, const NS: usize>(
        za: &[D; NS],
        zb: &[D; NS],
        fa: &[D; NS],
        fb: &[D; NS],
        h: D,
        is: usize,
        isd: usize,
    ) -> [D; 6] {
        let com: [D; 4] = std::array::from_fn(|k| hermite_mid(za[k], zb[k], fa[k], fb[k], h));
        let s = hermite_mid(za[is], zb[is], za[isd], zb[isd], h);
        let sd = (za[isd] + zb[isd]) * 0.5;
        [com[0], com[1], com[2], com[3], s, sd]
    }

    /// A leg's power from its midpoint values m = (x, y, ẋ, ẏ, s, ṡ).
    pub(crate) fn mid_power<D: ScalarOver<P>>(&self, m: &[D; 6], foot: P) -> D {
        self.model
            .leg_power(&[m[0], m[1], m[2], m[3]], m[4], m[5], foot)
    }

    /// J_f residual r_i = sqrt(w_i)·D2_i: v = (s, ṡ) of samples i−1, i, i+1, then T_DS.
    pub(crate) fn jf_residual<D: ScalarOver<P>>(&self, v: &[D; 7], g0: Phase, g1: Phase) -> D {
        let f0 = self.model.leg_force(v[0], v[1]);
        let f1 = self.model.leg_force(v[2], v[3]);
        let f2 = self.model.leg_force(v[4], v[5]);
        let h0 = self.h_of(g0, v[6]);
        let h1 = self.h_of(g1, v[6]);
        let d2 = ((f2 - f1) / h1 - (f1 - f0) / h0) * 2.0 / (h0 + h1);
        ((h0 + h1) * 0.5).sqrt() * d2
    }
}

impl Transcription {
    /// The element functions' view of this problem, with `f64` parameters.
    pub(crate) fn physics(&self) -> Physics<f64> {
        Physics {
            model: self.model,
            step_time: self.step_time,
            n_ds: self.layout.n_ds,
            n_ss: self.layout.n_ss,
        }
    }

    pub(super) fn defect_ds<D: Scalar>(&self, v: &[D; 19]) -> [D; 8] {
        self.physics().defect_ds(v)
    }

    pub(super) fn defect_ss<D: Scalar>(&self, v: &[D; 14]) -> [D; 6] {
        self.physics().defect_ss(v)
    }

    pub(super) fn periodic<D: Scalar>(&self, v: &[D; 12]) -> [D; 6] {
        self.physics().periodic(v)
    }

    pub(super) fn power_node<D: Scalar>(&self, v: &[D; 6], foot: f64) -> D {
        self.physics().power_node(v, foot)
    }

    pub(super) fn power_mid_ds<D: Scalar>(&self, v: &[D; 17], leg: usize) -> D {
        self.physics().power_mid_ds(v, leg)
    }

    pub(super) fn power_mid_ss<D: Scalar>(&self, v: &[D; 13]) -> D {
        self.physics().power_mid_ss(v)
    }

    pub(super) fn jf_residual<D: Scalar>(&self, v: &[D; 7], g0: Phase, g1: Phase) -> D {
        self.physics().jf_residual(v, g0, g1)
    }
}
