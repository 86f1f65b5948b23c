//! The fit's loop: Nelder–Mead (argmin) from each start over the fitted parameters'
//! transformed coordinates, one inner solve per point, then the best point's cold
//! check and uncertainty.

use super::linearized::linearized_uncertainty;
use super::result::{EvalKind, Evaluation, FitResult, FitStatus, Uncertainty};
use super::spec::{FitSpec, Metric, START_FRACTIONS};
use crate::error::AdsmError;
use crate::params::Params;
use crate::reference::{pearson_r, rmse};
use crate::solution::Solution;
use crate::solve::solve;
use argmin::core::{CostFunction, Error, Executor, State, TerminationReason, TerminationStatus};
use argmin::solver::neldermead::NelderMead;
use std::cell::RefCell;
use std::time::Instant;

/// The cost of a point whose inner solve failed (above any 1 − r or plausible RMSE).
const FAILED_COST: f64 = 10.0;
/// Size of the initial simplex in the angle u (rad), with phi = sin²(u).
const SIMPLEX_STEP: f64 = 0.3;
/// The polishing run's initial simplex (rad).
const POLISH_STEP: f64 = 0.1;
/// Nelder–Mead's tolerance on the standard deviation of the simplex's costs.
const SD_TOLERANCE: f64 = 1e-6;
/// The loss of r the uncertainty is stated for.
const R_LOSS: f64 = 1e-3;
/// Central-difference step in q = ln(p + floor) for the uncertainty (5 %).
const Q_STEP: f64 = 0.05;

/// Fit `spec`; `progress` is called after every evaluation. Bad input is an error
/// (before any solve); a fit whose inner solves all fail is a result with status
/// [`FitStatus::NoSolution`].
pub fn fit(spec: &FitSpec, progress: &mut dyn FnMut(&Evaluation)) -> Result<FitResult, AdsmError> {
    spec.validate()?;
    let t0 = Instant::now();
    let ev = RefCell::new(Evaluator {
        spec,
        points: Vec::new(),
        history: Vec::new(),
        progress,
        start: 0,
    });
    // the starts: Nelder–Mead in the angles u, phi = sin²(u) the fraction of each
    // transformed interval
    let mut best_status = FitStatus::MaxIterations;
    let mut best_cost = f64::INFINITY;
    let mut keep = |out: Option<(f64, FitStatus)>| {
        if let Some((cost, status)) = out {
            if cost < best_cost {
                best_cost = cost;
                best_status = status;
            }
        }
    };
    for (s, fr) in START_FRACTIONS.iter().take(spec.starts).enumerate() {
        ev.borrow_mut().start = s;
        let u0: Vec<f64> = spec
            .fit
            .iter()
            .map(|p| fr[p.index()].sqrt().asin())
            .collect();
        keep(nelder_mead(&ev, u0, SIMPLEX_STEP, spec.iters_per_start));
    }
    // a last run from the best point with a smaller simplex (Nelder–Mead restarted
    // where its simplex has collapsed or its iterations ran out); then a cold scan of
    // that point's neighbourhood (`scan.rs`) and, where the scan found a better
    // point, one more such run from there
    ev.borrow_mut().start = spec.starts;
    keep(polish(&ev, spec));
    let before = ev.borrow().best();
    ev.borrow_mut().scan();
    if ev.borrow().best() != before {
        keep(polish(&ev, spec));
    }
    let mut ev = ev.into_inner();
    let Some(best) = ev.best() else {
        return Ok(ev.result(None, FitStatus::NoSolution, Vec::new(), t0));
    };
    // the best point's cold check: the inner problem's better local optimum is kept
    let p_best = ev.points[best].0.clone();
    let mut best = best;
    if ev.points[best]
        .1
        .as_ref()
        .is_some_and(|_| ev.history[ev.points[best].2].warm)
    {
        let cold = ev.evaluate_with(&p_best, EvalKind::ColdCheck, None);
        if let (Some(c), Some(b)) = (&ev.points[cold].1, &ev.points[best].1) {
            if c.j < b.j - 1e-9 * b.j.abs().max(1.0) {
                best = cold;
            }
        }
    }
    let unc = ev.uncertainty(best);
    let mut sol = ev.points[best].1.clone();
    // the fitted optimum's sensitivities, and the uncertainty they give
    let mut lin = None;
    if let Some(s) = sol.as_mut() {
        if let Ok(sens) = crate::sensitivity::sensitivities(s) {
            lin = linearized_uncertainty(spec, &s.vgrf_101, &sens);
            s.sensitivities = Some(sens);
        }
    }
    let mut res = ev.result(sol, best_status, unc, t0);
    res.sensitivity_uncertainty = lin;
    Ok(res)
}

/// The polishing run: Nelder–Mead from the best point so far with a simplex of
/// [`POLISH_STEP`].
fn polish(ev: &RefCell<Evaluator>, spec: &FitSpec) -> Option<(f64, FitStatus)> {
    let u0 = ev.borrow().best().map(|b| {
        let e = ev.borrow();
        let p = &e.points[b].0;
        spec.fit
            .iter()
            .map(|f| spec.fraction_of(*f, f.get(p)).sqrt().asin())
            .collect::<Vec<f64>>()
    })?;
    nelder_mead(ev, u0, POLISH_STEP, spec.iters_per_start)
}

/// One Nelder–Mead run from the angles `u0` with an initial simplex of `step` rad:
/// its best cost and whether it met its tolerance (None where argmin failed).
fn nelder_mead(
    ev: &RefCell<Evaluator<'_>>,
    u0: Vec<f64>,
    step: f64,
    iters: u64,
) -> Option<(f64, FitStatus)> {
    let mut simplex = vec![u0.clone()];
    for i in 0..u0.len() {
        let mut u = u0.clone();
        // (phi = sin²(u) is periodic: a vertex beyond π/2 stays within the bounds)
        u[i] += step;
        simplex.push(u);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(SD_TOLERANCE)
        .expect("a valid tolerance");
    let res = Executor::new(Objective { ev }, solver)
        .configure(|st| st.max_iters(iters))
        .run()
        .ok()?;
    let status = match res.state().get_termination_status() {
        TerminationStatus::Terminated(TerminationReason::SolverConverged) => FitStatus::Converged,
        _ => FitStatus::MaxIterations,
    };
    Some((res.state().get_best_cost(), status))
}

struct Objective<'a, 'b> {
    ev: &'a RefCell<Evaluator<'b>>,
}

impl CostFunction for Objective<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Vec<f64>) -> Result<f64, Error> {
        let mut ev = self.ev.borrow_mut();
        let mut p = ev.spec.base.clone();
        for (i, fp) in ev.spec.fit.iter().enumerate() {
            let phi = u[i].sin().powi(2);
            fp.set(&mut p, ev.spec.value_at(*fp, phi));
        }
        let i = ev.evaluate(&p, EvalKind::Search);
        Ok(ev.history[ev.points[i].2].cost)
    }
}

pub(super) struct Evaluator<'a> {
    pub(super) spec: &'a FitSpec,
    /// Every point: parameters, its solution where the solve succeeded, its index in
    /// the history.
    pub(super) points: Vec<(Params, Option<Solution>, usize)>,
    pub(super) history: Vec<Evaluation>,
    progress: &'a mut dyn FnMut(&Evaluation),
    start: usize,
}

impl Evaluator<'_> {
    /// The normalized coordinates of `p` (fractions of the transformed intervals).
    fn coords(&self, p: &Params) -> Vec<f64> {
        self.spec
            .fit
            .iter()
            .map(|f| self.spec.fraction_of(*f, f.get(p)))
            .collect()
    }

    /// The solved point nearest to `p`, as a warm start.
    fn nearest(&self, p: &Params) -> Option<usize> {
        let x = self.coords(p);
        self.points
            .iter()
            .enumerate()
            .filter(|(_, (_, s, _))| s.is_some())
            .map(|(i, (q, _, _))| {
                let d: f64 = self
                    .coords(q)
                    .iter()
                    .zip(&x)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum();
                (i, d)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// Evaluate `p` warm-started from the nearest solved point (cold where none is,
    /// or where the warm solve fails); the index of the new point.
    fn evaluate(&mut self, p: &Params, kind: EvalKind) -> usize {
        let init = self.nearest(p);
        self.evaluate_with(p, kind, init)
    }

    pub(super) fn evaluate_with(
        &mut self,
        p: &Params,
        kind: EvalKind,
        init: Option<usize>,
    ) -> usize {
        let t = Instant::now();
        let settings = &self.spec.settings;
        let warm_sol = init.and_then(|i| self.points[i].1.as_ref());
        let mut out = solve(p, settings, warm_sol).ok();
        let warm = warm_sol.is_some();
        let mut cold_retry = false;
        if warm && !out.as_ref().is_some_and(|s| s.status.is_success()) {
            cold_retry = true;
            out = solve(p, settings, None).ok();
        }
        let ok = out.filter(|s| s.status.is_success());
        let (r, e) = ok.as_ref().map_or((f64::NAN, f64::NAN), |s| {
            (
                pearson_r(&s.vgrf_101, &self.spec.reference),
                rmse(&s.vgrf_101, &self.spec.reference),
            )
        });
        let cost = match self.spec.metric {
            Metric::R => 1.0 - r,
            Metric::Rmse => e,
        };
        let cost = if cost.is_finite() { cost } else { FAILED_COST };
        let rec = Evaluation {
            index: self.history.len(),
            start: self.start,
            kind,
            k: p.k,
            c: p.c,
            alpha: p.alpha,
            cost,
            r,
            rmse: e,
            status: ok
                .as_ref()
                .map_or(crate::sqp::Status::NumericalError, |s| s.status),
            iterations: ok.as_ref().map_or(0, |s| s.info.iterations),
            j: ok.as_ref().map_or(f64::NAN, |s| s.j),
            t_stance: ok.as_ref().map_or(f64::NAN, |s| s.t_stance),
            warm,
            cold_retry,
            wall_s: t.elapsed().as_secs_f64(),
        };
        (self.progress)(&rec);
        self.history.push(rec);
        let ok = ok.filter(|_| cost < FAILED_COST);
        self.points.push((p.clone(), ok, self.history.len() - 1));
        self.points.len() - 1
    }

    /// The solved point of least cost.
    pub(super) fn best(&self) -> Option<usize> {
        self.points
            .iter()
            .enumerate()
            .filter(|(_, (_, s, _))| s.is_some())
            .min_by(|a, b| {
                self.history[a.1 .2]
                    .cost
                    .total_cmp(&self.history[b.1 .2].cost)
            })
            .map(|(i, _)| i)
    }

    /// Each fitted parameter's uncertainty at the point `best`: r at q ± h (h =
    /// [`Q_STEP`], one-sided steps clipped to the bounds), each warm from `best`.
    fn uncertainty(&mut self, best: usize) -> Vec<Uncertainty> {
        let p0 = self.points[best].0.clone();
        let r0 = self.history[self.points[best].2].r;
        let fit = self.spec.fit.clone();
        fit.iter()
            .map(|&f| {
                let v0 = f.get(&p0);
                let (ql, qh) = self.spec.q_bounds(f);
                let q0 = (v0 + f.floor()).ln();
                let mut r_at = |q: f64| {
                    let mut p = p0.clone();
                    let (lo, hi) = self.spec.bounds.of(f);
                    f.set(&mut p, (q.exp() - f.floor()).clamp(lo, hi));
                    let i = self.evaluate_with(&p, EvalKind::Uncertainty, Some(best));
                    self.history[self.points[i].2].r
                };
                // a three-point quadratic on q0 − h1, q0, q0 + h2 within the bounds
                let h1 = Q_STEP.min(q0 - ql);
                let h2 = Q_STEP.min(qh - q0);
                let (h1, h2) = if h1 < 1e-3 {
                    (0.0, Q_STEP)
                } else if h2 < 1e-3 {
                    (Q_STEP, 0.0)
                } else {
                    (h1, h2)
                };
                let curvature = if h1 > 0.0 && h2 > 0.0 {
                    let (rm, rp) = (r_at(q0 - h1), r_at(q0 + h2));
                    2.0 * (h1 * (rp - r0) - h2 * (r0 - rm)) / (h1 * h2 * (h1 + h2))
                } else {
                    // at a bound: one side, two steps, the same quadratic
                    let s = if h2 > 0.0 { 1.0 } else { -1.0 };
                    let (r1, r2) = (r_at(q0 + s * Q_STEP), r_at(q0 + 2.0 * s * Q_STEP));
                    (r2 - 2.0 * r1 + r0) / (Q_STEP * Q_STEP)
                };
                let dq = if curvature < 0.0 && curvature.is_finite() {
                    (2.0 * R_LOSS / -curvature).sqrt()
                } else {
                    f64::INFINITY
                };
                let (lo, hi) = self.spec.bounds.of(f);
                let at = |q: f64| (q.exp() - f.floor()).clamp(lo, hi);
                let (lower, upper) = if dq.is_finite() {
                    (at(q0 - dq), at(q0 + dq))
                } else {
                    (lo, hi)
                };
                let rel = if dq.is_finite() && v0 > 0.0 {
                    (upper - lower) / (2.0 * v0)
                } else {
                    f64::INFINITY
                };
                Uncertainty {
                    param: f,
                    value: v0,
                    lower,
                    upper,
                    rel_half_width: rel,
                    curvature,
                    identifiable: dq.is_finite() && rel < 0.5,
                }
            })
            .collect()
    }

    fn result(
        self,
        sol: Option<Solution>,
        status: FitStatus,
        uncertainty: Vec<Uncertainty>,
        t0: Instant,
    ) -> FitResult {
        let spec = self.spec;
        let (r, e) = sol.as_ref().map_or((f64::NAN, f64::NAN), |s| {
            (
                pearson_r(&s.vgrf_101, &spec.reference),
                rmse(&s.vgrf_101, &spec.reference),
            )
        });
        FitResult {
            status,
            fitted: spec.fit.clone(),
            metric: spec.metric,
            reference: spec.reference.source.clone(),
            params: sol
                .as_ref()
                .map_or_else(|| spec.base.clone(), |s| s.params.clone()),
            r,
            rmse: e,
            t_stance_model: sol.as_ref().map_or(f64::NAN, |s| s.t_stance),
            t_stance_reference: spec.reference_stance_time,
            solve_status: sol
                .as_ref()
                .map_or(crate::sqp::Status::NumericalError, |s| s.status),
            constraint_violation: sol
                .as_ref()
                .map_or(f64::NAN, |s| s.info.constraint_violation),
            stationarity: sol.as_ref().map_or(f64::NAN, |s| s.info.stationarity),
            uncertainty,
            sensitivity_uncertainty: None,
            evaluations: self.history.len(),
            wall_s: t0.elapsed().as_secs_f64(),
            solution: sol,
            history: self.history,
        }
    }
}
