//! The generic path: every element of a [`WalkingModel`](crate::model::WalkingModel)
//! from one body generic over the scalar, differentiated by num-dual at the fixed width
//! of [`crate::model::dual`] (docs/formulation.md §5 and §8).
//!
//! An element's variables are gathered in the order below ("node state" is the CoM's
//! (x, y, ẋ, ẏ) followed by leg 1's variables, then leg 2's where it is on the ground):
//! - defects: both nodes' states, the legs' controls, T_DS;
//! - periodicity: node 0's CoM and leg 2's variables, node N's CoM and leg 1's;
//! - power at a node / leg force / boundary row: the CoM and that leg's variables
//!   (power: then P⁺, P⁻);
//! - power at a midpoint: both nodes' states, T_DS, P⁺, P⁻;
//! - leg length: x, y;
//! - J_f residual: three samples' CoM and leg variables, T_DS.

use super::element_list::{Element, Placed};
use super::problem::Transcription;
use super::layout::{Layout, Phase};
use crate::model::dual::{D2Small, D1, D2, N, N_SMALL};
use crate::model::{hermite_mid, EquationsIn, Free, LegAt, ModelScales, Role, Scalar, Theta, WalkingModel};
use crate::params::Params;
use nalgebra::{DMatrix, DVector, SVector};
use num_dual::{hessian, jacobian};

/// What the generic elements read of the problem besides the equations and θ.
#[derive(Clone, Debug)]
pub struct Shape {
    /// Body mass (kg).
    pub mass: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// Maximal leg length (m).
    pub l_max: f64,
    /// Intervals in double support.
    pub n_ds: usize,
    /// Intervals in single support.
    pub n_ss: usize,
    /// The leg variables' roles.
    pub roles: Vec<Role>,
    /// Controls per leg and interval.
    pub n_controls: usize,
    /// Which CoM components are periodic.
    pub periodic_com: [bool; 4],
    /// The model parameters the optimizer chooses (variables after T_DS, read by every
    /// element after its own variables, before a power element's slacks).
    pub free: Vec<Free>,
}

impl Shape {
    /// The shape of problem `p` for model `w`.
    pub fn of(p: &Params, w: &dyn WalkingModel) -> Shape {
        let sc = Self::model_scales(p);
        Shape {
            mass: p.mass,
            gravity: p.gravity,
            l_max: p.l_max,
            n_ds: p.mesh.n_ds,
            n_ss: p.mesh.n_ss,
            roles: w.leg_vars(&sc).iter().map(|v| v.role).collect(),
            n_controls: w.leg_controls(&sc).len(),
            periodic_com: w.periodic_com(),
            free: w.free_params(),
        }
    }

    /// θ with the free parameters' values `f` in place.
    pub fn with_free<D: Scalar>(&self, th: &Theta<D>, f: &[D]) -> Theta<D> {
        let mut t = *th;
        for (which, &v) in self.free.iter().zip(f) {
            match which {
                Free::K => t.k = v,
                Free::L0 => t.l0 = v,
            }
        }
        t
    }

    /// An element's own variables, θ with its free parameters, and the slacks (the
    /// last two of a power element).
    fn split<'v, D: Scalar>(
        &self,
        th: &Theta<D>,
        e: &Element,
        v: &'v [D],
    ) -> (&'v [D], Theta<D>, &'v [D]) {
        let tail = if matches!(e, Element::Power { .. }) { 2 } else { 0 };
        let (rest, slacks) = v.split_at(v.len() - tail);
        let (own, free) = rest.split_at(rest.len() - self.free.len());
        (own, self.with_free(th, free), slacks)
    }

    /// The scales a model builds its variables from.
    pub fn model_scales(p: &Params) -> ModelScales {
        ModelScales {
            weight: p.weight(),
            s_static: p.weight() / p.k,
            step_time: p.step_time(),
            l_max: p.l_max,
        }
    }

    fn nl(&self) -> usize {
        self.roles.len()
    }

    /// Interval length of a phase.
    pub fn h_of<D: Scalar>(&self, phase: Phase, tds: D, step_time: D) -> D {
        match phase {
            Phase::Ds => tds / self.n_ds as f64,
            Phase::Ss => (step_time - tds) / self.n_ss as f64,
        }
    }

    /// Foot of a leg.
    fn foot<D: Scalar>(th: &Theta<D>, leg: usize) -> D {
        if leg == 1 {
            D::from(0.0)
        } else {
            -th.step_length
        }
    }

    /// A leg as the equations see it, from a CoM and its variables.
    fn leg<'a, D: Scalar>(th: &Theta<D>, leg: usize, com: &[D], vars: &'a [D]) -> LegAt<'a, D> {
        LegAt {
            com: [com[0], com[1], com[2], com[3]],
            foot: Self::foot(th, leg),
            vars,
        }
    }

    /// Width of a node state with `legs` legs on the ground.
    pub(super) fn width(&self, legs: usize) -> usize {
        4 + legs * self.nl()
    }

    /// Rate of a node state (`legs` legs on the ground) with the legs' controls `u`:
    /// (ẋ, ẏ, ẍ, ÿ) and each leg's [`Role::State`] variables' rates.
    fn rates<D: Scalar>(
        &self,
        eq: &dyn EquationsIn<D>,
        th: &Theta<D>,
        z: &[D],
        legs: usize,
        u: &[D],
    ) -> Vec<D> {
        let nl = self.nl();
        let (mut fx, mut fy) = (D::from(0.0), D::from(-self.mass * self.gravity));
        let mut leg_rates = Vec::new();
        for leg in 1..=legs {
            let vars = &z[4 + (leg - 1) * nl..4 + leg * nl];
            let at = Self::leg(th, leg, &z[..4], vars);
            let f = eq.force(th, &at);
            let l = at.length();
            fx += f * (z[0] - at.foot) / l;
            fy += f * z[1] / l;
            let nc = self.n_controls;
            leg_rates.extend(eq.leg_rates(th, &at, &u[(leg - 1) * nc..leg * nc]));
        }
        let mut out = vec![z[2], z[3], fx / self.mass, fy / self.mass];
        out.extend(leg_rates);
        out
    }

    /// The state components of a node state that have defects: the CoM and each leg's
    /// [`Role::State`] variables, by position in the node state.
    fn state_positions(&self, legs: usize) -> Vec<usize> {
        let mut pos: Vec<usize> = (0..4).collect();
        for leg in 0..legs {
            for (k, r) in self.roles.iter().enumerate() {
                if *r == Role::State {
                    pos.push(4 + leg * self.nl() + k);
                }
            }
        }
        pos
    }

    /// Number of defect rows of an interval.
    pub fn n_defects(&self, phase: Phase) -> usize {
        self.state_positions(Self::legs(phase)).len()
    }

    /// Number of periodicity rows.
    pub fn n_periodic(&self) -> usize {
        self.periodic_com.iter().filter(|p| **p).count() + self.nl()
    }

    pub(super) fn legs(phase: Phase) -> usize {
        match phase {
            Phase::Ds => 2,
            Phase::Ss => 1,
        }
    }

    /// The midpoint of an interval's interpolant: the CoM and State variables by their
    /// Hermite midpoints (rates without controls), algebraic variables by the mean.
    fn midpoint<D: Scalar>(
        &self,
        eq: &dyn EquationsIn<D>,
        th: &Theta<D>,
        za: &[D],
        zb: &[D],
        h: D,
        legs: usize,
    ) -> Vec<D> {
        let zero = vec![D::from(0.0); legs * self.n_controls];
        let (fa, fb) = (
            self.rates(eq, th, za, legs, &zero),
            self.rates(eq, th, zb, legs, &zero),
        );
        let pos = self.state_positions(legs);
        let mut m: Vec<D> = za.iter().zip(zb).map(|(a, b)| (*a + *b) * 0.5).collect();
        for (r, &i) in pos.iter().enumerate() {
            m[i] = hermite_mid(za[i], zb[i], fa[r], fb[r], h);
        }
        m
    }

    /// One node's term −(h/2)·λᵀf(z, u) of an interval's defects (their only
    /// curvature): `v` = (the node's state, the legs' controls, T_DS, the free
    /// parameters), `lam` the defect rows' physical multipliers.
    pub fn defect_node_term<D: Scalar>(
        &self,
        eq: &dyn EquationsIn<D>,
        th: &Theta<D>,
        phase: Phase,
        v: &[D],
        lam: &[f64],
    ) -> D {
        let (v, free) = v.split_at(v.len() - self.free.len());
        let th = self.with_free(th, free);
        let legs = Self::legs(phase);
        let (w, nu) = (self.width(legs), legs * self.n_controls);
        let (z, u, tds) = (&v[..w], &v[w..w + nu], v[w + nu]);
        let h = self.h_of(phase, tds, th.step_time);
        let f = self.rates(eq, &th, z, legs, u);
        let mut acc = D::from(0.0);
        for (fr, lr) in f.iter().zip(lam) {
            acc += *fr * *lr;
        }
        -h * 0.5 * acc
    }

    /// The element's residuals (physical units).
    pub fn element<D: Scalar>(
        &self,
        eq: &dyn EquationsIn<D>,
        th: &Theta<D>,
        e: &Element,
        v: &[D],
        n_ds_point: bool,
    ) -> Vec<D> {
        let nl = self.nl();
        let (v, th, slacks) = self.split(th, e, v);
        let th = &th;
        match *e {
            Element::DefectDs { .. } | Element::DefectSs { .. } => {
                let phase = if matches!(e, Element::DefectDs { .. }) {
                    Phase::Ds
                } else {
                    Phase::Ss
                };
                let legs = Self::legs(phase);
                let w = self.width(legs);
                let (za, zb) = (&v[..w], &v[w..2 * w]);
                let u = &v[2 * w..2 * w + legs * self.n_controls];
                let tds = v[2 * w + legs * self.n_controls];
                let h = self.h_of(phase, tds, th.step_time);
                let (fa, fb) = (
                    self.rates(eq, th, za, legs, u),
                    self.rates(eq, th, zb, legs, u),
                );
                self.state_positions(legs)
                    .iter()
                    .enumerate()
                    .map(|(r, &i)| zb[i] - za[i] - h * 0.5 * (fa[r] + fb[r]))
                    .collect()
            }
            Element::Periodic => {
                let w = 4 + nl;
                let (a, b) = (&v[..w], &v[w..2 * w]);
                let mut out = Vec::new();
                for k in 0..4 {
                    if self.periodic_com[k] {
                        let d = b[k] - a[k];
                        out.push(if k == 0 { d - th.step_length } else { d });
                    }
                }
                out.extend((4..w).map(|k| b[k] - a[k]));
                out
            }
            Element::Power { leg, point } => {
                let (pp, pm) = (slacks[0], slacks[1]);
                let p = if point % 2 == 0 {
                    self.power(eq, th, leg, &v[..4], &v[4..4 + nl])
                } else {
                    let phase = if n_ds_point { Phase::Ds } else { Phase::Ss };
                    let legs = Self::legs(phase);
                    let w = self.width(legs);
                    let h = self.h_of(phase, v[2 * w], th.step_time);
                    let m = self.midpoint(eq, th, &v[..w], &v[w..2 * w], h, legs);
                    let o = 4 + (leg - 1) * nl;
                    self.power(eq, th, leg, &m[..4], &m[o..o + nl])
                };
                vec![p - pp + pm]
            }
            Element::LegLength { leg, .. } => {
                let dx = v[0] - Self::foot(th, leg);
                vec![(dx * dx + v[1] * v[1]).sqrt() - self.l_max]
            }
            Element::LegForce { leg, .. } => {
                vec![-eq.force(th, &Self::leg(th, leg, &v[..4], &v[4..]))]
            }
            Element::Boundary { id, leg } => {
                vec![eq.boundary(id, th, &Self::leg(th, leg, &v[..4], &v[4..]))]
            }
        }
    }

    fn power<D: Scalar>(
        &self,
        eq: &dyn EquationsIn<D>,
        th: &Theta<D>,
        leg: usize,
        com: &[D],
        vars: &[D],
    ) -> D {
        let at = Self::leg(th, leg, com, vars);
        eq.force(th, &at) * eq.actuator_rate(th, &at)
    }

    /// J_f's residual sqrt(w)·D2 from three force samples (each the CoM and the leg's
    /// variables) and T_DS; `legs` is the leg of each sample.
    pub fn jf_residual<D: Scalar>(
        &self,
        eq: &dyn EquationsIn<D>,
        th: &Theta<D>,
        v: &[D],
        legs: [usize; 3],
        gaps: (Phase, Phase),
    ) -> D {
        let (v, free) = v.split_at(v.len() - self.free.len());
        let th = &self.with_free(th, free);
        let w = 4 + self.nl();
        let f: Vec<D> = (0..3)
            .map(|q| {
                let s = &v[q * w..(q + 1) * w];
                eq.force(th, &Self::leg(th, legs[q], &s[..4], &s[4..]))
            })
            .collect();
        let tds = v[3 * w];
        let h0 = self.h_of(gaps.0, tds, th.step_time);
        let h1 = self.h_of(gaps.1, tds, th.step_time);
        let d2 = ((f[2] - f[1]) / h1 - (f[1] - f[0]) / h0) * 2.0 / (h0 + h1);
        ((h0 + h1) * 0.5).sqrt() * d2
    }
}

/// The generic elements' variable lists (see the module docs).
pub fn vars(l: &Layout, e: &Element) -> Vec<usize> {
    let mut v = own_vars(l, e);
    let free = (0..l.n_free).map(|k| l.free(k));
    if let Element::Power { leg, point } = *e {
        let (pp, pm) = l.power_slacks(leg, point);
        v.truncate(v.len() - 2);
        v.extend(free);
        v.extend([pp, pm]);
    } else {
        v.extend(free);
    }
    v
}

/// An element's own variables (without the free parameters).
fn own_vars(l: &Layout, e: &Element) -> Vec<usize> {
    let nl = l.leg_vars;
    let node = |n: usize, legs: usize| -> Vec<usize> {
        let mut v: Vec<usize> = (0..4 + nl).map(|k| l.z1(n, k)).collect();
        if legs == 2 {
            v.extend((0..nl).map(|k| l.z2(n, k)));
        }
        v
    };
    let leg_at = |leg: usize, n: usize| -> Vec<usize> {
        let mut v: Vec<usize> = (0..4).map(|k| l.z1(n, k)).collect();
        v.extend((0..nl).map(|k| l.leg_var(leg, n, k)));
        v
    };
    let interval = |j: usize, legs: usize| -> Vec<usize> {
        let mut v = node(j, legs);
        v.extend(node(j + 1, legs));
        v
    };
    match *e {
        Element::DefectDs { interval: j } | Element::DefectSs { interval: j } => {
            let legs = if j < l.n_ds { 2 } else { 1 };
            let mut v = interval(j, legs);
            for leg in 1..=legs {
                v.extend((0..l.leg_controls).map(|k| l.control(leg, j, k)));
            }
            v.push(l.tds);
            v
        }
        Element::Periodic => {
            let mut v = leg_at(2, 0);
            v.extend(leg_at(1, l.n()));
            v
        }
        Element::Power { leg, point } => {
            let mut v = if point % 2 == 0 {
                leg_at(leg, point / 2)
            } else {
                let j = point / 2;
                let mut v = interval(j, if j < l.n_ds { 2 } else { 1 });
                v.push(l.tds);
                v
            };
            let (pp, pm) = l.power_slacks(leg, point);
            v.extend([pp, pm]);
            v
        }
        Element::LegLength { node, .. } => vec![l.z1(node, 0), l.z1(node, 1)],
        Element::LegForce { leg, node } => leg_at(leg, node),
        Element::Boundary { leg, .. } => leg_at(leg, if leg == 1 { 0 } else { l.n_ds }),
    }
}

/// The generic J_f residual `i`'s variables: samples i − 1, i, i + 1 and T_DS, with the
/// leg of each sample.
pub fn jf_vars(l: &Layout, i: usize) -> (Vec<usize>, [usize; 3]) {
    let n = l.n();
    let mut v = Vec::new();
    let mut legs = [1; 3];
    for (q, s) in [i - 1, i, i + 1].into_iter().enumerate() {
        let (leg, node) = if s <= n { (1, s) } else { (2, s - n) };
        legs[q] = leg;
        v.extend((0..4).map(|k| l.z1(node, k)));
        v.extend((0..l.leg_vars).map(|k| l.leg_var(leg, node, k)));
    }
    v.push(l.tds);
    v.extend((0..l.n_free).map(|k| l.free(k)));
    (v, legs)
}

/// θ of scalar type `D` from (k, c, T, L_step) and the rest length.
pub fn theta_of<D: Scalar>(th: [D; 4], l0: f64) -> Theta<D> {
    Theta {
        k: th[0],
        c: th[1],
        step_time: th[2],
        step_length: th[3],
        l0: D::from(l0),
    }
}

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
            |v| sh.element(eq.f64(), &theta_of(th, self.walking.rest_length()), &p.element, v, ds),
            |v| sh.element(eq.dual(), &theta_of(th.map(D1::from), self.walking.rest_length()), &p.element, v, ds),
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
        let linear_tail = if matches!(p.element, Element::Power { .. }) { 2 } else { 0 };
        let idx: Vec<usize> = p.vars[..p.vars.len() - linear_tail].to_vec();
        let xl: Vec<f64> = idx.iter().map(|&i| x[i]).collect();
        let eq = self.walking.equations();
        let th = theta_of(self.generic_theta().map(D2::from), self.walking.rest_length());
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
        let th = theta_of(self.generic_theta().map(D2Small::from), self.walking.rest_length());
        let terms = [&p.vars[..width], &p.vars[width..2 * width]]
            .into_iter()
            .map(|state| {
                let idx: Vec<usize> = state.iter().chain(shared).copied().collect();
                let m = idx.len();
                let xe = SVector::<f64, N_SMALL>::from_fn(|i, _| if i < m { x[idx[i]] } else { 0.0 });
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
        let th_of = |v: &[D1]| theta_of([v[m], v[m + 1], v[m + 2], v[m + 3]], self.walking.rest_length());
        let (_, jac) = values_jacobian(
            &xe,
            true,
            |_| unreachable!(),
            |v| sh.element(eq.dual(), &th_of(v), &p.element, &v[..m], ds),
        );
        let jac = jac.expect("Jacobian mode");
        let h = scalar_hessian(&xe, |v| {
            let th = theta_of([v[m], v[m + 1], v[m + 2], v[m + 3]], self.walking.rest_length());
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
        i: usize,
        want_grad: bool,
    ) -> (Vec<usize>, f64, Option<Vec<f64>>) {
        let l = &self.layout;
        let (idx, legs) = jf_vars(l, i);
        let gaps = (l.gap_phase(i - 1), l.gap_phase(i));
        let xl: Vec<f64> = idx.iter().map(|&j| x[j]).collect();
        let eq = self.walking.equations();
        let th = self.generic_theta();
        let sh = &self.shape;
        let (val, jac) = values_jacobian(
            &xl,
            want_grad,
            |v| vec![sh.jf_residual(eq.f64(), &theta_of(th, self.walking.rest_length()), v, legs, gaps)],
            |v| vec![sh.jf_residual(eq.dual(), &theta_of(th.map(D1::from), self.walking.rest_length()), v, legs, gaps)],
        );
        (idx, val[0], jac.map(|j| j.row(0).iter().copied().collect()))
    }

    /// J_f residual `i`'s Hessian, times `wgt`.
    pub(super) fn generic_jf_hessian(&self, x: &[f64], i: usize, wgt: f64) -> (Vec<usize>, DMatrix<f64>) {
        let l = &self.layout;
        let (idx, legs) = jf_vars(l, i);
        let gaps = (l.gap_phase(i - 1), l.gap_phase(i));
        let xl: Vec<f64> = idx.iter().map(|&j| x[j]).collect();
        let eq = self.walking.equations();
        let th = theta_of(self.generic_theta().map(D2::from), self.walking.rest_length());
        let h = scalar_hessian(&xl, |v| self.shape.jf_residual(eq.dual2(), &th, v, legs, gaps) * wgt);
        (idx, h)
    }

    /// J_f residual `i` with θ: (variables, value, ∂/∂θ, gradient, mixed ∂²/∂v∂θ).
    #[allow(clippy::type_complexity)]
    pub(super) fn generic_jf_param(
        &self,
        x: &[f64],
        i: usize,
    ) -> (Vec<usize>, f64, [f64; 4], Vec<f64>, Vec<[f64; 4]>) {
        let l = &self.layout;
        let (idx, legs) = jf_vars(l, i);
        let gaps = (l.gap_phase(i - 1), l.gap_phase(i));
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
                let th = theta_of([v[m], v[m + 1], v[m + 2], v[m + 3]], self.walking.rest_length());
                vec![sh.jf_residual(eq.dual(), &th, &v[..m], legs, gaps)]
            },
        );
        let jac = jac.expect("Jacobian mode");
        let h = scalar_hessian(&xe, |v| {
            let th = theta_of([v[m], v[m + 1], v[m + 2], v[m + 3]], self.walking.rest_length());
            sh.jf_residual(eq.dual2(), &th, &v[..m], legs, gaps)
        });
        let dth = std::array::from_fn(|j| jac[(0, m + j)]);
        let grad = (0..m).map(|a| jac[(0, a)]).collect();
        let mixed = (0..m).map(|a| std::array::from_fn(|j| h[(a, m + j)])).collect();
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
        let vars: Vec<f64> = (0..l.leg_vars).map(|k| x[l.leg_var(leg, node, k)]).collect();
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
        self.shape
            .element(self.walking.equations().f64(), &th, &e, &v, self.is_ds_point(&e))[0]
    }
}
