//! Warm re-solves by a tangent predictor: from a solution at p and a new p′ close to
//! it (the same model and mesh, only k, c, alpha, speed and step length changed, each
//! by at most [`PREDICTOR_REACH`] relative), step along the optimum's tangent
//! (dx̃*/dθ, dλ̃*/dθ by the implicit function theorem on the KKT system of the
//! active set it was found on, with the exact parametric right-hand sides
//! [`Transcription::parameter_derivatives`]), then correct by Newton's method on the
//! KKT system of p′ with that active set held fixed ([`ActiveSystem`], the sparse
//! LDLᵀ). The result must pass the solvers' own KKT test ([`ScaledProblem::kkt`] at
//! the settings' tolerance) with the active set unchanged: no free variable past its
//! bound, no inactive inequality violated, no active multiplier of the wrong sign.
//! Otherwise the caller falls back to the plain warm start, with the reason.
//!
//! Iterations count the predictor's step and each corrector step (one factorization
//! each). Design and measurements: `docs/fit.md`, section Sensitivities.

use super::kkt::{self, ActiveSet, AtPoint};
use super::sparse_kkt::ActiveSystem;
use crate::guess::warm_start;
use crate::linalg::Entries;
use crate::model::ModelKind;
use crate::nlp::{
    ConstraintEval, IterTrace, Kkt, Method, NlpOutput, NormModel, ScaledProblem, Settings, Status,
    Stop,
};
use crate::params::Params;
use crate::solution::Solution;
use crate::transcription::{Transcription, DS_CONTROL_FACTOR_MAX, N_THETA};

/// The largest relative change of any of k, c, alpha, speed and step length that the
/// predictor is tried for (a parameter at 0 must stay there).
pub const PREDICTOR_REACH: f64 = 0.05;
/// Corrector steps tried after the predictor before it is given up.
pub const CORRECTOR_STEPS: usize = 5;
/// How far (scaled) a free variable may end past its bound.
const BOUND_SLACK: f64 = 1e-9;
/// The points (the predicted one, then after each corrector step but the last) whose
/// crossed bounds are held rather than given up on.
const BOUND_ROUNDS: usize = CORRECTOR_STEPS;

/// Why the predictor is not tried for `s` and `p`, if it is not: a failed solve, a
/// model without sensitivities, another mesh or physical constant, a parameter moved
/// too far, multipliers missing.
pub(crate) fn not_eligible(s: &Solution, p: &Params, tr: &Transcription) -> Option<String> {
    let q = &s.params;
    if !s.status.is_success() {
        return Some(format!("the warm start ended {:?}", s.status));
    }
    if p.model != ModelKind::Adsm || q.model != ModelKind::Adsm || !tr.fast {
        return Some("no sensitivities for this model".into());
    }
    if !q.same_but_varied(p) {
        return Some("another mesh or physical constant".into());
    }
    for (name, change) in q.relative_changes(p) {
        if change > PREDICTOR_REACH {
            return Some(format!(
                "{name} moved by more than {PREDICTOR_REACH} relative"
            ));
        }
    }
    let sizes = s.multipliers.len() == tr.n_rows() && s.bound_multipliers.len() == tr.layout.n_var;
    let finite = s
        .multipliers
        .iter()
        .chain(&s.bound_multipliers)
        .all(|v| v.is_finite());
    if !(sizes && finite && (1.0..=DS_CONTROL_FACTOR_MAX).contains(&s.ds_control_factor)) {
        return Some("no usable multipliers".into());
    }
    None
}

/// The warm re-solve of `tr` (the problem p′, its double-support scale set here as
/// the plain warm start sets it) from the solution `s` (eligible: [`not_eligible`]),
/// with the number of bounds added to the active set; the reason where it gives up.
///
/// The predictor is the first Newton step on the active set's KKT system at p′
/// from the solution: its right-hand side, the KKT residual at p′ of a point that is
/// exact at p, is the tangent's −∂θ(∇L̃, c̃)·Δθ up to O(Δθ²), so the step lands at
/// the same O(Δθ²) distance from the new optimum as [`tangent_point`]'s, without
/// the parameter derivatives (20 ms at the default mesh, where the step costs one
/// Hessian and one factorization).
pub(crate) fn predict_correct(
    s: &Solution,
    tr: &mut Transcription,
    settings: &Settings,
) -> Result<(NlpOutput, usize), String> {
    let old = old_problem(s, tr)?;
    let x = warm_start(tr, &s.trajectory);
    tr.set_ds_control_factor(tr.ds_control_factor_for(x[tr.layout.tds]));
    let f = old.scales.obj / tr.scales.obj;
    let lam = crate::solve::rescaled(&s.multipliers, f, &old.row_scale, &tr.row_scale);
    let zb = crate::solve::rescaled(&s.bound_multipliers, f, &old.var_scale, &tr.var_scale);
    let mut work = Work::default();
    // the active set of the solution, in its own problem
    let set = {
        let mut at = ScaledProblem::new(&old, settings, Method::InteriorPoint);
        let xs = old.scale(&x);
        at.constraints(&xs, true, &mut work.ev);
        let (lam, zb) = (&s.multipliers, &s.bound_multipliers);
        active_set(&at, &xs, &work.ev, lam, zb, old.layout.tds)
    };
    let mut nlp = ScaledProblem::new(tr, settings, Method::InteriorPoint);
    nlp.start_clock();
    let on = OnSet::new(&nlp, set, &zb, None);
    let mut lam_on = vec![0.0; lam.len()];
    for &r in &on.set.rows {
        lam_on[r] = lam[r];
    }
    let xs = snap(&nlp, tr.scale(&x), &on.sides);
    correct(nlp, (xs, lam_on), on, work, settings.tol)
}

/// The tangent predictor's point for the problem `p` from the solution `s`, before
/// any correction (physical variables, in `p`'s layout; the variables on active
/// bounds where they were): the step whose error is second order in the change of
/// the parameters. Why not where the predictor would not be tried or fails.
pub fn tangent_point(s: &Solution, p: &Params) -> Result<Vec<f64>, String> {
    let tr = Transcription::new(p);
    if let Some(why) = not_eligible(s, p, &tr) {
        return Err(why);
    }
    let old = old_problem(s, &tr)?;
    let st = Settings::default();
    let (t, _) = Tangent::new(&old, s, tr.theta(), &st, &mut Work::default())?;
    Ok(old.unscale(&t.xs))
}

/// The problem that `s` solves, in its scaling, where its layout is `tr`'s.
fn old_problem(s: &Solution, tr: &Transcription) -> Result<Transcription, String> {
    let mut old = Transcription::with_model(&s.params, tr.walking.clone());
    old.set_ds_control_factor(s.ds_control_factor);
    if old.n_rows() != tr.n_rows() || old.layout.n_var != tr.layout.n_var {
        return Err("the problem's layout differs".into());
    }
    Ok(old)
}

/// The side of an active bound.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Side {
    Fixed,
    Lower,
    Upper,
}

/// The exact tangent's predicted point (scaled as the old problem).
struct Tangent {
    xs: Vec<f64>,
}

/// An active set as the corrector holds it.
struct OnSet {
    set: ActiveSet,
    /// The bound of each variable (None where free).
    sides: Vec<Option<Side>>,
    /// Variables held on the bounds they crossed, and those released again.
    held: Vec<usize>,
    released: Vec<usize>,
    /// The system (built at the first factorization where not given).
    sys: Option<ActiveSystem>,
}

impl OnSet {
    /// The active set `set` of a point whose bound multipliers are `zb`, in `nlp`.
    fn new(nlp: &ScaledProblem, set: ActiveSet, zb: &[f64], sys: Option<ActiveSystem>) -> OnSet {
        let sides = sides_of(nlp, &set, zb);
        OnSet {
            set,
            sides,
            held: Vec::new(),
            released: Vec::new(),
            sys,
        }
    }
}

/// The evaluations' buffers, shared by the predictor and the corrector (the same
/// layout, so the same patterns).
#[derive(Default)]
struct Work {
    ev: ConstraintEval,
    h: Entries,
    norm: NormModel,
}

impl Tangent {
    /// The tangent step at the solution `s` of `old` to the parameters `theta`, and
    /// the counters of its evaluations (with the step in the trace).
    fn new(
        old: &Transcription,
        s: &Solution,
        theta: [f64; N_THETA],
        settings: &Settings,
        w: &mut Work,
    ) -> Result<(Tangent, crate::nlp::SolveInfo), String> {
        let mut nlp = ScaledProblem::new(old, settings, Method::InteriorPoint);
        nlp.start_clock();
        let xs = old.scale(&warm_start(old, &s.trajectory));
        let (lam, zb) = (&s.multipliers, &s.bound_multipliers);
        nlp.constraints(&xs, true, &mut w.ev);
        let set = active_set(&nlp, &xs, &w.ev, lam, zb, old.layout.tds);
        nlp.hessian(&xs, lam, &mut w.h, &mut w.norm);
        let norm = (nlp.alpha() > 0.0).then_some(&w.norm);
        let mut sys = ActiveSystem::new(&set, xs.len(), &w.h, norm, &w.ev.jac);
        sys.factor(&w.h, norm, &w.ev.jac)
            .map_err(|e| format!("predictor: {e}"))?;
        let pd = old.parameter_derivatives(&xs, lam);
        let th0 = old.theta();
        let dth: [f64; N_THETA] = std::array::from_fn(|j| theta[j] - th0[j]);
        let along = |d: &[f64; N_THETA]| (0..N_THETA).map(|j| d[j] * dth[j]).sum::<f64>();
        let g: Vec<f64> = pd.dgrad.iter().map(along).collect();
        let c: Vec<f64> = pd.dc.iter().map(along).collect();
        let (dx, _) = sys.solve(&g, &c);
        let grad = nlp.gradient(&xs);
        let kkt = nlp.kkt(&xs, &grad, &w.ev, lam, zb);
        let f = nlp.objective_uncounted(&xs);
        nlp.info.trace.push(trace_of(f, &kkt));
        let xs_new: Vec<f64> = xs.iter().zip(&dx).map(|(a, b)| a + b).collect();
        let mut info = nlp.info;
        info.iterations = 1;
        let t = Tangent { xs: xs_new };
        Ok((t, info))
    }
}

/// The active set at the solution (its scaled point `xs`, constraints `ev`,
/// multipliers `lam` and `zb`), from the sparse Jacobian.
fn active_set(
    nlp: &ScaledProblem,
    xs: &[f64],
    ev: &ConstraintEval,
    lam: &[f64],
    zb: &[f64],
    tds: usize,
) -> ActiveSet {
    let mut cols: Vec<Vec<usize>> = vec![Vec::new(); ev.c.len()];
    let j = &ev.jac;
    for ((&r, &c), &v) in j.rows.iter().zip(&j.cols).zip(&j.vals) {
        if v.abs() > 1e-13 {
            cols[r].push(c);
        }
    }
    let at = AtPoint {
        c: &ev.c,
        lam,
        zb,
        xs,
        lo: &nlp.lo,
        hi: &nlp.hi,
        n_eq: nlp.n_eq,
        indicator: true,
    };
    kkt::active_set_of(&at, tds, |r, free| cols[r].iter().any(|&c| free[c]))
}

/// Which bound each variable of `set` is held on (by its multiplier's sign).
fn sides_of(nlp: &ScaledProblem, set: &ActiveSet, zb: &[f64]) -> Vec<Option<Side>> {
    let n = zb.len();
    let mut sides = vec![None; n];
    let mut free = vec![false; n];
    for &i in &set.free {
        free[i] = true;
    }
    for i in 0..n {
        if free[i] {
            continue;
        }
        sides[i] = Some(if nlp.fixed[i] {
            Side::Fixed
        } else if zb[i] < 0.0 {
            Side::Lower
        } else {
            Side::Upper
        });
    }
    sides
}

/// `xs` with the variables on active bounds put on them (the new problem's bounds).
fn snap(nlp: &ScaledProblem, mut xs: Vec<f64>, sides: &[Option<Side>]) -> Vec<f64> {
    for (i, side) in sides.iter().enumerate() {
        match side {
            Some(Side::Fixed | Side::Lower) => xs[i] = nlp.lo[i],
            Some(Side::Upper) => xs[i] = nlp.hi[i],
            None => {}
        }
    }
    xs
}

/// The trace record of an iteration starting at objective `f` with measures `kkt`.
fn trace_of(f: f64, kkt: &Kkt) -> IterTrace {
    IterTrace {
        f,
        feasibility: kkt.feas,
        stationarity: kkt.stat,
        penalty: 0.0,
        step: 1.0,
        qp_iterations: 1,
    }
}

/// Newton's method on the KKT system of `nlp` with the tangent's active set and
/// system, from the predicted point `start` (scaled in `nlp`'s problem): the output
/// where the KKT test passes with the active set unchanged (inequalities violated
/// by at most `tol`) but for the bounds that the predicted point and the corrector
/// steps crossed, now held ([`OnSet::hold_crossed`]; their number is
/// returned), within [`CORRECTOR_STEPS`] steps.
fn correct(
    mut nlp: ScaledProblem,
    start: (Vec<f64>, Vec<f64>),
    mut t: OnSet,
    mut w: Work,
    tol: f64,
) -> Result<(NlpOutput, usize), String> {
    let (mut xs, mut lam) = start;
    let mut iterations = nlp.info.iterations;
    for step in 0..=CORRECTOR_STEPS {
        if step < BOUND_ROUNDS {
            t.hold_crossed(&nlp, &mut xs);
        }
        nlp.constraints(&xs, true, &mut w.ev);
        let grad = nlp.gradient(&xs);
        let gl = lagrangian_gradient(&grad, &w.ev, &lam);
        let mut zb = bound_multipliers(&gl, &t.sides);
        t.release_wrong(&mut zb);
        let kkt = nlp.kkt(&xs, &grad, &w.ev, &lam, &zb);
        if let Some(why) = changed(&nlp, (&xs, &w.ev.c), (&lam, &zb), &t, tol) {
            return Err(why);
        }
        if nlp.converged(&kkt) {
            let c = w.ev.c.clone();
            let done = Stop::Done(Status::Converged);
            let out = nlp.finish(done, (xs, lam, zb), &kkt, &c, iterations);
            return Ok((out, t.held.len()));
        }
        if step == CORRECTOR_STEPS {
            return Err(format!(
                "the corrector did not converge in {CORRECTOR_STEPS} steps (KKT error {:.1e})",
                kkt.error()
            ));
        }
        let f = nlp.objective_uncounted(&xs);
        nlp.info.trace.push(trace_of(f, &kkt));
        nlp.hessian(&xs, &lam, &mut w.h, &mut w.norm);
        let norm = (nlp.alpha() > 0.0).then_some(&w.norm);
        let n = xs.len();
        let set = &t.set;
        let sys = t
            .sys
            .get_or_insert_with(|| ActiveSystem::new(set, n, &w.h, norm, &w.ev.jac));
        sys.factor(&w.h, norm, &w.ev.jac)
            .map_err(|e| format!("corrector: {e}"))?;
        let (dx, dl) = sys.solve(&gl, &w.ev.c);
        xs.iter_mut().zip(&dx).for_each(|(a, d)| *a += d);
        lam.iter_mut().zip(&dl).for_each(|(a, d)| *a += d);
        iterations += 1;
    }
    unreachable!("the loop returns at its last step")
}

impl OnSet {
    /// Hold the free variables that `xs` has past their bounds on them (put there,
    /// fixed in the system): the number held. Their multipliers must then come out of
    /// the right sign ([`changed`]), or the predictor gives up.
    fn hold_crossed(&mut self, nlp: &ScaledProblem, xs: &mut [f64]) -> usize {
        let mut held = 0;
        let released = &self.released;
        let mut now = Vec::new();
        self.set.free.retain(|&i| {
            if released.contains(&i) {
                return true;
            }
            let side = if xs[i] < nlp.lo[i] {
                Side::Lower
            } else if xs[i] > nlp.hi[i] {
                Side::Upper
            } else {
                return true;
            };
            xs[i] = if side == Side::Lower {
                nlp.lo[i]
            } else {
                nlp.hi[i]
            };
            self.sides[i] = Some(side);
            now.push(i);
            held += 1;
            false
        });
        if let Some(sys) = &mut self.sys {
            now.iter().for_each(|&i| sys.fix(i));
        }
        self.held.extend(now);
        held
    }

    /// Release the variables on bounds (held or of the active set) whose bound
    /// multipliers in `zb` came out of the wrong sign (free again, their multipliers
    /// zero; not held again): the number released.
    fn release_wrong(&mut self, zb: &mut [f64]) -> usize {
        let mut out = Vec::new();
        for (i, side) in self.sides.iter().enumerate() {
            let wrong = match side {
                Some(Side::Lower) => zb[i] > 0.0,
                Some(Side::Upper) => zb[i] < 0.0,
                _ => false,
            };
            if wrong && !self.released.contains(&i) {
                out.push(i);
            }
        }
        self.held.retain(|i| !out.contains(i));
        for &i in &out {
            self.sides[i] = None;
            self.set.free.push(i);
            if let Some(sys) = &mut self.sys {
                sys.unfix(i);
            }
            self.released.push(i);
            zb[i] = 0.0;
        }
        out.len()
    }
}

/// ∇f̃ + J̃ᵀλ̃.
fn lagrangian_gradient(grad: &[f64], ev: &ConstraintEval, lam: &[f64]) -> Vec<f64> {
    let mut g = grad.to_vec();
    let j = &ev.jac;
    for ((&r, &c), &v) in j.rows.iter().zip(&j.cols).zip(&j.vals) {
        g[c] += lam[r] * v;
    }
    g
}

/// The bound multipliers that make the Lagrangian stationary on the active bounds
/// (net, upper minus lower): −(∇L̃)_i there, zero on the free variables.
fn bound_multipliers(gl: &[f64], sides: &[Option<Side>]) -> Vec<f64> {
    gl.iter()
        .zip(sides)
        .map(|(g, s)| if s.is_some() { -g } else { 0.0 })
        .collect()
}

/// What changed the active set at the point `xs` (constraints `c`, multipliers
/// `lam`, `zb`), if anything: a free variable past its bound, an inactive inequality
/// violated by more than `tol`, an active inequality's or bound's multiplier of the
/// wrong sign.
fn changed(
    nlp: &ScaledProblem,
    (xs, c): (&[f64], &[f64]),
    (lam, zb): (&[f64], &[f64]),
    t: &OnSet,
    tol: f64,
) -> Option<String> {
    for &i in &t.set.free {
        if xs[i] < nlp.lo[i] - BOUND_SLACK || xs[i] > nlp.hi[i] + BOUND_SLACK {
            let past = (nlp.lo[i] - xs[i]).max(xs[i] - nlp.hi[i]);
            let weak = t.set.weak_bounds.contains(&i);
            return Some(format!(
                "variable {i} crossed its bound by {past:.1e} (scaled; weakly active: {weak})"
            ));
        }
    }
    let mut kept = vec![false; c.len()];
    for &r in &t.set.rows {
        kept[r] = true;
    }
    for r in nlp.n_eq..c.len() {
        if kept[r] && lam[r] < 0.0 {
            return Some(format!("the multiplier of row {r} changed sign"));
        }
        if !kept[r] && c[r] > tol {
            return Some(format!("row {r} became active"));
        }
    }
    for (i, side) in t.sides.iter().enumerate() {
        let wrong = match side {
            Some(Side::Lower) => zb[i] > 0.0,
            Some(Side::Upper) => zb[i] < 0.0,
            _ => false,
        };
        if wrong {
            return Some(format!("the bound multiplier of variable {i} changed sign"));
        }
    }
    None
}
