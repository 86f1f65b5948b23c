//! The quadratic model of one iteration: the Lagrangian Hessian made convex (see
//! [`crate::convexify`]), at alpha = 0 with the secant correction of the clipped
//! fallback, and the multipliers of the augmented model mapped back.

use super::solver::Sqp;
use super::state::{Evaluation, Iterate, Workspace};
use crate::convexify::{secant_downdate, Convexifier, Model as HessModel};
use crate::linalg::Entries;
use crate::qp::QpResult;
use std::time::Instant;

/// Scaled distance at which a bound or inequality counts as active.
const BOUND_ACTIVE: f64 = 1e-7;

/// The model an iteration built.
pub(super) struct QuadModel {
    /// Augmented (with its ρ) or clipped.
    pub model: HessModel,
    /// The clipped model carries the secant correction (its entries are
    /// [`Workspace::secant_entries`]).
    pub secant: bool,
    /// Rows the augmented term spans (1 or 0).
    pub row_w: Vec<f64>,
    /// Bounds it spans (1 or 0).
    pub var_w: Vec<f64>,
}

impl Sqp<'_> {
    /// Build this iteration's model at the iterate into the workspace.
    pub(super) fn quadratic_model(
        &mut self,
        it: &Iterate,
        e: &Evaluation,
        w: &mut Workspace,
    ) -> QuadModel {
        let st = self.settings;
        let (xs, lam) = (&it.xs, &it.lam);
        let n = xs.len();
        let alpha = self.nlp.alpha();
        // Where the fallback model is expected (a retry, or the last iteration found
        // no ρ), both Hessians come from one pass over the elements.
        let mut clipped_pre: Option<Entries> = None;
        if it.retry_clipped || w.convex.as_ref().is_some_and(|c| c.expects_fallback()) {
            let mut h = Entries::default();
            self.nlp
                .hessian_pair(xs, lam, &mut w.hess, &mut h, &mut w.norm);
            clipped_pre = Some(h);
        } else {
            self.nlp.hessian(xs, lam, &mut w.hess, &mut w.norm);
        }
        // (the Hessian's evaluation is timed by `crate::nlp`, its convexification here)
        let th = Instant::now();
        let tds = self.nlp.tds();
        let conv = w
            .convex
            .get_or_insert_with(|| Convexifier::new(n, tds, &w.hess, &w.norm.curvature, &e.ev.jac));
        let (row_w, var_w) = self.augmented_span(it, e);
        let nlp = &self.nlp;
        let model = conv.build(
            !it.retry_clipped,
            &w.hess,
            &w.norm.curvature,
            &e.ev.jac,
            &row_w,
            &var_w,
            st.hessian_reg,
            || {
                clipped_pre.unwrap_or_else(|| {
                    let mut h = Entries::default();
                    nlp.clipped_hessian_uncounted(xs, lam, &mut h);
                    h
                })
            },
        );
        if model == HessModel::Clipped {
            self.nlp.info.clipped_models += 1;
        }
        // Secant correction of the clipped model (alpha = 0, where J_f has no cone):
        // along the last step the clipped model over-estimates the Lagrangian's
        // curvature, and without it the iterates drift in short full steps for
        // hundreds of iterations (see `convexify::secant_downdate`). Curvature
        // b = Δxᵀ(∇L(x) − ∇L(x − Δx)), both at the current λ.
        let secant = model == HessModel::Clipped
            && alpha == 0.0
            && it.last_step.as_ref().is_some_and(|prev| {
                secant_model(
                    xs,
                    prev,
                    &e.grad_full,
                    &e.ev.jac,
                    lam,
                    conv,
                    st.hessian_reg,
                    &mut w.secant_entries,
                    &mut w.secant_row,
                )
            });
        self.nlp.info.secant_models += secant as usize;
        self.nlp.info.times.hessian += th.elapsed().as_secs_f64();
        QuadModel {
            model,
            secant,
            row_w,
            var_w,
        }
    }

    /// The rows and bounds the augmented term spans: equality rows, inequality rows
    /// at zero or with a positive multiplier, and bounds within BOUND_ACTIVE that hold
    /// exactly or carry a multiplier. On that set the reduced Hessian is positive
    /// definite at a strict local minimum, so a finite ρ makes the whole model PSD. (A
    /// near bound without multiplier is one the last step left: ρ on it pins the
    /// variable, and exact subproblem solves then crept off it by ρ⁻¹|∇L| per
    /// iteration: k = 5e3 at alpha = 0 took 1000 iterations at steps of 4e-9.)
    fn augmented_span(&self, it: &Iterate, e: &Evaluation) -> (Vec<f64>, Vec<f64>) {
        let nlp = &self.nlp;
        let (xs, lam, zb) = (&it.xs, &it.lam, &it.zb);
        let row_w: Vec<f64> = (0..nlp.n_rows())
            .map(|r| {
                let active = r < nlp.n_eq || lam[r] > 1e-8 || e.ev.c[r] > -BOUND_ACTIVE;
                active as u8 as f64
            })
            .collect();
        let var_w: Vec<f64> = (0..xs.len())
            .map(|i| {
                let (dl, du) = (xs[i] - nlp.lo[i], nlp.hi[i] - xs[i]);
                let near = dl <= BOUND_ACTIVE || du <= BOUND_ACTIVE;
                // a multiplier of the near bound's sign (upper: z > 0, lower: z < 0)
                let signed =
                    (du <= BOUND_ACTIVE && zb[i] > 1e-8) || (dl <= BOUND_ACTIVE && zb[i] < -1e-8);
                let held = signed || dl == 0.0 || du == 0.0;
                let active = nlp.fixed[i] || (near && held);
                active as u8 as f64
            })
            .collect();
        (row_w, var_w)
    }

    /// The augmented term ρ·w_r·∇c_r∇c_rᵀ shifts the subproblem's multipliers of rows
    /// active at its solution by −ρ·w_r·(J_r d): undo it, so λ estimates the
    /// exact-Hessian multipliers.
    pub(super) fn unaugment(&self, qp: &mut QpResult, qm: &QuadModel, jac: &Entries) {
        let rho = match qm.model {
            HessModel::Augmented(rho) if rho > 0.0 => rho,
            _ => return,
        };
        let (n, m) = (qp.d.len(), self.nlp.n_rows());
        let mut jd = vec![0.0; m];
        for ((&row, &col), &v) in jac.rows.iter().zip(&jac.cols).zip(&jac.vals) {
            jd[row] += v * qp.d[col];
        }
        for (r, &jdr) in jd.iter().enumerate() {
            if qm.row_w[r] > 0.0 && (r < self.nlp.n_eq || qp.lam[r] > 1e-9) {
                qp.lam[r] += rho * jdr;
            }
        }
        for i in 0..n {
            if qm.var_w[i] > 0.0 && qp.z_bound[i].abs() > 1e-9 {
                qp.z_bound[i] += rho * qp.d[i];
            }
        }
    }
}

/// The secant-corrected clipped model (see [`secant_downdate`]) along the step from
/// `prev` = (point, objective gradient, Jacobian values there) to `xs`, the curvature
/// measured at the current `lam`: the convexifier's model (+ `reg`·I) is written into
/// `out` with the lifted variable as column n, and the lift row's coefficients into
/// `lift_row`. False (and nothing written) where the model does not over-estimate
/// that curvature.
#[allow(clippy::too_many_arguments)]
fn secant_model(
    xs: &[f64],
    prev: &(Vec<f64>, Vec<f64>, Vec<f64>),
    grad: &[f64],
    jac: &Entries,
    lam: &[f64],
    conv: &Convexifier,
    reg: f64,
    out: &mut Entries,
    lift_row: &mut [f64],
) -> bool {
    let n = xs.len();
    let (x_old, g_old, jv_old) = prev;
    let dx: Vec<f64> = (0..n).map(|i| xs[i] - x_old[i]).collect();
    // b = Δxᵀ(∇L(x) − ∇L(x − Δx)), both at the current λ
    let mut y: Vec<f64> = (0..n).map(|i| grad[i] - g_old[i]).collect();
    for (k, ((&row, &col), &v)) in jac.rows.iter().zip(&jac.cols).zip(&jac.vals).enumerate() {
        y[col] += lam[row] * (v - jv_old[k]);
    }
    let b: f64 = dx.iter().zip(&y).map(|(a, b)| a * b).sum();
    // PΔx and ΔxᵀPΔx with P = model + δ·I (the subproblem adds δ)
    let pd = conv.mul(&dx, reg);
    let a: f64 = dx.iter().zip(&pd).map(|(a, b)| a * b).sum();
    let Some((beta, u)) = secant_downdate(&pd, a, b) else {
        return false;
    };
    let model = &conv.entries;
    out.rows.clone_from(&model.rows);
    out.cols.clone_from(&model.cols);
    out.vals.clone_from(&model.vals);
    for (i, ui) in u.iter().enumerate() {
        out.rows.push(i);
        out.cols.push(n);
        out.vals.push(-beta * ui);
        lift_row[i] = -ui;
    }
    out.rows.push(n);
    out.cols.push(n);
    out.vals.push(beta);
    true
}
