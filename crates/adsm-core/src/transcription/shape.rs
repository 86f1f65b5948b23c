//! The generic path's element bodies (docs/formulation.md §5 and §8): each element's
//! residuals from a model's equations, generic over the scalar, in the variable order
//! of `element_list.rs` (`generic_vars`).

use super::element_list::Element;
use super::layout::Phase;
use crate::model::{
    hermite_mid, EquationsIn, Free, LegAt, ModelScales, Role, Scalar, Theta, WalkingModel,
};
use crate::params::Params;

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
        let tail = if matches!(e, Element::Power { .. }) {
            2
        } else {
            0
        };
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
    pub(super) fn leg<'a, D: Scalar>(
        th: &Theta<D>,
        leg: usize,
        com: &[D],
        vars: &'a [D],
    ) -> LegAt<'a, D> {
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
