//! The choice of the barrier parameter μ: IPOPT's adaptive strategy (Nocedal,
//! Wächter & Waltz 2009, IPOPT's `mu_strategy adaptive` with its defaults), with
//! the monotone (Fiacco–McCormick) rule as its fallback.
//!
//! In the *free* mode each iteration picks μ = σ·(mean complementarity), where σ
//! minimizes a quality function of the step d(σ) = d_aff + σ·d_cen: the squared
//! dual and primal infeasibility left after the fraction-to-the-boundary step
//! lengths (linearized: scaled by (1 − α)²) plus the complementarity products at the
//! step, each over its count. d_aff and d_cen are two solves with one factorization
//! (the Newton step is affine in μ). A point stays free while it makes progress by
//! either of IPOPT's tests: acceptable to a filter of the free iterates' (objective,
//! violation) pairs, or a primal–dual error below one of the last four free
//! iterates'. Where it makes none, the *fixed* mode starts at
//! μ = min(0.8·(mean complementarity), 1e-3) and lowers μ by Fiacco–McCormick's rule
//! until a point makes progress again.

use super::iterate::{Point, Step};
use super::Ipm;
use crate::nlp::ConstraintEval;
use std::cell::RefCell;

/// The barrier problem counts as solved at error κ_ε·μ (fixed mode).
pub(super) const KAPPA_EPS: f64 = 10.0;
/// μ ← min(κ_μ·μ, μ^θ_μ) (fixed mode).
pub(super) const KAPPA_MU: f64 = 0.2;
pub(super) const THETA_MU: f64 = 1.5;
/// In the fixed mode μ is also lowered after this many iterations at one μ, where the
/// constraints hold to [`MU_STALL_FEAS`]: along J_f's flat direction (its norm is linear along the
/// residual) the barrier problem's Newton steps grow like 1/δ_w and it is solved
/// slowly (the 1.25 m/s Fig. 4 case at (10, 20): 496 iterations, 480 of them at
/// μ = 0.1; 50 with this rule; measured with the monotone rule alone, before the
/// adaptive one). Cost-model set then: 1445 iterations without the rule, 1061 after
/// 15 iterations, 897 after 30.
pub(super) const MU_STALL_ITER: usize = 30;
pub(super) const MU_STALL_FEAS: f64 = 1e-3;

/// μ ≤ this times the first mean complementarity (IPOPT's `mu_max_fact`).
const MU_MAX_FACT: f64 = 1e3;
/// Range and tolerance of the search for σ (IPOPT's `sigma_min`, `sigma_max`,
/// `quality_function_section_sigma_tol`, `quality_function_max_section_steps`).
const SIGMA_MIN: f64 = 1e-6;
const SIGMA_MAX: f64 = 1e2;
const SIGMA_TOL: f64 = 1e-2;
const MAX_SECTIONS: usize = 8;
/// The fixed mode starts at this times the mean complementarity
/// (`adaptive_mu_monotone_init_factor`).
const FIXED_INIT: f64 = 0.8;
/// ... and at most this (not in IPOPT): from a fixed-mode μ of 0.04 the (80, 160) mesh
/// wandered far into the interior and stalled (the SQP then solved it); capped at
/// 1e-3 the interior point solves it in 37 iterations, 1e-2 in 44. Table 1 with the
/// interior point: 5107 → 4991 iterations, weight sum 10196.6619 → 10196.6495, the
/// other sums and the cost-model set unchanged.
const FIXED_MAX: f64 = 1e-3;
/// Margin of the progress filter, relative to the NLP error and at most this
/// (`filter_margin_fact`, `filter_max_margin`).
const MARGIN_FACT: f64 = 1e-5;
const MAX_MARGIN: f64 = 1.0;
/// The KKT-error globalization: progress where the error is below this times one
/// of the last [`KKT_REFS`] free iterates' (`adaptive_mu_kkterror_red_fact`, `_iters`).
const KKT_RED: f64 = 0.9999;
const KKT_REFS: usize = 4;

/// Which rule sets μ this iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Mode {
    /// μ from the quality function, each iteration.
    Free,
    /// μ held and lowered by Fiacco–McCormick's rule once the barrier problem is solved.
    Fixed,
}

/// The adaptive strategy's state.
pub(super) struct BarrierUpdate {
    pub mode: Mode,
    /// (objective, violation) of the iterates accepted in the free mode, none
    /// dominating another.
    filter: Vec<(f64, f64)>,
    mu_max: f64,
    pub mu_min: f64,
    /// The KKT-error globalization's reference values (the last free iterates').
    refs: Vec<f64>,
}

/// What the μ rule found at the iterate, for the step and its record.
pub(super) struct Rule {
    /// The objective f̃ there.
    pub f: f64,
    /// The NLP error (the barrier problem's at μ = 0).
    pub error: f64,
    /// The mean complementarity.
    pub avg: f64,
    /// The quality function's ingredients (the free mode's step).
    pub quality: Quality,
    /// The fixed mode is on.
    pub fixed: bool,
}

/// The quality function's fixed ingredients at the current point (built once per
/// iteration: the progress test's primal–dual error and the oracle both use them).
pub(super) struct Quality {
    dual_sq: f64,
    primal_sq: f64,
    n_dual: f64,
    n_primal: f64,
    n_compl: f64,
}

impl BarrierUpdate {
    pub(super) fn new(mu_min: f64) -> BarrierUpdate {
        BarrierUpdate {
            mode: Mode::Free,
            filter: Vec::new(),
            mu_max: f64::NAN,
            mu_min,
            refs: Vec::new(),
        }
    }

    /// Whether (f, θ) with a margin is acceptable to the progress filter.
    fn acceptable(&self, f: f64, theta: f64, error: f64) -> bool {
        let margin = MARGIN_FACT * error.min(MAX_MARGIN);
        self.filter
            .iter()
            .all(|&(ef, et)| f + margin <= ef || theta + margin <= et)
    }

    fn remember(&mut self, f: f64, theta: f64) {
        self.filter.retain(|&(ef, et)| !(f <= ef && theta <= et));
        self.filter.push((f, theta));
    }

    /// The mode for this iteration, given the current point's objective `f`,
    /// violation `theta`, NLP error and mean complementarity. Returns the new fixed μ
    /// where the free mode has just been left.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn update_mode(
        &mut self,
        f: f64,
        theta: f64,
        error: f64,
        avg_compl: f64,
        pd_error: f64,
    ) -> Option<f64> {
        if self.mu_max.is_nan() {
            self.mu_max = MU_MAX_FACT * avg_compl;
        }
        // progress by either of IPOPT's globalization tests (`obj-constr-filter`,
        // `kkt-error`)
        let kkt = self.refs.len() < KKT_REFS || self.refs.iter().any(|&r| pd_error <= KKT_RED * r);
        let progress = kkt || self.acceptable(f, theta, error);
        match (self.mode, progress) {
            (_, true) => {
                self.mode = Mode::Free;
                self.remember(f, theta);
                if self.refs.len() >= KKT_REFS {
                    self.refs.remove(0);
                }
                self.refs.push(pd_error);
                None
            }
            (Mode::Free, false) => {
                self.mode = Mode::Fixed;
                Some(self.clamp((FIXED_INIT * avg_compl).min(FIXED_MAX)))
            }
            (Mode::Fixed, false) => None,
        }
    }

    fn clamp(&self, mu: f64) -> f64 {
        mu.max(self.mu_min).min(self.mu_max)
    }

    /// The free mode's σ (by a golden-section search of the quality function, as
    /// IPOPT's) and μ for the steps `aff` (at μ = 0) and `cen` (the step's change per
    /// unit σ): d = aff + σ·cen.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn oracle(
        &self,
        ipm: &Ipm,
        p: &Point,
        q: &Quality,
        aff: &Step,
        cen: &Step,
        avg_compl: f64,
        tau: f64,
    ) -> (f64, f64) {
        // one step d(σ) overwritten at each σ tried
        let d = RefCell::new(aff.plus(0.0, cen));
        let qf = |sigma: f64| {
            let mut d = d.borrow_mut();
            aff.plus_into(sigma, cen, &mut d);
            q.eval(ipm, p, &d, tau)
        };
        let q1 = qf(1.0);
        let sigma_1minus = 1.0 - SIGMA_TOL.max(1e-4);
        let q1m = qf(sigma_1minus);
        let sigma = if q1m > q1 {
            let up = SIGMA_MAX.min(self.mu_max / avg_compl);
            if 1.0 >= up {
                up
            } else {
                golden_section(&qf, (up, None), (1.0, Some(q1)))
            }
        } else {
            let lo = SIGMA_MIN.max(self.mu_min / avg_compl);
            let up = lo.max(sigma_1minus).min(self.mu_max / avg_compl);
            if lo >= up {
                lo
            } else {
                golden_section(&qf, (up, Some(q1m)), (lo, None))
            }
        };
        (sigma, self.clamp(sigma * avg_compl))
    }
}

/// The squared complementarity products at `p`, or at `p` moved by `d` with the step
/// lengths (α_p, α_d).
fn compl_sq(ipm: &Ipm, p: &Point, d: Option<(&Step, f64, f64)>) -> f64 {
    let mut compl = 0.0;
    for i in 0..p.x.len() {
        let (gl, gu, zl, zu) = match d {
            None => (
                p.x[i] - ipm.nlp.lo[i],
                ipm.nlp.hi[i] - p.x[i],
                p.zl[i],
                p.zu[i],
            ),
            Some((d, a_p, a_d)) => (
                p.x[i] + a_p * d.x[i] - ipm.nlp.lo[i],
                ipm.nlp.hi[i] - p.x[i] - a_p * d.x[i],
                p.zl[i] + a_d * d.zl[i],
                p.zu[i] + a_d * d.zu[i],
            ),
        };
        if ipm.finite_lo(i) {
            compl += (gl * zl).powi(2);
        }
        if ipm.finite_hi(i) {
            compl += (gu * zu).powi(2);
        }
    }
    for k in 0..p.s.len() {
        let (s, v) = match d {
            None => (p.s[k], p.v[k]),
            Some((d, a_p, a_d)) => (p.s[k] + a_p * d.s[k], p.v[k] + a_d * d.v[k]),
        };
        compl += (s * v).powi(2);
    }
    compl
}

impl Quality {
    pub(super) fn new(ipm: &Ipm, p: &Point, grad_l: &[f64], ev: &ConstraintEval) -> Quality {
        let ne = ipm.nlp.n_eq;
        let (mut dual_sq, mut n_dual, mut n_compl) = (0.0, 0.0, 0.0);
        for i in 0..p.x.len() {
            if ipm.nlp.fixed[i] {
                continue;
            }
            let r = grad_l[i] - p.zl[i] + p.zu[i];
            dual_sq += r * r;
            n_dual += 1.0;
            n_compl += ipm.finite_lo(i) as u8 as f64 + ipm.finite_hi(i) as u8 as f64;
        }
        for (k, &v) in p.v.iter().enumerate() {
            let r = p.lam[ne + k] - v;
            dual_sq += r * r;
        }
        n_dual += p.s.len() as f64;
        n_compl += p.s.len() as f64;
        let primal_sq = ev.c[..ne].iter().map(|c| c * c).sum::<f64>()
            + ev.c[ne..]
                .iter()
                .zip(&p.s)
                .map(|(c, s)| (c + s) * (c + s))
                .sum::<f64>();
        Quality {
            dual_sq,
            primal_sq,
            n_dual: n_dual.max(1.0),
            n_primal: (ev.c.len() as f64).max(1.0),
            n_compl: n_compl.max(1.0),
        }
    }

    /// The primal–dual system's error at `p`: squared infeasibilities and
    /// complementarity products, each over its count (IPOPT's
    /// `quality_function_pd_system`).
    pub(super) fn pd_error(&self, ipm: &Ipm, p: &Point) -> f64 {
        self.dual_sq / self.n_dual
            + self.primal_sq / self.n_primal
            + compl_sq(ipm, p, None) / self.n_compl
    }

    /// The quality of step `d` from `p` with the fraction to the boundary `tau`.
    fn eval(&self, ipm: &Ipm, p: &Point, d: &Step, tau: f64) -> f64 {
        let a_p = ipm.max_step_primal(p, d, tau);
        let a_d = ipm.max_step_dual(p, d, tau);
        let compl = compl_sq(ipm, p, Some((d, a_p, a_d)));
        (1.0 - a_d).powi(2) * self.dual_sq / self.n_dual
            + (1.0 - a_p).powi(2) * self.primal_sq / self.n_primal
            + compl / self.n_compl
    }
}

/// IPOPT's golden-section search for the σ minimizing `qf` between `up` and `lo`
/// (each with its quality where known).
fn golden_section(
    qf: &dyn Fn(f64) -> f64,
    (mut up, q_up): (f64, Option<f64>),
    (mut lo, q_lo): (f64, Option<f64>),
) -> f64 {
    let (up_in, lo_in) = (up, lo);
    let g = (3.0 - 5f64.sqrt()) / 2.0;
    let mut mid1 = lo + g * (up - lo);
    let mut mid2 = lo + (1.0 - g) * (up - lo);
    let mut q1 = qf(mid1);
    let mut q2 = qf(mid2);
    let mut sections = 0;
    while up - lo >= SIGMA_TOL * up && sections < MAX_SECTIONS {
        sections += 1;
        if q1 > q2 {
            lo = mid1;
            (mid1, q1) = (mid2, q2);
            mid2 = lo + (1.0 - g) * (up - lo);
            q2 = qf(mid2);
        } else {
            up = mid2;
            (mid2, q2) = (mid1, q1);
            mid1 = lo + g * (up - lo);
            q1 = qf(mid1);
        }
    }
    let (mut sigma, q) = if q1 < q2 { (mid1, q1) } else { (mid2, q2) };
    if up == up_in {
        if q_up.unwrap_or_else(|| qf(up)) < q {
            sigma = up;
        }
    } else if lo == lo_in && q_lo.unwrap_or_else(|| qf(lo)) < q {
        sigma = lo;
    }
    sigma
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The search brackets the minimum of a smooth function to IPOPT's resolution
    /// (8 sections of the golden ratio: 2 % of the interval), and keeps an end
    /// that is better than every inner point.
    #[test]
    fn the_golden_section_finds_the_minimum_and_the_better_end() {
        let q = |s: f64| (s - 0.3) * (s - 0.3);
        let s = golden_section(&q, (0.99, Some(q(0.99))), (1e-6, None));
        assert!((s - 0.3).abs() <= 0.02 * 0.99, "{s}");
        // increasing on the interval: the lower end
        let q = |s: f64| s;
        let s = golden_section(&q, (0.99, Some(q(0.99))), (1e-6, None));
        assert!(s <= 0.02 * 0.99, "{s}");
        assert_eq!(
            golden_section(&q, (0.99, None), (1e-6, Some(q(1e-6)))),
            1e-6
        );
    }

    /// The progress filter: a point is acceptable where it is better in the
    /// objective or the violation than every entry, by the margin.
    #[test]
    fn the_progress_filter_needs_one_better_coordinate() {
        let mut bu = BarrierUpdate::new(1e-11);
        assert_eq!(bu.update_mode(10.0, 1.0, 1.0, 0.1, 1e9), None);
        assert_eq!(bu.mode, Mode::Free);
        // worse in both, and no KKT-error progress once its references are full
        bu.refs = vec![1.0; KKT_REFS];
        let fixed = bu.update_mode(11.0, 2.0, 1.0, 1e-4, 2.0);
        assert_eq!(fixed, Some(FIXED_INIT * 1e-4));
        assert_eq!(bu.mode, Mode::Fixed);
        // better in the objective: free again
        assert_eq!(bu.update_mode(9.0, 2.0, 1.0, 0.1, 2.0), None);
        assert_eq!(bu.mode, Mode::Free);
        // a large mean complementarity: the fixed mode's μ is capped
        bu.refs = vec![1.0; KKT_REFS];
        assert_eq!(bu.update_mode(12.0, 3.0, 1.0, 0.1, 2.0), Some(FIXED_MAX));
    }
}
