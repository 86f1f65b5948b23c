//! The step of one iteration: the subproblem's data and box, its solve (elastic where
//! the linearization is inconsistent), the penalty update, and taking the accepted
//! step (multipliers, box, stall counters).

use super::line_search::Trial;
use super::model::QuadModel;
use super::solver::Sqp;
use super::state::{note_qp, Evaluation, Iterate, QpKind, Subproblems, Workspace};
use crate::convexify::Model as HessModel;
use crate::nlp::{Status, Stop};
use crate::qp::{ConeData, QpData, QpResult, Subproblem};
use std::time::Instant;

/// Factor by which the box shrinks after a cut step (the cut step itself is taken).
const RADIUS_CUT: f64 = 0.5;
/// Smallest step box (scaled units).
const MIN_RADIUS: f64 = 1e-6;
/// Successive tiny steps (< 1e-6) from active-set subproblems after which the rest of
/// a solve uses the interior-point solvers alone (see the SQP loop).
const ACTIVE_SET_STALLS: usize = 3;

impl Sqp<'_> {
    /// The subproblem structure model `qm` needs.
    pub(super) fn qp_kind(&self, qm: &QuadModel) -> QpKind {
        if qm.secant {
            QpKind::Secant
        } else if self.nlp.alpha() > 0.0 && qm.model == HessModel::Clipped {
            QpKind::Cone
        } else {
            QpKind::Quadratic
        }
    }

    /// Step bounds: the variable bounds intersected with the box.
    pub(super) fn step_box(&self, it: &Iterate) -> (Vec<f64>, Vec<f64>) {
        let (xs, radius) = (&it.xs, it.radius);
        let n = xs.len();
        let dlo: Vec<f64> = (0..n)
            .map(|i| (self.nlp.lo[i] - xs[i]).max(-radius))
            .collect();
        let dhi: Vec<f64> = (0..n)
            .map(|i| (self.nlp.hi[i] - xs[i]).min(radius))
            .collect();
        (dlo, dhi)
    }

    /// The columns of the lift row of model `qm` (secant correction, or J_f's exact
    /// quadratic where alpha > 0).
    pub(super) fn lift_cols<'a>(&self, qm: &QuadModel, w: &'a Workspace) -> Option<&'a [usize]> {
        if qm.secant {
            Some(&w.all_cols[..])
        } else {
            (self.qp_kind(qm) == QpKind::Quadratic && self.nlp.alpha() > 0.0)
                .then_some(&w.norm.lift_cols[..])
        }
    }

    /// The subproblem of model `qm`. Exact model: J_f enters as its quadratic
    /// (gradient in q, curvature in P). Fallback: J_f as the second-order cone of its
    /// linearization.
    pub(super) fn qp_data<'a>(
        &self,
        qm: &QuadModel,
        e: &'a Evaluation,
        w: &'a Workspace,
        dlo: &'a [f64],
        dhi: &'a [f64],
    ) -> QpData<'a> {
        let use_cone = self.qp_kind(qm) == QpKind::Cone;
        let use_lift = self.nlp.alpha() > 0.0 && !use_cone;
        let hess = if qm.secant {
            &w.secant_entries
        } else {
            &w.convex.as_ref().expect("built by the model").entries
        };
        QpData {
            hess,
            reg: self.settings.hessian_reg,
            grad: if use_cone { &e.grad_w } else { &e.grad_full },
            c: &e.ev.c,
            jac: &e.ev.jac,
            cone: use_cone.then_some(ConeData {
                r: &e.r_hat,
                jac: &e.jr,
                sqrt_eps: self.jf.sqrt_eps,
                weight: self.jf.cone_w,
            }),
            dlo,
            dhi,
            lift_row: if qm.secant {
                Some(&w.secant_row[..])
            } else {
                use_lift.then_some(&w.norm.lift_row[..])
            },
        }
    }

    /// Whether the previous active set is tried first. Where alpha > 0 only: at
    /// alpha = 0 the reduced Hessian has directions of curvature ~1e-8, along which
    /// the exact subproblem solution runs to the step box each iteration; Clarabel's
    /// interior solutions did not, and with the active set tried there the alpha = 0
    /// sweeps took as long or longer (k = 1e5 warm: 67 → 606 iterations). Also not
    /// after ACTIVE_SET_STALLS tiny steps (see [`Sqp::advance`]).
    pub(super) fn try_active(&self, it: &Iterate) -> bool {
        self.nlp.alpha() > 0.0 && it.active_set_stalls < ACTIVE_SET_STALLS
    }

    /// Solve the subproblem `data` of `kind`, elastic where the plain one fails;
    /// returns the result and the linearized violation the step leaves (0 unless
    /// elastic).
    pub(super) fn solve_subproblem(
        &mut self,
        it: &mut Iterate,
        subs: &mut Subproblems,
        kind: QpKind,
        data: &QpData,
        lift_cols: Option<&[usize]>,
    ) -> (QpResult, f64) {
        let st = self.settings;
        let (n, m, n_eq) = (it.xs.len(), self.nlp.n_rows(), self.nlp.n_eq);
        let tq = Instant::now();
        let (fixed, chain) = (&self.nlp.fixed, self.qp_chain);
        let build = |elastic: bool| {
            Subproblem::new(
                n,
                n_eq,
                m,
                fixed,
                data.hess,
                data.jac,
                data.cone.as_ref().map(|c| (c.jac, c.r.len())),
                lift_cols,
                elastic,
                st.qp_tol,
                st.qp_max_iter,
                st.active_set_rounds,
                chain,
            )
        };
        let slot = subs.slot(kind, false);
        let new_structure = slot.is_none();
        let sub = slot.get_or_insert_with(|| build(false));
        if new_structure && it.warm && self.seed_subproblems {
            sub.seed_multipliers(&it.lam, &it.zb);
        }
        let guess = it.active.as_ref().filter(|_| self.try_active(it));
        let mut qp = sub.solve(data, 0.0, guess);
        note_qp(&mut self.nlp.info, &qp);
        let mut lin_viol = 0.0;
        if !qp.usable() {
            // Inconsistent (or numerically hard) linearization: elastic mode.
            let sub = subs.slot(kind, true).get_or_insert_with(|| build(true));
            // Sℓ1QP: the elastic variables carry the merit penalty ν itself, so the
            // step reduces the linearized violation as far as the box allows.
            let pen = it.nu.max(10.0);
            qp = sub.solve(data, pen, None);
            note_qp(&mut self.nlp.info, &qp);
            self.nlp.info.elastic_solves += 1;
            it.nu = pen;
            lin_viol = qp.elastic_sum;
        }
        self.nlp.info.times.subproblem += tq.elapsed().as_secs_f64();
        (qp, lin_viol)
    }

    /// Take the accepted step `ls`: the active set, the box, the multipliers, the
    /// point; a stop where the steps stalled.
    pub(super) fn advance(
        &mut self,
        it: &mut Iterate,
        qp: &mut QpResult,
        ls: &Trial,
        e: &Evaluation,
        qm: &QuadModel,
        lin_viol: f64,
    ) -> Option<Stop> {
        let st = self.settings;
        let (n, m) = (it.xs.len(), self.nlp.n_rows());
        if qp.active.is_some() {
            it.active = qp.active.take();
        }
        // Adapt the box to the step the merit function accepted: a cut step means
        // the model was trusted too far; a full step at the box edge may go further.
        let t = ls.t;
        let d_inf = ls.d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if t < 1.0 {
            it.radius = (RADIUS_CUT * d_inf).max(t * d_inf).max(MIN_RADIUS);
        } else if d_inf >= 0.99 * it.radius {
            it.radius = (2.0 * it.radius).min(self.trust_box);
        }
        let tm = t.min(1.0);
        for i in 0..m {
            it.lam[i] += tm * (qp.lam[i] - it.lam[i]);
        }
        for i in 0..n {
            it.zb[i] += tm * (qp.z_bound[i] - it.zb[i]);
        }
        let dx: f64 = (0..n).fold(0.0, |a, i| a.max((ls.xt[i] - it.xs[i]).abs()));
        // Exact subproblem solutions on a degenerate active set (a bound and a
        // row that coincide, both without multiplier) can leave ρ pinning a
        // variable whose ∇L is not zero: the steps shrink to ~1e-7 while the KKT
        // test stalls at 1e-4..1e-3 (seen at k = 2e4, alpha = 0, before the active
        // set was restricted to alpha > 0: 1000 iterations; 23 with this rule).
        // After ACTIVE_SET_STALLS such steps in a row the interior point solves the
        // rest.
        if qp.on_active_set && dx < 1e-6 {
            it.active_set_stalls += 1;
            if it.active_set_stalls == ACTIVE_SET_STALLS {
                self.nlp.info.active_set_stopped = true;
            }
        } else if it.active_set_stalls < ACTIVE_SET_STALLS {
            it.active_set_stalls = 0;
        }
        if st.verbose {
            eprintln!(
                "      step t {t:.3e}  |d|inf {:.3e}  qp_it {}  elastic {}  model {:?}",
                dx,
                qp.iterations,
                lin_viol > 0.0,
                qm.model
            );
        }
        if self.nlp.alpha() == 0.0 {
            // (only the alpha = 0 secant correction reads it)
            it.last_step = Some((it.xs.clone(), e.grad_full.clone(), e.ev.jac.vals.clone()));
        }
        it.xs.copy_from_slice(&ls.xt);
        if dx < 1e-14 {
            it.stall += 1;
            if it.stall > 3 {
                let k = &it.last_kkt;
                return Some(
                    if k.feas <= st.acceptable_tol && k.stat <= st.acceptable_tol {
                        Stop::Done(Status::Acceptable)
                    } else {
                        Stop::Done(Status::LineSearchFailed)
                    },
                );
            }
        } else {
            it.stall = 0;
        }
        None
    }
}

/// Raise the merit penalty ν above the largest multiplier.
pub(super) fn update_penalty(nu: &mut f64, lam: &[f64]) {
    let lam_max = lam.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if *nu < 1.1 * lam_max + 1e-3 {
        *nu = (1.5 * lam_max).max(*nu * 2.0).max(1e-2);
    }
}
