//! The generic path: the values, Jacobians, Hessians and θ-derivatives of a
//! [`WalkingModel`](crate::model::WalkingModel)'s elements (their bodies in
//! `shape.rs`), by num-dual at the fixed widths of [`crate::model::dual`]
//! (docs/formulation.md §5 and §8).

use super::element_list::{generic_vars as vars, Element, JfElement, Placed};
use super::layout::Phase;
use super::problem::Transcription;
use super::shape::{theta_of, Shape};
use crate::model::dual::{D2Small, D1, D2, N, N_SMALL};
use crate::model::Free;
use crate::params::Params;
use nalgebra::{DMatrix, DVector, SVector};
use num_dual::{hessian, jacobian};

/// Values and, when asked, the Jacobian (row-major, `out × vars`) of a function of an
/// element's variables, by first-order dual numbers.
pub fn values_jacobian(
    x: &[f64],
    want_jac: bool,
    f64_fn: impl Fn(&[f64]) -> Vec<f64>,
    d1_fn: impl Fn(&[D1]) -> Vec<D1>,
) -> (Vec<f64>, Option<DMatrix<f64>>) {
    let m = x.len();
    assert!(m <= N, "a generic element reads {m} > {N} variables");
    if !want_jac {
        return (f64_fn(x), None);
    }
    let xe = SVector::<f64, N>::from_fn(|i, _| if i < m { x[i] } else { 0.0 });
    let (val, jac) = jacobian(
        |sv: SVector<D1, N>| DVector::from_vec(d1_fn(&sv.as_slice()[..m])),
        &xe,
    );
    let jac = DMatrix::from_fn(val.len(), m, |r, c| jac[(r, c)]);
    (val.iter().copied().collect(), Some(jac))
}

/// The Hessian (m × m) of a scalar function of an element's variables, by second-order
/// dual numbers.
pub fn scalar_hessian(x: &[f64], d2_fn: impl Fn(&[D2]) -> D2) -> DMatrix<f64> {
    let m = x.len();
    assert!(m <= N, "a generic element reads {m} > {N} variables");
    let xe = SVector::<f64, N>::from_fn(|i, _| if i < m { x[i] } else { 0.0 });
    let (_, _, h) = hessian(|sv: SVector<D2, N>| d2_fn(&sv.as_slice()[..m]), &xe);
    DMatrix::from_fn(m, m, |a, b| h[(a, b)])
}

/// The generic path's evaluations of the transcription's elements.
impl Transcription {
    /// (k, c, T, L_step) of the generic equations.
    pub(super) fn generic_theta(&self) -> [f64; 4] {
        let (k, c) = self.model_kc;
        [k, c, self.step_time, self.params.step_length]
    }

    fn is_ds_point(&self, e: &Element) -> bool {
        matches!(*e, Element::Power { point, .. } if point / 2 < self.layout.n_ds)
    }

    /// An element's values and (in Jacobian mode) its local Jacobian, column-major.
    pub(super) fn generic_values(
        &self,
        x: &[f64],
        p: &Placed,
        want_jac: bool,
    ) -> (Vec<f64>, Option<DMatrix<f64>>) {
        let xl: Vec<f64> = p.vars.iter().map(|&i| x[i]).collect();
        let eq = self.walking.equations();
        let th = self.generic_theta();
        let ds = self.is_ds_point(&p.element);
        let sh = &self.shape;
        values_jacobian(
            &xl,
            want_jac,
            |v| {
                sh.element(
                    eq.f64(),
                    &theta_of(th, self.walking.rest_length()),
                    &p.element,
                    v,
                    ds,
                )
            },
            |v| {
                sh.element(
                    eq.dual(),
                    &theta_of(th.map(D1::from), self.walking.rest_length()),
                    &p.element,
                    v,
                    ds,
                )
            },
        )
    }

    /// An element's multiplier-weighted Hessian Σ_k w_k ∇²c_k over its variables (the
    /// power slacks, which enter linearly, left out).
    pub(super) fn generic_hessian(
        &self,
        x: &[f64],
        p: &Placed,
        w: &[f64],
    ) -> Vec<(Vec<usize>, DMatrix<f64>)> {
        if let Some(terms) = self.defect_node_hessians(x, p, w) {
            return terms;
        }
        let linear_tail = if matches!(p.element, Element::Power { .. }) {
            2
        } else {
            0
        };
        let idx: Vec<usize> = p.vars[..p.vars.len() - linear_tail].to_vec();
        let xl: Vec<f64> = idx.iter().map(|&i| x[i]).collect();
        let eq = self.walking.equations();
        let th = theta_of(
            self.generic_theta().map(D2::from),
            self.walking.rest_length(),
        );
        let ds = self.is_ds_point(&p.element);
        let h = scalar_hessian(&xl, |v| {
            let mut full = v.to_vec();
            full.extend(std::iter::repeat_n(D2::from(0.0), linear_tail));
            let out = self.shape.element(eq.dual2(), &th, &p.element, &full, ds);
            let mut acc = D2::from(0.0);
            for (o, wk) in out.iter().zip(w) {
                acc += *o * *wk;
            }
            acc
        });
        vec![(idx, h)]
    }

    /// A defect element's Hessian as its two node terms' (each over one node's state,
    /// the controls, T_DS and the free parameters; the defect is otherwise linear), by
    /// the small dual numbers; `None` for other elements or a node term too wide.
    fn defect_node_hessians(
        &self,
        x: &[f64],
        p: &Placed,
        w: &[f64],
    ) -> Option<Vec<(Vec<usize>, DMatrix<f64>)>> {
        let phase = match p.element {
            Element::DefectDs { .. } => Phase::Ds,
            Element::DefectSs { .. } => Phase::Ss,
            _ => return None,
        };
        let width = self.shape.width(Shape::legs(phase));
        let shared = &p.vars[2 * width..];
        if width + shared.len() > N_SMALL {
            return None;
        }
        let eq = self.walking.equations().dual2_small();
        let th = theta_of(
            self.generic_theta().map(D2Small::from),
            self.walking.rest_length(),
        );
        let terms = [&p.vars[..width], &p.vars[width..2 * width]]
            .into_iter()
            .map(|state| {
                let idx: Vec<usize> = state.iter().chain(shared).copied().collect();
                let m = idx.len();
                let xe =
                    SVector::<f64, N_SMALL>::from_fn(|i, _| if i < m { x[idx[i]] } else { 0.0 });
                let (_, _, h) = hessian(
                    |sv: SVector<D2Small, N_SMALL>| {
                        self.shape
                            .defect_node_term(eq, &th, phase, &sv.as_slice()[..m], w)
                    },
                    &xe,
                );
                (idx, DMatrix::from_fn(m, m, |a, b| h[(a, b)]))
            })
            .collect();
        Some(terms)
    }

    /// An element's θ columns (values × 4) and the mixed block ∂²(Σ w_k c_k)/∂v∂θ
    /// (variables × 4), physical.
    pub(super) fn generic_param(
        &self,
        x: &[f64],
        p: &Placed,
        w: &[f64],
    ) -> (Vec<[f64; 4]>, Vec<[f64; 4]>) {
        let m = p.vars.len();
        let mut xe: Vec<f64> = p.vars.iter().map(|&i| x[i]).collect();
        xe.extend(self.generic_theta());
        let eq = self.walking.equations();
        let ds = self.is_ds_point(&p.element);
        let sh = &self.shape;
        let th_of = |v: &[D1]| {
            theta_of(
                [v[m], v[m + 1], v[m + 2], v[m + 3]],
                self.walking.rest_length(),
            )
        };
        let (_, jac) = values_jacobian(
            &xe,
            true,
            |_| unreachable!(),
            |v| sh.element(eq.dual(), &th_of(v), &p.element, &v[..m], ds),
        );
        let jac = jac.expect("Jacobian mode");
        let h = scalar_hessian(&xe, |v| {
            let th = theta_of(
                [v[m], v[m + 1], v[m + 2], v[m + 3]],
                self.walking.rest_length(),
            );
            let out = sh.element(eq.dual2(), &th, &p.element, &v[..m], ds);
            let mut acc = D2::from(0.0);
            for (o, wk) in out.iter().zip(w) {
                acc += *o * *wk;
            }
            acc
        });
        let dth = (0..jac.nrows())
            .map(|k| std::array::from_fn(|j| jac[(k, m + j)]))
            .collect();
        let mixed = (0..m)
            .map(|a| std::array::from_fn(|j| h[(a, m + j)]))
            .collect();
        (dth, mixed)
    }

    /// J_f residual `i`'s variables, value and (when asked) gradient over them.
    pub(super) fn generic_jf_residual(
        &self,
        x: &[f64],
        el: &JfElement,
        want_grad: bool,
    ) -> (f64, Option<Vec<f64>>) {
        let (legs, gaps) = (el.legs, el.gaps);
        let xl: Vec<f64> = el.vars.iter().map(|&j| x[j]).collect();
        let eq = self.walking.equations();
        let th = self.generic_theta();
        let sh = &self.shape;
        let (val, jac) = values_jacobian(
            &xl,
            want_grad,
            |v| {
                vec![sh.jf_residual(
                    eq.f64(),
                    &theta_of(th, self.walking.rest_length()),
                    v,
                    legs,
                    gaps,
                )]
            },
            |v| {
                vec![sh.jf_residual(
                    eq.dual(),
                    &theta_of(th.map(D1::from), self.walking.rest_length()),
                    v,
                    legs,
                    gaps,
                )]
            },
        );
        (val[0], jac.map(|j| j.row(0).iter().copied().collect()))
    }

    /// J_f residual `i`'s Hessian, times `wgt`.
    pub(super) fn generic_jf_hessian(&self, x: &[f64], el: &JfElement, wgt: f64) -> DMatrix<f64> {
        let (legs, gaps) = (el.legs, el.gaps);
        let xl: Vec<f64> = el.vars.iter().map(|&j| x[j]).collect();
        let eq = self.walking.equations();
        let th = theta_of(
            self.generic_theta().map(D2::from),
            self.walking.rest_length(),
        );
        scalar_hessian(&xl, |v| {
            self.shape.jf_residual(eq.dual2(), &th, v, legs, gaps) * wgt
        })
    }

    /// J_f residual `i` with θ: (variables, value, ∂/∂θ, gradient, mixed ∂²/∂v∂θ).
    #[allow(clippy::type_complexity)]
    pub(super) fn generic_jf_param(
        &self,
        x: &[f64],
        el: &JfElement,
    ) -> (Vec<usize>, f64, [f64; 4], Vec<f64>, Vec<[f64; 4]>) {
        let (legs, gaps) = (el.legs, el.gaps);
        let idx = el.vars.clone();
        let m = idx.len();
        let mut xe: Vec<f64> = idx.iter().map(|&j| x[j]).collect();
        xe.extend(self.generic_theta());
        let eq = self.walking.equations();
        let sh = &self.shape;
        let (val, jac) = values_jacobian(
            &xe,
            true,
            |_| unreachable!(),
            |v| {
                let th = theta_of(
                    [v[m], v[m + 1], v[m + 2], v[m + 3]],
                    self.walking.rest_length(),
                );
                vec![sh.jf_residual(eq.dual(), &th, &v[..m], legs, gaps)]
            },
        );
        let jac = jac.expect("Jacobian mode");
        let h = scalar_hessian(&xe, |v| {
            let th = theta_of(
                [v[m], v[m + 1], v[m + 2], v[m + 3]],
                self.walking.rest_length(),
            );
            sh.jf_residual(eq.dual2(), &th, &v[..m], legs, gaps)
        });
        let dth = std::array::from_fn(|j| jac[(0, m + j)]);
        let grad = (0..m).map(|a| jac[(0, a)]).collect();
        let mixed = (0..m)
            .map(|a| std::array::from_fn(|j| h[(a, m + j)]))
            .collect();
        (idx, val[0], dth, grad, mixed)
    }

    /// Number of variables of one J_f residual (the entries of its Jacobian row).
    pub fn jf_width(&self) -> usize {
        if self.fast {
            7
        } else {
            3 * (4 + self.layout.leg_vars) + 1 + self.layout.n_free
        }
    }

    /// The problem's parameters with the free model parameters at their values in `x`
    /// (what a solution reports: the k or L₀ the optimizer chose).
    pub fn params_at(&self, x: &[f64]) -> Params {
        let mut p = self.params.clone();
        for (k, which) in self.shape.free.iter().enumerate() {
            let v = x[self.layout.free(k)];
            match which {
                Free::K => p.k = v,
                Free::L0 => {
                    if let crate::model::ModelKind::Slip { l0, .. } = &mut p.model {
                        *l0 = v;
                    }
                }
            }
        }
        p
    }

    /// A leg's force at a node (physical variables `x`; leg 2 only in double support).
    pub fn leg_force_at(&self, x: &[f64], leg: usize, node: usize) -> f64 {
        let l = &self.layout;
        let com: Vec<f64> = (0..4).map(|k| x[l.z1(node, k)]).collect();
        let vars: Vec<f64> = (0..l.leg_vars)
            .map(|k| x[l.leg_var(leg, node, k)])
            .collect();
        let th = theta_of(self.generic_theta(), self.walking.rest_length());
        let free: Vec<f64> = (0..l.n_free).map(|k| x[l.free(k)]).collect();
        let th = self.shape.with_free(&th, &free);
        let at = Shape::leg(&th, leg, &com, &vars);
        self.walking.equations().f64().force(&th, &at)
    }

    /// A leg's actuator power at Simpson point `point` (node `point/2`, or the
    /// collocation midpoint of interval `point/2`), on either path.
    pub fn leg_power_at(&self, x: &[f64], leg: usize, point: usize) -> f64 {
        let e = Element::Power { leg, point };
        let idx = vars(&self.layout, &e);
        // the slacks' places (past the end of a layout without them) read as 0
        let mut v: Vec<f64> = idx[..idx.len() - 2].iter().map(|&i| x[i]).collect();
        v.extend([0.0, 0.0]);
        let th = theta_of(self.generic_theta(), self.walking.rest_length());
        self.shape.element(
            self.walking.equations().f64(),
            &th,
            &e,
            &v,
            self.is_ds_point(&e),
        )[0]
    }
}
