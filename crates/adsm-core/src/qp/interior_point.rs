//! A primal–dual interior-point method for the subproblems, with the bound rows
//! eliminated from its linear systems.
//!
//! Clarabel factors the KKT system of the whole standard form every iteration: one
//! row per constraint *and two rows per free variable* for the step box, so about
//! 3165 unknowns for 814 variables at the default mesh. A row of the nonnegative cone
//! with a single entry (a step bound, or an elastic variable's sign) needs none: its
//! Newton equation `a Δx_j − w Δz = h` gives `Δz = (a Δx_j − h)/w` and adds `a²/w` to
//! the diagonal of column j (the diagonal barrier term of an interior-point method
//! with native bounds). What is factored is then
//!
//! ```text
//! [ P + D        A_kᵀ       ] [ Δx   ]
//! [ A_k          −(W_k + δI) ] [ Δz_k ]      (k: the rows that are not bounds)
//! ```
//!
//! with D = Σ a²/w over each column's bound rows and W_k = S/Z on the kept
//! inequality rows, 0 on equalities and the NT scaling's dense block W² on J_f's
//! second-order cone (`soc.rs`): about half the dimension, with the same pattern
//! every iteration (QDLDL, ordering and symbolic analysis once per structure). Each
//! iteration is Mehrotra's predictor–corrector: one factorization, two solves, each
//! refined once against the unregularized matrix.
//!
//! Termination follows Clarabel's criteria (relative primal and dual residuals and
//! the duality gap, absolute or relative, below the subproblem tolerance). Where it
//! stops short (iteration limit, a stalled step, infeasible data) it reports
//! `Failed` and the next solver of the chain, Clarabel, takes the subproblem.

use super::soc;
use super::solver::{QpProblem, QpSetup, QpSolution, QpSolver, QpStatus};
use super::working_set::ActiveSet;
use crate::linalg::{factor_cached, pattern};
use clarabel::algebra::CscMatrix;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettingsBuilder};
use clarabel::solver::SupportedConeT;

/// Static regularization of the dual block (removed again by iterative refinement);
/// the primal block P + D is positive definite already (P carries the SQP's own
/// regularization).
const STATIC_REG: f64 = 1e-8;

/// Fraction of the step to the boundary of the cone.
const STEP_FRACTION: f64 = 0.99;

/// Iterative refinement: at most this many steps per solve (more cost more than the
/// interior-point iterations they save, measured over the cost-model set) ...
const REFINE_STEPS: usize = 1;

/// ... stopping once the residual is this small relative to the right-hand side.
const REFINE_TOL: f64 = 1e-13;

/// The largest second-order cone solved here. Its rows stay in the Newton system
/// with the dense block −W², whose factorization grows like its dimension cubed:
/// J_f's cone has 81 / 161 / 321 rows at the meshes (20, 40) / (40, 80) / (80, 160),
/// and at 321 the solve took 7.8 s against 6.4 s with Clarabel on the cone
/// (cost-model set, 1.25 m/s cold), while at 161 it saved 11 %. Larger cones go to
/// Clarabel, whose sparse form of W² does not grow so.
const MAX_SOC_DIM: usize = 200;

/// Iteration limit of this method (Clarabel, after it, has the structure's own).
const MAX_ITER: u32 = 60;

/// A nonnegative-cone row with one entry: a bound `a x_j ≤ b` on column j.
#[derive(Clone, Copy)]
struct BoundRow {
    row: usize,
    col: usize,
    /// Position of its entry in A's values.
    nz: usize,
}

/// The reduced KKT system of one standard-form structure.
struct Reduced {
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
    /// The unregularized matrix (upper triangle) and the regularized values factored.
    kkt: CscMatrix<f64>,
    reg_vals: Vec<f64>,
    all: Vec<usize>,
    fact: Option<QDLDLFactorisation<f64>>,
}

fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// y = K x for a symmetric K stored as its upper triangle.
fn sym_mul(k: &CscMatrix<f64>, x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for j in 0..k.n {
        for p in k.colptr[j]..k.colptr[j + 1] {
            let (i, v) = (k.rowval[p], k.nzval[p]);
            y[i] += v * x[j];
            if i != j {
                y[j] += v * x[i];
            }
        }
    }
}

/// y = A x.
fn a_mul(a: &CscMatrix<f64>, x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for (j, &xj) in x.iter().enumerate().take(a.n) {
        for p in a.colptr[j]..a.colptr[j + 1] {
            y[a.rowval[p]] += a.nzval[p] * xj;
        }
    }
}

/// y = Aᵀ z.
fn at_mul(a: &CscMatrix<f64>, z: &[f64], y: &mut [f64]) {
    for (j, v) in y.iter_mut().enumerate() {
        *v = (a.colptr[j]..a.colptr[j + 1])
            .map(|p| a.nzval[p] * z[a.rowval[p]])
            .sum();
    }
}

impl Reduced {
    fn new(p: &CscMatrix<f64>, a: &CscMatrix<f64>, n_zero: usize, soc: Option<Soc>) -> Reduced {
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
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        for j in 0..n {
            for k in p.colptr[j]..p.colptr[j + 1] {
                pairs.push((p.rowval[k], j));
            }
        }
        let n_p = pairs.len();
        pairs.extend((0..n).map(|j| (j, j)));
        let mut a_src = Vec::new();
        for j in 0..n {
            for k in a.colptr[j]..a.colptr[j + 1] {
                let r = a.rowval[k];
                if kkt_row[r] != usize::MAX {
                    a_src.push(k);
                    pairs.push((j, kkt_row[r]));
                }
            }
        }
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
            .map(|(&k, &q)| (k, q))
            .collect();
        let nnz = kkt.nzval.len();
        Reduced {
            n,
            m,
            bounds,
            kept,
            map_p: pos[..n_p].to_vec(),
            map_a,
            diag_x: pos[n_p..n + n_p].to_vec(),
            diag_z: pos[n_a_end..n_diag_end].to_vec(),
            soc_block: pos[n_diag_end..].to_vec(),
            kkt,
            reg_vals: vec![0.0; nnz],
            all: (0..nnz).collect(),
            fact: None,
        }
    }

    /// Fill and factor the system for the row weights `w` (s/z on the nonnegative
    /// rows, 0 on the equalities and the cone) and the cone's `W²` (upper triangle,
    /// see [`soc::NtScaling::squared_upper`]). False where the factorization fails.
    fn factor(&mut self, p: &CscMatrix<f64>, a: &CscMatrix<f64>, w: &[f64], w2: &[f64]) -> bool {
        let v = &mut self.kkt.nzval;
        v.iter_mut().for_each(|x| *x = 0.0);
        for (k, &q) in self.map_p.iter().enumerate() {
            v[q] += p.nzval[k];
        }
        for b in &self.bounds {
            let c = a.nzval[b.nz];
            v[self.diag_x[b.col]] += c * c / w[b.row];
        }
        for &(k, q) in &self.map_a {
            v[q] = a.nzval[k];
        }
        for (i, &r) in self.kept.iter().enumerate() {
            v[self.diag_z[i]] = -w[r];
        }
        for (&q, &val) in self.soc_block.iter().zip(w2) {
            v[q] -= val;
        }
        self.reg_vals.copy_from_slice(v);
        for &q in &self.diag_z {
            self.reg_vals[q] -= STATIC_REG;
        }
        let (n, dim) = (self.n, self.kkt.n);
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
        let usable = |f: &QDLDLFactorisation<f64>| f.D.iter().all(|d| d.is_finite() && *d != 0.0);
        // factor_cached refills from the matrix it is given: hand it the regularized
        // values, then restore the unregularized ones kept for refinement.
        std::mem::swap(&mut self.kkt.nzval, &mut self.reg_vals);
        let ok = factor_cached(&mut self.fact, &self.kkt, &self.all, opts, usable);
        std::mem::swap(&mut self.kkt.nzval, &mut self.reg_vals);
        ok
    }

    /// Solve the Newton system for the residual targets `rx` (stationarity
    /// right-hand side) and `h` (row right-hand sides, `a Δx − w Δz = h`), with the
    /// weights `w` the system was factored for. Returns (Δx, Δz).
    fn solve(
        &mut self,
        a: &CscMatrix<f64>,
        w: &[f64],
        rx: &[f64],
        h: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        let n = self.n;
        let dim = self.kkt.n;
        let mut rhs = vec![0.0; dim];
        rhs[..n].copy_from_slice(rx);
        for b in &self.bounds {
            rhs[b.col] += a.nzval[b.nz] * h[b.row] / w[b.row];
        }
        for (i, &r) in self.kept.iter().enumerate() {
            rhs[n + i] = h[r];
        }
        let fact = self.fact.as_mut().expect("factored before solving");
        let mut u = rhs.clone();
        fact.solve(&mut u);
        let scale = rhs.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
        let mut ku = vec![0.0; dim];
        let mut last = f64::INFINITY;
        for _ in 0..REFINE_STEPS {
            sym_mul(&self.kkt, &u, &mut ku);
            let mut r: Vec<f64> = rhs.iter().zip(&ku).map(|(a, b)| a - b).collect();
            let res = r.iter().fold(0.0f64, |m, v| m.max(v.abs())) / scale;
            if res <= REFINE_TOL || res > 0.5 * last {
                break;
            }
            last = res;
            fact.solve(&mut r);
            u.iter_mut().zip(&r).for_each(|(x, d)| *x += d);
        }
        let mut dz = vec![0.0; self.m];
        for (i, &r) in self.kept.iter().enumerate() {
            dz[r] = u[n + i];
        }
        for b in &self.bounds {
            dz[b.row] = (a.nzval[b.nz] * u[b.col] - h[b.row]) / w[b.row];
        }
        u.truncate(n);
        (u, dz)
    }
}

/// Where the second-order cone's rows sit: `[start, start + dim)`, the last rows.
#[derive(Clone, Copy)]
struct Soc {
    start: usize,
    dim: usize,
}

/// The interior-point method as a [`QpSolver`] for one structure of zero,
/// nonnegative and at most one second-order cone, in that row order.
pub(crate) struct InteriorPointQp {
    n_zero: usize,
    soc: Option<Soc>,
    tol: f64,
    max_iter: u32,
    sys: Option<Reduced>,
}

impl InteriorPointQp {
    /// For the cones of `setup`; `None` where their order or kinds are other than
    /// zero, nonnegative, then one second-order cone of at most [`MAX_SOC_DIM`] rows.
    pub(crate) fn new(setup: &QpSetup) -> Option<InteriorPointQp> {
        let (mut n_zero, mut rows) = (0, 0);
        let mut soc = None;
        for cone in setup.cones {
            match *cone {
                SupportedConeT::ZeroConeT(k) if rows == n_zero => {
                    n_zero += k;
                    rows += k;
                }
                SupportedConeT::NonnegativeConeT(k) if soc.is_none() => rows += k,
                SupportedConeT::SecondOrderConeT(k)
                    if soc.is_none() && (2..=MAX_SOC_DIM).contains(&k) =>
                {
                    soc = Some(Soc {
                        start: rows,
                        dim: k,
                    });
                    rows += k;
                }
                _ => return None,
            }
        }
        Some(InteriorPointQp {
            n_zero,
            soc,
            tol: setup.tol,
            max_iter: setup.max_iter.min(MAX_ITER),
            sys: None,
        })
    }
}

/// The largest α ≤ 1 with v + α dv ≥ 0 on `range`.
fn max_step(v: &[f64], dv: &[f64], range: std::ops::Range<usize>) -> f64 {
    let mut alpha = 1.0f64;
    for i in range {
        if dv[i] < 0.0 {
            alpha = alpha.min(-v[i] / dv[i]);
        }
    }
    alpha
}

/// The rows of one structure by cone: the nonnegative rows and the cone's.
#[derive(Clone, Copy)]
struct Cones {
    n_zero: usize,
    /// End of the nonnegative rows (start of the cone's, or m).
    nn_end: usize,
    soc: Option<Soc>,
}

impl Cones {
    fn soc_range(&self) -> std::ops::Range<usize> {
        self.soc.map(|c| c.start..c.start + c.dim).unwrap_or(0..0)
    }
    /// Degree of the cone: one per nonnegative row, one for the second-order cone.
    fn degree(&self) -> usize {
        self.nn_end - self.n_zero + self.soc.is_some() as usize
    }
    /// The largest α ≤ 1 keeping s + α ds and z + α dz in the cone.
    fn max_step(&self, s: &[f64], ds: &[f64], z: &[f64], dz: &[f64]) -> f64 {
        let nn = self.n_zero..self.nn_end;
        let mut alpha = max_step(s, ds, nn.clone()).min(max_step(z, dz, nn));
        let r = self.soc_range();
        if !r.is_empty() {
            alpha = alpha
                .min(soc::max_step(&s[r.clone()], &ds[r.clone()]))
                .min(soc::max_step(&z[r.clone()], &dz[r]));
        }
        alpha
    }
    /// Shift v's cone part into the interior (the +1 shift of the smallest element,
    /// v₀ − ‖v₁‖ for the second-order cone).
    fn shift_inside(&self, v: &mut [f64]) {
        let lo = v[self.n_zero..self.nn_end]
            .iter()
            .fold(f64::INFINITY, |a, &x| a.min(x));
        if lo <= 0.0 {
            v[self.n_zero..self.nn_end]
                .iter_mut()
                .for_each(|x| *x += 1.0 - lo);
        }
        let r = self.soc_range();
        if !r.is_empty() {
            let mg = soc::margin(&v[r.clone()]);
            if mg <= 0.0 {
                v[r.start] += 1.0 - mg;
            }
        }
    }
}

impl QpSolver for InteriorPointQp {
    fn solve(&mut self, qp: &QpProblem, _guess: Option<&ActiveSet>) -> QpSolution {
        let (p, q, a, b) = (qp.p, qp.q.as_slice(), qp.a, qp.b.as_slice());
        let (n, m, n_zero, soc) = (a.n, a.m, self.n_zero, self.soc);
        let sys = self
            .sys
            .get_or_insert_with(|| Reduced::new(p, a, n_zero, soc));
        let failed = |iterations| QpSolution {
            status: QpStatus::Failed,
            x: vec![f64::NAN; n],
            z: vec![0.0; m],
            s: Vec::new(),
            iterations,
            active: None,
            kkt_factorizations: 0,
        };
        let cones = Cones {
            n_zero,
            nn_end: soc.map(|c| c.start).unwrap_or(m),
            soc,
        };
        let (nn, sr) = (n_zero..cones.nn_end, cones.soc_range());
        let degree = cones.degree();
        let norm_q = norm2(q);
        let norm_b = norm2(b);

        // Starting point: the solve with unit weights on the cone rows,
        // P x + Aᵀz = −q, A x − z = b there (A x = b on the equalities), s = b − A x,
        // then s and z shifted into the cone's interior.
        let mut w = vec![0.0; m];
        w[nn.clone()].iter_mut().for_each(|v| *v = 1.0);
        let mut w2 = soc::identity_upper(sr.len());
        if !sys.factor(p, a, &w, &w2) {
            return failed(0);
        }
        let mq: Vec<f64> = q.iter().map(|v| -v).collect();
        let (mut x, mut z) = sys.solve(a, &w, &mq, b);
        let mut ax = vec![0.0; m];
        a_mul(a, &x, &mut ax);
        let mut s: Vec<f64> = vec![0.0; m];
        for r in n_zero..m {
            s[r] = b[r] - ax[r];
        }
        cones.shift_inside(&mut s);
        cones.shift_inside(&mut z);

        let mut px = vec![0.0; n];
        let mut atz = vec![0.0; n];
        for iter in 0..=self.max_iter {
            // residuals and termination (Clarabel's criteria)
            sym_mul(p, &x, &mut px);
            at_mul(a, &z, &mut atz);
            a_mul(a, &x, &mut ax);
            let rx: Vec<f64> = (0..n).map(|j| px[j] + q[j] + atz[j]).collect();
            let rp: Vec<f64> = (0..m).map(|r| ax[r] + s[r] - b[r]).collect();
            let xpx = dot(&x, &px);
            let cost_p = 0.5 * xpx + dot(q, &x);
            let cost_d = -0.5 * xpx - dot(b, &z);
            let (nx, nz, ns) = (norm2(&x), norm2(&z), norm2(&s));
            let res_p = norm2(&rp) / (norm_b + nx + ns).max(1.0);
            let res_d = norm2(&rx) / (norm_q + nx + nz).max(1.0);
            let gap_abs = (cost_p - cost_d).abs();
            let gap_rel = gap_abs / cost_p.abs().min(cost_d.abs()).max(1.0);
            if !(res_p.is_finite() && res_d.is_finite() && gap_abs.is_finite()) {
                return failed(iter);
            }
            if (gap_abs < self.tol || gap_rel < self.tol) && res_p < self.tol && res_d < self.tol {
                return QpSolution {
                    status: QpStatus::Solved,
                    x,
                    z,
                    s,
                    iterations: iter,
                    active: None,
                    kkt_factorizations: 0,
                };
            }
            if iter == self.max_iter {
                break;
            }
            let mu = if degree > 0 {
                dot(&s[n_zero..], &z[n_zero..]) / degree as f64
            } else {
                0.0
            };
            for r in nn.clone() {
                w[r] = s[r] / z[r];
            }
            let nt = if sr.is_empty() {
                None
            } else {
                match soc::NtScaling::new(&s[sr.clone()], &z[sr.clone()]) {
                    Some(nt) => Some(nt),
                    None => return failed(iter),
                }
            };
            if let Some(nt) = &nt {
                w2 = nt.squared_upper();
            }
            if !sys.factor(p, a, &w, &w2) {
                return failed(iter);
            }
            let mrx: Vec<f64> = rx.iter().map(|v| -v).collect();
            // Newton system: P Δx + AᵀΔz = −r_x, A Δx + Δs = −r_p and the linearized
            // complementarity λ∘(W⁻¹Δs + WΔz) = −r_c, with W the scaling (√(s/z) on
            // the nonnegative rows, NT on the cone) and λ = W z. With
            // ξ = λ \ (−r_c): Δs = Wξ − W²Δz, so A Δx − W²Δz = −r_p − Wξ.
            //
            // Predictor (affine scaling, r_c = λ∘λ): ξ = −λ, Wξ = −s.
            let h: Vec<f64> = (0..m)
                .map(|r| if r < n_zero { -rp[r] } else { -rp[r] + s[r] })
                .collect();
            let (_, dz_a) = sys.solve(a, &w, &mrx, &h);
            let mut ds_a: Vec<f64> = (0..m)
                .map(|r| {
                    if nn.contains(&r) {
                        -s[r] - w[r] * dz_a[r]
                    } else {
                        0.0
                    }
                })
                .collect();
            if let Some(nt) = &nt {
                let w2dz = nt.apply(&nt.apply(&dz_a[sr.clone()]));
                for (k, r) in sr.clone().enumerate() {
                    ds_a[r] = -s[r] - w2dz[k];
                }
            }
            let alpha_a = cones.max_step(&s, &ds_a, &z, &dz_a);
            let mu_a = if degree > 0 {
                (n_zero..m)
                    .map(|r| (s[r] + alpha_a * ds_a[r]) * (z[r] + alpha_a * dz_a[r]))
                    .sum::<f64>()
                    / degree as f64
            } else {
                0.0
            };
            let sigma = if mu > 0.0 {
                (mu_a / mu).powi(3).min(1.0)
            } else {
                0.0
            };
            // Corrector (centring and second-order term):
            // r_c = λ∘λ + (W⁻¹Δs_a)∘(WΔz_a) − σμe.
            let mut wxi = vec![0.0; m];
            for r in nn.clone() {
                let rc = s[r] * z[r] + ds_a[r] * dz_a[r] - sigma * mu;
                wxi[r] = -rc / z[r];
            }
            if let Some(nt) = &nt {
                let lam = nt.apply(&z[sr.clone()]);
                let mut t = soc::jordan(
                    &nt.apply_inv(&ds_a[sr.clone()]),
                    &nt.apply(&dz_a[sr.clone()]),
                );
                t.iter_mut().for_each(|v| *v = -*v);
                t[0] += sigma * mu;
                let mut xi = soc::jordan_solve(&lam, &t);
                xi.iter_mut().zip(&lam).for_each(|(v, l)| *v -= l);
                let wx = nt.apply(&xi);
                for (k, r) in sr.clone().enumerate() {
                    wxi[r] = wx[k];
                }
            }
            let h: Vec<f64> = (0..m).map(|r| -rp[r] - wxi[r]).collect();
            let (dx, dz) = sys.solve(a, &w, &mrx, &h);
            let mut ds: Vec<f64> = (0..m)
                .map(|r| {
                    if nn.contains(&r) {
                        wxi[r] - w[r] * dz[r]
                    } else {
                        0.0
                    }
                })
                .collect();
            if let Some(nt) = &nt {
                let w2dz = nt.apply(&nt.apply(&dz[sr.clone()]));
                for (k, r) in sr.clone().enumerate() {
                    ds[r] = wxi[r] - w2dz[k];
                }
            }
            let alpha = (STEP_FRACTION * cones.max_step(&s, &ds, &z, &dz)).min(1.0);
            if !(alpha.is_finite()) || alpha < 1e-10 {
                return failed(iter + 1);
            }
            x.iter_mut().zip(&dx).for_each(|(v, d)| *v += alpha * d);
            z.iter_mut().zip(&dz).for_each(|(v, d)| *v += alpha * d);
            s.iter_mut().zip(&ds).for_each(|(v, d)| *v += alpha * d);
        }
        failed(self.max_iter)
    }
}
