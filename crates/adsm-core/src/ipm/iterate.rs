//! The interior point's iterate and its measures: the start pushed inside the
//! bounds, the violation θ and the barrier objective φ_μ with its slope, the barrier
//! problem's error, the net bound multipliers, the largest steps to the boundary and
//! the multipliers' safeguard.

use super::Ipm;
use crate::nlp::ConstraintEval;

/// Bound push of a cold start (relative, and of the bounds' gap; IPOPT's
/// `bound_push`, `bound_frac`, `slack_bound_push`).
const BOUND_PUSH: f64 = 1e-2;
/// Bound push of a warm start (IPOPT's `warm_start_bound_push`, `warm_start_bound_frac`,
/// `warm_start_slack_bound_push`), and the floor of its bound and slack multipliers
/// (`warm_start_mult_bound_push`): a warm start is a neighbour's solution, and the less
/// it is moved off its active bounds the closer the run stays to that optimum's branch.
pub(crate) const WARM_BOUND_PUSH: f64 = 1e-3;
/// The push of a close warm start (from a converged solution, every varied parameter
/// within [`CLOSE_REACH`] relative of the start's, the rest of the problem the same):
/// its solution is near the new one, and a push of 1e-3 only moves it away. Over 41
/// small changes (k, c, alpha × 1.01 and speed + 0.01 at the three Fig. 4 cases, at
/// alpha = 0, 1e-5, 1e-3, 0.1 and at c = 1e3, 1e4) pushes of 1e-3 / 1e-4 / 1e-5 / 1e-6
/// / 1e-7 took 402 / 344 / 310 / 316 / 296 iterations in all, every one to the same
/// optimum; for the larger steps of the Table 1 sweeps 1e-7 is slower
/// (`docs/solver.md`, the interior point's start).
pub(crate) const CLOSE_WARM_PUSH: f64 = 1e-7;
/// The largest relative change of a parameter for which a warm start is close.
pub(crate) const CLOSE_REACH: f64 = 0.02;

/// The push of a warm start from a solution at `from` (`converged`: it passed the
/// KKT test) for the problem `to`.
pub(crate) fn warm_push(
    from: &crate::params::Params,
    converged: bool,
    to: &crate::params::Params,
) -> f64 {
    let close = converged
        && from.same_but_varied(to)
        && from
            .relative_changes(to)
            .iter()
            .all(|&(_, change)| change <= CLOSE_REACH);
    if close {
        CLOSE_WARM_PUSH
    } else {
        WARM_BOUND_PUSH
    }
}

/// Bound multipliers kept within [μ/(κ_Σ·gap), κ_Σ·μ/gap].
const KAPPA_SIGMA: f64 = 1e10;

/// The primal–dual iterate.
pub(super) struct Point {
    pub x: Vec<f64>,
    /// Slacks of the inequality rows.
    pub s: Vec<f64>,
    /// Row multipliers.
    pub lam: Vec<f64>,
    /// Lower and upper bound multipliers (0 where the bound is infinite or fixed).
    pub zl: Vec<f64>,
    pub zu: Vec<f64>,
    /// Multipliers of s ≥ 0.
    pub v: Vec<f64>,
}

/// A Newton step of the whole primal–dual iterate.
pub(super) struct Step {
    pub x: Vec<f64>,
    pub s: Vec<f64>,
    pub lam: Vec<f64>,
    pub zl: Vec<f64>,
    pub zu: Vec<f64>,
    pub v: Vec<f64>,
}

impl Step {
    /// self + t·other into `out` (of the same sizes), entry by entry as [`Step::plus`].
    pub(super) fn plus_into(&self, t: f64, other: &Step, out: &mut Step) {
        let f = |a: &[f64], b: &[f64], o: &mut [f64]| {
            o.iter_mut()
                .zip(a.iter().zip(b))
                .for_each(|(o, (a, b))| *o = a + t * b)
        };
        f(&self.x, &other.x, &mut out.x);
        f(&self.s, &other.s, &mut out.s);
        f(&self.lam, &other.lam, &mut out.lam);
        f(&self.zl, &other.zl, &mut out.zl);
        f(&self.zu, &other.zu, &mut out.zu);
        f(&self.v, &other.v, &mut out.v);
    }

    /// self + t·other.
    pub(super) fn plus(&self, t: f64, other: &Step) -> Step {
        let f = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| a + t * b).collect();
        Step {
            x: f(&self.x, &other.x),
            s: f(&self.s, &other.s),
            lam: f(&self.lam, &other.lam),
            zl: f(&self.zl, &other.zl),
            zu: f(&self.zu, &other.zu),
            v: f(&self.v, &other.v),
        }
    }
}

impl Ipm<'_> {
    pub(super) fn finite_lo(&self, i: usize) -> bool {
        !self.nlp.fixed[i] && self.nlp.lo[i].is_finite()
    }

    pub(super) fn finite_hi(&self, i: usize) -> bool {
        !self.nlp.fixed[i] && self.nlp.hi[i].is_finite()
    }

    /// The start: x pushed inside its bounds, slacks inside theirs, multipliers 1 on
    /// the bounds and from `warm` (or 0) on the rows.
    pub(super) fn start(
        &mut self,
        mut x: Vec<f64>,
        warm: Option<&(Vec<f64>, Vec<f64>)>,
        ev: &mut ConstraintEval,
    ) -> Point {
        let n = x.len();
        let push_rel = if warm.is_some() {
            self.warm_push
        } else {
            BOUND_PUSH
        };
        for i in 0..n {
            if self.nlp.fixed[i] {
                x[i] = self.nlp.lo[i];
                continue;
            }
            let (l, u) = (self.nlp.lo[i], self.nlp.hi[i]);
            let gap = u - l;
            if l.is_finite() {
                let push = (push_rel * l.abs().max(1.0)).min(push_rel * gap);
                x[i] = x[i].max(l + push);
            }
            if u.is_finite() {
                let push = (push_rel * u.abs().max(1.0)).min(push_rel * gap);
                x[i] = x[i].min(u - push);
            }
        }
        self.nlp.constraints(&x, false, ev);
        let ne = self.nlp.n_eq;
        let s: Vec<f64> = ev.c[ne..].iter().map(|c| (-c).max(push_rel)).collect();
        let (lam, zl, zu) = match warm {
            Some((lam, zb)) => {
                let zl = (0..n)
                    .map(|i| {
                        if self.finite_lo(i) {
                            (-zb[i]).max(self.warm_push)
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let zu = (0..n)
                    .map(|i| {
                        if self.finite_hi(i) {
                            zb[i].max(self.warm_push)
                        } else {
                            0.0
                        }
                    })
                    .collect();
                (lam.clone(), zl, zu)
            }
            None => (
                vec![0.0; ev.c.len()],
                (0..n).map(|i| self.finite_lo(i) as u8 as f64).collect(),
                (0..n).map(|i| self.finite_hi(i) as u8 as f64).collect(),
            ),
        };
        let v = match warm {
            Some((lam, _)) => lam[ne..].iter().map(|l| l.max(self.warm_push)).collect(),
            None => vec![1.0; s.len()],
        };
        Point {
            x,
            s,
            lam,
            zl,
            zu,
            v,
        }
    }

    /// ℓ1 violation of c_E = 0 and c_I + s = 0.
    pub(super) fn theta(&self, c: &[f64], s: &[f64]) -> f64 {
        let ne = self.nlp.n_eq;
        c[..ne].iter().map(|v| v.abs()).sum::<f64>()
            + c[ne..]
                .iter()
                .zip(s)
                .map(|(c, s)| (c + s).abs())
                .sum::<f64>()
    }

    /// The barrier objective φ_μ.
    pub(super) fn barrier(&mut self, x: &[f64], s: &[f64], mu: f64) -> f64 {
        let f = self.nlp.objective(x);
        self.barrier_at(f, x, s, mu)
    }

    /// φ_μ at `x` whose objective is `f`.
    pub(super) fn barrier_at(&self, f: f64, x: &[f64], s: &[f64], mu: f64) -> f64 {
        let mut phi = f;
        for (i, &xi) in x.iter().enumerate() {
            if self.finite_lo(i) {
                phi -= mu * (xi - self.nlp.lo[i]).ln();
            }
            if self.finite_hi(i) {
                phi -= mu * (self.nlp.hi[i] - xi).ln();
            }
        }
        phi - mu * s.iter().map(|v| v.ln()).sum::<f64>()
    }

    /// `g` (a gradient's entry i) plus the bounds' barrier terms −μ/(x − lo) + μ/(hi − x)
    /// of variable i, added in that order.
    pub(super) fn with_barrier(&self, x: &[f64], i: usize, g: f64, mu: f64) -> f64 {
        let mut gi = g;
        if self.finite_lo(i) {
            gi -= mu / (x[i] - self.nlp.lo[i]);
        }
        if self.finite_hi(i) {
            gi += mu / (self.nlp.hi[i] - x[i]);
        }
        gi
    }

    /// ∇φ_μ along the step.
    pub(super) fn barrier_slope(&self, p: &Point, grad: &[f64], d: &Step, mu: f64) -> f64 {
        let mut g = 0.0;
        for i in 0..p.x.len() {
            if self.nlp.fixed[i] {
                continue;
            }
            g += self.with_barrier(&p.x, i, grad[i], mu) * d.x[i];
        }
        g - p.s.iter().zip(&d.s).map(|(s, ds)| mu / s * ds).sum::<f64>()
    }

    /// ∇f + Jᵀλ at `p` (`grad` is ∇f, `ev` holds J).
    pub(super) fn lagrangian_gradient(
        &self,
        p: &Point,
        grad: &[f64],
        ev: &ConstraintEval,
    ) -> Vec<f64> {
        let mut r = grad.to_vec();
        let j = &ev.jac;
        for ((&row, &col), &v) in j.rows.iter().zip(&j.cols).zip(&j.vals) {
            r[col] += p.lam[row] * v;
        }
        r
    }

    /// The net bound multipliers z_U − z_L; for a fixed variable, whatever makes its
    /// stationarity hold.
    pub(super) fn net_bounds(&self, p: &Point, grad_l: &[f64]) -> Vec<f64> {
        let mut zb: Vec<f64> = p.zu.iter().zip(&p.zl).map(|(u, l)| u - l).collect();
        for (i, z) in zb.iter_mut().enumerate() {
            if self.nlp.fixed[i] {
                *z = -grad_l[i];
            }
        }
        zb
    }

    /// The barrier problem's optimality error (scaled as the SQP's KKT test).
    pub(super) fn barrier_error(
        &self,
        p: &Point,
        grad_l: &[f64],
        ev: &ConstraintEval,
        mu: f64,
    ) -> f64 {
        let ne = self.nlp.n_eq;
        let r = grad_l;
        let mut stat: f64 = 0.0;
        let mut compl: f64 = 0.0;
        for i in 0..p.x.len() {
            if self.nlp.fixed[i] {
                continue;
            }
            stat = stat.max((r[i] - p.zl[i] + p.zu[i]).abs());
            if self.finite_lo(i) {
                compl = compl.max((p.zl[i] * (p.x[i] - self.nlp.lo[i]) - mu).abs());
            }
            if self.finite_hi(i) {
                compl = compl.max((p.zu[i] * (self.nlp.hi[i] - p.x[i]) - mu).abs());
            }
        }
        for (k, (&s, &v)) in p.s.iter().zip(&p.v).enumerate() {
            stat = stat.max((p.lam[ne + k] - v).abs());
            compl = compl.max((s * v - mu).abs());
        }
        let feas = ev.c[..ne]
            .iter()
            .map(|c| c.abs())
            .chain(ev.c[ne..].iter().zip(&p.s).map(|(c, s)| (c + s).abs()))
            .fold(0.0f64, f64::max);
        let z_norm: f64 = p
            .lam
            .iter()
            .chain(&p.zl)
            .chain(&p.zu)
            .chain(&p.v)
            .map(|v| v.abs())
            .sum();
        let count = p.lam.len() + p.zl.len() + p.zu.len() + p.v.len();
        let sd = (z_norm / count as f64 / 100.0).max(1.0);
        (stat / sd).max(feas).max(compl / sd)
    }

    /// The mean complementarity product over the finite bounds and the slacks.
    pub(super) fn avg_compl(&self, p: &Point) -> f64 {
        let (mut sum, mut count) = (0.0, 0usize);
        for i in 0..p.x.len() {
            if self.finite_lo(i) {
                sum += p.zl[i] * (p.x[i] - self.nlp.lo[i]);
                count += 1;
            }
            if self.finite_hi(i) {
                sum += p.zu[i] * (self.nlp.hi[i] - p.x[i]);
                count += 1;
            }
        }
        sum += p.s.iter().zip(&p.v).map(|(s, v)| s * v).sum::<f64>();
        count += p.s.len();
        sum / count.max(1) as f64
    }

    /// The largest step ≤ 1 keeping x and s a fraction τ inside their bounds.
    pub(super) fn max_step_primal(&self, p: &Point, d: &Step, tau: f64) -> f64 {
        let mut a: f64 = 1.0;
        for i in 0..p.x.len() {
            if self.finite_lo(i) && d.x[i] < 0.0 {
                a = a.min(-tau * (p.x[i] - self.nlp.lo[i]) / d.x[i]);
            }
            if self.finite_hi(i) && d.x[i] > 0.0 {
                a = a.min(tau * (self.nlp.hi[i] - p.x[i]) / d.x[i]);
            }
        }
        for (s, ds) in p.s.iter().zip(&d.s) {
            if *ds < 0.0 {
                a = a.min(-tau * s / ds);
            }
        }
        a
    }

    /// The largest step ≤ 1 keeping the bound multipliers a fraction τ inside 0.
    pub(super) fn max_step_dual(&self, p: &Point, d: &Step, tau: f64) -> f64 {
        let mut a: f64 = 1.0;
        let pairs =
            p.zl.iter()
                .zip(&d.zl)
                .chain(p.zu.iter().zip(&d.zu))
                .chain(p.v.iter().zip(&d.v));
        for (z, dz) in pairs {
            if *dz < 0.0 && *z > 0.0 {
                a = a.min(-tau * z / dz);
            }
        }
        a
    }

    /// Keep each bound multiplier within a factor κ_Σ of μ over its gap.
    pub(super) fn safeguard(&self, p: &mut Point, mu: f64) {
        let clamp = |z: f64, gap: f64| z.clamp(mu / (KAPPA_SIGMA * gap), KAPPA_SIGMA * mu / gap);
        for i in 0..p.x.len() {
            if self.finite_lo(i) {
                p.zl[i] = clamp(p.zl[i], p.x[i] - self.nlp.lo[i]);
            }
            if self.finite_hi(i) {
                p.zu[i] = clamp(p.zu[i], self.nlp.hi[i] - p.x[i]);
            }
        }
        for (v, s) in p.v.iter_mut().zip(&p.s) {
            *v = clamp(*v, *s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    /// Only a converged start within the reach of every varied parameter, on the same
    /// problem otherwise, is a close one.
    #[test]
    fn a_close_warm_start_is_converged_near_and_of_the_same_problem() {
        let p = Params::builder()
            .k(5e4)
            .c(2e4)
            .alpha(2.2e-4)
            .build()
            .unwrap();
        let mut q = p.clone();
        q.k *= 1.01;
        q.alpha *= 0.99;
        assert_eq!(warm_push(&p, true, &q), CLOSE_WARM_PUSH);
        assert_eq!(warm_push(&p, false, &q), WARM_BOUND_PUSH);
        q.c *= 1.0 + 1.5 * CLOSE_REACH;
        assert_eq!(warm_push(&p, true, &q), WARM_BOUND_PUSH);
        let mut r = p.clone();
        r.mass *= 1.001;
        assert_eq!(warm_push(&p, true, &r), WARM_BOUND_PUSH);
        assert_eq!(warm_push(&p, true, &p), CLOSE_WARM_PUSH);
    }
}
