//! The filter of the line search (Wächter & Biegler 2006, as in IPOPT): a trial point
//! is accepted when it improves the constraint violation θ or the objective φ enough
//! against the current iterate and is not dominated by an earlier iterate's (θ, φ).
//!
//! Why a filter: in this problem the interval-0 control s̈₁ travels ~100 scaled units
//! from the default guess, and each step along it adds bilinear collocation defects
//! (h·s̈ with h = T_DS/N_DS) of a few 1e-2. An ℓ1 merit function with ν ≈ 60 rejects such
//! steps for a relative objective gain of 1e-3 and backtracks to 1/64 of them; the
//! filter takes them and lets the next Newton step remove the defects.

/// Margin on θ (fraction of θ_k a step must remove to count as progress).
const GAMMA_THETA: f64 = 1e-5;
/// Margin on φ (as a fraction of θ_k).
const GAMMA_PHI: f64 = 1e-8;
/// Switching condition: δ·θ^S_THETA < t·(−∇φᵀd)^S_PHI makes an iteration f-type.
const DELTA: f64 = 1.0;
const S_THETA: f64 = 1.1;
const S_PHI: f64 = 2.3;
/// Armijo constant of f-type iterations.
const ETA_PHI: f64 = 1e-8;

/// How a trial point fares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Not acceptable.
    Rejected,
    /// Accepted by the Armijo condition on φ (objective-driven step; filter unchanged).
    FType,
    /// Accepted by sufficient decrease of θ or φ (the filter grows by the current point).
    HType,
}

/// The filter: (θ, φ) pairs no later iterate may be dominated by.
#[derive(Clone, Debug)]
pub struct Filter {
    entries: Vec<(f64, f64)>,
    theta_max: f64,
    theta_min: f64,
}

impl Filter {
    /// Filter for a run whose first iterate has violation `theta0`.
    pub fn new(theta0: f64) -> Filter {
        let base = theta0.max(1.0);
        Filter {
            entries: Vec::new(),
            theta_max: 1e4 * base,
            theta_min: 1e-4 * base,
        }
    }

    /// Whether (θ, φ) is outside the forbidden region.
    pub fn acceptable(&self, theta: f64, phi: f64) -> bool {
        theta <= self.theta_max && self.entries.iter().all(|&(tj, pj)| theta < tj || phi < pj)
    }

    /// Judge a trial at step length `t` from the current (θ_k, φ_k), where `gd` is the
    /// model's predicted objective change along the full step (∇φᵀd).
    pub fn judge(&self, cur: (f64, f64), gd: f64, t: f64, trial: (f64, f64)) -> Verdict {
        let (theta_k, phi_k) = cur;
        let (theta_t, phi_t) = trial;
        if !(theta_t.is_finite() && phi_t.is_finite() && self.acceptable(theta_t, phi_t)) {
            return Verdict::Rejected;
        }
        let switching = gd < 0.0 && t * (-gd).powf(S_PHI) > DELTA * theta_k.powf(S_THETA);
        if switching && theta_k <= self.theta_min {
            if phi_t <= phi_k + ETA_PHI * t * gd {
                Verdict::FType
            } else {
                Verdict::Rejected
            }
        } else if theta_t <= (1.0 - GAMMA_THETA) * theta_k || phi_t <= phi_k - GAMMA_PHI * theta_k {
            Verdict::HType
        } else {
            Verdict::Rejected
        }
    }

    /// Add the current iterate's margin corner (after an h-type step); entries it
    /// dominates are dropped.
    pub fn add(&mut self, cur: (f64, f64)) {
        let (theta, phi) = ((1.0 - GAMMA_THETA) * cur.0, cur.1 - GAMMA_PHI * cur.0);
        self.entries.retain(|&(tj, pj)| !(tj >= theta && pj >= phi));
        self.entries.push((theta, phi));
    }

    /// Forget every entry (after a step the filter did not accept).
    pub fn clear(&mut self) {
        self.entries.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominated_points_are_rejected_and_margins_apply() {
        let mut f = Filter::new(0.5);
        assert!(f.acceptable(1.0, 10.0));
        f.add((1.0, 10.0));
        // dominated: no better in either measure
        assert!(!f.acceptable(1.0, 10.0));
        assert!(!f.acceptable(2.0, 11.0));
        // better in one measure
        assert!(f.acceptable(0.5, 12.0));
        assert!(f.acceptable(3.0, 9.0));
        // an entry dominated by a newer one is dropped
        f.add((0.5, 9.0));
        assert_eq!(f.entries.len(), 1);
    }

    #[test]
    fn h_type_needs_progress_and_f_type_needs_armijo() {
        let f = Filter::new(1.0);
        // infeasible current point: h-type by θ decrease
        assert_eq!(f.judge((0.1, 1.0), -1.0, 1.0, (0.05, 1.2)), Verdict::HType);
        // neither θ nor φ improves
        assert_eq!(
            f.judge((0.1, 1.0), -1.0, 1.0, (0.2, 1.2)),
            Verdict::Rejected
        );
        // nearly feasible with a descent direction: f-type, Armijo on φ
        assert_eq!(
            f.judge((1e-9, 1.0), -1e-2, 1.0, (1e-3, 0.99)),
            Verdict::FType
        );
        assert_eq!(
            f.judge((1e-9, 1.0), -1e-2, 1.0, (1e-3, 1.0)),
            Verdict::Rejected
        );
        // beyond θ_max
        assert_eq!(
            f.judge((0.1, 1.0), -1.0, 1.0, (1e5, 0.0)),
            Verdict::Rejected
        );
    }
}
