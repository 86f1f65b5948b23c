//! The KKT system on an active set, sparse: [H Aᵀ; A 0] over the free variables and
//! the kept rows of a [`kkt::ActiveSet`](super::kkt::ActiveSet), factored by the
//! project's LDLᵀ through the interior point's Newton system ([`Newton`]) with no
//! barrier terms, no slack diagonal and no shifts: the variables on active bounds are
//! fixed (a unit row, a zero step), the Jacobian holds the kept rows alone, and J_f's
//! norm curvature keeps its lifted form (its lift's entries of every right-hand side
//! are zero, so eliminating the lift gives the exact Hessian). Its inertia must be
//! (free + lift + fixed, rows + lift, 0): a strict local minimum on the active set with
//! independent active rows; anything else is refused.
//!
//! The warm re-solve's tangent predictor and its Newton corrector solve with it
//! (`predictor.rs`); one symbolic analysis serves every factorization of the same
//! active set (`linalg/ldl.rs` keeps it).

use super::kkt::ActiveSet;
use crate::ipm::{Diagonals, Newton};
use crate::linalg::Entries;
use crate::nlp::NormModel;

/// The shifts (+δ on the free variables' diagonal, −δ on the rows') tried, δ and
/// 100·δ, where the unshifted matrix has a zero pivot: LDLᵀ does not pivot, and the
/// ordering may put a row, or a variable of zero curvature, first.
const SHIFT: f64 = 1e-10;
/// Refinement steps of a solve on a shifted factorization, on the unshifted matrix.
const REFINE: usize = 4;

/// The active-set KKT system of one problem's layout.
pub(super) struct ActiveSystem {
    /// Variables, and whether each is fixed (on an active bound).
    n: usize,
    fixed: Vec<bool>,
    /// The kept rows, in order; `keep[k]` is the position among the Jacobian's
    /// entries of the k-th kept entry.
    rows: Vec<usize>,
    keep: Vec<usize>,
    /// The kept Jacobian, its rows numbered in `rows`' order.
    jac: Entries,
    lift: bool,
    newton: Newton,
    /// The shift of the last factorization.
    delta: f64,
    zeros_n: Vec<f64>,
    zeros_m: Vec<f64>,
}

impl ActiveSystem {
    /// The system of `set` over `n` variables, for the Hessian pattern `h`, J_f's
    /// model `norm` (where alpha > 0) and the Jacobian pattern `jac` (all rows).
    pub(super) fn new(
        set: &ActiveSet,
        n: usize,
        h: &Entries,
        norm: Option<&NormModel>,
        jac: &Entries,
    ) -> ActiveSystem {
        let mut fixed = vec![true; n];
        for &i in &set.free {
            fixed[i] = false;
        }
        let mut at = vec![usize::MAX; jac.rows.iter().max().map_or(0, |r| r + 1)];
        for (q, &r) in set.rows.iter().enumerate() {
            if r < at.len() {
                at[r] = q;
            }
        }
        let mut kept = Entries::default();
        let mut keep = Vec::new();
        for (k, (&r, &c)) in jac.rows.iter().zip(&jac.cols).enumerate() {
            if at[r] != usize::MAX {
                keep.push(k);
                kept.rows.push(at[r]);
                kept.cols.push(c);
                kept.vals.push(jac.vals[k]);
            }
        }
        let m = set.rows.len();
        let newton = Newton::new(n, m, h, norm, &kept);
        ActiveSystem {
            n,
            fixed,
            rows: set.rows.clone(),
            keep,
            jac: kept,
            lift: norm.is_some(),
            newton,
            delta: 0.0,
            zeros_n: vec![0.0; n],
            zeros_m: vec![0.0; m],
        }
    }

    /// Hold variable `i` fixed from the next factorization on.
    pub(super) fn fix(&mut self, i: usize) {
        self.fixed[i] = true;
    }

    /// Free variable `i` again from the next factorization on.
    pub(super) fn unfix(&mut self, i: usize) {
        self.fixed[i] = false;
    }

    /// Factor at the Hessian `h`, J_f's model `norm` and the Jacobian `jac` (all rows,
    /// the pattern of [`ActiveSystem::new`]'s). An error where the inertia is not a
    /// minimum's. Where a pivot is zero, the matrix is shifted ([`SHIFT`]), and
    /// [`ActiveSystem::solve`] refines the shift away.
    pub(super) fn factor(
        &mut self,
        h: &Entries,
        norm: Option<&NormModel>,
        jac: &Entries,
    ) -> Result<(), String> {
        for (v, &k) in self.jac.vals.iter_mut().zip(&self.keep) {
            *v = jac.vals[k];
        }
        let diag = Diagonals {
            sigma_x: &self.zeros_n,
            d_rows: &self.zeros_m,
        };
        let want = self.rows.len() + self.lift as usize;
        let mut last = String::from("the KKT matrix on the active set is singular");
        // (a shift that was needed once is needed again: the same pattern and order)
        for delta in [0.0, SHIFT, 100.0 * SHIFT] {
            if delta < self.delta {
                continue;
            }
            let ok = self
                .newton
                .factor_as_is(h, norm, &self.jac, &self.fixed, &diag, delta, delta);
            match (ok, self.newton.negative_pivots()) {
                (true, Some(neg)) if neg == want => {
                    self.delta = delta;
                    return Ok(());
                }
                (true, Some(neg)) => {
                    last = format!(
                        "the KKT matrix on the active set has {neg} negative pivots, not {want}"
                    )
                }
                _ => {}
            }
        }
        Err(last)
    }

    /// The step (dx̃ over all variables, zero on the fixed ones; dλ̃ over all `m`
    /// rows, zero where not kept) of `K·(dx̃, dλ̃) = −(g, c)`: `g` per variable (its
    /// entries on fixed variables unused), `c` per row (of the kept rows). With
    /// [`REFINE`] steps of iterative refinement on the unshifted matrix.
    pub(super) fn solve(&mut self, g: &[f64], c: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut rhs = vec![0.0; self.newton.dim()];
        for i in 0..self.n {
            if !self.fixed[i] {
                rhs[i] = -g[i];
            }
        }
        for (q, &r) in self.rows.iter().enumerate() {
            rhs[self.newton.row_index(q)] = -c[r];
        }
        let mut sol = self.newton.solve(&rhs);
        let first_row = self.n + self.lift as usize;
        for _ in 0..REFINE {
            if self.delta == 0.0 {
                break;
            }
            // K = K_shifted − δ on the free variables' diagonal + δ on the rows'
            let mut r = self.newton.mul(&sol);
            for k in 0..r.len() {
                let fixed = k < self.n && self.fixed[k];
                if k >= first_row {
                    r[k] += self.delta * sol[k];
                } else if !fixed {
                    r[k] -= self.delta * sol[k];
                }
            }
            r.iter_mut().zip(&rhs).for_each(|(ri, b)| *ri = b - *ri);
            let d = self.newton.solve(&r);
            sol.iter_mut().zip(&d).for_each(|(s, d)| *s += d);
        }
        let mut dx = sol[..self.n].to_vec();
        for (d, &f) in dx.iter_mut().zip(&self.fixed) {
            if f {
                *d = 0.0;
            }
        }
        let mut dl = vec![0.0; c.len()];
        for (q, &r) in self.rows.iter().enumerate() {
            dl[r] = sol[self.newton.row_index(q)];
        }
        (dx, dl)
    }
}
