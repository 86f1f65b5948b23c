//! The smoothing pass of a multi-start sweep (`starts` > 1): the backward pass
//! generalized to both neighbours, repeated until nothing improves.
//!
//! Each round re-solves, in order, every point from its next neighbour's kept
//! solution (last point to first), then every point from its previous neighbour's
//! (first to last). A re-solve replaces the point's solution when it succeeds with J
//! lower by more than [`BACKWARD_GAIN`] relative, or succeeds where the point had
//! failed. A point is re-solved from a neighbour only when that neighbour's kept
//! solution changed since the point was last solved from it (the forward pass counts
//! as solved from the previous point), so a round that changes nothing ends the pass.
//! Every re-solve's optimum is recorded in the point's `optima`. At most
//! [`MAX_SMOOTH_ROUNDS`] rounds (each replacement lowers a J, so the pass ends anyway).

#[cfg(doc)]
use super::chain::BACKWARD_GAIN;
use super::chain::{attempt, make_row, replaces, timed_solve};
use super::rows::{Start, SweepRow};
use super::spec::SweepSpec;
use crate::error::AdsmError;
use crate::multistart::record;
use crate::reference::Reference;
use crate::sqp::Settings;

/// Rounds of the smoothing pass at most.
pub const MAX_SMOOTH_ROUNDS: usize = 20;

/// The smoothing pass over one chain's rows, in place.
pub(super) fn smooth_pass(
    spec: &SweepSpec,
    rows: &mut [SweepRow],
    settings: &Settings,
    reference: Option<&Reference>,
) -> Result<(), AdsmError> {
    let n = rows.len();
    // version[i]: how often point i's kept solution was replaced by this pass;
    // tried[i][side]: the version of neighbour i − 1 (side 0) or i + 1 (side 1)
    // that point i was last solved from.
    let mut version = vec![0usize; n];
    let mut tried: Vec<[Option<usize>; 2]> = (0..n)
        .map(|i| {
            let from_prev = i > 0 && rows[i - 1].is_success();
            [from_prev.then_some(0), None]
        })
        .collect();
    for _ in 0..MAX_SMOOTH_ROUNDS {
        let mut changed = false;
        let order = (0..n.saturating_sub(1))
            .rev()
            .map(|i| (i, i + 1, 1))
            .chain((1..n).map(|i| (i, i - 1, 0)));
        for (i, j, side) in order {
            if !rows[j].is_success() || tried[i][side] == Some(version[j]) {
                continue;
            }
            tried[i][side] = Some(version[j]);
            let start = if side == 1 {
                Start::NextNeighbour
            } else {
                Start::Neighbour
            };
            let p = rows[i].solution.params.clone();
            let (b, tb) = timed_solve(&p, settings, Some(&rows[j].solution))?;
            let cur = &mut rows[i];
            record(&mut cur.optima, &b, &start.to_string());
            let wins = replaces(&b, cur);
            cur.attempts.push(attempt(start, &b, tb));
            if wins {
                let (retry, attempts) = (cur.retry.clone(), cur.attempts.clone());
                let optima = std::mem::take(&mut cur.optima);
                *cur = make_row(spec.param, cur.value, b, start, retry, attempts, reference);
                cur.optima = optima;
                version[i] += 1;
                changed = true;
            } else {
                cur.total_iterations += b.info.iterations;
                cur.time += tb;
            }
        }
        if !changed {
            break;
        }
    }
    Ok(())
}
