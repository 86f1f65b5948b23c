//! One chain of the continuation: the forward pass with its jump test and cold
//! retries, and the backward pass.

use super::bookkeeping::{attempt, make_row, take_resolve, timed_solve};
use super::checkpoint::Checkpoint;
use super::gate::{Gate, Kind, Priority};
use super::rows::{Attempt, PointEvent, Progress, Retry, Start, SweepRow};
use super::single_start::{merge_single_start, DefaultSolves};
use super::smooth::smooth_pass;
use super::spec::{Guard, SweepSpec};
use crate::error::AdsmError;
use crate::multistart::{better, record, solve_family_with, Optimum};
use crate::params::Params;
use crate::reference::Reference;
use crate::solution::Solution;
use crate::sqp::Settings;
use crate::starts::StartKind;
use rayon::prelude::*;

/// Relative change of J against the previous converged point that counts as a jump.
pub const J_JUMP_REL: f64 = 0.5;
/// Change of T_DS or T_stance (s) against the previous converged point that counts
/// as a jump.
pub const TIME_JUMP_S: f64 = 0.05;

/// What jumped between `prev` and `s` (None: no jump), per [`J_JUMP_REL`] and
/// [`TIME_JUMP_S`].
pub fn jump(prev: &Solution, s: &Solution) -> Option<String> {
    let rel = (s.j - prev.j).abs() / prev.j.abs().max(1e-12);
    if !(rel <= J_JUMP_REL) {
        return Some(format!("J {:.4} -> {:.4}", prev.j, s.j));
    }
    if !((s.t_ds - prev.t_ds).abs() <= TIME_JUMP_S) {
        return Some(format!("T_DS {:.4} -> {:.4} s", prev.t_ds, s.t_ds));
    }
    if !((s.t_stance - prev.t_stance).abs() <= TIME_JUMP_S) {
        return Some(format!(
            "T_stance {:.4} -> {:.4} s",
            prev.t_stance, s.t_stance
        ));
    }
    None
}

/// Least alpha of a point that a multi-start sweep takes as unimodal: its forward
/// pass solves only the first [`UNIMODAL_STARTS`] starts of the point's family. On
/// `adsm sweep --table1 --starts 8` every solve of the weight sweep's alpha ≥ 2.5e-4
/// reached one optimum (J within 1e-6 relative), in every run measured; see
/// `docs/multistart.md`.
pub const UNIMODAL_MIN_ALPHA: f64 = 2.5e-4;

/// Least damping c (N·s/m²) of a point that a multi-start sweep takes as unimodal
/// ([`UNIMODAL_MIN_ALPHA`]): on `adsm sweep --table1 --starts 8` no start of the
/// family, nor any stage after the forward pass, found an optimum lower than the
/// warm solve's by more than 1e-6 relative at the damping sweep's c ≥ 7500, in every
/// run measured. Both thresholds are measured on Table 1's sweeps only (alpha at
/// k = 5e4, c = 100; c at k = 2e4, alpha = 0); elsewhere they are an assumption
/// (`adsm solve --starts N` solves every start).
pub const UNIMODAL_MIN_C: f64 = 7500.0;

/// Starts of the family a multi-start forward pass solves at a unimodal point
/// ([`UNIMODAL_MIN_ALPHA`], [`UNIMODAL_MIN_C`]): the default guess, a homotopy, and
/// the other method's solve of the default guess, the first and last of which the
/// single-start chains beside the forward pass share.
pub const UNIMODAL_STARTS: usize = 3;

/// The number of starts of `p`'s family in the forward pass of a sweep of `starts`
/// starts: `starts`, or at most [`UNIMODAL_STARTS`] at a unimodal point.
pub fn family_size(p: &Params, starts: usize) -> usize {
    if p.alpha >= UNIMODAL_MIN_ALPHA || p.c >= UNIMODAL_MIN_C {
        starts.min(UNIMODAL_STARTS)
    } else {
        starts
    }
}

/// A point's cold solve: the best of its start family of [`family_size`] starts
/// (start 0, the default guess, alone when `starts` = 1; from cell `shared` where
/// given, and its other-method start from the same cell of `ctx.other_defaults`),
/// every start's attempt, and the optima found.
pub(super) fn cold_solve(
    ctx: Ctx,
    p: &Params,
    shared: Option<(&DefaultSolves, usize)>,
) -> Result<(Solution, Start, Vec<Attempt>, Vec<Optimum>), AdsmError> {
    let other = ctx.settings.with_other_method();
    let known = |kind: StartKind| -> Option<Result<(Solution, f64), AdsmError>> {
        // an error (invalid input) is not kept: it is computed again, and returned
        let from = |cells: &DefaultSolves,
                    k: usize,
                    solve: &dyn Fn() -> Result<(Solution, f64), AdsmError>| {
            match cells.get(k, || solve().ok()) {
                Some(v) => Ok(v),
                None => solve(),
            }
        };
        match (kind, shared) {
            (StartKind::Default, Some((d, k))) => Some(from(d, k, &|| ctx.solve(p, None))),
            (StartKind::OtherMethod, Some((_, k))) => ctx
                .other_defaults
                .map(|d| from(d, k, &|| timed_solve(p, &other, None))),
            _ => None,
        }
    };
    let fam = solve_family_with(p, ctx.settings, family_size(p, ctx.spec.starts), &known)?;
    let optima = fam.optima();
    let attempts = fam
        .solves
        .iter()
        .enumerate()
        .map(|(i, (_, s, t))| attempt(Start::family(i), s, *t))
        .collect();
    let b = fam.best();
    let s = fam.solves.into_iter().nth(b).expect("starts >= 1").1;
    Ok((s, Start::family(b), attempts, optima))
}

/// Run one chain (points `range` of `spec`): the forward pass, then the backward
/// pass, or, where `starts` > 1, the single-start chains (by the settings' method and
/// by the other one) beside the forward pass, their rows merged in
/// ([`merge_single_start`]), and the smoothing pass. With `gated`, as
/// one chain of a scheduled run (its solves through the gate, its default-guess
/// solves in the cells the run's helpers fill).
pub(super) fn run_chain(
    spec: &SweepSpec,
    range: std::ops::Range<usize>,
    settings: &Settings,
    reference: Option<&Reference>,
    progress: Progress,
    checkpoint: Option<&Checkpoint>,
    gated: Option<Gated>,
) -> Result<Vec<SweepRow>, AdsmError> {
    let ctx = Ctx {
        spec,
        settings,
        reference,
        progress,
        checkpoint,
        gate: gated.map(|g| (g.gate, g.chain)),
        other_defaults: None,
    };
    chain(ctx, range, gated.and_then(|g| g.defaults))
}

/// A chain of a scheduled run: the run's gate, the chain's index in the run (its
/// priority) and, under the default guard, the cells of its default-guess solves.
#[derive(Clone, Copy)]
pub(super) struct Gated<'a> {
    pub gate: &'a Gate,
    pub chain: usize,
    pub defaults: Option<&'a DefaultSolves>,
}

/// What every pass of one chain reads: the sweep, the solver settings, the
/// reference, where progress goes, where checkpoints are kept and, in a scheduled
/// run, the gate with the chain's index.
#[derive(Clone, Copy)]
pub(super) struct Ctx<'a> {
    spec: &'a SweepSpec,
    settings: &'a Settings,
    reference: Option<&'a Reference>,
    progress: Progress<'a>,
    checkpoint: Option<&'a Checkpoint>,
    gate: Option<(&'a Gate, usize)>,
    /// A multi-start forward pass's cells of the other method's default-guess solves,
    /// shared with the other-method single-start chain beside it.
    other_defaults: Option<&'a DefaultSolves>,
}

impl Ctx<'_> {
    /// One of the chain's own solves of point `p` (from `init`, or the default guess),
    /// with its wall time; through the gate in a scheduled run.
    fn solve(&self, p: &Params, init: Option<&Solution>) -> Result<(Solution, f64), AdsmError> {
        match self.gate {
            None => timed_solve(p, self.settings, init),
            Some((gate, chain)) => {
                // a gated chain runs one solve at a time: its point does not matter
                let priority = Priority {
                    chain,
                    kind: Kind::Chain,
                    point: 0,
                };
                gate.run(priority, || timed_solve(p, self.settings, init))
            }
        }
    }
}

/// [`run_chain`], its default-guess solves from `shared` where given.
fn chain(
    ctx: Ctx,
    range: std::ops::Range<usize>,
    shared: Option<&DefaultSolves>,
) -> Result<Vec<SweepRow>, AdsmError> {
    let Ctx {
        spec,
        settings,
        reference,
        progress,
        checkpoint,
        ..
    } = ctx;
    let matches = |row: &SweepRow, i: usize| matches(spec, row, i);
    if let Some(cp) = checkpoint {
        let path = cp.chain_path(spec.param, &range);
        if let Some(rows) =
            cp.load::<Vec<SweepRow>>(&path, settings, (spec.warm, spec.guard, spec.starts))
        {
            if rows.len() == range.len()
                && rows.iter().zip(range.clone()).all(|(r, i)| matches(r, i))
            {
                for (row, i) in rows.iter().zip(range.clone()) {
                    progress(&PointEvent::of(row, i));
                }
                return Ok(rows);
            }
        }
    }
    let chain_range = range.clone();
    let mut rows = if spec.warm && spec.starts > 1 {
        // The single-start chain beside the forward pass (rayon::join; the same
        // results on one thread), its rows merged in before the smoothing pass.
        let single = SweepSpec {
            starts: 1,
            ..spec.clone()
        };
        let single_cp = checkpoint.map(Checkpoint::single_start);
        let quiet: Progress = &|_: &PointEvent| {};
        let defaults = DefaultSolves::new(range.len());
        let single_ctx = Ctx {
            spec: &single,
            progress: quiet,
            checkpoint: single_cp.as_ref(),
            ..ctx
        };
        // and the single-start chain by the other method (at alpha = 0 the two
        // methods' continuations follow different branches of optima)
        let other_settings = settings.with_other_method();
        let other_cp = checkpoint.map(Checkpoint::other_method);
        let other_ctx = Ctx {
            settings: &other_settings,
            checkpoint: other_cp.as_ref(),
            ..single_ctx
        };
        let other_defaults = DefaultSolves::new(range.len());
        let forward_ctx = Ctx {
            other_defaults: Some(&other_defaults),
            ..ctx
        };
        let (rows, (plain, other)) = rayon::join(
            || forward_pass(forward_ctx, range.clone(), Some(&defaults)),
            || {
                rayon::join(
                    || chain(single_ctx, range.clone(), Some(&defaults)),
                    || chain(other_ctx, range.clone(), Some(&other_defaults)),
                )
            },
        );
        let mut rows = rows?;
        merge_single_start(&mut rows, plain?);
        merge_single_start(&mut rows, other?);
        rows
    } else if spec.warm && spec.guard == Guard::Always && shared.is_none() && ctx.gate.is_none() {
        // Every point's default-guess solve depends on nothing in the chain: they
        // run as parallel tasks beside the forward pass, which takes each from its
        // cell (rayon::join; the same results on one thread).
        let defaults = DefaultSolves::new(range.len());
        let (rows, ()) = rayon::join(
            || forward_pass(ctx, range.clone(), Some(&defaults)),
            || default_solves(ctx, range.clone(), &defaults),
        );
        rows?
    } else {
        forward_pass(ctx, range, shared)?
    };
    if spec.warm && spec.starts > 1 {
        smooth_pass(&mut rows, settings, reference)?;
    } else if spec.warm {
        backward_pass(ctx, &mut rows)?;
    }
    if let Some(cp) = checkpoint {
        cp.save(
            &cp.chain_path(spec.param, &chain_range),
            settings,
            (spec.warm, spec.guard, spec.starts),
            &rows,
        )?;
    }
    Ok(rows)
}

/// Fill `defaults` with the default-guess solves of the points of `range` that have
/// no checkpointed row, in parallel, skipping those another thread has taken on.
fn default_solves(ctx: Ctx, range: std::ops::Range<usize>, defaults: &DefaultSolves) {
    let first = range.start;
    range.into_par_iter().for_each(|i| {
        if saved_point(ctx, i).is_none() {
            solve_ahead(ctx.spec, first, i, ctx.settings, defaults);
        }
    });
}

/// In a scheduled run: the first of `range`'s default-guess solves that no thread
/// has taken on yet and whose point has no checkpointed row (a point skipped is
/// marked taken on, with nothing to read), if any.
pub(super) fn next_ahead(
    spec: &SweepSpec,
    range: std::ops::Range<usize>,
    settings: &Settings,
    checkpoint: Option<&Checkpoint>,
    defaults: &DefaultSolves,
) -> Option<usize> {
    let first = range.start;
    while let Some(k) = defaults.first_unclaimed(0..range.len()) {
        let i = first + k;
        let saved = saved_row(spec, settings, checkpoint, i).is_some();
        if !saved && spec.point_params(i).is_ok() {
            return Some(i);
        }
        // nothing to solve ahead here: the chain reads its row, or reports the error
        defaults.solve_ahead(k, || None);
    }
    None
}

/// Solve point `i`'s default guess ahead of its chain into `defaults` (false where
/// another thread has taken it on meanwhile).
pub(super) fn solve_ahead(
    spec: &SweepSpec,
    first: usize,
    i: usize,
    settings: &Settings,
    defaults: &DefaultSolves,
) -> bool {
    let Ok(p) = spec.point_params(i) else {
        return false;
    };
    defaults.solve_ahead(i - first, || timed_solve(&p, settings, None).ok())
}

/// The checkpointed forward-pass row of point `i`, where one matches the run.
fn saved_point(ctx: Ctx, i: usize) -> Option<SweepRow> {
    saved_row(ctx.spec, ctx.settings, ctx.checkpoint, i)
}

/// [`saved_point`] from its parts.
fn saved_row(
    spec: &SweepSpec,
    settings: &Settings,
    checkpoint: Option<&Checkpoint>,
    i: usize,
) -> Option<SweepRow> {
    checkpoint.and_then(|cp| {
        cp.load::<SweepRow>(
            &cp.point_path(spec.param, i),
            settings,
            (spec.warm, spec.guard, spec.starts),
        )
        .filter(|r| matches(spec, r, i))
    })
}

/// Whether checkpointed `row` belongs to point `i` of `spec`.
fn matches(spec: &SweepSpec, row: &SweepRow, i: usize) -> bool {
    spec.point_params(i).is_ok_and(|p| row.solution.params == p)
        && row.value.to_bits() == spec.values[i].to_bits()
        && row.param == spec.param
}

/// The forward pass of one chain: every point warm from the last good one (cold
/// where there is none), with the guard's cold solves and retries.
fn forward_pass(
    ctx: Ctx,
    range: std::ops::Range<usize>,
    shared: Option<&DefaultSolves>,
) -> Result<Vec<SweepRow>, AdsmError> {
    let Ctx {
        spec,
        settings,
        reference,
        progress,
        checkpoint,
        ..
    } = ctx;
    let first = range.start;
    let mut rows: Vec<SweepRow> = Vec::with_capacity(range.len());
    let mut last_good: Option<Solution> = None;
    for i in range {
        let saved = saved_point(ctx, i);
        let resumed = saved.is_some();
        let p = spec.point_params(i)?;
        let cell = shared.map(|d| (d, i - first));
        let neighbour = if spec.warm { last_good.as_ref() } else { None };
        let row = match (saved, neighbour) {
            (Some(row), _) => row,
            (None, None) => {
                let (s, start, a, optima) = cold_solve(ctx, &p, cell)?;
                let mut row = make_row(
                    spec.param,
                    spec.values[i],
                    s,
                    start,
                    Retry::None,
                    a,
                    reference,
                );
                row.optima = optima;
                row
            }
            (None, Some(prev)) => warm_point(ctx, i, &p, prev, cell)?,
        };
        if row.is_success() {
            last_good = Some(row.solution.clone());
        }
        if let (Some(cp), false) = (checkpoint, resumed) {
            cp.save(
                &cp.point_path(spec.param, i),
                settings,
                (spec.warm, spec.guard, spec.starts),
                &row,
            )?;
        }
        progress(&PointEvent::of(&row, i));
        rows.push(row);
    }
    Ok(rows)
}

/// Point `i` (parameters `p`) of the forward pass solved warm from `prev`, the
/// chain's last good solution, with the guard's cold solve (from `cell` where given)
/// where the guard asks for it or the warm solve failed or jumped.
fn warm_point(
    ctx: Ctx,
    i: usize,
    p: &Params,
    prev: &Solution,
    cell: Option<(&DefaultSolves, usize)>,
) -> Result<SweepRow, AdsmError> {
    let spec = ctx.spec;
    // Guard::Always needs the cold solve at every point: run it beside the warm one
    // (rayon::join; the same results on one thread), or after it in a scheduled run
    // (whose helpers solve it ahead).
    let (warm, cold) = if spec.guard != Guard::Always {
        (ctx.solve(p, Some(prev)), None)
    } else if ctx.gate.is_some() {
        let w = ctx.solve(p, Some(prev));
        (w, Some(cold_solve(ctx, p, cell)))
    } else {
        let (w, c) = rayon::join(|| ctx.solve(p, Some(prev)), || cold_solve(ctx, p, cell));
        (w, Some(c))
    };
    let (w, tw) = warm?;
    let mut attempts = vec![attempt(Start::Neighbour, &w, tw)];
    let mut optima = Vec::new();
    record(&mut optima, &w, &Start::Neighbour.to_string());
    let retry = if !w.status.is_success() {
        Retry::WarmFailed
    } else if let Some(what) = jump(prev, &w) {
        Retry::Jump(what)
    } else if spec.guard == Guard::Always {
        Retry::Always
    } else {
        Retry::None
    };
    let (s, start) = if retry == Retry::None {
        (w, Start::Neighbour)
    } else {
        let (c, cold_start, cold_attempts, cold_optima) = match cold {
            Some(c) => c?,
            None => cold_solve(ctx, p, cell)?,
        };
        attempts.extend(cold_attempts);
        crate::multistart::merge(&mut optima, &cold_optima);
        if better(&c, &w) {
            (c, cold_start)
        } else {
            (w, Start::Neighbour)
        }
    };
    let mut row = make_row(
        spec.param,
        spec.values[i],
        s,
        start,
        retry,
        attempts,
        ctx.reference,
    );
    row.optima = optima;
    Ok(row)
}

/// The backward (next-neighbour) pass of the continuation policy, in place.
fn backward_pass(ctx: Ctx, rows: &mut [SweepRow]) -> Result<(), AdsmError> {
    let reference = ctx.reference;
    let n = rows.len();
    let mut improved_next = false;
    for i in (0..n.saturating_sub(1)).rev() {
        let next = &rows[i + 1];
        let suspect = !rows[i].is_success() || next.retry != Retry::None || improved_next;
        improved_next = false;
        if !(suspect && next.is_success()) {
            continue;
        }
        let p = rows[i].solution.params.clone();
        let (b, tb) = ctx.solve(&p, Some(&next.solution))?;
        improved_next = take_resolve(&mut rows[i], b, tb, Start::NextNeighbour, reference);
    }
    Ok(())
}
