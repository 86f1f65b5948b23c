//! A primal–dual interior-point method for the subproblems, with the bound rows
//! eliminated from its linear systems.
//!
//! Clarabel factors the KKT system of the whole standard form every iteration: one
//! row per constraint *and two rows per free variable* for the step box, so about
//! 3165 unknowns for 814 variables at the default mesh. Here the single-entry rows
//! (the bounds) leave the Newton system as diagonal terms, as in an interior point
//! with native bounds, so about 1547 unknowns are factored (`newton_system.rs`); J_f's
//! second-order cone is scaled by Nesterov–Todd (`soc.rs`). Each iteration is
//! Mehrotra's predictor–corrector: one factorization and two solves, the corrector's
//! refined (the predictor's direction only sets the centring: refining it cost 14 %
//! more per iteration for the same iterations, measured over the cost-model set).
//!
//! Termination follows Clarabel's criteria (relative primal and dual residuals and
//! the duality gap, absolute or relative, below the subproblem tolerance). Where it
//! stops short (iteration limit, a stalled step, infeasible data) it reports
//! `Failed` and the next solver of the chain, Clarabel, takes the subproblem.

use super::newton_system::{a_and_at_mul, dot, norm2, sym_mul, Reduced, Soc};
use super::soc;
use super::solver::{QpProblem, QpSetup, QpSolution, QpSolver, QpStatus};
use super::working_set::ActiveSet;
use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

/// Fraction of the step to the boundary of the cone.
const STEP_FRACTION: f64 = 0.99;

/// The largest second-order cone solved here. Its rows stay in the Newton system
/// with the dense block −W², whose factorization grows like its dimension cubed:
/// J_f's cone has 81 / 161 / 321 rows at the meshes (20, 40) / (40, 80) / (80, 160),
/// and at 321 the solve took 7.8 s against 6.4 s with Clarabel on the cone
/// (cost-model set, 1.25 m/s cold), while at 161 it saved 11 %. Larger cones go to
/// Clarabel, whose sparse form of W² does not grow so.
const MAX_SOC_DIM: usize = 200;

/// Floor of the multipliers a start takes over from the last subproblem of its
/// structure (the SQP's consecutive subproblems are close). Over the cost-model set:
/// 3313 interior-point iterations from z = 1, 2844 with this floor, 2943 with 0.1
/// (whose path at the (80, 160) mesh took 38 SQP iterations against 34), 2990 with
/// 0.3; 0.01 (2731) took the alpha = 0, k = 5e4 point to another optimum.
const WARM_Z_FLOOR: f64 = 0.05;

/// Iteration limit of this method (Clarabel, after it, has the structure's own).
const MAX_ITER: u32 = 60;

/// The interior-point method as a [`QpSolver`] for one structure of zero,
/// nonnegative and at most one second-order cone, in that row order.
pub(crate) struct InteriorPointQp {
    n_zero: usize,
    soc: Option<Soc>,
    tol: f64,
    max_iter: u32,
    sys: Option<Reduced>,
    /// The multipliers of this structure's last solved subproblem.
    last_z: Option<Vec<f64>>,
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
            last_z: None,
        })
    }
}

/// The largest α ≤ 1 with v + α dv ≥ 0 on `range`. Without a branch per row: the
/// signs of dv are as good as random, and their mispredictions cost more than the
/// divisions (the minimum of the same ratios, so the same α).
fn max_step(v: &[f64], dv: &[f64], range: std::ops::Range<usize>) -> f64 {
    v[range.clone()]
        .iter()
        .zip(&dv[range])
        .map(|(&v, &d)| if d < 0.0 { -v / d } else { f64::INFINITY })
        .fold(1.0f64, f64::min)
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
    /// The mean complementarity μ = sᵀz / degree over the cone's rows (0 without any).
    fn mean_compl(&self, s: &[f64], z: &[f64]) -> f64 {
        let degree = self.degree();
        if degree > 0 {
            dot(&s[self.n_zero..], &z[self.n_zero..]) / degree as f64
        } else {
            0.0
        }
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
    /// The cone's unit element over all m rows: 1 on the nonnegative rows, e₁ on the
    /// second-order cone, 0 on the equalities.
    fn unit(&self, m: usize) -> Vec<f64> {
        let mut v = vec![0.0; m];
        v[self.n_zero..self.nn_end]
            .iter_mut()
            .for_each(|x| *x = 1.0);
        if let Some(c) = self.soc {
            v[c.start] = 1.0;
        }
        v
    }
    /// Move v's cone part into the interior: each nonnegative entry to at least 1,
    /// and where the second-order part is not inside, v₀ shifted to the margin
    /// v₀ − ‖v₁‖ = 1.
    fn floor_inside(&self, v: &mut [f64]) {
        v[self.n_zero..self.nn_end]
            .iter_mut()
            .for_each(|x| *x = x.max(1.0));
        let r = self.soc_range();
        if !r.is_empty() {
            let mg = soc::margin(&v[r.clone()]);
            if mg <= 0.0 {
                v[r.start] += 1.0 - mg;
            }
        }
    }
}

/// A direction of the interior point: (Δx, Δz, Δs), with the rows' right-hand side
/// `h` of its Newton system as work space.
struct Direction {
    dx: Vec<f64>,
    dz: Vec<f64>,
    ds: Vec<f64>,
    h: Vec<f64>,
}

impl Direction {
    fn new(n: usize, m: usize) -> Direction {
        Direction {
            dx: vec![0.0; n],
            dz: vec![0.0; m],
            ds: vec![0.0; m],
            h: vec![0.0; m],
        }
    }
}

/// One solve of the Newton system for the target Wξ (`wxi`, per row) into `out`: the
/// rows' right-hand side is `−r_p − Wξ`, and the slack step `Δs = Wξ − W²Δz` (W² = w
/// on the nonnegative rows, the NT scaling's on the cone, 0 on the equalities),
/// refined where `refine`.
#[allow(clippy::too_many_arguments)]
fn newton_step(
    sys: &mut Reduced,
    a: &CscMatrix<f64>,
    w: &[f64],
    nt: Option<&soc::NtScaling>,
    cones: &Cones,
    mrx: &[f64],
    rp: &[f64],
    wxi: &[f64],
    refine: bool,
    out: &mut Direction,
) {
    let m = rp.len();
    let Direction { dx, dz, ds, h } = out;
    for r in 0..m {
        h[r] = -rp[r] - wxi[r];
    }
    sys.solve(a, w, mrx, h, refine, dx, dz);
    let nn = cones.n_zero..cones.nn_end;
    for r in 0..m {
        ds[r] = if nn.contains(&r) {
            wxi[r] - w[r] * dz[r]
        } else {
            0.0
        };
    }
    if let Some(nt) = nt {
        let sr = cones.soc_range();
        let w2dz = nt.apply(&nt.apply(&dz[sr.clone()]));
        for (k, r) in sr.enumerate() {
            ds[r] = wxi[r] - w2dz[k];
        }
    }
}

/// The interior point's iterate: (x, z, s).
struct Point {
    x: Vec<f64>,
    z: Vec<f64>,
    s: Vec<f64>,
}

impl Point {
    /// The start: x = 0 (the SQP's own iterate, d = 0), s = b floored at the cone's
    /// unit element, z = that unit element, or on the nonnegative rows the last
    /// subproblem's z (`last_z`) floored at [`WARM_Z_FLOOR`]. Over the cost-model set,
    /// with z = 1 everywhere, this took 3313 interior-point iterations, against 3499
    /// with s = b shifted by one constant and 3897 with Clarabel's start (the solve with
    /// unit weights on the cone rows, which costs a factorization more).
    fn start(b: &[f64], cones: &Cones, last_z: Option<&[f64]>, n: usize) -> Point {
        let m = b.len();
        let x = vec![0.0; n];
        let mut z = cones.unit(m);
        if let Some(last) = last_z.filter(|v| v.len() == m) {
            for r in cones.n_zero..cones.nn_end {
                z[r] = last[r].max(WARM_Z_FLOOR);
            }
        }
        let mut s: Vec<f64> = vec![0.0; m];
        s[cones.n_zero..].copy_from_slice(&b[cones.n_zero..]);
        cones.floor_inside(&mut s);
        Point { x, z, s }
    }

    /// Move along `d` by the fraction [`STEP_FRACTION`] of the step to the cone's
    /// boundary (at most 1); false where that step is not finite or below 1e-10.
    fn take(&mut self, d: &Direction, cones: &Cones) -> bool {
        let alpha = (STEP_FRACTION * cones.max_step(&self.s, &d.ds, &self.z, &d.dz)).min(1.0);
        if !(alpha.is_finite()) || alpha < 1e-10 {
            return false;
        }
        self.x
            .iter_mut()
            .zip(&d.dx)
            .for_each(|(v, d)| *v += alpha * d);
        self.z
            .iter_mut()
            .zip(&d.dz)
            .for_each(|(v, d)| *v += alpha * d);
        self.s
            .iter_mut()
            .zip(&d.ds)
            .for_each(|(v, d)| *v += alpha * d);
        true
    }

    /// The solution at this iterate after `iterations`.
    fn solved(self, iterations: u32) -> QpSolution {
        QpSolution {
            status: QpStatus::Solved,
            x: self.x,
            z: self.z,
            s: self.s,
            iterations,
            active: None,
            kkt_factorizations: 0,
        }
    }
}

/// A failed solve of `n` variables and `m` rows after `iterations`.
fn failed(n: usize, m: usize, iterations: u32) -> QpSolution {
    QpSolution {
        status: QpStatus::Failed,
        x: vec![f64::NAN; n],
        z: vec![0.0; m],
        s: Vec::new(),
        iterations,
        active: None,
        kkt_factorizations: 0,
    }
}

/// The residuals' measures of Clarabel's termination criteria.
struct Residuals {
    /// Relative primal and dual residuals.
    res_p: f64,
    res_d: f64,
    /// Absolute and relative duality gap.
    gap_abs: f64,
    gap_rel: f64,
}

impl Residuals {
    fn finite(&self) -> bool {
        self.res_p.is_finite() && self.res_d.is_finite() && self.gap_abs.is_finite()
    }

    /// The gap (absolute or relative) and both residuals below `tol`.
    fn converged(&self, tol: f64) -> bool {
        (self.gap_abs < tol || self.gap_rel < tol) && self.res_p < tol && self.res_d < tol
    }
}

/// The scaling of the iterate's cone: NT on the second-order cone (the nonnegative
/// rows' w = s/z is in [`Work::w`]).
struct Scaling {
    nt: Option<soc::NtScaling>,
}

/// One solve's work space: the residuals, the scaling's diagonal and the Newton
/// system's right-hand sides, the predictor's and the corrector's directions.
struct Work {
    norm_q: f64,
    norm_b: f64,
    px: Vec<f64>,
    atz: Vec<f64>,
    ax: Vec<f64>,
    /// Dual residual r_x = Px + q + Aᵀz, its negative, primal residual r_p = Ax + s − b.
    rx: Vec<f64>,
    mrx: Vec<f64>,
    rp: Vec<f64>,
    /// w = s/z on the nonnegative rows, and the NT scaling's W² (upper triangle).
    w: Vec<f64>,
    w2: Vec<f64>,
    /// The targets Wξ of the predictor and the corrector.
    wxi_a: Vec<f64>,
    wxi: Vec<f64>,
    affine: Direction,
    step: Direction,
}

impl Work {
    fn new(qp: &QpProblem) -> Work {
        let (n, m) = (qp.a.n, qp.a.m);
        Work {
            norm_q: norm2(qp.q),
            norm_b: norm2(qp.b),
            px: vec![0.0; n],
            atz: vec![0.0; n],
            ax: vec![0.0; m],
            rx: vec![0.0; n],
            mrx: vec![0.0; n],
            rp: vec![0.0; m],
            w: vec![0.0; m],
            w2: Vec::new(),
            wxi_a: vec![0.0; m],
            wxi: vec![0.0; m],
            affine: Direction::new(n, m),
            step: Direction::new(n, m),
        }
    }

    /// The residuals at `pt` and their measures.
    fn residuals(&mut self, qp: &QpProblem, pt: &Point) -> Residuals {
        let (p, q, a, b) = (qp.p, qp.q.as_slice(), qp.a, qp.b.as_slice());
        let (n, m) = (a.n, a.m);
        let Point { x, z, s } = pt;
        let Work {
            norm_q,
            norm_b,
            px,
            atz,
            ax,
            rx,
            rp,
            ..
        } = self;
        sym_mul(p, x, px);
        a_and_at_mul(a, x, z, ax, atz);
        for j in 0..n {
            rx[j] = px[j] + q[j] + atz[j];
        }
        for r in 0..m {
            rp[r] = ax[r] + s[r] - b[r];
        }
        let xpx = dot(x, px);
        let cost_p = 0.5 * xpx + dot(q, x);
        let cost_d = -0.5 * xpx - dot(b, z);
        let (nx, nz, ns) = (norm2(x), norm2(z), norm2(s));
        let gap_abs = (cost_p - cost_d).abs();
        Residuals {
            res_p: norm2(rp) / (*norm_b + nx + ns).max(1.0),
            res_d: norm2(rx) / (*norm_q + nx + nz).max(1.0),
            gap_abs,
            gap_rel: gap_abs / cost_p.abs().min(cost_d.abs()).max(1.0),
        }
    }

    /// The scaling at `pt` and the Newton system factored with it; `None` where the
    /// cone's scaling or the factorization fails.
    fn scale_and_factor(
        &mut self,
        sys: &mut Reduced,
        a: &CscMatrix<f64>,
        pt: &Point,
        cones: &Cones,
    ) -> Option<Scaling> {
        let (s, z) = (&pt.s, &pt.z);
        for r in cones.n_zero..cones.nn_end {
            self.w[r] = s[r] / z[r];
        }
        let sr = cones.soc_range();
        let nt = if sr.is_empty() {
            None
        } else {
            Some(soc::NtScaling::new(&s[sr.clone()], &z[sr])?)
        };
        if let Some(nt) = &nt {
            self.w2 = nt.squared_upper();
        }
        if !sys.factor(a, &self.w, &self.w2) {
            return None;
        }
        self.mrx.iter_mut().zip(&self.rx).for_each(|(v, r)| *v = -r);
        Some(Scaling { nt })
    }

    // Newton system: P Δx + AᵀΔz = −r_x, A Δx + Δs = −r_p and the linearized
    // complementarity λ∘(W⁻¹Δs + WΔz) = −r_c, with W the scaling (√(s/z) on
    // the nonnegative rows, NT on the cone) and λ = W z. With
    // ξ = λ \ (−r_c): Δs = Wξ − W²Δz, so A Δx − W²Δz = −r_p − Wξ.

    /// The predictor (affine scaling, r_c = λ∘λ: ξ = −λ, Wξ = −s) into
    /// [`Work::affine`], and the centring σ = (μ_a/μ)³ (at most 1) it implies, `mu`
    /// the mean complementarity at `pt`.
    fn predictor(
        &mut self,
        sys: &mut Reduced,
        a: &CscMatrix<f64>,
        sc: &Scaling,
        cones: &Cones,
        pt: &Point,
        mu: f64,
    ) -> f64 {
        let (s, z, n_zero) = (&pt.s, &pt.z, cones.n_zero);
        let m = s.len();
        for (r, v) in self.wxi_a.iter_mut().enumerate() {
            *v = if r < n_zero { 0.0 } else { -s[r] };
        }
        let nt = sc.nt.as_ref();
        let (mrx, rp) = (&self.mrx, &self.rp);
        newton_step(
            sys,
            a,
            &self.w,
            nt,
            cones,
            mrx,
            rp,
            &self.wxi_a,
            false,
            &mut self.affine,
        );
        let (dz_a, ds_a) = (&self.affine.dz, &self.affine.ds);
        let alpha_a = cones.max_step(s, ds_a, z, dz_a);
        let degree = cones.degree();
        let mu_a = if degree > 0 {
            (n_zero..m)
                .map(|r| (s[r] + alpha_a * ds_a[r]) * (z[r] + alpha_a * dz_a[r]))
                .sum::<f64>()
                / degree as f64
        } else {
            0.0
        };
        if mu > 0.0 {
            (mu_a / mu).powi(3).min(1.0)
        } else {
            0.0
        }
    }

    /// The corrector (centring and second-order term:
    /// r_c = λ∘λ + (W⁻¹Δs_a)∘(WΔz_a) − σμe) into [`Work::step`], refined.
    #[allow(clippy::too_many_arguments)]
    fn corrector(
        &mut self,
        sys: &mut Reduced,
        a: &CscMatrix<f64>,
        sc: &Scaling,
        cones: &Cones,
        pt: &Point,
        sigma: f64,
        mu: f64,
    ) {
        let (s, z) = (&pt.s, &pt.z);
        let (dz_a, ds_a) = (&self.affine.dz, &self.affine.ds);
        let wxi = &mut self.wxi;
        wxi.iter_mut().for_each(|v| *v = 0.0);
        for r in cones.n_zero..cones.nn_end {
            let rc = s[r] * z[r] + ds_a[r] * dz_a[r] - sigma * mu;
            wxi[r] = -rc / z[r];
        }
        if let Some(nt) = &sc.nt {
            let sr = cones.soc_range();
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
            for (k, r) in sr.enumerate() {
                wxi[r] = wx[k];
            }
        }
        let nt = sc.nt.as_ref();
        let (mrx, rp) = (&self.mrx, &self.rp);
        newton_step(
            sys,
            a,
            &self.w,
            nt,
            cones,
            mrx,
            rp,
            &self.wxi,
            true,
            &mut self.step,
        );
    }
}

impl QpSolver for InteriorPointQp {
    fn seed(&mut self, z: &[f64]) {
        if self.last_z.is_none() {
            self.last_z = Some(z.to_vec());
        }
    }

    /// Mehrotra's predictor–corrector from [`Point::start`] until Clarabel's criteria
    /// hold ([`Residuals::converged`]), at most `max_iter` iterations.
    fn solve(&mut self, qp: &QpProblem, _guess: Option<&ActiveSet>) -> QpSolution {
        let (p, a) = (qp.p, qp.a);
        let (n, m, n_zero, soc) = (a.n, a.m, self.n_zero, self.soc);
        let sys = self
            .sys
            .get_or_insert_with(|| Reduced::new(p, a, n_zero, soc));
        sys.load(p, a);
        let cones = Cones {
            n_zero,
            nn_end: soc.map(|c| c.start).unwrap_or(m),
            soc,
        };
        let mut pt = Point::start(qp.b, &cones, self.last_z.as_deref(), n);
        let mut work = Work::new(qp);
        for iter in 0..=self.max_iter {
            let res = work.residuals(qp, &pt);
            if !res.finite() {
                return failed(n, m, iter);
            }
            if res.converged(self.tol) {
                self.last_z = Some(pt.z.clone());
                return pt.solved(iter);
            }
            if iter == self.max_iter {
                break;
            }
            let mu = cones.mean_compl(&pt.s, &pt.z);
            let Some(sc) = work.scale_and_factor(sys, a, &pt, &cones) else {
                return failed(n, m, iter);
            };
            let sigma = work.predictor(sys, a, &sc, &cones, &pt, mu);
            work.corrector(sys, a, &sc, &cones, &pt, sigma, mu);
            if !pt.take(&work.step, &cones) {
                return failed(n, m, iter + 1);
            }
        }
        failed(n, m, self.max_iter)
    }
}
