//! A positive-semidefinite quadratic model for the subproblem.
//!
//! First choice: the exact Lagrangian Hessian (J_f's norm curvature included, exactly,
//! through the lifted variable of [`crate::transcription::NormModel`], so the subproblem
//! models J_f by its quadratic, without the cone) made convex by the augmented-Lagrangian
//! term `ρ·Σ_r w_r ∇c̃_r ∇c̃_rᵀ` over the equality rows and the inequality rows active
//! in the last subproblem (`w_r ∈ {0, 1}`). On the equality-feasible set of the subproblem
//! this term only adds a constant, so the step is the exact-Hessian SQP step whenever
//! the reduced Hessian is positive definite (Finsler's lemma: some ρ then makes the
//! sum PSD). ρ is found by LDLᵀ inertia tests (QDLDL, as inside Clarabel), starting
//! from the last successful value. Fallback when no ρ ≤ `RHO_MAX` works: the exact
//! Hessian convexified element by element (negative eigenvalues clipped), with T_DS
//! decoupled, and J_f kept as the second-order cone of its linearization. At alpha = 0
//! the SQP corrects that fallback along its last step by a PSD rank-one secant
//! downdate ([`secant_downdate`]), in the lifted variable's place.
//!
//! The model's dimension is `n + 1` when J_f is present (the lifted variable, index
//! `n`); its entries are zero in the fallback, whose subproblem has no such variable.
//!
//! The measurements behind ρ, δ, the fallback and the secant correction:
//! `docs/solver.md`, section Convexification.

use crate::linalg::{factor_cached, Entries, Ldl};
use clarabel::algebra::CscMatrix;
use clarabel::qdldl::QDLDLSettingsBuilder;

/// Largest augmented-Lagrangian weight tried before falling back to clipping.
pub const RHO_MAX: f64 = 1e6;

/// Grid values of ρ tested in order above ρ0 before one test at `RHO_MAX` decides
/// whether any passes (see [`Convexifier::build`]).
const ASCENT_STEPS: usize = 2;

/// Smallest curvature, relative to the model's own, that [`secant_downdate`] leaves
/// along the step.
pub const SECANT_FLOOR: f64 = 1e-2;

/// A rank-one secant correction of a PSD model P along a step Δx.
///
/// `pd` = PΔx, `a` = ΔxᵀPΔx, `b` = the Lagrangian's curvature along the step,
/// Δxᵀ(∇L(x + Δx) − ∇L(x)). Where the model over-estimates it (the clipped fallback at
/// alpha = 0 does by 10²–10³ while the iterates drift), the corrected model is
/// P − β·uuᵀ with u = PΔx/√a and β = 1 − max(b, ε·a)/a, ε = [`SECANT_FLOOR`]: its
/// curvature along Δx is max(b, ε·a), and it stays PSD (β < 1, uᵀP⁺u = 1). It enters a
/// subproblem through one lifted variable s with the row s = uᵀd and the block
/// `[P, −β·u; −β·uᵀ, β]` in (d, s), which is PSD and on that row equals P − β·uuᵀ.
/// Returns (β, u), or `None` where the model is not off by more than 2×.
pub fn secant_downdate(pd: &[f64], a: f64, b: f64) -> Option<(f64, Vec<f64>)> {
    let target = b.max(SECANT_FLOOR * a);
    if !(a > 0.0 && a.is_finite() && b.is_finite() && target < 0.5 * a) {
        return None;
    }
    let sa = a.sqrt();
    Some((1.0 - target / a, pd.iter().map(|v| v / sa).collect()))
}

/// Which model the last call produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Model {
    /// Exact Hessian plus ρ·(active constraint outer products).
    Augmented(f64),
    /// Element-wise eigenvalue clipping.
    Clipped,
}

mod structure;

use std::sync::Arc;
use structure::Structure;

/// Builds the model in a fixed pattern: the sum of the Hessian entries, the
/// constraint outer products and one diagonal entry per variable, handed on
/// compressed (one entry per position of the model's upper triangle).
pub struct Convexifier {
    /// The pattern and the positions of the terms (shared by the solves on it).
    st: Arc<Structure>,
    /// The last model's Hessian values (the clipped ones with T_DS decoupled).
    hess_vals: Vec<f64>,
    /// The last values of J_f's norm curvature (empty where unused).
    norm_vals: Vec<f64>,
    /// The last model's row and bound weights w_r, w_i and Jacobian values.
    row_w: Vec<f64>,
    var_w: Vec<f64>,
    jac_vals: Vec<f64>,
    /// The last model's ρ, and T_DS's own curvature in place of its diagonal ρ·w_i in
    /// the fallback.
    rho_now: f64,
    tds_diag: Option<f64>,
    /// The compressed Hessian and norm terms of the iteration, and its compressed
    /// outer products Σ_r w_r ∇c_r∇c_rᵀ (built at the first ρ > 0 tested).
    base: Vec<f64>,
    outer: Vec<f64>,
    outer_ready: bool,
    /// The assembled model handed to the subproblem: one entry per position of its
    /// upper triangle (CSC order): base + ρ·outer + the diagonal.
    pub entries: Entries,
    csc: CscMatrix<f64>,
    rho: f64,
    tds: usize,
    /// The LDLᵀ factorization of the inertia tests: ordering and symbolic analysis
    /// are done once, later tests only refactor the values.
    fact: Option<Ldl>,
    /// 0..nnz, the positions refilled on each refactorization.
    all: Vec<usize>,
    /// Factorizations made (diagnostics).
    pub factorizations: usize,
    /// How many searches in a row found no ρ ≤ `RHO_MAX` (0 after a search that
    /// found one).
    failed_streak: usize,
}

impl Convexifier {
    /// Prepare for a Hessian pattern and a Jacobian pattern (fixed across iterations).
    /// `norm`: the pattern of J_f's norm curvature over `(x̃, s)` (empty at alpha = 0),
    /// used with the exact model only; the fallback keeps J_f as a cone and zeros these
    /// entries.
    pub fn new(n: usize, tds: usize, hess: &Entries, norm: &Entries, jac: &Entries) -> Convexifier {
        let st = structure::structure(n, hess, norm, jac);
        let nnz = st.csc.nzval.len();
        let mut entries = Entries::default();
        entries.rows.clone_from(&st.rows);
        entries.cols.clone_from(&st.cols);
        entries.vals = vec![0.0; nnz];
        Convexifier {
            hess_vals: vec![0.0; hess.rows.len()],
            norm_vals: vec![0.0; norm.rows.len()],
            row_w: vec![0.0; st.n_rows],
            var_w: vec![0.0; n],
            jac_vals: vec![0.0; jac.vals.len()],
            rho_now: 0.0,
            tds_diag: None,
            base: vec![0.0; nnz],
            outer: vec![0.0; nnz],
            outer_ready: false,
            entries,
            csc: st.csc.clone(),
            rho: 1e-2,
            tds,
            fact: None,
            all: (0..nnz).collect(),
            factorizations: 0,
            failed_streak: 0,
            st,
        }
    }

    /// Take an iteration's terms: the Hessian values, J_f's norm curvature (None:
    /// zero), the row weights w_r and the bound weights w_i.
    fn begin(
        &mut self,
        hess: &Entries,
        norm: Option<&Entries>,
        jac: &Entries,
        row_w: &[f64],
        var_w: &[f64],
    ) {
        self.hess_vals.copy_from_slice(&hess.vals);
        match norm {
            Some(e) => self.norm_vals.copy_from_slice(&e.vals),
            None => self.norm_vals.iter_mut().for_each(|v| *v = 0.0),
        }
        self.jac_vals.copy_from_slice(&jac.vals);
        self.row_w.copy_from_slice(row_w);
        self.var_w.copy_from_slice(var_w);
        self.tds_diag = None;
        self.outer_ready = false;
    }

    /// Sum the Hessian and norm terms into `base`, in their order.
    fn compress_base(&mut self) {
        let b = &mut self.base;
        b.iter_mut().for_each(|x| *x = 0.0);
        let (n_h, pos) = (self.hess_vals.len(), &self.st.pos);
        for (k, &h) in self.hess_vals.iter().enumerate() {
            b[pos[k]] += h;
        }
        for (k, &h) in self.norm_vals.iter().enumerate() {
            b[pos[n_h + k]] += h;
        }
    }

    /// Sum the outer products w_r∇c_r∇c_rᵀ into `outer` (rows of weight 0 add only
    /// zeros and are skipped).
    fn compress_outer(&mut self) {
        let o = &mut self.outer;
        o.iter_mut().for_each(|x| *x = 0.0);
        for &[r, ka, kb, q] in &self.st.outer {
            let w = self.row_w[r as usize];
            if w != 0.0 {
                o[q as usize] += w * self.jac_vals[ka as usize] * self.jac_vals[kb as usize];
            }
        }
        self.outer_ready = true;
    }

    /// The compressed entries of the model at weight ρ: base + ρ·outer, then the
    /// diagonal ρ·w_i (T_DS's own curvature in the fallback).
    fn set_rho(&mut self, rho: f64) {
        self.rho_now = rho;
        if rho != 0.0 && !self.outer_ready {
            self.compress_outer();
        }
        let v = &mut self.entries.vals;
        v.copy_from_slice(&self.base);
        if rho != 0.0 {
            for (x, &o) in v.iter_mut().zip(&self.outer) {
                *x += rho * o;
            }
        }
        let d0 = self.hess_vals.len() + self.norm_vals.len() + self.st.pairs.len();
        for i in 0..self.var_w.len() {
            let d = self.diag(i);
            self.entries.vals[self.st.pos[d0 + i]] += d;
        }
    }

    /// The last model's diagonal term of variable i: ρ·w_i, or T_DS's own curvature
    /// in the fallback.
    fn diag(&self, i: usize) -> f64 {
        match self.tds_diag {
            Some(t) if i == self.tds => t,
            _ => self.rho_now * self.var_w[i],
        }
    }

    /// y = (model + `reg`·I)·x over the first x.len() variables (the lifted one
    /// left out), the terms' products added one by one in their order.
    pub fn mul(&self, x: &[f64], reg: f64) -> Vec<f64> {
        let mut y: Vec<f64> = x.iter().map(|v| reg * v).collect();
        let m = x.len();
        let mut add = |r: usize, c: usize, v: f64| {
            if r >= m || c >= m {
                return;
            }
            y[r] += v * x[c];
            if r != c {
                y[c] += v * x[r];
            }
        };
        let ((hr, hc), (nr, nc)) = (self.st.hess(), self.st.norm());
        for k in 0..self.hess_vals.len() {
            add(hr[k], hc[k], self.hess_vals[k]);
        }
        for k in 0..self.norm_vals.len() {
            add(nr[k], nc[k], self.norm_vals[k]);
        }
        for &(r, ka, kb, ca, cb) in &self.st.pairs {
            let w = self.rho_now * self.row_w[r];
            if w != 0.0 {
                add(
                    ca.min(cb),
                    ca.max(cb),
                    w * self.jac_vals[ka] * self.jac_vals[kb],
                );
            }
        }
        for i in 0..self.var_w.len() {
            add(i, i, self.diag(i));
        }
        y
    }

    /// Whether the next model will likely be the fallback (the SQP then builds both
    /// Hessians in one pass): the last two searches found no ρ. After a single
    /// failure the next search usually finds one (a warm re-solve's first model, or
    /// one clipped iteration of a Fig. 4 solve), so the clipped pass would be wasted;
    /// measured over the cost-model set, Hessian phase (minimum of 3 runs) 528 →
    /// 514 ms, Fig. 4 cold 1.25 / 1.5 m/s 26.3 / 45.9 → 21.9 / 35.6 ms; with one
    /// failure as the test, or never expecting the fallback, 528 / 526 ms.
    pub fn expects_fallback(&self) -> bool {
        self.failed_streak >= 2
    }

    /// Whether the last search found no ρ.
    fn last_failed(&self) -> bool {
        self.failed_streak > 0
    }

    /// Whether the assembled matrix plus `reg`·I is positive definite.
    fn is_pd(&mut self, reg: f64) -> bool {
        self.csc.nzval.copy_from_slice(&self.entries.vals);
        for c in 0..self.st.n_p {
            // diagonal is the last entry of each column (upper triangle, sorted rows)
            let last = self.csc.colptr[c + 1] - 1;
            self.csc.nzval[last] += reg;
        }
        self.factorizations += 1;
        let pd = |f: &Ldl| f.d().iter().all(|&d| d > 0.0 && d.is_finite());
        // (the ordering and symbolic analysis of this pattern are kept by `Ldl`
        // across solves)
        let opts = || {
            QDLDLSettingsBuilder::default()
                .regularize_enable(false)
                .build()
                .expect("qdldl settings")
        };
        factor_cached(&mut self.fact, &self.csc, &self.all, opts, pd)
    }

    /// The clipped model is PSD except through the T_DS row `[A b; bᵀ c]` (left exact).
    /// Its PSD completion (c ≥ bᵀA⁻¹b) freezes T_DS where A is weak, so the fallback
    /// decouples T_DS instead: b = 0 and c = max(c, δ), a block-diagonal Newton model in
    /// which T_DS moves by its own exact curvature.
    fn repair_tds(&mut self, reg: f64) {
        let t = self.tds;
        let mut diag = 0.0;
        let (hr, hc) = self.st.hess();
        for k in 0..self.hess_vals.len() {
            let (r, col) = (hr[k], hc[k]);
            if r == t && col == t {
                diag += self.hess_vals[k];
                self.hess_vals[k] = 0.0;
            } else if r == t || col == t {
                self.hess_vals[k] = 0.0;
            }
        }
        self.tds_diag = Some(diag.max(reg.max(1e-8)));
    }

    /// The fallback model from element-clipped entries, T_DS decoupled (PSD).
    pub fn use_clipped(
        &mut self,
        h: &Entries,
        jac: &Entries,
        row_w: &[f64],
        var_w: &[f64],
        reg: f64,
    ) {
        self.begin(h, None, jac, row_w, var_w);
        self.repair_tds(reg);
        self.compress_base();
        self.set_rho(0.0);
    }

    /// Assemble a PSD model from the exact Hessian; `clipped` is called for the fallback.
    /// `allow_exact = false` goes straight to the fallback.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        allow_exact: bool,
        exact: &Entries,
        norm: &Entries,
        jac: &Entries,
        row_w: &[f64],
        var_w: &[f64],
        reg: f64,
        clipped: impl FnOnce() -> Entries,
    ) -> Model {
        let rho0 = (self.rho / 4.0).max(1e-4);
        if !allow_exact {
            let h = clipped();
            self.use_clipped(&h, jac, row_w, var_w, reg);
            return Model::Clipped;
        }
        self.begin(exact, Some(norm), jac, row_w, var_w);
        self.compress_base();
        let model = self.search(rho0, jac, row_w, var_w, reg, clipped);
        self.failed_streak = match model {
            Model::Clipped => self.failed_streak + 1,
            Model::Augmented(_) => 0,
        };
        model
    }

    /// [`Convexifier::build`]'s search for ρ from `rho0` over the loaded exact model,
    /// or the fallback.
    fn search(
        &mut self,
        rho0: f64,
        jac: &Entries,
        row_w: &[f64],
        var_w: &[f64],
        reg: f64,
        clipped: impl FnOnce() -> Entries,
    ) -> Model {
        let mut rho = rho0;
        // Where the last search failed (the reduced Hessian was indefinite), one test
        // at ρ_max first: if it fails too, the ascending search (~8 factorizations)
        // is skipped. This never changes the outcome: H + ρ·ΣJᵀJ only gains in ρ, so
        // no ρ below ρ_max can pass where ρ_max fails.
        let mut top_passes = false;
        if self.last_failed() {
            self.set_rho(RHO_MAX);
            if !self.is_pd(reg) {
                let h = clipped();
                self.use_clipped(&h, jac, row_w, var_w, reg);
                return Model::Clipped;
            }
            top_passes = true;
        }
        // The model is the first of ρ = 0, ρ0, 10ρ0, … ≤ ρ_max that is positive
        // definite. Positive definiteness only gains in ρ, so ρ0 is tested first:
        // where it fails (the usual case) so does ρ = 0, which is then not tested;
        // where it passes, ρ = 0 is tested too. Same model as testing ρ = 0 first, one
        // test fewer per iteration where ρ0 is too small.
        self.set_rho(rho0);
        if self.is_pd(reg) {
            self.set_rho(0.0);
            if self.is_pd(reg) {
                self.rho = rho0;
                return Model::Augmented(0.0);
            }
            self.set_rho(rho0);
            self.rho = rho0;
            return Model::Augmented(rho0);
        }
        let mut grid = Vec::new();
        rho *= 10.0;
        while rho <= RHO_MAX {
            grid.push(rho);
            rho *= 10.0;
        }
        // The same first ρ as testing the grid in order (again by monotonicity), with
        // fewer tests: after ASCENT_STEPS failures one test at ρ_max decides whether
        // any ρ passes, and where ρ_max passes, bisection finds the first.
        let mut lo = 0;
        while lo < grid.len() && !top_passes && lo < ASCENT_STEPS {
            self.set_rho(grid[lo]);
            if self.is_pd(reg) {
                self.rho = grid[lo];
                return Model::Augmented(grid[lo]);
            }
            lo += 1;
        }
        if lo < grid.len() && !top_passes {
            self.set_rho(RHO_MAX);
            top_passes = self.is_pd(reg);
        }
        if top_passes {
            let mut hi = grid.len();
            while lo < hi {
                let mid = (lo + hi) / 2;
                self.set_rho(grid[mid]);
                if self.is_pd(reg) {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            if lo < grid.len() {
                self.set_rho(grid[lo]);
                self.rho = grid[lo];
                return Model::Augmented(grid[lo]);
            }
        }
        let h = clipped();
        self.use_clipped(&h, jac, row_w, var_w, reg);
        Model::Clipped
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    fn entries(rows: Vec<usize>, cols: Vec<usize>, vals: Vec<f64>) -> Entries {
        let mut e = Entries::default();
        e.rows = rows;
        e.cols = cols;
        e.vals = vals;
        e
    }

    /// A Jacobian of 3 rows over 6 variables and a Hessian (upper triangle, one
    /// duplicate entry) D + noise − γ·JᵀJ: indefinite, positive definite on null(J),
    /// so the first ρ that makes H + ρ·JᵀJ positive definite is near γ (log-uniform
    /// over 1e-3 … 1e5 by seed).
    fn problem(seed: u64) -> (usize, Entries, Entries) {
        let mut next = crate::testing::uniform(seed);
        let n = 6;
        let (mut jr, mut jc, mut jv) = (Vec::new(), Vec::new(), Vec::new());
        let mut jd = DMatrix::<f64>::zeros(3, n);
        for r in 0..3 {
            for c in 0..n {
                if (r + c) % 2 == 0 || c == r {
                    let v = next() * 3.0;
                    jr.push(r);
                    jc.push(c);
                    jv.push(v);
                    jd[(r, c)] = v;
                }
            }
        }
        let gamma = 10f64.powf(-3.0 + 4.0 * (next() + 1.0));
        let jtj = jd.transpose() * &jd;
        let (mut hr, mut hc, mut hv) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            for k in i..n {
                let d = if i == k { 0.3 + 0.2 * (i as f64) } else { 0.0 };
                hr.push(i);
                hc.push(k);
                hv.push(d + 0.01 * next() - gamma * jtj[(i, k)]);
            }
        }
        // a duplicate entry, as element Hessians overlap
        hr.push(1);
        hc.push(2);
        hv.push(0.01 * next());
        (n, entries(hr, hc, hv), entries(jr, jc, jv))
    }

    /// Dense H + ρ·JᵀJ + reg·I.
    fn dense(n: usize, h: &Entries, j: &Entries, rho: f64, reg: f64) -> DMatrix<f64> {
        let mut m = DMatrix::<f64>::identity(n, n) * reg;
        for ((&r, &c), &v) in h.rows.iter().zip(&h.cols).zip(&h.vals) {
            m[(r, c)] += v;
            if r != c {
                m[(c, r)] += v;
            }
        }
        let mut jd = DMatrix::<f64>::zeros(3, n);
        for ((&r, &c), &v) in j.rows.iter().zip(&j.cols).zip(&j.vals) {
            jd[(r, c)] += v;
        }
        m + rho * jd.transpose() * jd
    }

    /// The bisected search gives the model of the search in order: the first of
    /// ρ = 0, ρ0, 10ρ0, … ≤ ρ_max (ρ0 = ρ_last/4) that is positive definite, checked
    /// against dense eigenvalues, over iterations that move ρ_last up and down.
    #[test]
    fn rho_search_finds_the_first_positive_definite_grid_value() {
        let reg = 1e-8;
        for seed in 0..40 {
            let (n, h, j) = problem(seed);
            let none = Entries::default();
            let mut conv = Convexifier::new(n, n - 1, &h, &none, &j);
            let (row_w, var_w) = (vec![1.0; 3], vec![0.0; n]);
            for scale in [1.0, 30.0, 0.01, 3000.0, 1.0] {
                let hs = entries(
                    h.rows.clone(),
                    h.cols.clone(),
                    h.vals.iter().map(|v| v * scale).collect(),
                );
                let rho0 = (conv.rho / 4.0).max(1e-4);
                let was_failed = conv.last_failed();
                let pd = |rho: f64| dense(n, &hs, &j, rho, reg).symmetric_eigenvalues().min() > 0.0;
                let mut want = None;
                if !was_failed || pd(RHO_MAX) {
                    let mut rho = rho0;
                    if pd(rho0) {
                        want = Some(if pd(0.0) { 0.0 } else { rho0 });
                    } else {
                        rho *= 10.0;
                        while rho <= RHO_MAX {
                            if pd(rho) {
                                want = Some(rho);
                                break;
                            }
                            rho *= 10.0;
                        }
                    }
                }
                let got = conv.build(true, &hs, &none, &j, &row_w, &var_w, reg, || hs.clone());
                match want {
                    Some(rho) => {
                        assert_eq!(got, Model::Augmented(rho), "seed {seed} scale {scale}")
                    }
                    None => assert_eq!(got, Model::Clipped, "seed {seed} scale {scale}"),
                }
            }
        }
    }

    /// The compressed entries sum to the dense model, and two convexifiers on one
    /// pattern share its structure while another pattern gets its own.
    #[test]
    fn compressed_model_is_the_sum_and_structures_are_shared_by_pattern() {
        let (n, h, j) = problem(7);
        let none = Entries::default();
        let mut a = Convexifier::new(n, n - 1, &h, &none, &j);
        let b = Convexifier::new(n, n - 1, &h, &none, &j);
        assert!(Arc::ptr_eq(&a.st, &b.st));
        let (_, _, j2) = problem(8);
        let mut j_other = j2.clone();
        j_other.rows.pop();
        j_other.cols.pop();
        j_other.vals.pop();
        let c = Convexifier::new(n, n - 1, &h, &none, &j_other);
        assert!(!Arc::ptr_eq(&a.st, &c.st));
        let (row_w, var_w) = (vec![1.0; 3], vec![0.0; n]);
        a.begin(&h, None, &j, &row_w, &var_w);
        a.compress_base();
        a.set_rho(250.0);
        let want = dense(n, &h, &j, 250.0, 0.0);
        let mut got = DMatrix::<f64>::zeros(n, n);
        let e = &a.entries;
        assert_eq!(e.rows.len(), n * (n + 1) / 2);
        for ((&r, &c), &v) in e.rows.iter().zip(&e.cols).zip(&e.vals) {
            got[(r, c)] += v;
            if r != c {
                got[(c, r)] += v;
            }
        }
        assert!((got - &want).amax() <= 1e-12 * want.amax());
        // the product of the terms one by one is the same matrix
        let x = DVector::from_fn(n, |i, _| (i as f64).cos());
        let y = a.mul(x.as_slice(), 0.0);
        let yw = &want * &x;
        for i in 0..n {
            assert!((y[i] - yw[i]).abs() <= 1e-12 * yw.amax());
        }
    }

    /// The lifted block is PSD, and on the row s = uᵀd it is P − β·uuᵀ, whose
    /// curvature along Δx is max(b, ε·a).
    #[test]
    fn secant_downdate_is_psd_and_hits_the_target_curvature() {
        let n = 6;
        // a PSD P with one near-null direction, as the clipped models have
        let g = DMatrix::from_fn(n, n, |i, j| {
            ((i * 7 + j * 3) % 5) as f64 - 2.0 + (i == j) as u8 as f64
        });
        let mut p = &g * g.transpose();
        p[(5, 5)] += 1e-9;
        let dx = DVector::from_fn(n, |i, _| 0.3 * i as f64 - 0.7);
        let pd = &p * &dx;
        let a = dx.dot(&pd);
        for b in [-3.0 * a, -1e-3 * a, 0.0, 1e-4 * a, 0.3 * a] {
            let (beta, u) = secant_downdate(pd.as_slice(), a, b).expect("over-estimated");
            let u = DVector::from_vec(u);
            let mut lifted = DMatrix::zeros(n + 1, n + 1);
            lifted.view_mut((0, 0), (n, n)).copy_from(&p);
            for i in 0..n {
                lifted[(i, n)] = -beta * u[i];
                lifted[(n, i)] = -beta * u[i];
            }
            lifted[(n, n)] = beta;
            let min_eig = lifted.symmetric_eigenvalues().min();
            assert!(min_eig > -1e-9 * a, "b = {b}: eigenvalue {min_eig}");
            let reduced = &p - beta * &u * u.transpose();
            let curv = dx.dot(&(&reduced * &dx));
            let want = b.max(SECANT_FLOOR * a);
            assert!((curv - want).abs() <= 1e-9 * a, "b = {b}: {curv} vs {want}");
            // the lifted form on s = uᵀd equals the reduced one for any d
            let d = DVector::from_fn(n, |i, _| (i as f64).sin());
            let s = u.dot(&d);
            let mut ds = d.clone().insert_row(n, s);
            ds[n] = s;
            let q_lift = ds.dot(&(&lifted * &ds));
            let q_red = d.dot(&(&reduced * &d));
            assert!((q_lift - q_red).abs() <= 1e-9 * q_red.abs().max(1.0));
        }
        // not over-estimated (b ≥ a/2), or a degenerate step: no correction
        assert!(secant_downdate(pd.as_slice(), a, 0.6 * a).is_none());
        assert!(secant_downdate(pd.as_slice(), 0.0, -1.0).is_none());
        assert!(secant_downdate(pd.as_slice(), a, f64::NAN).is_none());
    }
}
