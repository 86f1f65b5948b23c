//! The constraints' local Jacobians of the paper's model by hand-derived derivatives.
//!
//! First-order dual numbers over an element's variables (up to 19) carry a vector of
//! that width through every operation; the constraints with their Jacobian were a
//! tenth of a solve. Every element here is linear but for the leg's force components
//! and power, whose gradients come from their jets (`model/second_order.rs`):
//!
//! ```text
//! defect   d = z_b − z_a − (h/2)(f(z_a, u) + f(z_b, u)):
//!          ∂d/∂z_a = −I − (h/2) ∂f/∂z(z_a),  ∂d/∂z_b = I − (h/2) ∂f/∂z(z_b),
//!          ∂d/∂u = −h (the controls' rows),   ∂d/∂T_DS = −(h′/2)(f(z_a, u) + f(z_b, u))
//! power    P(node) − p⁺ + p⁻: ∇P from its jet; at a midpoint ∇P = J_mᵀ ∇P̂ (`mid_hessian.rs`)
//! length   L − L_max: ∇L = e;   force  −F: −∇F;   periodicity: ±1
//! ```
//!
//! The values are the element functions' own (`elements.rs`), so they are the same as
//! without the Jacobian; the Jacobian agrees with num-dual's to rounding (tests below).

use super::element_list::{Element, Placed};
use super::elements::{gather, Physics};
use super::layout::Phase;
use super::problem::Transcription;
use super::rate_derivatives::com_rates;
use nalgebra::SMatrix;

/// ∂f/∂z of a node's rate (`NS` = 8 in double support, 6 in single support; the
/// controls' rows are zero).
fn rate_jacobian<const NS: usize>(
    ph: &Physics<f64>,
    z: &[f64; NS],
    legs: &[usize],
) -> SMatrix<f64, NS, NS> {
    let r = com_rates(ph, z, legs);
    let mut j = SMatrix::<f64, NS, NS>::zeros();
    for k in 0..4 {
        for i in 0..NS {
            j[(k, i)] = r.jf[k][i];
        }
    }
    // ṡ1 (and ṡ2) are states; s̈1 (and s̈2) the controls
    j[(4, 5)] = 1.0;
    if NS == 8 {
        j[(6, 7)] = 1.0;
    }
    j
}

/// A collocation defect's Jacobian over (z_a, z_b, u, T_DS) (`N` = 2·NS + NU + 1), the
/// controls u entering rows `u_rows`.
fn defect_jacobian<const NS: usize, const N: usize>(
    ph: &Physics<f64>,
    phase: Phase,
    v: &[f64; N],
    fa: &[f64; NS],
    fb: &[f64; NS],
    legs: &[usize],
    u_rows: &[usize],
) -> SMatrix<f64, NS, N> {
    let za: [f64; NS] = std::array::from_fn(|i| v[i]);
    let zb: [f64; NS] = std::array::from_fn(|i| v[NS + i]);
    let t = N - 1;
    let h = ph.h_of(phase, v[t]);
    let dh = match phase {
        Phase::Ds => 1.0 / ph.n_ds as f64,
        Phase::Ss => -1.0 / ph.n_ss as f64,
    };
    let (ja, jb) = (rate_jacobian(ph, &za, legs), rate_jacobian(ph, &zb, legs));
    let mut j = SMatrix::<f64, NS, N>::zeros();
    for k in 0..NS {
        for i in 0..NS {
            let d = if i == k { 1.0 } else { 0.0 };
            j[(k, i)] = -d - h * 0.5 * ja[(k, i)];
            j[(k, NS + i)] = d - h * 0.5 * jb[(k, i)];
        }
        j[(k, t)] = -(dh * 0.5) * (fa[k] + fb[k]);
    }
    for (c, &row) in u_rows.iter().enumerate() {
        j[(row, 2 * NS + c)] = -h;
    }
    j
}

impl Transcription {
    /// One element's rows with their Jacobian, pushed in place (the fast path's
    /// [`Transcription::constraints`] in Jacobian mode).
    pub(super) fn put_element_jacobian(
        &self,
        x: &[f64],
        p: &Placed,
        out: &mut super::constraints::ConstraintEval,
    ) {
        let ph = self.physics();
        let model = &self.model;
        let v = &p.vars;
        let n = p.n_rows();
        macro_rules! push {
            ($idx:expr, $val:expr, $jac:expr) => {{
                let jac = $jac;
                self.push_element(out, p.row, &$idx[..], &$val[..], Some(jac.as_slice()), n)
            }};
        }
        match p.element {
            Element::DefectDs { .. } => {
                let idx: [usize; 19] = v[..].try_into().expect("DS defect arity");
                let w = gather(x, &idx);
                let za: [f64; 8] = std::array::from_fn(|i| w[i]);
                let zb: [f64; 8] = std::array::from_fn(|i| w[8 + i]);
                let fa = model.rhs_ds(&za, w[16], w[17]);
                let fb = model.rhs_ds(&zb, w[16], w[17]);
                let val = self.defect_ds(&w);
                push!(
                    idx,
                    val,
                    defect_jacobian(&ph, Phase::Ds, &w, &fa, &fb, &[1, 2], &[5, 7])
                )
            }
            Element::DefectSs { .. } => {
                let idx: [usize; 14] = v[..].try_into().expect("SS defect arity");
                let w = gather(x, &idx);
                let za: [f64; 6] = std::array::from_fn(|i| w[i]);
                let zb: [f64; 6] = std::array::from_fn(|i| w[6 + i]);
                let fa = model.rhs_ss(&za, w[12]);
                let fb = model.rhs_ss(&zb, w[12]);
                let val = self.defect_ss(&w);
                push!(
                    idx,
                    val,
                    defect_jacobian(&ph, Phase::Ss, &w, &fa, &fb, &[1], &[5])
                )
            }
            Element::Periodic => {
                let idx: [usize; 12] = v[..].try_into().expect("periodicity arity");
                let val = self.periodic(&gather(x, &idx));
                let jac = SMatrix::<f64, 6, 12>::from_fn(|k, i| {
                    if i == k {
                        -1.0
                    } else if i == 6 + k {
                        1.0
                    } else {
                        0.0
                    }
                });
                push!(idx, val, jac)
            }
            Element::Power { leg, point } if point % 2 == 0 => {
                let idx: [usize; 8] = v[..].try_into().expect("node power arity");
                let w = gather(x, &idx);
                let core = [w[0], w[1], w[2], w[3], w[4], w[5]];
                let foot = model.foot_x(leg);
                let jet = model.leg_power_jet(&[w[0], w[1], w[2], w[3]], w[4], w[5], foot);
                let val = [self.power_node(&core, foot) - w[6] + w[7]];
                let jac = SMatrix::<f64, 1, 8>::from_fn(|_, i| match i {
                    0..=5 => jet.grad[i],
                    6 => -1.0,
                    _ => 1.0,
                });
                push!(idx, val, jac)
            }
            Element::Power { leg, point } if point / 2 < self.layout.n_ds => {
                let idx: [usize; 19] = v[..].try_into().expect("DS midpoint power arity");
                let w = gather(x, &idx);
                let core: [f64; 17] = std::array::from_fn(|i| w[i]);
                let grad = self.power_mid_ds_gradient(&core, leg);
                let val = [self.power_mid_ds(&core, leg) - w[17] + w[18]];
                let jac = SMatrix::<f64, 1, 19>::from_fn(|_, i| match i {
                    0..=16 => grad[i],
                    17 => -1.0,
                    _ => 1.0,
                });
                push!(idx, val, jac)
            }
            Element::Power { .. } => {
                let idx: [usize; 15] = v[..].try_into().expect("SS midpoint power arity");
                let w = gather(x, &idx);
                let core: [f64; 13] = std::array::from_fn(|i| w[i]);
                let grad = self.power_mid_ss_gradient(&core);
                let val = [self.power_mid_ss(&core) - w[13] + w[14]];
                let jac = SMatrix::<f64, 1, 15>::from_fn(|_, i| match i {
                    0..=12 => grad[i],
                    13 => -1.0,
                    _ => 1.0,
                });
                push!(idx, val, jac)
            }
            Element::LegLength { leg, .. } => {
                let idx: [usize; 2] = v[..].try_into().expect("leg length arity");
                let jet = model.leg_length_jet(x[idx[0]], x[idx[1]], model.foot_x(leg));
                let val = [
                    model.leg_length(x[idx[0]], x[idx[1]], model.foot_x(leg)) - self.params.l_max
                ];
                push!(idx, val, SMatrix::<f64, 1, 2>::from_fn(|_, i| jet.grad[i]))
            }
            Element::LegForce { .. } => {
                let idx: [usize; 2] = v[..].try_into().expect("leg force arity");
                let jet = model.law.jet(x[idx[0]], x[idx[1]]);
                let val = [-model.leg_force(x[idx[0]], x[idx[1]])];
                push!(idx, val, SMatrix::<f64, 1, 2>::from_fn(|_, i| -jet.grad[i]))
            }
            Element::Boundary { .. } => unreachable!("the paper's model has no boundary rows"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::transcription::testing::{assert_same, ds_node_state, uniform};
    use nalgebra::SVector;
    use num_dual::{gradient, jacobian};

    /// Every hand-derived local Jacobian equals num-dual's on the element function.
    #[test]
    fn hand_derived_jacobians_equal_the_dual_numbers() {
        let p = Params::builder().k(5e4).c(2e4).build().expect("params");
        let tr = Transcription::new(&p);
        let ph = tr.physics();
        let mut rnd = uniform(29);
        for _ in 0..20 {
            let (a, b) = (ds_node_state(&mut rnd), ds_node_state(&mut rnd));
            let (u1, u2, tds) = (20.0 * rnd(), 20.0 * rnd(), 0.1 + 0.05 * rnd());
            let v: [f64; 19] = std::array::from_fn(|i| match i {
                0..=7 => a[i],
                8..=15 => b[i - 8],
                16 => u1,
                17 => u2,
                _ => tds,
            });
            let fa = ph.model.rhs_ds(&a, u1, u2);
            let fb = ph.model.rhs_ds(&b, u1, u2);
            let (_, want) = jacobian(
                |sv: SVector<_, 19>| SVector::from(tr.defect_ds(&std::array::from_fn(|i| sv[i]))),
                &SVector::from(v),
            );
            let got = defect_jacobian(&ph, Phase::Ds, &v, &fa, &fb, &[1, 2], &[5, 7]);
            assert_same("DS defect", &got, &want);
            let w: [f64; 14] = std::array::from_fn(|i| match i {
                0..=5 => a[i],
                6..=11 => b[i - 6],
                12 => u1,
                _ => tds,
            });
            let (za, zb): ([f64; 6], [f64; 6]) =
                (std::array::from_fn(|i| a[i]), std::array::from_fn(|i| b[i]));
            let (fa, fb) = (ph.model.rhs_ss(&za, u1), ph.model.rhs_ss(&zb, u1));
            let (_, want) = jacobian(
                |sv: SVector<_, 14>| SVector::from(tr.defect_ss(&std::array::from_fn(|i| sv[i]))),
                &SVector::from(w),
            );
            assert_same(
                "SS defect",
                &defect_jacobian(&ph, Phase::Ss, &w, &fa, &fb, &[1], &[5]),
                &want,
            );
            for leg in [1, 2] {
                let core: [f64; 17] = std::array::from_fn(|i| v[if i == 16 { 18 } else { i }]);
                let (_, want) = gradient(
                    |sv: SVector<_, 17>| tr.power_mid_ds(&std::array::from_fn(|i| sv[i]), leg),
                    &SVector::from(core),
                );
                let got = tr.power_mid_ds_gradient(&core, leg);
                assert_same("DS midpoint power", &got.transpose(), &want.transpose());
            }
            let core: [f64; 13] = std::array::from_fn(|i| w[if i == 12 { 13 } else { i }]);
            let (_, want) = gradient(
                |sv: SVector<_, 13>| tr.power_mid_ss(&std::array::from_fn(|i| sv[i])),
                &SVector::from(core),
            );
            assert_same(
                "SS midpoint power",
                &tr.power_mid_ss_gradient(&core).transpose(),
                &want.transpose(),
            );
        }
    }
}
