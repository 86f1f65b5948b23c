//! The convex subproblem of one SQP iteration:
//!
//! ```text
//! min  ½ dᵀ(H + δI)d + gᵀd + w·τ  [+ ν·Σ e]
//! s.t. c_E + A_E d = 0            [− e⁺ + e⁻]   (zero cone)
//!      c_I + A_I d ≤ 0            [− e]         (nonnegative cone)
//!      dlo ≤ d ≤ dhi                            (bounds ∩ safeguard box)
//!      τ ≥ ‖(r̂ + Ĵ d, √ε̂)‖                      (second-order cone: J_f)
//! ```
//! in scaled variables, laid out in Clarabel's standard form. With J_f modelled by its
//! exact quadratic instead of the cone, the step carries one more variable `s` (column
//! n) with the row `s + vᵀd = 0` (zero cone; see [`crate::transcription::NormModel`]).
//! The bracketed elastic variables are present only in the elastic variant, used when
//! the linearization is inconsistent (ℓ1 penalty ν).
//! The sparsity pattern is built once; each iteration refills values through
//! precomputed positions. The structure's [`QpSolver`] chain then solves it (see
//! [`crate::qp::default_chain`]).

use super::solver::{QpProblem, QpSetup, QpSolution, QpSolver, QpStatus, SolverChain};
use super::working_set::{ActiveSet, Layout};
use crate::linalg::{pattern, Entries};
use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;
use std::time::Instant;

/// Values of one subproblem, all scaled.
#[derive(Clone, Copy)]
pub struct QpData<'a> {
    /// Hessian entries (upper triangle), pattern fixed across calls.
    pub hess: &'a Entries,
    /// Diagonal regularization δ ≥ 0.
    pub reg: f64,
    /// Gradient of the smooth part of the objective (J_w).
    pub grad: &'a [f64],
    /// Constraint values (equalities first).
    pub c: &'a [f64],
    /// Constraint Jacobian entries, pattern fixed across calls.
    pub jac: &'a Entries,
    /// J_f cone data: residuals r̂, Jacobian entries Ĵ, √ε̂ and the weight w of τ.
    pub cone: Option<ConeData<'a>>,
    /// Lower step bounds (finite: bounds intersected with the safeguard box).
    pub dlo: &'a [f64],
    /// Upper step bounds.
    pub dhi: &'a [f64],
    /// Coefficients v of the lift row `s + vᵀd = 0` (with a lifted J_f model).
    pub lift_row: Option<&'a [f64]>,
}

/// The J_f part of a subproblem.
#[derive(Clone, Copy)]
pub struct ConeData<'a> {
    /// Scaled residuals r̂.
    pub r: &'a [f64],
    /// Their Jacobian entries (row = residual index).
    pub jac: &'a Entries,
    /// √ε in the same scale as r̂.
    pub sqrt_eps: f64,
    /// Objective weight of τ.
    pub weight: f64,
}

/// Result of one subproblem.
#[derive(Clone, Debug)]
pub struct QpResult {
    /// The solver's status.
    pub status: QpStatus,
    /// Step d (scaled).
    pub d: Vec<f64>,
    /// Multipliers of the constraint rows (scaled, NLP sign convention).
    pub lam: Vec<f64>,
    /// Net bound multiplier per variable (upper minus lower).
    pub z_bound: Vec<f64>,
    /// Model value of τ (the linearized J_f, scaled like r̂), 0 without cone.
    pub tau: f64,
    /// Sum of elastic variables (0 in the plain variant).
    pub elastic_sum: f64,
    /// Interior-point iterations.
    pub iterations: u32,
    /// The active set of this solution (plain variant without cone only), the guess
    /// for the next subproblem.
    pub active: Option<ActiveSet>,
    /// Solved on the guessed active set (no interior-point solve).
    pub on_active_set: bool,
    /// LDLᵀ factorizations of the active-set attempt (0 when none was made).
    pub kkt_factorizations: u32,
    /// Wall time of the active-set attempt (s), accepted or not.
    pub active_set_time: f64,
}

impl QpResult {
    /// Whether the step can be used.
    pub fn usable(&self) -> bool {
        self.status.is_solved() && self.d.iter().all(|v| v.is_finite())
    }
}

/// Where the blocks of rows of A sit: `[eq | fixed | lift]` zero cone,
/// `[ineq | bounds (2 per free variable) | elastic ≥ 0]` nonnegative, then the cone.
struct Rows {
    n_eq: usize,
    n_ineq: usize,
    n_el: usize,
    row_fixed0: usize,
    row_lift: usize,
    row_ineq0: usize,
    row_bound0: usize,
    row_el0: usize,
    row_cone0: usize,
}

/// A subproblem structure (plain or elastic) with its fixed sparsity pattern.
pub struct Subproblem {
    n: usize,
    n_eq: usize,
    n_rows: usize,
    fixed: Vec<usize>,
    free: Vec<usize>,
    elastic: bool,
    has_cone: bool,
    has_lift: bool,
    row_ineq0: usize,
    row_bound0: usize,
    n_cols: usize,
    p: CscMatrix<f64>,
    p_hess: Vec<usize>,
    p_diag: Vec<usize>,
    a: CscMatrix<f64>,
    a_jac: Vec<usize>,
    a_cone_jac: Vec<usize>,
    a_lift: Vec<usize>,
    /// Where the rows sit, for the active-set solve (plain variant without cone).
    layout: Option<Layout>,
    /// The solvers, tried in order until one solves.
    solvers: Vec<Box<dyn QpSolver>>,
}

/// P: the Hessian pattern plus a diagonal entry for every step variable; the
/// positions of the Hessian entries and of the diagonal.
fn p_pattern(n: usize, n_cols: usize, hess: &Entries) -> (CscMatrix<f64>, Vec<usize>, Vec<usize>) {
    let mut ppairs: Vec<(usize, usize)> = hess
        .rows
        .iter()
        .zip(&hess.cols)
        .map(|(&r, &c)| (r, c))
        .collect();
    let nh = ppairs.len();
    ppairs.extend((0..n).map(|i| (i, i)));
    let (p, ppos) = pattern(n_cols, n_cols, &ppairs);
    (p, ppos[..nh].to_vec(), ppos[nh..].to_vec())
}

/// The (row, col) pairs of A in the order [`set_constants`] reads them: the Jacobian,
/// fixed rows, bounds, elastic columns, the lift row, the cone.
fn a_pairs(
    rw: &Rows,
    fixed: &[usize],
    free: &[usize],
    jac: &Entries,
    e_col0: usize,
    lift: Option<(usize, &[usize])>,
    cone: Option<(usize, &Entries)>,
) -> Vec<(usize, usize)> {
    let mut apairs: Vec<(usize, usize)> = jac
        .rows
        .iter()
        .zip(&jac.cols)
        .map(|(&r, &c)| (r, c))
        .collect();
    // remap constraint rows: eq rows keep index, ineq rows shift past the fixed rows
    // and the lift row
    for pr in apairs.iter_mut() {
        if pr.0 >= rw.n_eq {
            pr.0 += rw.row_ineq0 - rw.n_eq;
        }
    }
    for (k, &i) in fixed.iter().enumerate() {
        apairs.push((rw.row_fixed0 + k, i));
    }
    for (k, &i) in free.iter().enumerate() {
        apairs.push((rw.row_bound0 + 2 * k, i));
        apairs.push((rw.row_bound0 + 2 * k + 1, i));
    }
    if rw.n_el > 0 {
        for r in 0..rw.n_eq {
            apairs.push((r, e_col0 + 2 * r));
            apairs.push((r, e_col0 + 2 * r + 1));
        }
        for r in 0..rw.n_ineq {
            apairs.push((rw.row_ineq0 + r, e_col0 + 2 * rw.n_eq + r));
        }
        for k in 0..rw.n_el {
            apairs.push((rw.row_el0 + k, e_col0 + k));
        }
    }
    if let Some((s_col, cols)) = lift {
        apairs.push((rw.row_lift, s_col));
        apairs.extend(cols.iter().map(|&c| (rw.row_lift, c)));
    }
    if let Some((tau_col, cj)) = cone {
        apairs.push((rw.row_cone0, tau_col));
        for (&r, &c) in cj.rows.iter().zip(&cj.cols) {
            apairs.push((rw.row_cone0 + 1 + r, c));
        }
    }
    apairs
}

/// Write A's constant entries (fixed rows, bounds, elastic, lift and τ coefficients)
/// at the positions `apos` of [`a_pairs`]; returns the positions of the lift row's
/// and the cone Jacobian's entries.
#[allow(clippy::too_many_arguments)]
fn set_constants(
    a: &mut CscMatrix<f64>,
    apos: &[usize],
    n_jac: usize,
    rw: &Rows,
    n_fixed: usize,
    n_free: usize,
    n_lift: Option<usize>,
    n_cone_jac: Option<usize>,
) -> (Vec<usize>, Vec<usize>) {
    let mut k = n_jac;
    for _ in 0..n_fixed {
        a.nzval[apos[k]] = 1.0;
        k += 1;
    }
    for _ in 0..n_free {
        a.nzval[apos[k]] = 1.0;
        a.nzval[apos[k + 1]] = -1.0;
        k += 2;
    }
    if rw.n_el > 0 {
        for _ in 0..rw.n_eq {
            a.nzval[apos[k]] = -1.0;
            a.nzval[apos[k + 1]] = 1.0;
            k += 2;
        }
        for _ in 0..rw.n_ineq {
            a.nzval[apos[k]] = -1.0;
            k += 1;
        }
        for _ in 0..rw.n_el {
            a.nzval[apos[k]] = -1.0;
            k += 1;
        }
    }
    let mut a_lift = Vec::new();
    if let Some(n_lift) = n_lift {
        a.nzval[apos[k]] = 1.0;
        k += 1;
        a_lift = apos[k..k + n_lift].to_vec();
        k += n_lift;
    }
    let mut a_cone_jac = Vec::new();
    if let Some(n_cone_jac) = n_cone_jac {
        a.nzval[apos[k]] = -1.0;
        k += 1;
        a_cone_jac = apos[k..k + n_cone_jac].to_vec();
    }
    (a_lift, a_cone_jac)
}

impl Subproblem {
    /// Build the structure from the patterns of the first evaluation.
    /// `fixed[i]`: variable i is fixed (its step is 0). `lift_cols`: the columns of
    /// the lift row, with a lifted J_f model (then `hess` may use column n). `chain`
    /// builds the solvers (see [`crate::qp::default_chain`]).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        n: usize,
        n_eq: usize,
        n_rows: usize,
        is_fixed: &[bool],
        hess: &Entries,
        jac: &Entries,
        cone_jac: Option<(&Entries, usize)>,
        lift_cols: Option<&[usize]>,
        elastic: bool,
        qp_tol: f64,
        qp_max_iter: u32,
        active_set_rounds: usize,
        chain: SolverChain,
    ) -> Subproblem {
        let fixed: Vec<usize> = (0..n).filter(|&i| is_fixed[i]).collect();
        let free: Vec<usize> = (0..n).filter(|&i| !is_fixed[i]).collect();
        let has_cone = cone_jac.is_some();
        let has_lift = lift_cols.is_some();
        assert!(
            !(has_cone && has_lift),
            "J_f is either a cone or a lifted quadratic"
        );
        let n_r = cone_jac.map(|c| c.1).unwrap_or(0);
        let n_ineq = n_rows - n_eq;
        let e_col0 = n + has_cone as usize + has_lift as usize;
        let n_el = if elastic { 2 * n_eq + n_ineq } else { 0 };
        let n_cols = e_col0 + n_el;
        let (p, p_hess, p_diag) = p_pattern(n, n_cols, hess);

        let row_lift = n_eq + fixed.len();
        let row_ineq0 = row_lift + has_lift as usize;
        let row_bound0 = row_ineq0 + n_ineq;
        let row_el0 = row_bound0 + 2 * free.len();
        let rw = Rows {
            n_eq,
            n_ineq,
            n_el,
            row_fixed0: n_eq,
            row_lift,
            row_ineq0,
            row_bound0,
            row_el0,
            row_cone0: row_el0 + n_el,
        };
        let cone = cone_jac.map(|(cj, _)| (n, cj));
        let apairs = a_pairs(
            &rw,
            &fixed,
            &free,
            jac,
            e_col0,
            lift_cols.map(|c| (n, c)),
            cone,
        );
        let m = rw.row_cone0 + if has_cone { n_r + 2 } else { 0 };
        let (mut a, apos) = pattern(m, n_cols, &apairs);
        let n_jac = jac.rows.len();
        let a_jac = apos[..n_jac].to_vec();
        let (a_lift, a_cone_jac) = set_constants(
            &mut a,
            &apos,
            n_jac,
            &rw,
            fixed.len(),
            free.len(),
            lift_cols.map(|c| c.len()),
            cone_jac.map(|(cj, _)| cj.rows.len()),
        );
        let mut cones = vec![
            SupportedConeT::ZeroConeT(n_eq + fixed.len() + has_lift as usize),
            SupportedConeT::NonnegativeConeT(n_ineq + 2 * free.len() + n_el),
        ];
        if has_cone {
            cones.push(SupportedConeT::SecondOrderConeT(n_r + 2));
        }
        let layout = (!elastic && !has_cone).then(|| Layout {
            n_x: n_cols,
            n,
            row_ineq0,
            row_bound0,
            free: free.clone(),
        });
        let solvers = chain(&QpSetup {
            cones: &cones,
            layout: layout.as_ref(),
            tol: qp_tol,
            max_iter: qp_max_iter,
            active_set_rounds,
        });
        Subproblem {
            n,
            n_eq,
            n_rows,
            fixed,
            free,
            elastic,
            has_cone,
            has_lift,
            row_ineq0,
            row_bound0,
            n_cols,
            p,
            p_hess,
            p_diag,
            a,
            a_jac,
            a_cone_jac,
            a_lift,
            layout,
            solvers,
        }
    }

    /// The step, row multipliers and net bound multipliers of a solution (x, z) in
    /// Clarabel's layout.
    fn split(&self, x: &[f64], z: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (n, n_eq) = (self.n, self.n_eq);
        let n_ineq = self.n_rows - n_eq;
        let mut lam = vec![0.0; self.n_rows];
        lam[..n_eq].copy_from_slice(&z[..n_eq]);
        let (row_ineq0, row_bound0) = (self.row_ineq0, self.row_bound0);
        lam[n_eq..].copy_from_slice(&z[row_ineq0..row_ineq0 + n_ineq]);
        let mut z_bound = vec![0.0; n];
        for (k, &i) in self.free.iter().enumerate() {
            z_bound[i] = z[row_bound0 + 2 * k] - z[row_bound0 + 2 * k + 1];
        }
        for (k, &i) in self.fixed.iter().enumerate() {
            z_bound[i] = z[n_eq + k];
        }
        (x[..n].to_vec(), lam, z_bound)
    }

    /// Refill P and A with the values of `q` and return the vectors q and b of the
    /// standard form. `penalty`: ℓ1 weight ν of the elastic variables.
    fn refill(&mut self, q: &QpData, penalty: f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.n;
        let n_eq = self.n_eq;
        let n_ineq = self.n_rows - n_eq;
        // P
        self.p.nzval.iter_mut().for_each(|v| *v = 0.0);
        for (k, &pos) in self.p_hess.iter().enumerate() {
            self.p.nzval[pos] += q.hess.vals[k];
        }
        for &pos in &self.p_diag {
            self.p.nzval[pos] += q.reg;
        }
        // q vector
        let mut qv = vec![0.0; self.n_cols];
        qv[..n].copy_from_slice(q.grad);
        let e_col0 = n + self.has_cone as usize + self.has_lift as usize;
        if self.has_cone {
            qv[n] = q.cone.as_ref().map(|c| c.weight).unwrap_or(0.0);
        }
        if self.elastic {
            qv[e_col0..].iter_mut().for_each(|v| *v = penalty);
        }
        // A values (the constant entries were set at construction)
        for &pos in &self.a_jac {
            self.a.nzval[pos] = 0.0;
        }
        for (k, &pos) in self.a_jac.iter().enumerate() {
            self.a.nzval[pos] += q.jac.vals[k];
        }
        if let Some(v) = q.lift_row {
            for (&pos, &val) in self.a_lift.iter().zip(v) {
                self.a.nzval[pos] = val;
            }
        }
        if let Some(cd) = &q.cone {
            for &pos in &self.a_cone_jac {
                self.a.nzval[pos] = 0.0;
            }
            for (k, &pos) in self.a_cone_jac.iter().enumerate() {
                self.a.nzval[pos] -= cd.jac.vals[k];
            }
        }
        // b
        let mut b = Vec::with_capacity(self.a.m);
        b.extend(q.c[..n_eq].iter().map(|v| -v));
        b.extend(self.fixed.iter().map(|_| 0.0));
        if self.has_lift {
            b.push(0.0);
        }
        b.extend(q.c[n_eq..].iter().map(|v| -v));
        for &i in &self.free {
            b.push(q.dhi[i]);
            b.push(-q.dlo[i]);
        }
        if self.elastic {
            b.extend(std::iter::repeat_n(0.0, 2 * n_eq + n_ineq));
        }
        if let Some(cd) = &q.cone {
            b.push(0.0);
            b.extend_from_slice(cd.r);
            b.push(cd.sqrt_eps);
        }
        debug_assert_eq!(b.len(), self.a.m);
        (qv, b)
    }

    /// Start the solvers' multipliers from the NLP's row multipliers `lam` and net
    /// bound multipliers `zb` (the inverse of [`Subproblem::split`]; the step box's
    /// rows take a bound's multiplier, the other rows zero), where they have solved
    /// nothing yet.
    pub fn seed_multipliers(&mut self, lam: &[f64], zb: &[f64]) {
        let z = self.seed_layout(lam, zb);
        for solver in self.solvers.iter_mut() {
            solver.seed(&z);
        }
    }

    /// `lam` and `zb` in the standard form's row layout (see
    /// [`Subproblem::seed_multipliers`]).
    fn seed_layout(&self, lam: &[f64], zb: &[f64]) -> Vec<f64> {
        let n_eq = self.n_eq;
        let n_ineq = self.n_rows - n_eq;
        let mut z = vec![0.0; self.a.m];
        z[..n_eq].copy_from_slice(&lam[..n_eq]);
        for (k, &i) in self.fixed.iter().enumerate() {
            z[n_eq + k] = zb[i];
        }
        z[self.row_ineq0..self.row_ineq0 + n_ineq].copy_from_slice(&lam[n_eq..]);
        for (k, &i) in self.free.iter().enumerate() {
            z[self.row_bound0 + 2 * k] = zb[i].max(0.0);
            z[self.row_bound0 + 2 * k + 1] = (-zb[i]).max(0.0);
        }
        z
    }

    /// Refill values and solve. `penalty`: ℓ1 weight ν of the elastic variables;
    /// `guess`: an active set to try first (plain variant without cone).
    pub fn solve(&mut self, q: &QpData, penalty: f64, guess: Option<&ActiveSet>) -> QpResult {
        let start = Instant::now();
        let (qv, b) = self.refill(q, penalty);
        let prob = QpProblem {
            p: &self.p,
            q: &qv,
            a: &self.a,
            b: &b,
        };
        let mut kkt_factorizations = 0;
        let mut active_set_time = 0.0;
        let mut on_active_set = false;
        let mut last: Option<QpSolution> = None;
        for solver in self.solvers.iter_mut() {
            let sol = solver.solve(&prob, guess);
            kkt_factorizations += sol.kkt_factorizations;
            if solver.is_active_set() && guess.is_some() {
                active_set_time = start.elapsed().as_secs_f64();
            }
            let done = sol.status.is_solved();
            on_active_set = done && solver.is_active_set();
            last = Some(sol);
            if done {
                break;
            }
        }
        let sol = last.expect("a subproblem has at least one solver");
        let (d, lam, z_bound) = self.split(&sol.x, &sol.z);
        let e_col0 = self.n + self.has_cone as usize + self.has_lift as usize;
        let elastic_sum = if self.elastic {
            sol.x[e_col0..].iter().sum()
        } else {
            0.0
        };
        let active = match sol.active {
            Some(a) => Some(a),
            None if sol.s.is_empty() => None,
            None => self
                .layout
                .as_ref()
                .map(|lay| lay.active_from(&sol.z, &sol.s)),
        };
        QpResult {
            status: sol.status,
            d,
            lam,
            z_bound,
            tau: if self.has_cone { sol.x[self.n] } else { 0.0 },
            elastic_sum,
            iterations: sol.iterations,
            active,
            on_active_set,
            kkt_factorizations,
            active_set_time,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qp::chain::default_chain;

    /// A banded convex QP shaped like the SQP's: 60 variables (two fixed), 20
    /// equality and 30 inequality rows, a box; rows of the data are random.
    struct Case {
        n: usize,
        n_eq: usize,
        n_rows: usize,
        fixed: Vec<bool>,
        hess: Entries,
        jac: Entries,
        grad: Vec<f64>,
        c: Vec<f64>,
        dlo: Vec<f64>,
        dhi: Vec<f64>,
    }

    fn case(seed: u64) -> Case {
        let mut r = crate::testing::uniform(seed);
        let (n, n_eq, n_ineq) = (60, 20, 30);
        let mut hess = Entries::default();
        for i in 0..n {
            // upper triangle of a diagonally dominant band (PD), some directions flat
            let d = if i % 7 == 0 { 1e-6 } else { 2.0 + r() };
            hess.rows.push(i);
            hess.cols.push(i);
            hess.vals.push(d);
            if i + 1 < n && i % 7 != 0 && (i + 1) % 7 != 0 {
                hess.rows.push(i);
                hess.cols.push(i + 1);
                hess.vals.push(0.5 * r());
            }
        }
        let mut jac = Entries::default();
        for row in 0..n_eq + n_ineq {
            for k in 0..4 {
                let col = (3 * row + 11 * k) % n;
                jac.rows.push(row);
                jac.cols.push(col);
                jac.vals.push(r() + if k == 0 { 2.0 } else { 0.0 });
            }
        }
        let grad = (0..n).map(|_| 3.0 * r()).collect();
        let mut fixed = vec![false; n];
        fixed[5] = true;
        fixed[40] = true;
        // feasible by construction: c = −J d0 (equalities), −J d0 − slack (inequalities)
        // at a point d0 inside the box
        let d0: Vec<f64> = (0..n)
            .map(|i| {
                if fixed[i] {
                    0.0
                } else {
                    0.4 * (r() + 1.0) * 0.5
                }
            })
            .collect();
        let mut c = vec![0.0; n_eq + n_ineq];
        for ((&row, &col), &v) in jac.rows.iter().zip(&jac.cols).zip(&jac.vals) {
            c[row] -= v * d0[col];
        }
        for ci in c[n_eq..].iter_mut() {
            *ci -= 0.2 * (r() + 1.0);
        }
        let dlo = (0..n)
            .map(|i| if i % 5 == 0 { 0.0 } else { -1.0 })
            .collect();
        let dhi = vec![1.0; n];
        Case {
            n,
            n_eq,
            n_rows: n_eq + n_ineq,
            fixed,
            hess,
            jac,
            grad,
            c,
            dlo,
            dhi,
        }
    }

    fn solve(cs: &Case, rounds: usize, guess: Option<&ActiveSet>) -> QpResult {
        solve_with(cs, rounds, guess, default_chain)
    }

    fn solve_with(
        cs: &Case,
        rounds: usize,
        guess: Option<&ActiveSet>,
        chain: SolverChain,
    ) -> QpResult {
        solve_case(cs, None, rounds, guess, chain)
    }

    /// The subproblem structure of `cs` (with J_f's cone where given).
    fn build_case(
        cs: &Case,
        cone: Option<&ConeData>,
        rounds: usize,
        chain: SolverChain,
    ) -> Subproblem {
        Subproblem::new(
            cs.n,
            cs.n_eq,
            cs.n_rows,
            &cs.fixed,
            &cs.hess,
            &cs.jac,
            cone.map(|c| (c.jac, c.r.len())),
            None,
            false,
            1e-10,
            200,
            rounds,
            chain,
        )
    }

    /// The data of `cs` (with J_f's cone where given).
    fn case_data<'a>(cs: &'a Case, cone: Option<ConeData<'a>>) -> QpData<'a> {
        QpData {
            hess: &cs.hess,
            reg: 1e-8,
            grad: &cs.grad,
            c: &cs.c,
            jac: &cs.jac,
            cone,
            dlo: &cs.dlo,
            dhi: &cs.dhi,
            lift_row: None,
        }
    }

    /// Build the subproblem structure of `cs` (with J_f's cone where given) and solve
    /// it once.
    fn solve_case(
        cs: &Case,
        cone: Option<ConeData>,
        rounds: usize,
        guess: Option<&ActiveSet>,
        chain: SolverChain,
    ) -> QpResult {
        let mut sub = build_case(cs, cone.as_ref(), rounds, chain);
        sub.solve(&case_data(cs, cone), 0.0, guess)
    }

    /// Seeding lays a solution's multipliers out as the standard form's rows, so that
    /// splitting them gives them back; a structure seeded with them solves the same
    /// subproblem to the same step.
    #[test]
    fn seeded_multipliers_are_split_back_and_solve_the_same_step() {
        for seed in [3, 11] {
            let cs = case(seed);
            let first = solve(&cs, 0, None);
            assert!(first.status.is_solved());
            let mut seeded = build_case(&cs, None, 0, default_chain);
            let z = seeded.seed_layout(&first.lam, &first.z_bound);
            let (_, lam, zb) = seeded.split(&vec![0.0; seeded.n_cols], &z);
            assert_eq!(lam, first.lam);
            assert_eq!(zb, first.z_bound);
            seeded.seed_multipliers(&first.lam, &first.z_bound);
            let again = seeded.solve(&case_data(&cs, None), 0.0, None);
            assert!(again.status.is_solved());
            let dd = again
                .d
                .iter()
                .zip(&first.d)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(dd < 1e-6, "seed {seed}: steps differ by {dd}");
        }
    }

    /// J_f's cone data for `cs`: twelve residuals r̂ over a band of the columns, their
    /// Jacobian Ĵ.
    fn cone_data(cs: &Case, seed: u64) -> (Vec<f64>, Entries) {
        let mut rng = crate::testing::uniform(seed + 100);
        let n_r = 12;
        let mut cj = Entries::default();
        for row in 0..n_r {
            for k in 0..5 {
                cj.rows.push(row);
                cj.cols.push((4 * row + k) % cs.n);
                cj.vals.push(rng());
            }
        }
        ((0..n_r).map(|_| 2.0 * rng()).collect(), cj)
    }

    /// ‖(r̂ + Ĵd, √ε̂)‖ with √ε̂ = 0.5.
    fn cone_norm(cs: &Case, seed: u64, d: &[f64]) -> f64 {
        let (mut r, cj) = cone_data(cs, seed);
        for ((&i, &j), &v) in cj.rows.iter().zip(&cj.cols).zip(&cj.vals) {
            r[i] += v * d[j];
        }
        (r.iter().map(|v| v * v).sum::<f64>() + 0.25).sqrt()
    }

    /// The case with J_f's cone: τ ≥ ‖(r̂ + Ĵd, √ε̂)‖ at weight 1 ([`cone_data`]).
    /// Returns (result, the model's objective ½dᵀ(H + δI)d + gᵀd + τ).
    fn solve_cone(cs: &Case, seed: u64, chain: SolverChain) -> (QpResult, f64) {
        let (r, cj) = cone_data(cs, seed);
        let cone = ConeData {
            r: &r,
            jac: &cj,
            sqrt_eps: 0.5,
            weight: 1.0,
        };
        let res = solve_case(cs, Some(cone), 0, None, chain);
        let d = &res.d;
        let mut f = res.tau;
        for ((&i, &j), &v) in cs.hess.rows.iter().zip(&cs.hess.cols).zip(&cs.hess.vals) {
            f += if i == j { 0.5 } else { 1.0 } * v * d[i] * d[j];
        }
        f += (0..cs.n)
            .map(|i| 0.5e-8 * d[i] * d[i] + cs.grad[i] * d[i])
            .sum::<f64>();
        (res, f)
    }

    /// With J_f's second-order cone, the interior point solves every case itself and
    /// reaches Clarabel's solution: the objective, τ, the step and the multipliers;
    /// τ is the norm it bounds.
    #[test]
    fn interior_point_solves_the_cone_subproblem() {
        for seed in 1..=8 {
            let cs = case(seed);
            let (ip, f_ip) = solve_cone(&cs, seed, interior_point_only);
            let (cl, f_cl) = solve_cone(&cs, seed, clarabel_only);
            assert_eq!(ip.status, QpStatus::Solved, "seed {seed}");
            assert!(cl.usable(), "seed {seed}: {:?}", cl.status);
            assert!(
                ip.iterations < 40,
                "seed {seed}: {} iterations",
                ip.iterations
            );
            assert!(
                (f_ip - f_cl).abs() <= 1e-9 * f_cl.abs().max(1.0),
                "seed {seed}: objective {f_ip} vs {f_cl}"
            );
            assert!((ip.tau - cl.tau).abs() < IP_STEP_TOL, "seed {seed}: tau");
            // τ is the norm of the cone's argument (the weight keeps it on the cone)
            let norm = cone_norm(&cs, seed, &ip.d);
            assert!(
                (ip.tau - norm).abs() < 1e-7,
                "seed {seed}: τ {} vs {norm}",
                ip.tau
            );
            // Objective values agree to 2e-11 and τ to 2.2e-7 here; along the case's
            // flat directions (curvature 1e-6) the steps differ by up to 3.5e-6 and
            // the multipliers by 4e-6, both solvers within their tolerance.
            assert_same_solution(seed, &ip, &cl, 1e-5);
        }
    }

    fn clarabel_only(setup: &QpSetup) -> Vec<Box<dyn QpSolver>> {
        vec![Box::new(crate::qp::ClarabelQp::new(setup))]
    }

    fn interior_point_only(setup: &QpSetup) -> Vec<Box<dyn QpSolver>> {
        vec![Box::new(
            crate::qp::interior_point::InteriorPointQp::new(setup).expect("cones it solves"),
        )]
    }

    /// How far the bound-eliminating interior point's step and multipliers may be
    /// from Clarabel's on these cases. Both stop on the same criteria (relative
    /// residuals and duality gap below 1e-10); Clarabel's last step overshoots
    /// them, so along the cases' flat directions (curvature 1e-6) it lands closer
    /// to the exact solution: measured against solves at 1e-13, the interior
    /// point's steps are within 4.3e-7 and Clarabel's within 5.3e-9.
    const IP_STEP_TOL: f64 = 1e-6;
    const IP_MULTIPLIER_TOL: f64 = 1e-4;

    /// Two solutions agree: steps within `step_tol`, row and bound multipliers within
    /// [`IP_MULTIPLIER_TOL`].
    fn assert_same_solution(seed: u64, ip: &QpResult, cl: &QpResult, step_tol: f64) {
        assert!(max_diff(&ip.d, &cl.d) < step_tol, "seed {seed}: step");
        assert!(
            max_diff(&ip.lam, &cl.lam) < IP_MULTIPLIER_TOL,
            "seed {seed}: rows"
        );
        assert!(
            max_diff(&ip.z_bound, &cl.z_bound) < IP_MULTIPLIER_TOL,
            "seed {seed}: bounds"
        );
    }

    /// The residuals and duality gap of a solution of `cs`: stationarity of the
    /// step, the worst violated row or bound, and the complementarity.
    fn kkt_error(cs: &Case, r: &QpResult) -> f64 {
        let n = cs.n;
        let mut g = cs.grad.clone();
        for ((&i, &j), &v) in cs.hess.rows.iter().zip(&cs.hess.cols).zip(&cs.hess.vals) {
            g[i] += v * r.d[j];
            if i != j {
                g[j] += v * r.d[i];
            }
        }
        for i in 0..n {
            g[i] += 1e-8 * r.d[i] + r.z_bound[i];
        }
        let mut row = cs.c.clone();
        for ((&i, &j), &v) in cs.jac.rows.iter().zip(&cs.jac.cols).zip(&cs.jac.vals) {
            row[i] += v * r.d[j];
            g[j] += v * r.lam[i];
        }
        let stat = (0..n)
            .filter(|&i| !cs.fixed[i])
            .fold(0.0f64, |m, i| m.max(g[i].abs()));
        let mut err = stat;
        for (k, &v) in row.iter().enumerate() {
            let viol = if k < cs.n_eq { v.abs() } else { v.max(0.0) };
            err = err.max(viol);
            if k >= cs.n_eq {
                err = err.max((r.lam[k] * v).abs()).max((-r.lam[k]).max(0.0));
            }
        }
        for i in 0..n {
            err = err.max((cs.dlo[i] - r.d[i]).max(r.d[i] - cs.dhi[i]).max(0.0));
        }
        err
    }

    /// The bound-eliminating interior point solves every case itself (the plain
    /// cases and their moved neighbours) to the subproblem's KKT conditions, at
    /// Clarabel's objective value, step and multipliers.
    #[test]
    fn interior_point_meets_clarabels_tolerance() {
        for seed in 1..=8 {
            let mut moved = case(seed);
            moved
                .grad
                .iter_mut()
                .enumerate()
                .for_each(|(i, g)| *g += 0.3 * ((i % 3) as f64 - 1.0));
            for cs in [case(seed), moved] {
                let ip = solve_with(&cs, 0, None, interior_point_only);
                let cl = solve_with(&cs, 0, None, clarabel_only);
                assert_eq!(ip.status, QpStatus::Solved, "seed {seed}");
                assert!(cl.usable(), "seed {seed}: {:?}", cl.status);
                assert!(
                    ip.iterations < 40,
                    "seed {seed}: {} iterations",
                    ip.iterations
                );
                let (e_ip, e_cl) = (kkt_error(&cs, &ip), kkt_error(&cs, &cl));
                assert!(
                    e_ip < 1e-7 && e_cl < 1e-7,
                    "seed {seed}: KKT {e_ip:e} / {e_cl:e}"
                );
                assert_same_solution(seed, &ip, &cl, IP_STEP_TOL);
            }
        }
    }

    /// An infeasible subproblem is not reported solved: the interior point gives it
    /// up, and the chain's Clarabel says why.
    #[test]
    fn interior_point_gives_up_an_infeasible_subproblem() {
        let mut cs = case(3);
        // a bound the box cannot meet: row 0 asks for J d = 1e3
        cs.c[0] = -1e3;
        let ip = solve_with(&cs, 0, None, interior_point_only);
        assert!(!ip.status.is_solved(), "{:?}", ip.status);
        let chain = solve_with(&cs, 0, None, default_chain);
        assert_eq!(chain.status, QpStatus::Infeasible);
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
    }

    /// Whatever the guess, the result is Clarabel's solution (the reference here:
    /// the bound-eliminating interior point is compared with it below): from Clarabel's own
    /// active set in one LDLᵀ solve, from a perturbed problem's active set after a
    /// few rounds, and from an empty guess either found or left to Clarabel.
    #[test]
    fn active_set_solve_reproduces_the_interior_point_solution() {
        for seed in 1..=5 {
            let cs = case(seed);
            let ip = solve_with(&cs, 0, None, clarabel_only);
            assert!(
                ip.usable() && !ip.on_active_set,
                "seed {seed}: {:?}",
                ip.status
            );
            let act = ip
                .active
                .clone()
                .expect("plain variant reports its active set");
            assert!(
                act.size() > 5,
                "seed {seed}: too few active constraints to test"
            );
            let fast = solve(&cs, 8, Some(&act));
            assert!(fast.on_active_set && fast.iterations == 0, "seed {seed}");
            assert_eq!(fast.kkt_factorizations, 1, "seed {seed}");
            assert!(max_diff(&fast.d, &ip.d) < 1e-7, "seed {seed}: step");
            assert!(
                max_diff(&fast.lam, &ip.lam) < 1e-6,
                "seed {seed}: row multipliers"
            );
            assert!(
                max_diff(&fast.z_bound, &ip.z_bound) < 1e-6,
                "seed {seed}: bounds"
            );
            assert_eq!(fast.active.as_ref(), Some(&act), "seed {seed}");

            // the active set of a neighbouring problem, and no guess at all
            let mut moved = case(seed);
            moved
                .grad
                .iter_mut()
                .enumerate()
                .for_each(|(i, g)| *g += 0.3 * ((i % 3) as f64 - 1.0));
            let ip_moved = solve_with(&moved, 0, None, clarabel_only);
            let empty = ActiveSet {
                rows: vec![false; act.rows.len()],
                bounds: vec![0; act.bounds.len()],
            };
            for guess in [&act, &empty] {
                let r = solve(&moved, 8, Some(guess));
                assert!(r.usable(), "seed {seed}");
                // Where no working set passed, the chain's interior point solved
                // it: Clarabel's tolerance, not the exact solution (see
                // `interior_point_meets_clarabels_tolerance`).
                let (tol_d, tol_lam) = if r.on_active_set {
                    (1e-7, 1e-6)
                } else {
                    (IP_STEP_TOL, IP_MULTIPLIER_TOL)
                };
                assert!(max_diff(&r.d, &ip_moved.d) < tol_d, "seed {seed}: step");
                assert!(
                    max_diff(&r.lam, &ip_moved.lam) < tol_lam,
                    "seed {seed}: rows"
                );
            }
        }
    }
}
