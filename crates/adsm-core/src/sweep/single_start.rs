//! The single-start chain that a multi-start sweep (`starts` > 1) runs beside its own
//! forward pass: the default-guess solves the two chains share, and the merge of its
//! rows, so that no point of a multi-start sweep ends above the `--starts 1` sweep's.

use super::chain::replaces;
use super::rows::SweepRow;
use crate::solution::Solution;
use std::sync::OnceLock;

/// The default-guess solves of a chain's points, shared by a multi-start forward pass
/// (start 0 of each family) and the single-start chain beside it, or by a
/// single-start forward pass with the default guard and the parallel tasks that solve
/// them ahead of it: whichever needs a point's solve first computes it, and the other
/// reuses it. (The solve itself runs no rayon tasks, so a thread waiting on a cell
/// never waits on its own work.)
pub(super) struct DefaultSolves(Vec<OnceLock<Option<(Solution, f64)>>>);

impl DefaultSolves {
    /// Empty cells for a chain of `n` points.
    pub(super) fn new(n: usize) -> DefaultSolves {
        DefaultSolves((0..n).map(|_| OnceLock::new()).collect())
    }

    /// The cell of the chain's point `k` (0 = its first point).
    pub(super) fn cell(&self, k: usize) -> &OnceLock<Option<(Solution, f64)>> {
        &self.0[k]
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
