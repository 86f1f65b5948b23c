//! The interior point's line search: backtracking by halves from the largest step
//! that keeps x and s a fraction τ inside their bounds (`crate::ipm`'s rule), each trial
//! judged by the NLP layer's filter on (θ, φ_μ); then the step, the bound multipliers with
//! their own largest step.

use super::iterate::{Point, Step};
use super::state::{Measures, State};
use super::Ipm;
use crate::nlp::Verdict;
use std::time::Instant;

/// Halvings of the line search before it gives up.
const MAX_BACKTRACKS: usize = 40;

/// An accepted trial point.
pub(super) struct Accepted {
    x: Vec<f64>,
    s: Vec<f64>,
    /// The objective f̃ at `x`.
    pub f: f64,
    /// The primal step length.
    pub a: f64,
    /// The bound multipliers' step length.
    pub a_z: f64,
    /// The largest primal step the fraction to the boundary allows.
    pub a_max: f64,
    pub verdict: Verdict,
}

impl Ipm<'_> {
    /// The first trial along `d` from the iterate that the state's filter accepts
    /// (an h-type one adds the current point to the filter), on the barrier problem
    /// at the state's μ with the fraction to the boundary `tau`; `None` after
    /// [`MAX_BACKTRACKS`] halvings.
    pub(super) fn search(
        &mut self,
        s: &mut State,
        at: &Measures,
        d: &Step,
        tau: f64,
    ) -> Option<Accepted> {
        let tl = Instant::now();
        let accepted = self.backtrack(s, at, d, tau);
        self.nlp.info.times.line_search += tl.elapsed().as_secs_f64();
        accepted
    }

    /// [`Ipm::search`], untimed.
    fn backtrack(
        &mut self,
        state: &mut State,
        at: &Measures,
        d: &Step,
        tau: f64,
    ) -> Option<Accepted> {
        let (p, ev, mu, grad) = (&state.p, &state.ev, state.mu, &at.grad);
        let (filter, trial) = (&mut state.filter, &mut state.trial);
        let a_z = self.max_step_dual(p, d, tau);
        let theta0 = self.theta(&ev.c, &p.s);
        let phi0 = match state.f {
            Some(f) => self.barrier_at(f, &p.x, &p.s, mu),
            None => self.barrier(&p.x, &p.s, mu),
        };
        let gd = self.barrier_slope(p, grad, d, mu);
        let a_max = self.max_step_primal(p, d, tau);
        let mut a = a_max;
        for _ in 0..MAX_BACKTRACKS {
            let x: Vec<f64> = p.x.iter().zip(&d.x).map(|(x, dx)| x + a * dx).collect();
            let s: Vec<f64> = p.s.iter().zip(&d.s).map(|(s, ds)| s + a * ds).collect();
            self.nlp.constraints(&x, false, trial);
            let theta = self.theta(&trial.c, &s);
            let f = self.nlp.objective(&x);
            let phi = self.barrier_at(f, &x, &s, mu);
            let verdict = filter.judge((theta0, phi0), gd, a, (theta, phi));
            if verdict != Verdict::Rejected {
                if verdict == Verdict::HType {
                    filter.add((theta0, phi0));
                }
                return Some(Accepted {
                    x,
                    s,
                    f,
                    a,
                    a_z,
                    a_max,
                    verdict,
                });
            }
            a *= 0.5;
        }
        None
    }

    /// Move `p` to the accepted point: the row multipliers by the primal step, the
    /// bound multipliers by their own, then kept near μ/gap.
    pub(super) fn take_step(&self, p: &mut Point, d: &Step, t: Accepted, mu: f64) {
        p.x = t.x;
        p.s = t.s;
        let (a, a_z) = (t.a, t.a_z);
        p.lam
            .iter_mut()
            .zip(&d.lam)
            .for_each(|(l, dl)| *l += a * dl);
        p.zl.iter_mut()
            .zip(&d.zl)
            .for_each(|(z, dz)| *z += a_z * dz);
        p.zu.iter_mut()
            .zip(&d.zu)
            .for_each(|(z, dz)| *z += a_z * dz);
        p.v.iter_mut().zip(&d.v).for_each(|(z, dz)| *z += a_z * dz);
        self.safeguard(p, mu);
    }
}
