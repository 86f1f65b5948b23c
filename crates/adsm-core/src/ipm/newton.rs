//! The interior point's Newton system on the whole NLP, and its inertia correction.
//!
//! Unknowns, in this order: the step dx (n), J_f's lift (one, where alpha > 0), the
//! row multipliers' step dλ (m), and the lift's row (one). The matrix (upper triangle)
//!
//! ```text
//! [ W + Σ_x + δ_w·I     0 … C_xt     Jᵀ           −v  ]
//! [                     C_tt + δ_w   0             1  ]
//! [                                  −D − δ_c·I    0  ]
//! [                                                −δ_c ]
//! ```
//!
//! where W is the exact Hessian of the Lagrangian, C J_f's norm curvature in its lifted
//! form ([`NormModel`]: eliminating the lift gives the exact a·(JᵀJ − vvᵀ)), Σ_x the
//! bounds' barrier terms, D = 0 on the equality rows and s/v on the inequality rows
//! (their slacks eliminated). Its inertia must be (n + lift, m + lift, 0) for the step
//! to descend on the barrier problem; where it is not, δ_w grows as in IPOPT
//! (Wächter & Biegler 2006, Algorithm IC). Fixed variables keep a unit row and no
//! other entries, so their step is zero.
//!
//! The tangent predictor of a warm re-solve (`crate::sensitivity::predictor`) factors
//! the same system on an active set: no Σ_x, D or shifts, the variables on active
//! bounds fixed, the active rows alone.

use super::scatter::{Positions, Scatter};
use crate::linalg::{factor_cached, pattern, sym_mul, Entries, Ldl};
use crate::nlp::NormModel;
use clarabel::algebra::CscMatrix;
use clarabel::qdldl::QDLDLSettingsBuilder;

/// First δ_w tried where the last iteration needed none (IPOPT's `first_hessian_perturbation`).
const DELTA_W_FIRST: f64 = 1e-4;
/// Growth of δ_w after a failed test: the first search's and later ones'.
const GROW_FIRST: f64 = 100.0;
const GROW: f64 = 8.0;
/// Largest δ_w tried before the step is given up.
const DELTA_W_MAX: f64 = 1e40;
/// Smallest δ_w (a smaller one restarts from it).
const DELTA_W_MIN: f64 = 1e-20;

/// The Newton system's pattern, its values and factors.
pub(crate) struct Newton {
    n: usize,
    lift: bool,
    m: usize,
    dim: usize,
    mat: CscMatrix<f64>,
    all: Vec<usize>,
    pos_h: Vec<usize>,
    pos_c: Vec<usize>,
    pos_j: Vec<usize>,
    pos_lift: Vec<usize>,
    pos_diag: Vec<usize>,
    fact: Option<Ldl>,
    /// The entries that reach the matrix (built at the first fill).
    scatter: Option<Scatter>,
    /// The matrix's values without its diagonal shifts, at the last iterate.
    base: Vec<f64>,
    /// The base is new since the last factorization (its off-diagonal values are
    /// not yet in the matrix and its factors).
    fresh: bool,
    /// The diagonal's values of the last trial (the factors' update).
    diag_vals: Vec<f64>,
    /// The δ_w of the last iteration that needed one (0 where none).
    pub delta_w_last: f64,
    /// Factorizations made.
    pub factorizations: usize,
}

/// What the matrix holds besides its derivatives.
pub(crate) struct Diagonals<'a> {
    /// Σ_x per variable (unused for a fixed one, whose diagonal is 1).
    pub sigma_x: &'a [f64],
    /// D per row (0 on equalities, s/v on inequalities).
    pub d_rows: &'a [f64],
}

impl Newton {
    /// The pattern for the Hessian `h`, the norm curvature `norm` (alpha > 0) and the
    /// Jacobian `jac` over `n` variables and `m` rows.
    pub(crate) fn new(
        n: usize,
        m: usize,
        h: &Entries,
        norm: Option<&NormModel>,
        jac: &Entries,
    ) -> Newton {
        let lift = norm.is_some();
        let nl = lift as usize;
        let dim = n + nl + m + nl;
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        pairs.extend(h.rows.iter().zip(&h.cols).map(|(&r, &c)| (r, c)));
        let n_h = pairs.len();
        if let Some(nm) = norm {
            let c = &nm.curvature;
            pairs.extend(c.rows.iter().zip(&c.cols).map(|(&r, &c)| (r, c)));
        }
        let n_c = pairs.len();
        pairs.extend(
            jac.rows
                .iter()
                .zip(&jac.cols)
                .map(|(&r, &c)| (c, n + nl + r)),
        );
        let n_j = pairs.len();
        if let Some(nm) = norm {
            let row = n + nl + m;
            pairs.extend(nm.lift_cols.iter().map(|&c| (c, row)));
            pairs.push((n, row));
        }
        let n_l = pairs.len();
        pairs.extend((0..dim).map(|i| (i, i)));
        let (mat, pos) = pattern(dim, dim, &pairs);
        let all = (0..mat.nzval.len()).collect();
        Newton {
            n,
            lift,
            m,
            dim,
            mat,
            all,
            pos_h: pos[..n_h].to_vec(),
            pos_c: pos[n_h..n_c].to_vec(),
            pos_j: pos[n_c..n_j].to_vec(),
            pos_lift: pos[n_j..n_l].to_vec(),
            pos_diag: pos[n_l..].to_vec(),
            fact: None,
            scatter: None,
            base: Vec::new(),
            fresh: true,
            diag_vals: Vec::new(),
            delta_w_last: 0.0,
            factorizations: 0,
        }
    }

    /// Unknowns of the system.
    pub(crate) fn dim(&self) -> usize {
        self.dim
    }

    /// Index of row r's multiplier step among the unknowns.
    pub(crate) fn row_index(&self, r: usize) -> usize {
        self.n + self.lift as usize + r
    }

    /// The base values (the derivatives, [`Scatter`]) at this iterate into `base`.
    fn fill_base(&mut self, h: &Entries, norm: Option<&NormModel>, jac: &Entries, fixed: &[bool]) {
        let pos = Positions {
            h: &self.pos_h,
            c: &self.pos_c,
            lift: &self.pos_lift,
            jac: &self.pos_j,
        };
        let sc = self
            .scatter
            .get_or_insert_with(|| Scatter::new(&pos, h, norm, jac, fixed));
        let lift_one = norm.map(|nm| self.pos_lift[nm.lift_cols.len()]);
        self.base.resize(self.mat.nzval.len(), 0.0);
        sc.fill(&mut self.base, h, norm, jac, lift_one);
        self.fresh = true;
    }

    /// The matrix: the base plus the diagonal (Σ_x and δ_w on the variables, a fixed
    /// one's 1; −D and −δ_c on the rows), added last. The off-diagonal values are
    /// copied only where the base is new (`self.fresh`); another trial at the same
    /// iterate rewrites the diagonal alone, each entry as its base plus its shift.
    fn fill_shifted(&mut self, fixed: &[bool], diag: &Diagonals, delta_w: f64, delta_c: f64) {
        let (v, base, at) = (&mut self.mat.nzval, &self.base, &self.pos_diag);
        if self.fresh {
            v.copy_from_slice(base);
        }
        let mut set = |i: usize, shift: f64| v[at[i]] = base[at[i]] + shift;
        for i in 0..self.n {
            set(
                i,
                if fixed[i] {
                    1.0
                } else {
                    diag.sigma_x[i] + delta_w
                },
            );
        }
        let nl = self.lift as usize;
        if self.lift {
            set(self.n, delta_w);
        }
        for r in 0..self.m {
            set(self.n + nl + r, -(diag.d_rows[r] + delta_c));
        }
        if self.lift {
            set(self.dim - 1, -delta_c);
        }
    }

    /// Factor with the smallest δ_w (IPOPT's rule) that gives the inertia of a
    /// descent step; δ_c = 1e-8·μ^¼ where a pivot is zero. False where none up to
    /// [`DELTA_W_MAX`] does.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn factor(
        &mut self,
        h: &Entries,
        norm: Option<&NormModel>,
        jac: &Entries,
        fixed: &[bool],
        diag: &Diagonals,
        mu: f64,
    ) -> bool {
        let negatives = self.m + self.lift as usize;
        let grow = if self.delta_w_last == 0.0 {
            GROW_FIRST
        } else {
            GROW
        };
        let (mut delta_w, mut delta_c) = (0.0, 0.0);
        self.fill_base(h, norm, jac, fixed);
        loop {
            let ok = self.factor_shifted(fixed, diag, delta_w, delta_c);
            let count = match (&self.fact, ok) {
                (Some(f), true) => f.d().iter().filter(|&&d| d < 0.0).count(),
                _ => usize::MAX,
            };
            if count == negatives {
                if delta_w > 0.0 {
                    self.delta_w_last = delta_w;
                }
                return true;
            }
            if !ok && delta_c == 0.0 {
                // a zero pivot: the rows may be dependent
                delta_c = 1e-8 * mu.powf(0.25);
                continue;
            }
            delta_w = if delta_w == 0.0 {
                if self.delta_w_last == 0.0 {
                    DELTA_W_FIRST
                } else {
                    (self.delta_w_last / 3.0).max(DELTA_W_MIN)
                }
            } else {
                delta_w * grow
            };
            if delta_w > DELTA_W_MAX {
                return false;
            }
        }
    }

    /// Fill the matrix with these shifts and factor it, without an inertia test
    /// ([`Newton::factor`]'s trials, and the start's least-squares multipliers). False
    /// where a pivot is zero or not finite.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn factor_as_is(
        &mut self,
        h: &Entries,
        norm: Option<&NormModel>,
        jac: &Entries,
        fixed: &[bool],
        diag: &Diagonals,
        delta_w: f64,
        delta_c: f64,
    ) -> bool {
        self.fill_base(h, norm, jac, fixed);
        self.factor_shifted(fixed, diag, delta_w, delta_c)
    }

    /// Factor the base with these shifts ([`Newton::fill_shifted`]).
    fn factor_shifted(
        &mut self,
        fixed: &[bool],
        diag: &Diagonals,
        delta_w: f64,
        delta_c: f64,
    ) -> bool {
        let full = self.fresh || self.fact.is_none();
        self.fill_shifted(fixed, diag, delta_w, delta_c);
        self.fresh = false;
        self.factorizations += 1;
        if !full {
            // the factors hold this iterate's off-diagonal values: the diagonal only
            let f = self.fact.as_mut().expect("factored before");
            let v = &self.mat.nzval;
            self.diag_vals.clear();
            self.diag_vals.extend(self.pos_diag.iter().map(|&k| v[k]));
            f.update_values(&self.pos_diag, &self.diag_vals);
            return f.refactor() && finite_pivots(f);
        }
        factor_cached(
            &mut self.fact,
            &self.mat,
            &self.all,
            || {
                QDLDLSettingsBuilder::default()
                    .regularize_enable(false)
                    .build()
                    .expect("valid QDLDL settings")
            },
            finite_pivots,
        )
    }

    /// K·x for the matrix last filled (its upper triangle).
    pub(crate) fn mul(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.dim];
        sym_mul(&self.mat, x, &mut y);
        y
    }

    /// The negative pivots of the last factorization (its inertia's second number),
    /// None where it failed or none was made.
    pub(crate) fn negative_pivots(&self) -> Option<usize> {
        self.fact
            .as_ref()
            .map(|f| f.d().iter().filter(|&&d| d < 0.0).count())
    }

    /// Solve with the last factors, with one step of iterative refinement on the
    /// matrix factored.
    pub(crate) fn solve(&mut self, rhs: &[f64]) -> Vec<f64> {
        let f = self.fact.as_mut().expect("factored before solving");
        let mut x = rhs.to_vec();
        f.solve(&mut x);
        let mut r = vec![0.0; self.dim];
        sym_mul(&self.mat, &x, &mut r);
        r.iter_mut().zip(rhs).for_each(|(ri, b)| *ri = b - *ri);
        f.solve(&mut r);
        x.iter_mut().zip(&r).for_each(|(xi, ri)| *xi += ri);
        x
    }
}

/// Every pivot finite (a usable step, the inertia aside).
fn finite_pivots(f: &Ldl) -> bool {
    f.d().iter().all(|d| d.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guess::default_guess;
    use crate::nlp::{ConstraintEval, Method, ScaledProblem, Settings};
    use crate::params::Params;
    use crate::transcription::Transcription;
    use nalgebra::{DMatrix, DVector};

    /// ∇f + Jᵀλ at `xs`.
    fn lagrangian_gradient(nlp: &mut ScaledProblem, xs: &[f64], lam: &[f64]) -> Vec<f64> {
        let mut g = nlp.gradient_uncounted(xs);
        let mut ev = ConstraintEval::default();
        nlp.constraints(xs, true, &mut ev);
        let j = &ev.jac;
        for ((&r, &c), &v) in j.rows.iter().zip(&j.cols).zip(&j.vals) {
            g[c] += lam[r] * v;
        }
        g
    }

    /// The Newton step (lifted J_f curvature, slack rows, fixed variables) equals the
    /// dense solve of `[W + Σ, Jᵀ; J, −D]` with W the Lagrangian's Hessian by central
    /// differences of its gradient: the system models the NLP's exact second order.
    #[test]
    fn the_step_solves_the_newton_system_of_the_finite_difference_hessian() {
        for alpha in [0.3, 0.0, 1.0] {
            let p = Params::builder()
                .speed(1.5)
                .k(7e4)
                .c(4.2e4)
                .alpha(alpha)
                .mesh(3, 5)
                .build()
                .unwrap();
            let tr = Transcription::new(&p);
            let st = Settings::default();
            let mut nlp = ScaledProblem::new(&tr, &st, Method::InteriorPoint);
            let xs = tr.scale(&default_guess(&tr));
            let (n, m, ne) = (xs.len(), nlp.n_rows(), nlp.n_eq);
            let lam: Vec<f64> = (0..m).map(|r| 0.3 + 0.01 * (r % 7) as f64).collect();
            let fixed = nlp.fixed.clone();
            let sigma_x: Vec<f64> = (0..n).map(|i| 0.5 + 0.1 * (i % 3) as f64).collect();
            let d_rows: Vec<f64> = (0..m).map(|r| if r < ne { 0.0 } else { 0.2 }).collect();
            let mut h = Entries::default();
            let mut norm = NormModel::default();
            nlp.hessian_uncounted(&xs, &lam, &mut h, &mut norm);
            let mut ev = ConstraintEval::default();
            nlp.constraints(&xs, true, &mut ev);
            let norm_ref = (alpha > 0.0).then_some(&norm);
            let mut nw = Newton::new(n, m, &h, norm_ref, &ev.jac);
            let diag = Diagonals {
                sigma_x: &sigma_x,
                d_rows: &d_rows,
            };
            assert!(nw.factor(&h, norm_ref, &ev.jac, &fixed, &diag, 0.1));
            let delta_w = if nw.delta_w_last > 0.0 {
                nw.delta_w_last
            } else {
                0.0
            };
            // right-hand side: a fixed variable's entry is 0
            let mut rhs = vec![0.0; nw.dim()];
            for i in 0..n {
                rhs[i] = if fixed[i] {
                    0.0
                } else {
                    ((i % 5) as f64 - 2.0) * 0.1
                };
            }
            for r in 0..m {
                rhs[nw.row_index(r)] = ((r % 3) as f64 - 1.0) * 0.01;
            }
            let sol = nw.solve(&rhs);
            // the dense system
            let eps = 1e-6;
            let free: Vec<usize> = (0..n).filter(|&i| !fixed[i]).collect();
            let nf = free.len();
            let mut k = DMatrix::<f64>::zeros(nf + m, nf + m);
            for (a, &i) in free.iter().enumerate() {
                let mut xp = xs.clone();
                let mut xm = xs.clone();
                xp[i] += eps;
                xm[i] -= eps;
                let gp = lagrangian_gradient(&mut nlp, &xp, &lam);
                let gm = lagrangian_gradient(&mut nlp, &xm, &lam);
                for (b, &j) in free.iter().enumerate() {
                    k[(b, a)] = (gp[j] - gm[j]) / (2.0 * eps);
                }
                k[(a, a)] += sigma_x[i] + delta_w;
            }
            let col_of: Vec<Option<usize>> = {
                let mut v = vec![None; n];
                for (a, &i) in free.iter().enumerate() {
                    v[i] = Some(a);
                }
                v
            };
            let j = &ev.jac;
            for ((&r, &c), &v) in j.rows.iter().zip(&j.cols).zip(&j.vals) {
                if let Some(a) = col_of[c] {
                    k[(nf + r, a)] += v;
                    k[(a, nf + r)] += v;
                }
            }
            for r in 0..m {
                k[(nf + r, nf + r)] = -d_rows[r];
            }
            let b = DVector::from_iterator(
                nf + m,
                free.iter()
                    .map(|&i| rhs[i])
                    .chain((0..m).map(|r| rhs[nw.row_index(r)])),
            );
            let dense = k.lu().solve(&b).expect("nonsingular");
            let scale = dense.amax();
            for (a, &i) in free.iter().enumerate() {
                let e = (sol[i] - dense[a]).abs();
                assert!(
                    e <= 1e-5 * scale,
                    "alpha {alpha}: dx[{i}] {} vs {}",
                    sol[i],
                    dense[a]
                );
            }
            for r in 0..m {
                let e = (sol[nw.row_index(r)] - dense[nf + r]).abs();
                assert!(e <= 1e-5 * scale, "alpha {alpha}: dλ[{r}]");
            }
            for (i, &f) in fixed.iter().enumerate() {
                if f {
                    assert_eq!(sol[i], 0.0, "fixed variable {i} moved");
                }
            }
        }
    }
}
