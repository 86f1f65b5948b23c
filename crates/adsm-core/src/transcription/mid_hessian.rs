//! Exact Hessians of the midpoint power elements by the chain rule.
//!
//! A leg's power at an interval's midpoint sees both nodes' states and T_DS (17
//! variables in double support, 13 in single support), but only through the six
//! midpoint values m = (x, y, ẋ, ẏ, s, ṡ) of the interpolant: P(v) = P̂(m(v)). Dual
//! numbers of second order over all of v cost O(17²) per operation, and these elements
//! were 70 % of the Lagrangian Hessian's evaluation. Here
//!
//! ```text
//! ∇²P = J_mᵀ ∇²P̂ J_m + Σ_k ∂P̂/∂m_k · ∇²m_k
//! ```
//!
//! with ∇²P̂ from the power's hand-derived jet ([`crate::model::Model::leg_power_jet`]), and m's first and second derivatives
//! from two passes, one per node (over its state and T_DS). Two passes suffice because
//! the interpolant is a sum of one part per node,
//! `(a + b)/2 + h(T_DS)·(ḟ(z_a) − ḟ(z_b))/8`: no second derivative couples z_a and z_b.
//! Both passes see the whole dependence on T_DS (the other node held fixed), so
//! ∂m/∂T_DS and ∂²m/∂T_DS² are taken from the first one. Within a pass m is linear in
//! the node's state and rate given h, which is linear in T_DS; only the CoM
//! acceleration is nonlinear, and each leg's share of it sees only (x, y, s, ṡ), so a
//! pass needs the derivatives over those four per leg, from the force components' jets
//! ([`crate::model::Model::leg_force_xy_jet`]; dual numbers over all 9 (7) of the node's
//! variables it took 8 % of a damping-sweep solve; the Hessian phase of the
//! cost-model set fell 786 → 589 ms with this).

use super::elements::Physics;
use super::layout::Phase;
use super::problem::Transcription;
use super::rate_derivatives::{com_rates, ComRates};
use crate::model::{leg_state, Jet, ScalarOver};
use nalgebra::{SMatrix, SVector};

/// [`Physics::mid_power`]'s jet: leg `leg`'s power at the midpoint values m.
fn mid_power_jet(ph: &Physics<f64>, m: &[f64; 6], leg: usize) -> Jet<6> {
    ph.model
        .leg_power_jet(&[m[0], m[1], m[2], m[3]], m[4], m[5], ph.model.foot_x(leg))
}

/// The midpoint map of one interval kind (`NS` state variables per node) and the
/// leg's power of it.
trait MidMap<const NS: usize> {
    fn physics(&self) -> &Physics<f64>;
    fn phase(&self) -> Phase;
    fn mid<D: ScalarOver<f64>>(&self, za: &[D; NS], zb: &[D; NS], tds: D) -> [D; 6];
    /// A node's state rate (without the controls, which enter no midpoint).
    fn rate(&self, z: &[f64; NS]) -> [f64; NS];
    /// The legs on the ground.
    fn legs(&self) -> &'static [usize];
    /// The power's leg.
    fn power_leg(&self) -> usize;
    /// The power's value, gradient and Hessian over the midpoint values.
    fn power_jet(&self, m: &[f64; 6]) -> Jet<6>;
}

/// Leg `leg`'s midpoint in a double-support interval.
struct DsMid<'a>(&'a Physics<f64>, usize);
/// Leg 1's midpoint in a single-support interval.
struct SsMid<'a>(&'a Physics<f64>);

impl MidMap<8> for DsMid<'_> {
    fn physics(&self) -> &Physics<f64> {
        self.0
    }
    fn phase(&self) -> Phase {
        Phase::Ds
    }
    fn mid<D: ScalarOver<f64>>(&self, za: &[D; 8], zb: &[D; 8], tds: D) -> [D; 6] {
        self.0.mid_ds(za, zb, tds, self.1)
    }
    fn rate(&self, z: &[f64; 8]) -> [f64; 8] {
        self.0.rate_ds(z)
    }
    fn legs(&self) -> &'static [usize] {
        &[1, 2]
    }
    fn power_leg(&self) -> usize {
        self.1
    }
    fn power_jet(&self, m: &[f64; 6]) -> Jet<6> {
        mid_power_jet(self.0, m, self.1)
    }
}

impl MidMap<6> for SsMid<'_> {
    fn physics(&self) -> &Physics<f64> {
        self.0
    }
    fn phase(&self) -> Phase {
        Phase::Ss
    }
    fn mid<D: ScalarOver<f64>>(&self, za: &[D; 6], zb: &[D; 6], tds: D) -> [D; 6] {
        self.0.mid_ss(za, zb, tds)
    }
    fn rate(&self, z: &[f64; 6]) -> [f64; 6] {
        self.0.rate_ss(z)
    }
    fn legs(&self) -> &'static [usize] {
        &[1]
    }
    fn power_leg(&self) -> usize {
        1
    }
    fn power_jet(&self, m: &[f64; 6]) -> Jet<6> {
        mid_power_jet(self.0, m, 1)
    }
}

impl Transcription {
    /// Exact Hessian of [`Physics::power_mid_ds`] at v = (z_j(8), z_{j+1}(8), T_DS).
    pub(super) fn power_mid_ds_hessian(&self, v: &[f64; 17], leg: usize) -> SMatrix<f64, 17, 17> {
        mid_power_hessian::<_, 8, 17>(&DsMid(&self.physics(), leg), v)
    }

    /// Exact Hessian of [`Physics::power_mid_ss`] at v = (z_j(6), z_{j+1}(6), T_DS).
    pub(super) fn power_mid_ss_hessian(&self, v: &[f64; 13]) -> SMatrix<f64, 13, 13> {
        mid_power_hessian::<_, 6, 13>(&SsMid(&self.physics()), v)
    }

    /// The gradient of [`Physics::power_mid_ds`] at v = (z_j(8), z_{j+1}(8), T_DS).
    pub(super) fn power_mid_ds_gradient(&self, v: &[f64; 17], leg: usize) -> SVector<f64, 17> {
        mid_power_gradient::<_, 8, 17>(&DsMid(&self.physics(), leg), v)
    }

    /// The gradient of [`Physics::power_mid_ss`] at v = (z_j(6), z_{j+1}(6), T_DS).
    pub(super) fn power_mid_ss_gradient(&self, v: &[f64; 13]) -> SVector<f64, 13> {
        mid_power_gradient::<_, 6, 13>(&SsMid(&self.physics()), v)
    }
}

/// What one node contributes to m's derivatives (over its state and T_DS, the other
/// node's state held at its value).
///
/// With h = h(T_DS) (linear, slope h′) and the node's rate f(z) = (ẋ, ẏ, ẍ, ÿ, …),
/// m_k = (z_a,k + z_b,k)/2 + h·(f_k(z_a) − f_k(z_b))/8 for the CoM (k < 4), the
/// leg's s the same with ṡ as its rate, and ṡ's midpoint the mean. Only ẍ and ÿ are
/// nonlinear ([`com_rates`]).
struct NodePass<const NS: usize> {
    /// The CoM rates' Jacobian over the node's state.
    jf: [[f64; NS]; 4],
    /// ẍ's and ÿ's Hessians over the node's state.
    hf: [SMatrix<f64, NS, NS>; 2],
    /// The sign of the node's rate in the interpolant (+1 for node a, −1 for node b).
    sign: f64,
    /// h and h′.
    h: f64,
    dh: f64,
}

impl<const NS: usize> NodePass<NS> {
    fn new<M: MidMap<NS>>(map: &M, z: &[f64; NS], tds: f64, node_b: bool) -> Self {
        let ph = map.physics();
        let h = ph.h_of(map.phase(), tds);
        let dh = match map.phase() {
            Phase::Ds => 1.0 / ph.n_ds as f64,
            Phase::Ss => -1.0 / ph.n_ss as f64,
        };
        let sign = if node_b { -1.0 } else { 1.0 };
        let ComRates { jf, hf } = com_rates(ph, z, map.legs());
        NodePass {
            jf,
            hf,
            sign,
            h,
            dh,
        }
    }

    /// ∂m_k/∂(the node's state variable i) (i < NS).
    fn dm(&self, k: usize, i: usize, power_leg: (usize, usize)) -> f64 {
        let (is, isd) = power_leg;
        match k {
            0..=3 => {
                let base = if i == k { 0.5 } else { 0.0 };
                base + self.sign * self.h * 0.125 * self.jf[k][i]
            }
            4 if i == is => 0.5,
            4 if i == isd => self.sign * self.h * 0.125,
            5 if i == isd => 0.5,
            _ => 0.0,
        }
    }

    /// Adds Σ_k g_k ∂²m_k over the node's variables to `out` at columns `col(i)`
    /// (T_DS at `t`), in k order; the (T_DS, T_DS) entry is zero.
    fn add_second<const N: usize>(
        &self,
        g: &SVector<f64, 6>,
        power_leg: (usize, usize),
        col: impl Fn(usize) -> usize,
        t: usize,
        out: &mut SMatrix<f64, N, N>,
    ) {
        for k in 0..6 {
            let gk = g[k];
            if gk == 0.0 {
                continue;
            }
            match k {
                0..=3 => {
                    for i in 0..NS {
                        let cross = gk * (self.sign * self.dh * 0.125 * self.jf[k][i]);
                        out[(col(i), t)] += cross;
                        out[(t, col(i))] += cross;
                    }
                    if k >= 2 {
                        for i in 0..NS {
                            for j in 0..NS {
                                out[(col(i), col(j))] +=
                                    gk * (self.sign * self.h * 0.125 * self.hf[k - 2][(i, j)]);
                            }
                        }
                    }
                }
                4 => {
                    let cross = gk * (self.sign * self.dh * 0.125);
                    out[(col(power_leg.1), t)] += cross;
                    out[(t, col(power_leg.1))] += cross;
                }
                _ => {}
            }
        }
    }
}

/// m's Jacobian over v = (z_a, z_b, T_DS) from both nodes' passes.
fn mid_jacobian<M: MidMap<NS>, const NS: usize, const N: usize>(
    map: &M,
    za: &[f64; NS],
    zb: &[f64; NS],
    pa: &NodePass<NS>,
    pb: &NodePass<NS>,
) -> SMatrix<f64, 6, N> {
    let (fa, fb) = (map.rate(za), map.rate(zb));
    let leg = leg_state(map.power_leg());
    let dh = pa.dh;
    let mut jm = SMatrix::<f64, 6, N>::zeros();
    for k in 0..6 {
        for i in 0..NS {
            jm[(k, i)] = pa.dm(k, i, leg);
            jm[(k, NS + i)] = pb.dm(k, i, leg);
        }
        jm[(k, N - 1)] = match k {
            0..=3 => dh * 0.125 * (fa[k] - fb[k]),
            4 => dh * 0.125 * (za[leg.1] - zb[leg.1]),
            _ => 0.0,
        };
    }
    jm
}

/// What both derivatives of P(v) = P̂(m(v)) at v = (z_a, z_b, T_DS) are made of:
/// P̂'s jet at m, both nodes' passes and m's Jacobian J_m.
struct MidChain<const NS: usize, const N: usize> {
    p: Jet<6>,
    pa: NodePass<NS>,
    pb: NodePass<NS>,
    jm: SMatrix<f64, 6, N>,
}

impl<const NS: usize, const N: usize> MidChain<NS, N> {
    fn at<M: MidMap<NS>>(map: &M, v: &[f64; N]) -> Self {
        debug_assert!(N == 2 * NS + 1);
        let za: [f64; NS] = std::array::from_fn(|i| v[i]);
        let zb: [f64; NS] = std::array::from_fn(|i| v[NS + i]);
        let tds = v[N - 1];
        let p = map.power_jet(&map.mid(&za, &zb, tds));
        let pa = NodePass::new(map, &za, tds, false);
        let pb = NodePass::new(map, &zb, tds, true);
        let jm = mid_jacobian::<M, NS, N>(map, &za, &zb, &pa, &pb);
        MidChain { p, pa, pb, jm }
    }
}

/// The gradient J_mᵀ∇P̂ of P(v) = P̂(m(v)) over v = (z_a, z_b, T_DS), `N` = 2·NS + 1.
fn mid_power_gradient<M: MidMap<NS>, const NS: usize, const N: usize>(
    map: &M,
    v: &[f64; N],
) -> SVector<f64, N> {
    let c = MidChain::<NS, N>::at(map, v);
    c.jm.transpose() * c.p.grad
}

/// The Hessian of P(v) = P̂(m(v)) over v = (z_a, z_b, T_DS), `N` = 2·NS + 1.
fn mid_power_hessian<M: MidMap<NS>, const NS: usize, const N: usize>(
    map: &M,
    v: &[f64; N],
) -> SMatrix<f64, N, N> {
    let c = MidChain::<NS, N>::at(map, v);
    let mut h = c.jm.transpose() * c.p.hess * c.jm;
    // Σ_k g_k ∇²m_k: no second derivative couples z_a and z_b, and only node a's pass
    // is counted in the (T_DS, T_DS) entry (zero in both)
    let leg = leg_state(map.power_leg());
    c.pa.add_second(&c.p.grad, leg, |i| i, N - 1, &mut h);
    c.pb.add_second(&c.p.grad, leg, |i| NS + i, N - 1, &mut h);
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::transcription::testing::{assert_same, ds_node_state, uniform};
    use nalgebra::SVector;
    use num_dual::hessian;

    /// (z_a, z_b, T_DS) of one element, each node's state NS = (N − 1)/2 long.
    fn element<const N: usize>(a: &[f64], b: &[f64], tds: f64) -> [f64; N] {
        let ns = (N - 1) / 2;
        std::array::from_fn(|i| match i {
            _ if i < ns => a[i],
            _ if i < 2 * ns => b[i - ns],
            _ => tds,
        })
    }

    /// Both chain-rule Hessians equal num-dual's over all of the element's variables,
    /// at states off the trajectory (both legs loaded and unloaded, either sign of ṡ).
    #[test]
    fn chain_rule_hessians_equal_the_full_dual_numbers() {
        let p = Params::builder().k(5e4).c(2e4).build().expect("params");
        let tr = Transcription::new(&p);
        let ph = tr.physics();
        let mut rnd = uniform(7);
        for _ in 0..20 {
            let (a, b) = (ds_node_state(&mut rnd), ds_node_state(&mut rnd));
            let tds = 0.1 + 0.05 * rnd();
            let v: [f64; 17] = element(&a, &b, tds);
            for leg in [1, 2] {
                let (_, _, want) = hessian(
                    |sv: SVector<_, 17>| ph.power_mid_ds(&std::array::from_fn(|i| sv[i]), leg),
                    &SVector::from(v),
                );
                assert_same(
                    &format!("DS leg {leg}"),
                    &tr.power_mid_ds_hessian(&v, leg),
                    &want,
                );
            }
            let w: [f64; 13] = element(&a[..6], &b[..6], tds);
            let (_, _, want) = hessian(
                |sv: SVector<_, 13>| ph.power_mid_ss(&std::array::from_fn(|i| sv[i])),
                &SVector::from(w),
            );
            assert_same("SS", &tr.power_mid_ss_hessian(&w), &want);
        }
    }
}
