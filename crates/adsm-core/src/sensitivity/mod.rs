//! Parametric sensitivities of an optimum: how J*, the 101-point vGRF, T_stance and
//! T_DS move with k, c, alpha, speed and step length, by the implicit function theorem
//! on the KKT system at the solution.
//!
//! Steps: `kkt.rs` (the active set and the reduced KKT matrix [H Aᵀ; A 0] with the exact
//! Lagrangian Hessian, factored once by dense LU and solved for every parameter),
//! `stance.rs` (the post-processing map x ↦ vgrf_101, differentiated by a dual number
//! along dx*/dp). The right-hand sides ∂θ(∇L̃, c̃) are exact
//! ([`Transcription::parameter_derivatives`]). dJ*/dp is the envelope theorem's ∂L/∂p;
//! the chain rule ∂J/∂p + ∇J·dx*/dp is reported beside it as a check of the linear
//! solve. Design and measurements: `docs/fit.md`, section Sensitivities. The report
//! types are `crate::sensitivity_report`'s (a [`Solution`] stores them).

mod kkt;
pub mod predictor;
mod sparse_kkt;
mod stance;

use crate::error::AdsmError;
use crate::guess::warm_start;
use crate::linalg::Entries;
use crate::solution::Solution;
use crate::transcription::{
    physics_at, theta, ConstraintEval, ParamDerivatives, Transcription, N_THETA,
};
use nalgebra::DMatrix;
use num_dual::Dual64;

pub use crate::sensitivity_report::{
    ParamSensitivity, Sensitivities, SensitivityStatus, SENSITIVITY_PARAMS,
};
pub use kkt::{BOUND_NEAR, MULT_ACTIVE, SINGULAR_PIVOT_RATIO};
pub use predictor::{tangent_point, CORRECTOR_STEPS, PREDICTOR_REACH};

/// A weakly active constraint moving by more than this (scaled units per relative
/// change of a parameter) makes the sensitivities [`SensitivityStatus::Degenerate`].
pub const WEAK_MOTION: f64 = 1e-8;

fn param_value(tr: &Transcription, q: usize) -> f64 {
    let p = &tr.params;
    [p.k, p.c, p.alpha, p.speed, p.step_length][q]
}

/// dθ/dp for p in [`SENSITIVITY_PARAMS`] order, θ = (k, c, T, L_step, alpha), T = L/v.
fn theta_of_params(tr: &Transcription) -> [[f64; N_THETA]; 5] {
    let p = &tr.params;
    let mut d = [[0.0; N_THETA]; 5];
    d[0][theta::K] = 1.0;
    d[1][theta::C] = 1.0;
    d[2][theta::ALPHA] = 1.0;
    d[3][theta::T] = -p.step_length / (p.speed * p.speed);
    d[4][theta::L] = 1.0;
    d[4][theta::T] = 1.0 / p.speed;
    d
}

/// The sensitivities of `sol` (its parameters, mesh and stored multipliers). An input
/// error only where the solution's arrays do not fit its own mesh; a failed solve or a
/// singular KKT matrix is a status.
pub fn sensitivities(sol: &Solution) -> Result<Sensitivities, AdsmError> {
    if !sol.status.is_success() {
        return Ok(Sensitivities::failed(
            SensitivityStatus::NotConverged,
            format!("the solve ended {:?}: no sensitivities", sol.status),
        ));
    }
    let at = AtSolution::new(sol)?;
    let inp = at.kkt_input();
    let set = kkt::active_set(&inp, at.tr.layout.tds);
    let fac = match kkt::factor(&inp, set) {
        Ok(f) => f,
        Err(failed) => {
            let (set, ratio) = *failed;
            return Ok(at.singular(&set, ratio));
        }
    };
    let solves = ThetaSolves::new(&at, &fac);
    let (params, moved) = at.per_parameter(&fac, &solves);
    Ok(at.report(&fac, params, &moved, solves.worst_res))
}

/// A solution in the solver's scaled variables, with the derivatives there.
struct AtSolution<'s> {
    tr: Transcription,
    /// Row and bound multipliers (scaled).
    lam: &'s [f64],
    zb: &'s [f64],
    /// The physical and the scaled point.
    x: Vec<f64>,
    xs: Vec<f64>,
    /// Constraint values (the Jacobian dense in `jac`).
    ev: ConstraintEval,
    jac: DMatrix<f64>,
    /// Objective gradient and exact Lagrangian Hessian (dense).
    grad: Vec<f64>,
    hess: DMatrix<f64>,
    /// Scaled stationarity |∇f̃ + Aᵀλ̃ + z̃|∞.
    stat: f64,
    /// Scaled bounds.
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl<'s> AtSolution<'s> {
    /// The transcription of `sol`'s problem (its scale factor) and the values,
    /// Jacobian, gradient and exact Hessian at its point; an input error where its
    /// arrays do not fit its mesh.
    fn new(sol: &'s Solution) -> Result<AtSolution<'s>, AdsmError> {
        sol.params.validate()?;
        sol.trajectory.validate().map_err(AdsmError::InvalidGuess)?;
        let mut tr = Transcription::new(&sol.params);
        tr.set_ds_control_factor(sol.ds_control_factor);
        let n = tr.layout.n_var;
        let m = tr.n_rows();
        if sol.multipliers.len() != m || sol.bound_multipliers.len() != n {
            return Err(AdsmError::InvalidGuess(format!(
                "the solution's multipliers ({} rows, {} bounds) do not fit its mesh ({m} rows, {n} variables)",
                sol.multipliers.len(),
                sol.bound_multipliers.len()
            )));
        }
        let x = warm_start(&tr, &sol.trajectory);
        let xs = tr.scale(&x);
        let (lam, zb) = (&sol.multipliers, &sol.bound_multipliers);

        // scaled values, Jacobian, gradient, exact Hessian
        let mut ev = ConstraintEval::default();
        tr.constraints(&xs, true, &mut ev);
        let mut jac = DMatrix::<f64>::zeros(m, n);
        for ((&r, &c), &v) in ev.jac.rows.iter().zip(&ev.jac.cols).zip(&ev.jac.vals) {
            jac[(r, c)] += v;
        }
        let grad = tr.objective_gradient(&xs);
        let hess = exact_hessian(&tr, &xs, lam);
        let mut stat = 0.0f64;
        for i in 0..n {
            if tr.lo[i] == tr.hi[i] {
                continue;
            }
            let r: f64 = grad[i] + (0..m).map(|r| jac[(r, i)] * lam[r]).sum::<f64>() + zb[i];
            stat = stat.max(r.abs());
        }
        let scaled =
            |b: &[f64]| -> Vec<f64> { b.iter().zip(&tr.var_scale).map(|(a, s)| a / s).collect() };
        let (lo, hi) = (scaled(&tr.lo), scaled(&tr.hi));
        Ok(AtSolution {
            tr,
            lam,
            zb,
            x,
            xs,
            ev,
            jac,
            grad,
            hess,
            stat,
            lo,
            hi,
        })
    }

    /// The KKT system's inputs.
    fn kkt_input(&self) -> kkt::KktInput<'_> {
        kkt::KktInput {
            hess: &self.hess,
            jac: &self.jac,
            at: kkt::AtPoint {
                c: &self.ev.c,
                lam: self.lam,
                zb: self.zb,
                xs: &self.xs,
                lo: &self.lo,
                hi: &self.hi,
                n_eq: self.tr.n_eq,
                indicator: false,
            },
        }
    }

    /// One line on the active set `s`.
    fn summary(&self, s: &kkt::ActiveSet) -> String {
        format!(
            "{} equality rows, {} active inequalities, {} active bounds, {} weakly active, {} rows dropped",
            self.tr.n_eq,
            s.active_ineq,
            s.bounds,
            s.weak_bounds.len() + s.weak_rows.len(),
            s.dropped
        )
    }

    /// The report where the KKT matrix on the active set `set` is singular (LU pivot
    /// ratio `ratio`).
    fn singular(&self, set: &kkt::ActiveSet, ratio: f64) -> Sensitivities {
        let mut s = Sensitivities::failed(
            SensitivityStatus::Singular,
            format!(
                "the KKT matrix on the active set is singular (pivot ratio {ratio:.1e}); {}",
                self.summary(set)
            ),
        );
        s.active_inequalities = set.active_ineq;
        s.active_bounds = set.bounds;
        s.weakly_active = set.weak_bounds.len() + set.weak_rows.len();
        s.kkt_size = set.free.len() + set.rows.len();
        s.pivot_ratio = ratio;
        s.stationarity = self.stat;
        s
    }

    /// Each parameter's sensitivities (in [`SENSITIVITY_PARAMS`] order), and which of
    /// the weakly active constraints (bounds, then rows) the solution moves per
    /// relative change of some parameter.
    fn per_parameter(
        &self,
        fac: &kkt::Factored,
        solves: &ThetaSolves,
    ) -> (Vec<ParamSensitivity>, Vec<bool>) {
        let tr = &self.tr;
        let n = tr.layout.n_var;
        let (pd, dx_th) = (&solves.pd, &solves.dx_th);
        let base = tr.physics();
        let th = tr.theta();
        let weight = tr.params.weight();
        let j0 = tr.scales.obj;
        let mut params = Vec::with_capacity(5);
        // weakly active constraints that the solution moves (per relative change of p)
        let mut moved = vec![false; fac.set.weak_bounds.len() + fac.set.weak_rows.len()];
        for (q, dth) in theta_of_params(tr).iter().enumerate() {
            let dxs: Vec<f64> = (0..n)
                .map(|i| (0..N_THETA).map(|j| dth[j] * dx_th[j][i]).sum())
                .collect();
            let pv = param_value(tr, q).abs().max(1e-6);
            let nb = fac.set.weak_bounds.len();
            for (w, &i) in fac.set.weak_bounds.iter().enumerate() {
                moved[w] |= (dxs[i] * pv).abs() > WEAK_MOTION;
            }
            for (w, &r) in fac.set.weak_rows.iter().enumerate() {
                let dcr: f64 = (0..N_THETA).map(|j| dth[j] * pd.dc[r][j]).sum();
                let lin: f64 = (0..n).map(|i| self.jac[(r, i)] * dxs[i]).sum::<f64>() + dcr;
                moved[nb + w] |= (lin * pv).abs() > WEAK_MOTION;
            }
            let xd: Vec<Dual64> = (0..n)
                .map(|i| Dual64::new(self.x[i], dxs[i] * tr.var_scale[i]))
                .collect();
            let thd = [0, 1, 2, 3].map(|j| Dual64::new(th[j], dth[j]));
            let (v101, t_stance) = if tr.fast {
                let ph = physics_at(&base, thd);
                stance::vgrf_101(&ph, &tr.layout, &xd, weight)
            } else {
                stance::vgrf_101_generic(tr, &xd, thd)
            };
            let dot = |v: &[f64; N_THETA]| (0..N_THETA).map(|j| dth[j] * v[j]).sum::<f64>();
            let value = param_value(tr, q);
            params.push(ParamSensitivity {
                param: SENSITIVITY_PARAMS[q].to_string(),
                value,
                dj: j0 * dot(&solves.dl_th),
                dj_chain: j0 * dot(&solves.dj_chain_th),
                dt_ds: dxs[tr.layout.tds] * tr.var_scale[tr.layout.tds],
                dt_stance: t_stance.eps,
                dvgrf_101: v101.iter().map(|v| v.eps).collect(),
            });
        }
        (params, moved)
    }

    /// The report of the computed `params`: singular where a value is not finite,
    /// else ok or degenerate (T_DS on its upper bound, or a weakly active constraint
    /// that the solution moves, `moved`), with a note on the active set and the
    /// conditioning (`worst_res`, the linear solves' largest residual).
    fn report(
        &self,
        fac: &kkt::Factored,
        params: Vec<ParamSensitivity>,
        moved: &[bool],
        worst_res: f64,
    ) -> Sensitivities {
        let set = &fac.set;
        let finite = params.iter().all(|p| {
            p.dj.is_finite() && p.dj_chain.is_finite() && p.dvgrf_101.iter().all(|v| v.is_finite())
        });
        if !finite {
            return Sensitivities::failed(
                SensitivityStatus::Singular,
                format!(
                    "the KKT solve gave non-finite values; {}",
                    self.summary(set)
                ),
            );
        }
        let mut note = format!(
            "{}; KKT {}x{}, pivot ratio {:.1e}, solve residual {:.1e}",
            self.summary(set),
            set.free.len() + set.rows.len(),
            set.free.len() + set.rows.len(),
            fac.pivot_ratio,
            worst_res
        );
        if set.upper_tds {
            note.push_str("; T_DS is on its upper bound 0.9·T (held fixed)");
        }
        let weak_moved = moved.iter().filter(|&&m| m).count();
        if weak_moved > 0 {
            note.push_str(&format!(
                "; {weak_moved} weakly active constraints move with a parameter (one-sided derivatives)"
            ));
        }
        let status = if weak_moved > 0 || set.upper_tds {
            SensitivityStatus::Degenerate
        } else {
            SensitivityStatus::Ok
        };
        Sensitivities {
            status,
            note,
            params,
            active_inequalities: set.active_ineq,
            active_bounds: set.bounds,
            weakly_active: set.weak_bounds.len() + set.weak_rows.len(),
            kkt_size: set.free.len() + set.rows.len(),
            pivot_ratio: fac.pivot_ratio,
            solve_residual: worst_res,
            stationarity: self.stat,
        }
    }
}

/// The KKT system solved once per θ, and J's derivatives along θ.
struct ThetaSolves {
    /// The parameter derivatives ∂θ(∇L̃, c̃, f̃) at the solution.
    pd: ParamDerivatives,
    /// dx̃/dθ_j per θ.
    dx_th: Vec<Vec<f64>>,
    /// The solves' largest relative residual.
    worst_res: f64,
    /// Explicit ∂L̃/∂θ (envelope).
    dl_th: [f64; N_THETA],
    /// ∂f̃/∂θ + ∇f̃·dx̃/dθ (chain).
    dj_chain_th: [f64; N_THETA],
}

impl ThetaSolves {
    /// One solve of the factored system `fac` per θ at the solution `at`.
    fn new(at: &AtSolution, fac: &kkt::Factored) -> ThetaSolves {
        let (lam, grad) = (at.lam, &at.grad);
        let pd = at.tr.parameter_derivatives(&at.xs, lam);
        let mut dx_th = Vec::with_capacity(N_THETA);
        let mut worst_res = 0.0f64;
        for j in 0..N_THETA {
            let dg: Vec<f64> = pd.dgrad.iter().map(|v| v[j]).collect();
            let dc: Vec<f64> = pd.dc.iter().map(|v| v[j]).collect();
            let (dx, _dl, res) = fac.solve(&dg, &dc);
            worst_res = worst_res.max(res);
            dx_th.push(dx);
        }
        let dl_th: [f64; N_THETA] = std::array::from_fn(|j| {
            pd.df[j] + lam.iter().zip(&pd.dc).map(|(l, d)| l * d[j]).sum::<f64>()
        });
        let dj_chain_th: [f64; N_THETA] = std::array::from_fn(|j| {
            pd.df[j] + grad.iter().zip(&dx_th[j]).map(|(g, d)| g * d).sum::<f64>()
        });
        ThetaSolves {
            pd,
            dx_th,
            worst_res,
            dl_th,
            dj_chain_th,
        }
    }
}

/// The exact Hessian of the scaled Lagrangian, dense: the element Hessians
/// ([`Transcription::lagrangian_hessian`]) plus the curvature of J_f's norm,
/// a·Jᵀ(I − u·uᵀ)·J with a = alpha/(J0·J_f), u = r/J_f, J = ∂r/∂x̃.
fn exact_hessian(tr: &Transcription, xs: &[f64], lam: &[f64]) -> DMatrix<f64> {
    let n = tr.layout.n_var;
    let mut e = Entries::default();
    tr.lagrangian_hessian(xs, lam, false, &mut e);
    let mut h = DMatrix::<f64>::zeros(n, n);
    for ((&r, &c), &v) in e.rows.iter().zip(&e.cols).zip(&e.vals) {
        h[(r, c)] += v;
        if r != c {
            h[(c, r)] += v;
        }
    }
    let a = tr.params.alpha;
    if a > 0.0 {
        let mut je = Entries::default();
        let r = tr.jf_residuals(xs, Some(&mut je));
        let jf = Transcription::jf_from_residuals(&r);
        let coef = a / (tr.scales.obj * jf);
        let mut jd = DMatrix::<f64>::zeros(r.len(), n);
        for ((&row, &col), &v) in je.rows.iter().zip(&je.cols).zip(&je.vals) {
            jd[(row, col)] += v;
        }
        let u = nalgebra::DVector::from_iterator(r.len(), r.iter().map(|v| v / jf));
        let jtu = jd.transpose() * &u;
        let jtj = jd.transpose() * &jd;
        h += (jtj - &jtu * jtu.transpose()) * coef;
    }
    h
}
