//! A sweep row's bookkeeping: the row of a kept solution, the attempt of a solve,
//! and whether (and how) a re-solve replaces a row's solution; shared by the chain's
//! passes (`chain.rs`), the smoothing pass (`smooth.rs`), the merge of the
//! single-start chains (`single_start.rs`) and the shared points (`shared.rs`,
//! `spread.rs`).

use super::rows::{Attempt, Retry, Start, SweepRow};
use super::spec::SweepParam;
use crate::error::AdsmError;
use crate::multistart::record;
use crate::params::Params;
use crate::reference::{pearson_r, rmse, Reference};
use crate::solution::Solution;
use crate::solve::solve;
use crate::sqp::Settings;
use std::time::Instant;

/// Relative J decrease that makes a backward (next-neighbour) re-solve replace a
/// point's solution.
pub const BACKWARD_GAIN: f64 = 1e-9;

/// Solve `p` (from `init`, or the default guess), with the wall time (s).
pub(super) fn timed_solve(
    p: &Params,
    settings: &Settings,
    init: Option<&Solution>,
) -> Result<(Solution, f64), AdsmError> {
    let t0 = Instant::now();
    let s = solve(p, settings, init)?;
    Ok((s, t0.elapsed().as_secs_f64()))
}

/// The attempt of solve `s` from `start` that took `time` s.
pub(super) fn attempt(start: Start, s: &Solution, time: f64) -> Attempt {
    Attempt {
        start,
        status: s.status,
        iterations: s.info.iterations,
        j: s.j,
        time,
    }
}

/// The row of point `value` of a `param` sweep that keeps `sol` (from `start`), with
/// its retry and attempts (no optima yet), and r and RMSE against `reference`.
pub(super) fn make_row(
    param: SweepParam,
    value: f64,
    sol: Solution,
    start: Start,
    retry: Retry,
    attempts: Vec<Attempt>,
    reference: Option<&Reference>,
) -> SweepRow {
    let finite = |v: f64| v.is_finite().then_some(v);
    let r = reference.and_then(|rf| finite(pearson_r(&sol.vgrf_101, rf)));
    let e = reference.and_then(|rf| finite(rmse(&sol.vgrf_101, rf)));
    SweepRow {
        param,
        value,
        status: sol.status,
        iterations: sol.info.iterations,
        total_iterations: attempts.iter().map(|a| a.iterations).sum(),
        summary: sol.summary(),
        r,
        rmse: e,
        time: attempts.iter().map(|a| a.time).sum(),
        start,
        retry,
        attempts,
        solution: sol,
        optima: Vec::new(),
    }
}

/// Whether a neighbour's re-solve `b` replaces the kept solution of `cur` (backward
/// and smoothing passes): it succeeds, and `cur` failed or `b`'s J is lower by more
/// than [`BACKWARD_GAIN`] relative.
pub(super) fn replaces(b: &Solution, cur: &SweepRow) -> bool {
    b.status.is_success()
        && (!cur.is_success() || b.j < cur.summary.j - BACKWARD_GAIN * cur.summary.j.abs())
}

/// Take the re-solve `b` of `row` (from `start`, `tb` s) into it: one more attempt,
/// its optimum recorded, and its solution where it [`replaces`] the row's (the row's
/// retry, attempts and optima kept); whether it did. The backward pass, the
/// smoothing pass and the spread of shared points all take their re-solves so.
pub(super) fn take_resolve(
    row: &mut SweepRow,
    b: Solution,
    tb: f64,
    start: Start,
    reference: Option<&Reference>,
) -> bool {
    record(&mut row.optima, &b, &start.to_string());
    row.attempts.push(attempt(start, &b, tb));
    if !replaces(&b, row) {
        row.total_iterations += b.info.iterations;
        row.time += tb;
        return false;
    }
    let optima = std::mem::take(&mut row.optima);
    let attempts = std::mem::take(&mut row.attempts);
    let retry = row.retry.clone();
    *row = make_row(row.param, row.value, b, start, retry, attempts, reference);
    row.optima = optima;
    true
}
