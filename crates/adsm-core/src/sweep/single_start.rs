//! The single-start chains that a multi-start sweep (`starts` > 1) runs beside its own
//! forward pass (by the settings' method and by the other one): the default-guess
//! solves a chain shares with the forward pass, and the merge of its rows, so that no
//! point of a multi-start sweep ends above the `--starts 1` sweep's.

use super::bookkeeping::replaces;
use super::rows::SweepRow;
use crate::solution::Solution;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

/// The default-guess solves of a chain's points, shared by a multi-start forward pass
/// (start 0 of each family) and the single-start chain beside it, or by a
/// single-start forward pass with the default guard and the solves computed ahead of
/// it (parallel tasks, or a scheduled run's helpers): whichever needs a point's solve
/// first computes it, and the other reuses it.
pub(super) struct DefaultSolves(Vec<Cell>);

type Solved = Option<(Solution, f64)>;

/// One point's solve: claimed by the first thread that takes it on, then set.
struct Cell {
    claimed: AtomicBool,
    value: OnceLock<Solved>,
}

impl DefaultSolves {
    /// Empty cells for a chain of `n` points.
    pub(super) fn new(n: usize) -> DefaultSolves {
        DefaultSolves(
            (0..n)
                .map(|_| Cell {
                    claimed: AtomicBool::new(false),
                    value: OnceLock::new(),
                })
                .collect(),
        )
    }

    /// The solve of the chain's point `k` (0 = its first point): computed by `solve`
    /// here unless another thread has taken it on, whose result is then waited for
    /// (holding no gate slot; and a solve runs no rayon tasks, so a thread waiting on
    /// a cell never waits on its own work).
    pub(super) fn get(&self, k: usize, solve: impl FnOnce() -> Solved) -> Solved {
        self.solve_ahead(k, solve);
        self.0[k].value.wait().clone()
    }

    /// Compute point `k`'s solve ahead of the chain, unless another thread has taken
    /// it on: whether this thread did.
    pub(super) fn solve_ahead(&self, k: usize, solve: impl FnOnce() -> Solved) -> bool {
        let c = &self.0[k];
        if c.claimed.swap(true, Ordering::AcqRel) {
            return false;
        }
        c.fill(solve);
        true
    }

    /// The first of points `range` whose solve no thread has taken on, if any.
    pub(super) fn first_unclaimed(&self, range: std::ops::Range<usize>) -> Option<usize> {
        range
            .into_iter()
            .find(|&k| !self.0[k].claimed.load(Ordering::Acquire))
    }
}

impl Cell {
    /// Set the claimed cell to `solve`'s result; where `solve` panics, to None (so
    /// that a thread waiting on it computes it again instead of waiting forever).
    fn fill(&self, solve: impl FnOnce() -> Solved) {
        struct Unfilled<'a>(&'a OnceLock<Solved>);
        impl Drop for Unfilled<'_> {
            fn drop(&mut self) {
                // a no-op once set
                let _ = self.0.set(None);
            }
        }
        let guard = Unfilled(&self.value);
        let v = solve();
        let _ = self.value.set(v);
        drop(guard);
    }
}

/// Merge the rows of the single-start chain (`starts` = 1, its backward pass
/// included) into the rows of a multi-start forward pass, point by point: a
/// single-start row replaces the point's row where it [`replaces`] it (so no point of
/// a multi-start sweep ends above the single-start sweep's), and its attempts and
/// optima are kept either way.
pub(super) fn merge_single_start(rows: &mut [SweepRow], plain: Vec<SweepRow>) {
    for (row, p) in rows.iter_mut().zip(plain) {
        let mut attempts = std::mem::take(&mut row.attempts);
        let mut optima = std::mem::take(&mut row.optima);
        attempts.extend(p.attempts.iter().cloned());
        crate::multistart::merge(&mut optima, &p.optima);
        if replaces(&p.solution, row) {
            *row = p;
        }
        row.total_iterations = attempts.iter().map(|a| a.iterations).sum();
        row.time = attempts.iter().map(|a| a.time).sum();
        row.attempts = attempts;
        row.optima = optima;
    }
}
