//! The Newton system of the interior point (`interior_point.rs`) for one
//! standard-form structure, with the bound rows eliminated.
//!
//! A row of the nonnegative cone with a single entry (a step bound, or an elastic
//! variable's sign) is eliminated: its Newton equation `a Δx_j − w Δz = h` gives
//! `Δz = (a Δx_j − h)/w` and adds `a²/w` to the diagonal of column j. What is
//! factored is
//!
//! ```text
//! [ P + D        A_kᵀ       ] [ Δx   ]
//! [ A_k          −(W_k + δI) ] [ Δz_k ]      (k: the rows that are not bounds)
//! ```
//!
//! with W_k = S/Z on the kept inequality rows, 0 on equalities and the dense block W²
//! on the second-order cone. The pattern is fixed per structure (QDLDL's ordering and
//! symbolic analysis once); each solve is refined against the unregularized matrix.

pub(super) use crate::linalg::sym_mul;
use crate::linalg::{factor_cached, kkt_pairs, pattern, usable_pivots, Ldl};
use clarabel::algebra::CscMatrix;
use clarabel::qdldl::QDLDLSettingsBuilder;

/// Static regularization of the dual block (removed again by iterative refinement);
/// the primal block P + D is positive definite already (P carries the SQP's own
/// regularization).
const STATIC_REG: f64 = 1e-8;

/// Iterative refinement: at most this many steps per solve (more cost more than the
/// interior-point iterations they save, measured over the cost-model set) ...
const REFINE_STEPS: usize = 1;

/// ... stopping once the residual is this small relative to the right-hand side.
const REFINE_TOL: f64 = 1e-13;

/// Where the second-order cone's rows sit: `[start, start + dim)`, the last rows.
#[derive(Clone, Copy)]
pub(super) struct Soc {
    pub start: usize,
    pub dim: usize,
}

/// A nonnegative-cone row with one entry: a bound `a x_j ≤ b` on column j.
#[derive(Clone, Copy)]
struct BoundRow {
    row: usize,
    col: usize,
    /// Position of its entry in A's values.
    nz: usize,
}

/// The reduced KKT system of one standard-form structure.
pub(super) struct Reduced {
    n: usize,
    m: usize,
    bounds: Vec<BoundRow>,
    /// Rows kept in the system, in order (equalities and general inequalities).
    kept: Vec<usize>,
    /// KKT position of each entry of P.
    map_p: Vec<usize>,
    /// (entry of A, KKT position) for the kept rows' entries.
    map_a: Vec<(usize, usize)>,
    /// KKT position of each column's diagonal.
    diag_x: Vec<usize>,
    /// KKT position of each kept row's diagonal.
    diag_z: Vec<usize>,
    /// KKT positions of the second-order cone's dense block `−W²` (upper triangle,
    /// row by row), empty without a cone.
    soc_block: Vec<usize>,
    /// The positions whose values change with the weights from one interior-point
    /// iteration to the next (the diagonals and the cone's block), ascending; P's and
    /// A's entries change only with the subproblem ([`Reduced::load`]).
    varying: Vec<usize>,
    /// Their regularized values, handed to the factorization.
    varying_vals: Vec<f64>,
    /// P's part of each column's diagonal entry.
    p_diag: Vec<f64>,
    /// Whether the factorization holds the loaded subproblem's P and A.
    loaded_in_factor: bool,
    /// The unregularized matrix (upper triangle) and the regularized values factored.
    kkt: CscMatrix<f64>,
    reg_vals: Vec<f64>,
    all: Vec<usize>,
    fact: Option<Ldl>,
    /// Work vectors of [`Reduced::solve`] (right-hand side, solution, product,
    /// residual), KKT-sized.
    rhs: Vec<f64>,
    u: Vec<f64>,
    ku: Vec<f64>,
    res: Vec<f64>,
}

pub(super) fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `ax` = A x and `atz` = Aᵀ z in one pass over A (each sum in the order of a
/// separate product).
pub(super) fn a_and_at_mul(
    a: &CscMatrix<f64>,
    x: &[f64],
    z: &[f64],
    ax: &mut [f64],
    atz: &mut [f64],
) {
    ax.iter_mut().for_each(|v| *v = 0.0);
    for (j, (&xj, t)) in x.iter().zip(atz.iter_mut()).enumerate().take(a.n) {
        let (f, l) = (a.colptr[j], a.colptr[j + 1]);
        let mut acc = 0.0;
        for (&r, &v) in a.rowval[f..l].iter().zip(&a.nzval[f..l]) {
            ax[r] += v * xj;
            acc += v * z[r];
        }
        *t = acc;
    }
}

impl Reduced {
    pub(super) fn new(
        p: &CscMatrix<f64>,
        a: &CscMatrix<f64>,
        n_zero: usize,
        soc: Option<Soc>,
    ) -> Reduced {
        let (n, m) = (a.n, a.m);
        let mut count = vec![0usize; m];
        let mut last = vec![(0usize, 0usize); m];
        for j in 0..n {
            for k in a.colptr[j]..a.colptr[j + 1] {
                let r = a.rowval[k];
                count[r] += 1;
                last[r] = (j, k);
            }
        }
        let soc0 = soc.map(|c| c.start).unwrap_or(m);
        let is_bound = |r: usize| r >= n_zero && r < soc0 && count[r] == 1;
        let bounds: Vec<BoundRow> = (0..m)
            .filter(|&r| is_bound(r))
            .map(|r| BoundRow {
                row: r,
                col: last[r].0,
                nz: last[r].1,
            })
            .collect();
        let kept: Vec<usize> = (0..m).filter(|&r| !is_bound(r)).collect();
        let mut kkt_row = vec![usize::MAX; m];
        for (i, &r) in kept.iter().enumerate() {
            kkt_row[r] = n + i;
        }
        let (mut pairs, n_p, a_src) = kkt_pairs(p, a, n, |r| {
            (kkt_row[r] != usize::MAX).then_some(kkt_row[r])
        });
        let n_a_end = pairs.len();
        pairs.extend((0..kept.len()).map(|i| (n + i, n + i)));
        let n_diag_end = pairs.len();
        if let Some(c) = soc {
            for i in 0..c.dim {
                for j in i..c.dim {
                    pairs.push((kkt_row[c.start + i], kkt_row[c.start + j]));
                }
            }
        }
        let dim = n + kept.len();
        let (kkt, pos) = pattern(dim, dim, &pairs);
        let map_a = a_src
            .iter()
            .zip(&pos[n + n_p..n_a_end])
            .map(|(&(k, _), &q)| (k, q))
            .collect();
        let nnz = kkt.nzval.len();
        let diag_x: Vec<usize> = pos[n_p..n + n_p].to_vec();
        let diag_z: Vec<usize> = pos[n_a_end..n_diag_end].to_vec();
        let soc_block: Vec<usize> = pos[n_diag_end..].to_vec();
        let mut varying: Vec<usize> = diag_x
            .iter()
            .chain(&diag_z)
            .chain(&soc_block)
            .copied()
            .collect();
        varying.sort_unstable();
        varying.dedup();
        Reduced {
            n,
            m,
            bounds,
            kept,
            map_p: pos[..n_p].to_vec(),
            map_a,
            diag_x,
            diag_z,
            soc_block,
            varying_vals: vec![0.0; varying.len()],
            varying,
            p_diag: vec![0.0; n],
            loaded_in_factor: false,
            kkt,
            reg_vals: vec![0.0; nnz],
            all: (0..nnz).collect(),
            fact: None,
            rhs: vec![0.0; dim],
            u: vec![0.0; dim],
            ku: vec![0.0; dim],
            res: vec![0.0; dim],
        }
    }

    /// Load one subproblem's P and A (their entries stay until the next load; the
    /// weights' entries are filled by [`Reduced::factor`]).
    pub(super) fn load(&mut self, p: &CscMatrix<f64>, a: &CscMatrix<f64>) {
        let v = &mut self.kkt.nzval;
        v.iter_mut().for_each(|x| *x = 0.0);
        for (k, &q) in self.map_p.iter().enumerate() {
            v[q] += p.nzval[k];
        }
        for (d, &q) in self.p_diag.iter_mut().zip(&self.diag_x) {
            *d = v[q];
        }
        for &(k, q) in &self.map_a {
            v[q] = a.nzval[k];
        }
        self.reg_vals.copy_from_slice(v);
        self.loaded_in_factor = false;
    }

    /// Fill and factor the system of the loaded subproblem for the row weights `w`
    /// (s/z on the nonnegative rows, 0 on the equalities and the cone) and the cone's
    /// `W²` (upper triangle, see [`super::soc::NtScaling::squared_upper`]). False
    /// where the factorization fails.
    pub(super) fn factor(&mut self, a: &CscMatrix<f64>, w: &[f64], w2: &[f64]) -> bool {
        let v = &mut self.kkt.nzval;
        for &q in &self.soc_block {
            v[q] = 0.0;
        }
        for (&q, &d) in self.diag_x.iter().zip(&self.p_diag) {
            v[q] = d;
        }
        for b in &self.bounds {
            let c = a.nzval[b.nz];
            v[self.diag_x[b.col]] += c * c / w[b.row];
        }
        for (i, &r) in self.kept.iter().enumerate() {
            v[self.diag_z[i]] = -w[r];
        }
        for (&q, &val) in self.soc_block.iter().zip(w2) {
            v[q] -= val;
        }
        for &q in &self.varying {
            self.reg_vals[q] = v[q];
        }
        for &q in &self.diag_z {
            self.reg_vals[q] -= STATIC_REG;
        }
        let (n, dim) = (self.n, self.kkt.n);
        if let (Some(f), true) = (self.fact.as_mut(), self.loaded_in_factor) {
            // only the weights' entries changed since the last factorization
            for (val, &q) in self.varying_vals.iter_mut().zip(&self.varying) {
                *val = self.reg_vals[q];
            }
            f.update_values(&self.varying, &self.varying_vals);
            return f.refactor() && usable_pivots(f);
        }
        let opts = || {
            let signs: Vec<i8> = (0..dim).map(|i| if i < n { 1 } else { -1 }).collect();
            QDLDLSettingsBuilder::default()
                .Dsigns(signs)
                .regularize_enable(true)
                .regularize_eps(1e-13)
                .regularize_delta(2e-7)
                .build()
                .expect("qdldl settings")
        };
        // factor_cached refills from the matrix it is given: hand it the regularized
        // values, then restore the unregularized ones kept for refinement.
        std::mem::swap(&mut self.kkt.nzval, &mut self.reg_vals);
        let ok = factor_cached(&mut self.fact, &self.kkt, &self.all, opts, usable_pivots);
        std::mem::swap(&mut self.kkt.nzval, &mut self.reg_vals);
        self.loaded_in_factor = self.fact.is_some();
        ok
    }

    /// Solve the Newton system for the residual targets `rx` (stationarity
    /// right-hand side) and `h` (row right-hand sides, `a Δx − w Δz = h`), with the
    /// weights `w` the system was factored for, refined (at most [`REFINE_STEPS`])
    /// where `refine`, into (`dx`, `dz`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn solve(
        &mut self,
        a: &CscMatrix<f64>,
        w: &[f64],
        rx: &[f64],
        h: &[f64],
        refine: bool,
        dx: &mut [f64],
        dz: &mut [f64],
    ) {
        let n = self.n;
        let (rhs, u, ku, res) = (&mut self.rhs, &mut self.u, &mut self.ku, &mut self.res);
        rhs[..n].copy_from_slice(rx);
        for b in &self.bounds {
            rhs[b.col] += a.nzval[b.nz] * h[b.row] / w[b.row];
        }
        for (i, &r) in self.kept.iter().enumerate() {
            rhs[n + i] = h[r];
        }
        let fact = self.fact.as_mut().expect("factored before solving");
        u.copy_from_slice(rhs);
        fact.solve(u);
        let scale = rhs.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
        let mut last = f64::INFINITY;
        let steps = if refine { REFINE_STEPS } else { 0 };
        for _ in 0..steps {
            sym_mul(&self.kkt, u, ku);
            res.iter_mut()
                .zip(rhs.iter().zip(ku.iter()))
                .for_each(|(r, (a, b))| *r = a - b);
            let rel = res.iter().fold(0.0f64, |m, v| m.max(v.abs())) / scale;
            if rel <= REFINE_TOL || rel > 0.5 * last {
                break;
            }
            last = rel;
            fact.solve(res);
            u.iter_mut().zip(res.iter()).for_each(|(x, d)| *x += d);
        }
        debug_assert_eq!(dz.len(), self.m);
        for (i, &r) in self.kept.iter().enumerate() {
            dz[r] = u[n + i];
        }
        for b in &self.bounds {
            dz[b.row] = (a.nzval[b.nz] * u[b.col] - h[b.row]) / w[b.row];
        }
        dx.copy_from_slice(&u[..n]);
    }
}
