//! Solving one problem from a family of starts ([`crate::starts`]) and recording the
//! distinct local optima found.
//!
//! - The starts are solved in parallel on the current rayon pool; the results are
//!   collected in start order, and the best is chosen by (success, lower J, lower
//!   start index), so the outcome does not depend on which solve finished first or
//!   on the number of threads.
//! - An **optimum** is a solve that succeeded and whose independent re-check
//!   ([`crate::check::recheck`]) finds no scaled violation above [`RECHECK_TOL`].
//!   Two optima are **distinct** when their J differ by more than [`DISTINCT_REL`]
//!   relative. Each distinct optimum is recorded once, with the first start (in the
//!   order the starts were tried) that found it and how many starts reached it.

use crate::check::recheck;
use crate::error::AdsmError;
use crate::params::Params;
pub use crate::solution::Optimum;
use crate::solution::Solution;
use crate::solve::solve;
use crate::sqp::Settings;
use crate::starts::{StartFamily, StartKind};
use rayon::prelude::*;

/// Relative J difference above which two optima are distinct.
pub const DISTINCT_REL: f64 = 1e-6;

/// Whether objective values `a` and `b` are the same optimum (not distinct by
/// [`DISTINCT_REL`]).
pub fn same_optimum(a: f64, b: f64) -> bool {
    (a - b).abs() <= DISTINCT_REL * a.abs().max(b.abs())
}

/// Largest scaled violation of the independent re-check for a solve to count as an
/// optimum.
pub const RECHECK_TOL: f64 = 1e-6;

/// Record `sol` (found from `start`) in `optima` if it is an optimum: a new entry
/// when its J is distinct from every recorded one, else one more `found`. The list
/// stays sorted by J.
pub fn record(optima: &mut Vec<Optimum>, sol: &Solution, start: &str) {
    if !sol.status.is_success() || !sol.j.is_finite() || !(recheck(sol).max_scaled <= RECHECK_TOL) {
        return;
    }
    if let Some(o) = optima.iter_mut().find(|o| same_optimum(o.j, sol.j)) {
        o.found += 1;
        return;
    }
    let at = optima.partition_point(|o| o.j < sol.j);
    optima.insert(
        at,
        Optimum {
            j: sol.j,
            j_w: sol.j_w,
            j_f: sol.j_f,
            t_ds: sol.t_ds,
            t_stance: sol.t_stance,
            peak_vgrf: sol.peak_vgrf,
            n_peaks: sol.n_peaks,
            start: start.to_string(),
            found: 1,
        },
    );
}

/// Merge `other` into `optima` (entries of `optima` first).
pub fn merge(optima: &mut Vec<Optimum>, other: &[Optimum]) {
    for o in other {
        if let Some(p) = optima.iter_mut().find(|p| same_optimum(p.j, o.j)) {
            p.found += o.found;
        } else {
            let at = optima.partition_point(|p| p.j < o.j);
            optima.insert(at, o.clone());
        }
    }
}

/// Whether `a` is a better solve than `b`: success first, then the lower J; between
/// failures the lower constraint violation.
pub fn better(a: &Solution, b: &Solution) -> bool {
    match (a.status.is_success(), b.status.is_success()) {
        (true, false) => true,
        (false, true) => false,
        (true, true) => a.j < b.j,
        (false, false) => a.info.constraint_violation < b.info.constraint_violation,
    }
}

/// Every start's solve of one problem, in start order.
#[derive(Clone, Debug)]
pub struct FamilySolves {
    /// (start, its solution, wall time in s), in start order.
    pub solves: Vec<(StartKind, Solution, f64)>,
}

impl FamilySolves {
    /// Index of the best solve (the lowest index among equals).
    pub fn best(&self) -> usize {
        let mut b = 0;
        for i in 1..self.solves.len() {
            if better(&self.solves[i].1, &self.solves[b].1) {
                b = i;
            }
        }
        b
    }

    /// The distinct optima among the solves.
    pub fn optima(&self) -> Vec<Optimum> {
        let mut o = Vec::new();
        for (k, s, _) in &self.solves {
            record(&mut o, s, &k.to_string());
        }
        o
    }
}

/// Solve `p` from each of its `n` starts, in parallel on the current rayon pool.
pub fn solve_family(p: &Params, settings: &Settings, n: usize) -> Result<FamilySolves, AdsmError> {
    solve_family_with(p, settings, n, &|| {
        let t0 = std::time::Instant::now();
        let s = StartFamily::solve(p, settings, StartKind::Default)?;
        Ok((s, t0.elapsed().as_secs_f64()))
    })
}

/// The solve of the default guess with its wall time (s).
pub type DefaultSolve<'a> = dyn Fn() -> Result<(Solution, f64), AdsmError> + Sync + 'a;

/// [`solve_family`] with start 0 (the default guess) from `default`, so that a caller
/// holding that solve already (a sweep's single-start chain) does not repeat it.
pub fn solve_family_with(
    p: &Params,
    settings: &Settings,
    n: usize,
    default: &DefaultSolve,
) -> Result<FamilySolves, AdsmError> {
    let family = StartFamily::new(p, n)?;
    let one = |&k: &StartKind| {
        if k == StartKind::Default {
            let (s, t) = default()?;
            return Ok((k, s, t));
        }
        let t0 = std::time::Instant::now();
        let s = StartFamily::solve(p, settings, k)?;
        Ok((k, s, t0.elapsed().as_secs_f64()))
    };
    // a single start runs here, with no rayon task (a scheduled sweep's chains run on
    // threads of their own, outside the pool)
    let solves: Vec<Result<(StartKind, Solution, f64), AdsmError>> = if family.kinds.len() == 1 {
        family.kinds.iter().map(one).collect()
    } else {
        family.kinds.par_iter().map(one).collect()
    };
    Ok(FamilySolves {
        solves: solves.into_iter().collect::<Result<_, _>>()?,
    })
}

/// Solve `p` from `n` starts (and from `init`, if given, which comes first: it wins
/// ties), keep the best, and list the distinct optima found in its
/// [`Solution::optima`]. With `n` = 1 and no `init` this is [`solve`] from the
/// default guess.
pub fn solve_starts(
    p: &Params,
    settings: &Settings,
    init: Option<&Solution>,
    n: usize,
) -> Result<Solution, AdsmError> {
    crate::starts::validate_starts(n)?;
    let (warm, family) = match init {
        Some(s) => {
            let (w, f) = rayon::join(
                || solve(p, settings, Some(s)),
                || solve_family(p, settings, n),
            );
            (Some(w?), f?)
        }
        None => (None, solve_family(p, settings, n)?),
    };
    let mut optima = Vec::new();
    if let Some(w) = &warm {
        record(&mut optima, w, "init");
    }
    merge(&mut optima, &family.optima());
    let b = family.best();
    let mut best = match warm {
        Some(w) if !better(&family.solves[b].1, &w) => w,
        _ => family.solves.into_iter().nth(b).expect("n >= 1").1,
    };
    best.optima = optima;
    Ok(best)
}
