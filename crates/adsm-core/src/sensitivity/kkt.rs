//! The KKT system on the active set at a solution, factored once, solved for the
//! parameter directions: [H  Aᵀ; A  0]·(dx̃, dλ̃) = −(∂θ∇L̃, ∂θc̃), in the solver's
//! scaled variables with the scales held fixed.
//!
//! The active set: every equality row; an inequality row whose multiplier exceeds
//! [`MULT_ACTIVE`]; a bound whose variable is fixed, or lies within [`BOUND_NEAR`]
//! (scaled) of it with a multiplier above [`MULT_ACTIVE`] of the right sign. A variable
//! on an active bound does not move (dx̃ = 0; no bound depends on the parameters except
//! T_DS ≤ 0.9·T, reported where active). Constraints that are near their bound but
//! carry no multiplier (weakly active: the derivative is one-sided there) are counted.
//! Such a constraint makes the derivative one-sided only where the solution moves it:
//! [`super::sensitivities`] counts those that the computed dx̃ moves (the slacks at
//! heel strike and toe-off, where the power is identically zero, do not move).
//! Rows whose coefficients on the free variables all vanish (the power rows at heel
//! strike and toe-off, where the force is identically zero and both slacks are on
//! their bounds) are dropped: they hold for every parameter.

use nalgebra::{DMatrix, DVector};

/// A multiplier above this (scaled) makes its constraint active.
pub const MULT_ACTIVE: f64 = 1e-7;
/// A scaled distance to a bound (or a scaled inequality value) below this is "at" it.
pub const BOUND_NEAR: f64 = 1e-6;
/// A KKT matrix whose smallest to largest LU pivot ratio falls below this is singular.
pub const SINGULAR_PIVOT_RATIO: f64 = 1e-14;

/// The inputs of the system, all scaled.
pub(super) struct KktInput<'a> {
    /// Dense symmetric Lagrangian Hessian (n × n).
    pub hess: &'a DMatrix<f64>,
    /// Constraint Jacobian (rows × n), dense.
    pub jac: &'a DMatrix<f64>,
    /// The point: constraint values, multipliers, the point and its bounds.
    pub at: AtPoint<'a>,
}

/// What was found about the active set.
#[derive(Clone, Debug, Default)]
pub(super) struct ActiveSet {
    /// Free variables (not on an active bound).
    pub free: Vec<usize>,
    /// Rows kept in the system.
    pub rows: Vec<usize>,
    /// Active inequality rows.
    pub active_ineq: usize,
    /// Variables on an active bound (fixed ones included).
    pub bounds: usize,
    /// Variables at a bound without a multiplier (left free).
    pub weak_bounds: Vec<usize>,
    /// Inequality rows at zero without a multiplier (left out).
    pub weak_rows: Vec<usize>,
    /// Rows dropped as identically satisfied on the free variables.
    pub dropped: usize,
    /// A variable on an upper bound that depends on the parameters (T_DS ≤ 0.9·T).
    pub upper_tds: bool,
}

/// The factored system.
pub(super) struct Factored {
    pub set: ActiveSet,
    lu: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    k: DMatrix<f64>,
    n: usize,
    /// Smallest over largest |pivot| of the LU.
    pub pivot_ratio: f64,
}

/// The point an active set is read from, all scaled: constraint values, multipliers,
/// the point and its bounds.
pub(super) struct AtPoint<'a> {
    /// Constraint values.
    pub c: &'a [f64],
    /// Row multipliers.
    pub lam: &'a [f64],
    /// Bound multipliers (net: upper minus lower).
    pub zb: &'a [f64],
    /// Scaled point and bounds.
    pub xs: &'a [f64],
    pub lo: &'a [f64],
    pub hi: &'a [f64],
    /// Number of equality rows (first).
    pub n_eq: usize,
    /// Read an interior point's solution: a bound or an inequality is active where
    /// its multiplier also exceeds its distance (slack), as barrier complementarity
    /// z·d ≈ μ makes it on active ones and not on the others (d < √μ < z there).
    pub indicator: bool,
}

/// The active set of the system `inp` (dense Jacobian).
pub(super) fn active_set(inp: &KktInput, tds: usize) -> ActiveSet {
    let n = inp.at.xs.len();
    active_set_of(&inp.at, tds, |r, free| {
        (0..n).any(|i| free[i] && inp.jac[(r, i)].abs() > 1e-13)
    })
}

/// The active set at `at`; `touches(r, free)` says whether row r has a coefficient
/// on a variable that `free` marks (a row that has none is dropped).
pub(super) fn active_set_of(
    at: &AtPoint,
    tds: usize,
    touches: impl Fn(usize, &[bool]) -> bool,
) -> ActiveSet {
    let n = at.xs.len();
    let mut set = ActiveSet::default();
    let mut is_free = vec![false; n];
    for i in 0..n {
        let fixed = at.lo[i] == at.hi[i];
        let (d_lo, d_hi) = (at.xs[i] - at.lo[i], at.hi[i] - at.xs[i]);
        let near_lo = at.lo[i].is_finite() && d_lo < BOUND_NEAR;
        let near_hi = at.hi[i].is_finite() && d_hi < BOUND_NEAR;
        let (on_lo, on_hi) = if at.indicator {
            (
                at.lo[i].is_finite() && -at.zb[i] > MULT_ACTIVE.max(d_lo),
                at.hi[i].is_finite() && at.zb[i] > MULT_ACTIVE.max(d_hi),
            )
        } else {
            (
                near_lo && at.zb[i] < -MULT_ACTIVE,
                near_hi && at.zb[i] > MULT_ACTIVE,
            )
        };
        if fixed || on_lo || on_hi {
            set.bounds += 1;
            if on_hi && i == tds {
                set.upper_tds = true;
            }
        } else {
            if near_lo || near_hi {
                set.weak_bounds.push(i);
            }
            set.free.push(i);
            is_free[i] = true;
        }
    }
    for r in 0..at.c.len() {
        let keep = if r < at.n_eq {
            true
        } else if at.lam[r] > MULT_ACTIVE && (!at.indicator || at.lam[r] > -at.c[r]) {
            set.active_ineq += 1;
            true
        } else {
            if at.c[r] > -BOUND_NEAR {
                set.weak_rows.push(r);
            }
            false
        };
        if !keep {
            continue;
        }
        if touches(r, &is_free) {
            set.rows.push(r);
        } else {
            set.dropped += 1;
        }
    }
    set
}

/// Build and factor the reduced KKT matrix; `None` where the LU is singular.
pub(super) fn factor(inp: &KktInput, set: ActiveSet) -> Result<Factored, Box<(ActiveSet, f64)>> {
    let nf = set.free.len();
    let ma = set.rows.len();
    let dim = nf + ma;
    let mut k = DMatrix::<f64>::zeros(dim, dim);
    for (a, &i) in set.free.iter().enumerate() {
        for (b, &j) in set.free.iter().enumerate() {
            k[(a, b)] = inp.hess[(i, j)];
        }
    }
    for (q, &r) in set.rows.iter().enumerate() {
        for (a, &i) in set.free.iter().enumerate() {
            let v = inp.jac[(r, i)];
            k[(nf + q, a)] = v;
            k[(a, nf + q)] = v;
        }
    }
    let lu = k.clone().lu();
    let u = lu.u();
    let diag: Vec<f64> = (0..dim).map(|i| u[(i, i)].abs()).collect();
    let max = diag.iter().cloned().fold(0.0, f64::max);
    let min = diag.iter().cloned().fold(f64::INFINITY, f64::min);
    let ratio = if max > 0.0 { min / max } else { 0.0 };
    if !(ratio.is_finite() && ratio > SINGULAR_PIVOT_RATIO) {
        return Err(Box::new((set, ratio)));
    }
    Ok(Factored {
        set,
        lu,
        k,
        n: inp.at.xs.len(),
        pivot_ratio: ratio,
    })
}

impl Factored {
    /// dx̃ (all variables; zero on active bounds) and dλ̃ (all rows; zero where not
    /// kept) for the right-hand side ∂θ∇L̃ (`dgrad`, per variable) and ∂θc̃ (`dc`, per
    /// row), with one step of iterative refinement; also the relative residual.
    pub fn solve(&self, dgrad: &[f64], dc: &[f64]) -> (Vec<f64>, Vec<f64>, f64) {
        let nf = self.set.free.len();
        let mut b = DVector::<f64>::zeros(nf + self.set.rows.len());
        for (a, &i) in self.set.free.iter().enumerate() {
            b[a] = -dgrad[i];
        }
        for (q, &r) in self.set.rows.iter().enumerate() {
            b[nf + q] = -dc[r];
        }
        let mut s = self.lu.solve(&b).unwrap_or_else(|| DVector::zeros(b.len()));
        let res = &b - &self.k * &s;
        if let Some(ds) = self.lu.solve(&res) {
            s += ds;
        }
        let res = &b - &self.k * &s;
        let rel = res.amax() / b.amax().max(1e-300);
        let mut dx = vec![0.0; self.n];
        for (a, &i) in self.set.free.iter().enumerate() {
            dx[i] = s[a];
        }
        let mut dl = vec![0.0; dc.len()];
        for (q, &r) in self.set.rows.iter().enumerate() {
            dl[r] = s[nf + q];
        }
        (dx, dl, rel)
    }
}
