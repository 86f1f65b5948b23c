//! The `solve` entry point: validation, the initial point (default guess or warm
//! start, its multipliers moved into the new scaling), and the SQP runs with their
//! rescaling restarts (or one run of the NLP interior point, `Method::InteriorPoint`).
//!
//! Why the restarts exist and their thresholds: `docs/solver.md`, sections Scaling and
//! Rescaling restarts.

use crate::error::AdsmError;
use crate::guess::{default_guess, warm_start};
use crate::ipm::{warm_push, Ipm, WARM_BOUND_PUSH};
use crate::model::WalkingModel;
use crate::nlp::{Method, Predictor, Settings, SolveInfo, Status, Stop};
use crate::params::Params;
use crate::sensitivity::predictor;
use crate::solution::{build_solution, Solution};
use crate::sqp::Sqp;
use crate::transcription::{Transcription, DS_CONTROL_FACTOR_MAX};
use std::sync::Arc;

/// Solve the problem `p` from the default guess, or warm-started from `init`: by the
/// tangent predictor and its corrector where `init` is a solution of the same model
/// and mesh at parameters close to `p`'s ([`Settings::predictor`];
/// [`crate::sensitivity::predictor`]), else (and where it gives up: the reason is in
/// `info.predictor`) by the warm-started solver.
pub fn solve(
    p: &Params,
    settings: &Settings,
    init: Option<&Solution>,
) -> Result<Solution, AdsmError> {
    solve_model(p, p.model.walking(), settings, init)
}

/// [`solve`] for a walking model given by its implementation of the seam (one not
/// among [`ModelKind`](crate::model::ModelKind)'s, e.g. a user's or a test's own).
pub fn solve_model(
    p: &Params,
    model: Arc<dyn WalkingModel>,
    settings: &Settings,
    init: Option<&Solution>,
) -> Result<Solution, AdsmError> {
    p.validate()?;
    settings.validate()?;
    if let Some(s) = init {
        if s.params.model.name() != p.model.name() {
            return Err(AdsmError::InvalidGuess(format!(
                "the warm start is a solution of the {} model, the problem is the {} model",
                s.params.model.name(),
                p.model.name()
            )));
        }
    }
    let mut tr = Transcription::with_model(p, model);
    let x0 = match init {
        Some(s) => {
            s.trajectory.validate().map_err(AdsmError::InvalidGuess)?;
            warm_start(&tr, &s.trajectory)
        }
        None => default_guess(&tr),
    };
    let fell_back = match init {
        Some(s) if settings.predictor => match by_predictor(s, &mut tr, settings) {
            Ok(sol) => return Ok(sol),
            Err(why) => Some(why),
        },
        _ => None,
    };
    let mut sol = run_from(tr, settings, &x0, init)?;
    if let Some((why, spent)) = fell_back {
        sol.info.predictor = Predictor::FellBack(why);
        sol.info.times.total += spent;
    }
    Ok(sol)
}

/// The warm re-solve of `tr` from `s` by the tangent predictor
/// ([`crate::sensitivity::predictor`]) where `s` is eligible and the corrector
/// converges; else why not, and the time the attempt took (s). `tr`'s
/// double-support scale may be changed (the fallback sets its own).
fn by_predictor(
    s: &Solution,
    tr: &mut Transcription,
    settings: &Settings,
) -> Result<Solution, (String, f64)> {
    let t0 = std::time::Instant::now();
    if let Some(why) = predictor::not_eligible(s, &tr.params.clone(), tr) {
        return Err((why, t0.elapsed().as_secs_f64()));
    }
    match predictor::predict_correct(s, tr, settings) {
        Ok((out, held_bounds)) => {
            let mut info = out.info;
            note_smallest_violation(&mut info);
            info.predictor = Predictor::Used { held_bounds };
            info.times.total = t0.elapsed().as_secs_f64();
            let x = tr.unscale(&out.xs);
            Ok(build_solution(
                tr,
                settings,
                &x,
                Status::Converged,
                info,
                out.lam,
                out.zb,
            ))
        }
        Err(why) => Err((why, t0.elapsed().as_secs_f64())),
    }
}

/// The multipliers of `s` in the scaling of `tr`, where its mesh matches.
fn warm_multipliers(tr: &Transcription, s: &Solution) -> Option<(Vec<f64>, Vec<f64>)> {
    let p = &tr.params;
    let same = s.trajectory.n_ds == p.mesh.n_ds
        && s.trajectory.n_ss == p.mesh.n_ss
        && s.multipliers.len() == tr.n_rows()
        && s.bound_multipliers.len() == tr.layout.n_var
        && s.multipliers
            .iter()
            .chain(&s.bound_multipliers)
            .all(|v| v.is_finite());
    same.then(|| rescale_multipliers(tr, s)).flatten()
}

/// Scaled constraint violation below which some iterate of a failed solve must have
/// come for the failure to be called numerical rather than infeasible.
pub const INFEASIBLE_VIOLATION: f64 = 1e-3;

/// The smallest violation of the solve's iterates and its final point.
fn note_smallest_violation(info: &mut SolveInfo) {
    info.smallest_violation = info
        .trace
        .iter()
        .map(|t| t.feasibility)
        .fold(info.constraint_violation, f64::min);
}

/// The status of a solve that failed (not at a limit) after both methods: infeasible
/// where no iterate came within [`INFEASIBLE_VIOLATION`] of feasibility (the smallest
/// violation reached is `info.smallest_violation`; e.g. the SLIP at k = 5e4, where no
/// periodic gait exists), else as the solver said.
fn infeasible_or(status: Status, info: &SolveInfo) -> Status {
    let failed = !status.is_success() && !matches!(status, Status::MaxIterations | Status::MaxTime);
    if failed && info.smallest_violation > INFEASIBLE_VIOLATION {
        Status::Infeasible
    } else {
        status
    }
}

/// Solve `p` from the physical point `x0` (a start of a
/// [`StartFamily`](crate::starts::StartFamily)): no multipliers are handed over.
pub(crate) fn solve_from_point(
    p: &Params,
    settings: &Settings,
    x0: &[f64],
) -> Result<Solution, AdsmError> {
    p.validate()?;
    settings.validate()?;
    run_from(Transcription::new(p), settings, x0, None)
}

/// The SQP runs from `x0` (multipliers from `init` where its mesh matches).
fn run_from(
    mut tr: Transcription,
    settings: &Settings,
    x0: &[f64],
    init: Option<&Solution>,
) -> Result<Solution, AdsmError> {
    // (1 from the default guess)
    tr.set_ds_control_factor(tr.ds_control_factor_for(x0[tr.layout.tds]));
    let lam0 = init.and_then(|s| warm_multipliers(&tr, s));
    let t0 = std::time::Instant::now();
    // The NLP interior point where asked for; where it stalls or fails (not at a
    // limit), the SQP from the same start, with what is left of the iteration and time
    // limits (its counters then add to the interior point's).
    let mut before: Option<SolveInfo> = None;
    if settings.method == Method::InteriorPoint {
        let push = init.map_or(WARM_BOUND_PUSH, |s| {
            warm_push(&s.params, s.status.is_success(), &tr.params)
        });
        let out = Ipm::new(&tr, settings)
            .with_warm_push(push)
            .run(tr.scale(x0), lam0.clone());
        let limit = matches!(out.stop.status(), Status::MaxIterations | Status::MaxTime);
        if out.stop.status().is_success() || limit {
            let x = tr.unscale(&out.xs);
            let status = out.stop.status();
            let mut info = out.info;
            note_smallest_violation(&mut info);
            return Ok(build_solution(
                &tr, settings, &x, status, info, out.lam, out.zb,
            ));
        }
        if settings.verbose {
            eprintln!(
                "interior point: {:?}; the SQP from the same start",
                out.stop.status()
            );
        }
        before = Some(out.info);
    }
    // Runs of the SQP: a run stops early where T_DS has moved far from the one the
    // DS controls' scale was set for, and the next run resumes from its point and
    // multipliers in the new scaling (cold k = 1e5 at alpha = 0: T_DS falls from 0.1 to
    // 0.012 s, and the solve took 269 iterations in the start's scaling).
    let mut xs = tr.scale(x0);
    let mut warm = lam0;
    let mut info = SolveInfo::default();
    let used = before.as_ref().map_or(0, |i| i.iterations);
    loop {
        let mut st = settings.clone();
        st.max_iter = settings.max_iter.saturating_sub(info.iterations + used);
        st.max_time = (settings.max_time - t0.elapsed().as_secs_f64()).max(0.0);
        let out = Sqp::new(&tr, &st)
            .stop_for_rescale(info.rescales < MAX_RESCALES)
            .seed_subproblems(info.rescales == 0)
            .run(xs, warm);
        info.extend(out.info);
        let x = tr.unscale(&out.xs);
        if out.stop != Stop::Rescale {
            if let Some(mut first) = before {
                first.extend(info);
                info = first;
            }
            note_smallest_violation(&mut info);
            let status = infeasible_or(out.stop.status(), &info);
            return Ok(build_solution(
                &tr, settings, &x, status, info, out.lam, out.zb,
            ));
        }
        let old_scale = tr.var_scale.clone();
        let f = tr.ds_control_factor_for(x[tr.layout.tds]);
        if settings.verbose {
            eprintln!(
                "rescale: T_DS {:.4} s, double-support controls' scale ×{:.3} → ×{:.3}",
                x[tr.layout.tds],
                tr.ds_control_factor(),
                f
            );
        }
        tr.set_ds_control_factor(f);
        info.rescales += 1;
        // rows keep their scales; a bound multiplier follows σ_x
        let zb = rescaled(&out.zb, 1.0, &old_scale, &tr.var_scale);
        xs = tr.scale(&x);
        warm = Some((out.lam, zb));
    }
}

/// Rescaling restarts of one solve at most (see [`solve`]).
pub const MAX_RESCALES: usize = 3;

/// The warm start's scaled multipliers in the scaling of `tr`. Multipliers are stored
/// scaled, and the scales follow the parameters (spring rows and variables with M·g/k,
/// the objective with alpha): a start from another point of a sweep would otherwise
/// hand the SQP multipliers off by the ratio of the two scalings (2× between k = 5e3
/// and 1e4, up to 4× between two points of the weight sweep). The double-support
/// controls' scale also follows the start ([`Solution::ds_control_factor`]).
fn rescale_multipliers(tr: &Transcription, s: &Solution) -> Option<(Vec<f64>, Vec<f64>)> {
    let f_old = s.ds_control_factor;
    if !(1.0..=DS_CONTROL_FACTOR_MAX).contains(&f_old) {
        return None;
    }
    if s.params == tr.params && f_old == tr.ds_control_factor() {
        return Some((s.multipliers.clone(), s.bound_multipliers.clone()));
    }
    // (a file's parameters are checked before they set scales)
    s.params.validate().ok()?;
    let mut old = Transcription::new(&s.params);
    old.set_ds_control_factor(f_old);
    if old.n_rows() != tr.n_rows() || old.layout.n_var != tr.layout.n_var {
        return None;
    }
    let f = old.scales.obj / tr.scales.obj;
    let lam = rescaled(&s.multipliers, f, &old.row_scale, &tr.row_scale);
    let zb = rescaled(&s.bound_multipliers, f, &old.var_scale, &tr.var_scale);
    lam.iter()
        .chain(&zb)
        .all(|v| v.is_finite())
        .then_some((lam, zb))
}

/// Scaled multipliers `vals` moved from one scaling to another, keeping their
/// physical values (λ_r = obj·λ̃_r/σ_r, z_i = obj·z̃_i/σ_i): `obj_ratio` is
/// obj_old/obj_new, `old_scale` and `new_scale` the row or variable scales.
pub(crate) fn rescaled(
    vals: &[f64],
    obj_ratio: f64,
    old_scale: &[f64],
    new_scale: &[f64],
) -> Vec<f64> {
    vals.iter()
        .zip(old_scale.iter().zip(new_scale))
        .map(|(v, (so, sn))| v * obj_ratio * sn / so)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A warm start from another parameter set hands the SQP the same physical
    /// multipliers (λ_r = obj·λ̃_r/σ_r, z_i = obj·z̃_i/σ_i) in the new problem's scaling,
    /// the double-support controls' scale factors of both included.
    #[test]
    fn warm_multipliers_keep_their_physical_values_across_scalings() {
        let p1 = Params::builder()
            .k(2e4)
            .c(100.0)
            .alpha(0.0)
            .mesh(10, 20)
            .build()
            .unwrap();
        let mut s1 = solve(&p1, &Settings::default(), None).unwrap();
        assert!(s1.status.is_success());
        assert!(s1.multipliers.iter().any(|v| v.abs() > 1e-6));
        // nonzero bound multipliers on every variable (the controls have no bounds,
        // so a solution's are zero there), and a rescaled start
        s1.bound_multipliers = (0..s1.bound_multipliers.len())
            .map(|i| 1.0 + i as f64)
            .collect();
        s1.ds_control_factor = 3.0;
        let p2 = Params::builder()
            .k(8e4)
            .c(100.0)
            .alpha(0.3)
            .mesh(10, 20)
            .build()
            .unwrap();
        let (mut t1, mut t2) = (Transcription::new(&p1), Transcription::new(&p2));
        t1.set_ds_control_factor(3.0);
        t2.set_ds_control_factor(10.0);
        // the two scalings differ: the check below is not the identity
        assert!((t1.scales.obj / t2.scales.obj - 1.0).abs() > 0.1);
        assert!((t1.scales.s / t2.scales.s - 4.0).abs() < 1e-12);
        let (lam, zb) = rescale_multipliers(&t2, &s1).expect("same layout");
        for r in 0..t1.n_rows() {
            let phys1 = t1.scales.obj * s1.multipliers[r] / t1.row_scale[r];
            let phys2 = t2.scales.obj * lam[r] / t2.row_scale[r];
            assert!(
                (phys1 - phys2).abs() <= 1e-12 * phys1.abs().max(1e-300),
                "row {r}"
            );
        }
        for i in 0..t1.layout.n_var {
            let phys1 = t1.scales.obj * s1.bound_multipliers[i] / t1.var_scale[i];
            let phys2 = t2.scales.obj * zb[i] / t2.var_scale[i];
            assert!(
                (phys1 - phys2).abs() <= 1e-12 * phys1.abs().max(1e-300),
                "var {i}"
            );
        }
        // same parameters: unchanged; a different layout (alpha = 1 drops the slacks
        // and power rows): none
        let same = rescale_multipliers(&t1, &s1).unwrap();
        assert_eq!(same, (s1.multipliers.clone(), s1.bound_multipliers.clone()));
        let p3 = Params::builder()
            .k(2e4)
            .alpha(1.0)
            .mesh(10, 20)
            .build()
            .unwrap();
        assert!(rescale_multipliers(&Transcription::new(&p3), &s1).is_none());
        // a file's factor outside [1, DS_CONTROL_FACTOR_MAX]: no multipliers
        for bad in [0.0, -1.0, f64::NAN, 1e3] {
            let mut s = s1.clone();
            s.ds_control_factor = bad;
            assert!(rescale_multipliers(&t1, &s).is_none(), "{bad}");
        }
    }
}
