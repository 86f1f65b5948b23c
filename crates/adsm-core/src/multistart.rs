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
use crate::solution::Solution;
use crate::solve::solve;
use crate::sqp::Settings;
use crate::starts::{StartFamily, StartKind};
use rayon::prelude::*;

pub use crate::summary::Optimum;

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
/// when its J is distinct from every recorded one, else one more `found`. An entry
/// describes the lowest-J solve of its optimum (and the start of that solve), so no
/// kept solution is above its optimum's entry. The list stays sorted by J.
pub fn record(optima: &mut Vec<Optimum>, sol: &Solution, start: &str) {
    if !sol.status.is_success() || !sol.j.is_finite() || !(recheck(sol).max_scaled <= RECHECK_TOL) {
        return;
    }
    let new = Optimum {
        summary: sol.summary(),
        start: start.to_string(),
        found: 1,
    };
    merge(optima, std::slice::from_ref(&new));
}

/// Merge `other` into `optima` (entries of `optima` first): an optimum in both is one
/// entry, with both counts, described by the lower-J one (the earlier on a tie).
pub fn merge(optima: &mut Vec<Optimum>, other: &[Optimum]) {
    for o in other {
        if let Some(p) = optima
            .iter_mut()
            .find(|p| same_optimum(p.summary.j, o.summary.j))
        {
            let found = p.found + o.found;
            if o.summary.j < p.summary.j {
                *p = o.clone();
            }
            p.found = found;
        } else {
            let at = optima.partition_point(|p| p.summary.j < o.summary.j);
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
    solve_family_with(p, settings, n, &|_| None)
}

/// A start's solve (with its wall time, s) that a caller holds already, or shares
/// with another part of its run; None: the start is solved here.
pub type KnownSolve<'a> =
    dyn Fn(StartKind) -> Option<Result<(Solution, f64), AdsmError>> + Sync + 'a;

/// [`solve_family`] with the solves `known` gives taken from it, so that a caller
/// holding them already (a sweep's single-start chains: the default guess by the
/// settings' method and by the other one) does not repeat them.
pub fn solve_family_with(
    p: &Params,
    settings: &Settings,
    n: usize,
    known: &KnownSolve,
) -> Result<FamilySolves, AdsmError> {
    let family = StartFamily::new(p, n)?;
    let one = |&k: &StartKind| {
        if let Some(r) = known(k) {
            let (s, t) = r?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::summary::Summary;

    fn optimum(j: f64, start: &str, found: usize) -> Optimum {
        Optimum {
            summary: Summary {
                j,
                j_w: j,
                j_f: 0.0,
                t_ds: 0.1,
                t_stance: 0.6,
                peak_vgrf: 1.0,
                n_peaks: 2,
            },
            start: start.into(),
            found,
        }
    }

    /// One optimum found twice is one entry with both counts, described by its lower
    /// solve (the earlier on a tie); distinct ones stay sorted.
    #[test]
    fn an_entry_describes_the_lowest_solve_of_its_optimum() {
        let mut optima = vec![optimum(1.0, "default", 1), optimum(2.0, "shaped", 1)];
        merge(&mut optima, &[optimum(1.0 - 1e-10, "neighbour", 2)]);
        assert_eq!(optima.len(), 2);
        assert_eq!(optima[0].summary.j, 1.0 - 1e-10);
        assert_eq!(optima[0].start, "neighbour");
        assert_eq!(optima[0].found, 3);
        merge(
            &mut optima,
            &[optimum(2.0, "init", 1), optimum(1.5, "init", 1)],
        );
        assert_eq!(optima[2].start, "shaped", "a tie keeps the earlier");
        assert_eq!(optima[2].found, 2);
        let js: Vec<f64> = optima.iter().map(|o| o.summary.j).collect();
        assert_eq!(js, vec![1.0 - 1e-10, 1.5, 2.0]);
    }
}
