//! The transcription as the solvers see it: scaled, with the run's counters. The
//! bounds are divided by the variable scales once; each evaluation a solver makes is
//! counted (per constraint evaluation, Jacobian, objective value or full gradient,
//! Hessian) and timed (`times.evaluation`, the Hessian's `times.hessian`) into the
//! run's [`SolveInfo`]. The `*_uncounted` evaluations are neither: the ones the
//! solvers have never counted (printing, the interior point's start and final
//! multipliers, its objective for the barrier rule).

use super::info::SolveInfo;
use super::settings::{Method, Settings};
use crate::linalg::Entries;
use crate::transcription::{ConstraintEval, NormModel, Transcription, JF_EPS};
use std::time::Instant;

/// The scaled NLP of one run: bounds, row kinds, counted evaluations, counters.
pub(crate) struct ScaledProblem<'a> {
    tr: &'a Transcription,
    pub(super) settings: &'a Settings,
    /// Scaled lower bounds.
    pub(crate) lo: Vec<f64>,
    /// Scaled upper bounds.
    pub(crate) hi: Vec<f64>,
    /// Fixed variables (equal scaled bounds).
    pub(crate) fixed: Vec<bool>,
    /// Equality rows (the first rows; the rest are inequalities c ≤ 0).
    pub(crate) n_eq: usize,
    /// The run's counters, times and diagnostics.
    pub(crate) info: SolveInfo,
    /// Start of the run (see [`ScaledProblem::start_clock`]).
    pub(super) t0: Instant,
}

/// J_f's scales in the SQP's cone model.
#[derive(Clone, Copy, Debug)]
pub(crate) struct JfScales {
    /// J_f residual scale (N/s^1.5): r̂ = r / jf_ref.
    pub jf_ref: f64,
    /// Objective weight of the cone's τ (scaled).
    pub cone_w: f64,
    /// √ε of J_f in the scale of r̂.
    pub sqrt_eps: f64,
}

impl<'a> ScaledProblem<'a> {
    /// The scaled view of `tr` for a run of `method` with `settings`.
    pub(crate) fn new(
        tr: &'a Transcription,
        settings: &'a Settings,
        method: Method,
    ) -> ScaledProblem<'a> {
        let lo: Vec<f64> = tr
            .lo
            .iter()
            .zip(&tr.var_scale)
            .map(|(l, s)| l / s)
            .collect();
        let hi: Vec<f64> = tr
            .hi
            .iter()
            .zip(&tr.var_scale)
            .map(|(h, s)| h / s)
            .collect();
        let fixed = lo.iter().zip(&hi).map(|(l, h)| l == h).collect();
        ScaledProblem {
            tr,
            settings,
            lo,
            hi,
            fixed,
            n_eq: tr.n_eq,
            info: SolveInfo {
                solved_by: method,
                ..SolveInfo::default()
            },
            t0: Instant::now(),
        }
    }

    /// Number of constraint rows.
    pub(crate) fn n_rows(&self) -> usize {
        self.tr.n_rows()
    }

    /// The weight alpha of J_f in the objective (J_f's lift and cone exist where > 0).
    pub(crate) fn alpha(&self) -> f64 {
        self.tr.params.alpha
    }

    /// Single-support intervals of the mesh.
    pub(crate) fn n_single_support(&self) -> usize {
        self.tr.params.mesh.n_ss
    }

    /// The index of T_DS among the variables.
    pub(crate) fn tds(&self) -> usize {
        self.tr.layout.tds
    }

    /// J_f's scales of the SQP's cone model.
    pub(crate) fn jf_scales(&self) -> JfScales {
        let tr = self.tr;
        let p = &tr.params;
        let jf_ref = p.weight() / tr.step_time.powf(1.5);
        JfScales {
            jf_ref,
            cone_w: p.alpha * jf_ref / tr.scales.obj,
            sqrt_eps: JF_EPS.sqrt() / jf_ref,
        }
    }

    /// The double-support controls' scale ratio at the T_DS of `xs`
    /// ([`Transcription::ds_control_ratio`]) and the factor in use.
    pub(crate) fn ds_control_ratios(&self, xs: &[f64]) -> (f64, f64) {
        let (tr, tds) = (self.tr, self.tr.layout.tds);
        (
            tr.ds_control_ratio(xs[tds] * tr.var_scale[tds]),
            tr.ds_control_factor(),
        )
    }

    /// Row `r`'s description and unit, and its violation `v` (scaled) in that unit.
    pub(super) fn describe_row(&self, r: usize, v: f64) -> (String, String, f64) {
        let tr = self.tr;
        (
            tr.rows[r].describe(),
            tr.rows[r].unit().into(),
            v * tr.row_scale[r],
        )
    }

    // --- counted and timed evaluations

    /// Constraints at `x` into `out` (with their Jacobian where `jac`).
    pub(crate) fn constraints(&mut self, x: &[f64], jac: bool, out: &mut ConstraintEval) {
        let te = Instant::now();
        self.tr.constraints(x, jac, out);
        self.info.constraint_evals += 1;
        self.info.jacobian_evals += jac as usize;
        self.info.times.evaluation += te.elapsed().as_secs_f64();
    }

    /// The scaled objective f̃ at `x`.
    pub(crate) fn objective(&mut self, x: &[f64]) -> f64 {
        let te = Instant::now();
        let f = self.tr.objective(x).0;
        self.info.objective_evals += 1;
        self.info.times.evaluation += te.elapsed().as_secs_f64();
        f
    }

    /// The objective's gradient at `x`.
    pub(crate) fn gradient(&mut self, x: &[f64]) -> Vec<f64> {
        let te = Instant::now();
        let g = self.tr.objective_gradient(x);
        self.info.objective_evals += 1;
        self.info.times.evaluation += te.elapsed().as_secs_f64();
        g
    }

    /// The gradient of the work term alone at `x` (timed; counted with the full
    /// gradient at the same point, as one objective evaluation).
    pub(crate) fn work_gradient(&mut self, x: &[f64]) -> Vec<f64> {
        let te = Instant::now();
        let mut g = vec![0.0; x.len()];
        self.tr.work_objective(x, Some(&mut g));
        self.info.times.evaluation += te.elapsed().as_secs_f64();
        g
    }

    /// J_f's residuals at `x`, their Jacobian into `jac` (timed; counted with the full
    /// gradient at the same point).
    pub(crate) fn jf_residuals(&mut self, x: &[f64], jac: &mut Entries) -> Vec<f64> {
        let te = Instant::now();
        let r = self.tr.jf_residuals(x, Some(jac));
        self.info.times.evaluation += te.elapsed().as_secs_f64();
        r
    }

    /// The Lagrangian Hessian at (`x`, `lam`) into `h` and, where alpha > 0, J_f's
    /// second-order model into `norm`.
    pub(crate) fn hessian(
        &mut self,
        x: &[f64],
        lam: &[f64],
        h: &mut Entries,
        norm: &mut NormModel,
    ) {
        let th = Instant::now();
        self.hessian_uncounted(x, lam, h, norm);
        self.info.hessian_evals += 1;
        self.info.times.hessian += th.elapsed().as_secs_f64();
    }

    /// [`ScaledProblem::hessian`] with the element-wise clipped Hessian beside it into
    /// `clipped`, from one pass over the elements (one Hessian evaluation).
    pub(crate) fn hessian_pair(
        &mut self,
        x: &[f64],
        lam: &[f64],
        h: &mut Entries,
        clipped: &mut Entries,
        norm: &mut NormModel,
    ) {
        let th = Instant::now();
        self.tr.lagrangian_hessian_pair(x, lam, h, clipped);
        if self.alpha() > 0.0 {
            self.tr.jf_norm_model(x, norm);
        }
        self.info.hessian_evals += 1;
        self.info.times.hessian += th.elapsed().as_secs_f64();
    }

    // --- uncounted evaluations

    /// The scaled objective f̃ at `x`, not counted.
    pub(crate) fn objective_uncounted(&self, x: &[f64]) -> f64 {
        self.tr.objective(x).0
    }

    /// The objective's gradient at `x`, not counted.
    pub(crate) fn gradient_uncounted(&self, x: &[f64]) -> Vec<f64> {
        self.tr.objective_gradient(x)
    }

    /// [`ScaledProblem::hessian`], neither counted nor timed.
    pub(crate) fn hessian_uncounted(
        &self,
        x: &[f64],
        lam: &[f64],
        h: &mut Entries,
        norm: &mut NormModel,
    ) {
        self.tr.lagrangian_hessian(x, lam, false, h);
        if self.alpha() > 0.0 {
            self.tr.jf_norm_model(x, norm);
        }
    }

    /// The element-wise clipped Lagrangian Hessian at (`x`, `lam`) into `h`, neither
    /// counted nor timed (the SQP's fallback model, part of its model's evaluation).
    pub(crate) fn clipped_hessian_uncounted(&self, x: &[f64], lam: &[f64], h: &mut Entries) {
        self.tr.lagrangian_hessian(x, lam, true, h);
    }
}
