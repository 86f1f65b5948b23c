//! The smoothing pass of a multi-start sweep (`starts` > 1): the backward pass
//! generalized to both neighbours and to a beam of solutions per point, repeated until
//! nothing new is found.
//!
//! Each point carries a **beam**: its [`BEAM_WIDTH`] lowest-J distinct solutions
//! found so far (distinct by [`DISTINCT_REL`]; at first its kept solution). Each round
//! re-solves, in order, every point from each member of its next neighbour's beam
//! (last point to first), then from each member of its previous neighbour's (first to
//! last); a point's re-solves from one neighbour run in parallel and are reduced in
//! beam order. A re-solve enters the point's beam where it is among its lowest, and
//! replaces the point's kept solution when it succeeds with J lower by more than
//! [`BACKWARD_GAIN`] relative, or succeeds where the point had failed. A point is
//! solved from each beam member once (the forward pass counts as solved from the
//! previous point's kept solution), so a round in which no beam changes ends the
//! pass. Every re-solve's optimum is recorded in the point's `optima`. At most
//! [`MAX_SMOOTH_ROUNDS`] rounds.
//!
//! Why a beam: at alpha = 0 a neighbour's second- or third-best optimum often leads to
//! a point's best. On `adsm sweep --table1 --starts 8` a beam of 3 in place of the
//! kept solution alone lowered the stiffness sum from 19.0044 to 18.6505 and the
//! weight sum from 10196.0858 to 10195.6142, for 11 % more wall time; a beam of 5 gave
//! 18.4441 and 10195.6086 for 36 % more.

#[cfg(doc)]
use super::chain::BACKWARD_GAIN;
use super::chain::{take_resolve, timed_solve};
use super::rows::{Start, SweepRow};
use crate::error::AdsmError;
use crate::multistart::same_optimum;
#[cfg(doc)]
use crate::multistart::DISTINCT_REL;
use crate::reference::Reference;
use crate::solution::Solution;
use crate::sqp::Settings;
use rayon::prelude::*;
use std::collections::HashSet;

/// Rounds of the smoothing pass at most.
pub const MAX_SMOOTH_ROUNDS: usize = 20;

/// Distinct solutions a point passes on to its neighbours in the smoothing pass (its
/// lowest-J ones): a neighbour's second-best optimum can lead to a point's best.
pub const BEAM_WIDTH: usize = 3;

/// One solution of a point's beam, with an id unique within the pass.
struct Member {
    id: usize,
    solution: Solution,
}

/// Insert `b` into `beam` (lowest J first, at most [`BEAM_WIDTH`], distinct by
/// [`DISTINCT_REL`]); whether it entered.
fn enter(beam: &mut Vec<Member>, b: &Solution, next_id: &mut usize) -> bool {
    if !b.status.is_success() || !b.j.is_finite() {
        return false;
    }
    if beam.iter().any(|m| same_optimum(m.solution.j, b.j)) {
        return false;
    }
    let at = beam.partition_point(|m| m.solution.j <= b.j);
    if at >= BEAM_WIDTH {
        return false;
    }
    beam.insert(
        at,
        Member {
            id: *next_id,
            solution: b.clone(),
        },
    );
    *next_id += 1;
    beam.truncate(BEAM_WIDTH);
    true
}

/// The smoothing pass over one chain's rows, in place.
pub(super) fn smooth_pass(
    rows: &mut [SweepRow],
    settings: &Settings,
    reference: Option<&Reference>,
) -> Result<(), AdsmError> {
    let n = rows.len();
    let mut next_id = 0;
    let mut beams: Vec<Vec<Member>> = rows
        .iter()
        .map(|r| {
            let mut b = Vec::new();
            enter(&mut b, &r.solution, &mut next_id);
            b
        })
        .collect();
    // (point, member id) pairs solved already; the forward pass solved every point
    // from its previous neighbour's kept solution
    let mut tried: HashSet<(usize, usize)> = (1..n)
        .filter(|&i| rows[i - 1].is_success())
        .filter_map(|i| beams[i - 1].first().map(|m| (i, m.id)))
        .collect();
    for _ in 0..MAX_SMOOTH_ROUNDS {
        let mut changed = false;
        let order = (0..n.saturating_sub(1))
            .rev()
            .map(|i| (i, i + 1, 1))
            .chain((1..n).map(|i| (i, i - 1, 0)));
        for (i, j, side) in order {
            let todo: Vec<&Member> = beams[j]
                .iter()
                .filter(|m| !tried.contains(&(i, m.id)))
                .collect();
            if todo.is_empty() {
                continue;
            }
            let start = if side == 1 {
                Start::NextNeighbour
            } else {
                Start::Neighbour
            };
            let p = rows[i].solution.params.clone();
            // the beam's re-solves in parallel, reduced in beam order
            let solved: Vec<Result<(Solution, f64), AdsmError>> = todo
                .par_iter()
                .map(|m| timed_solve(&p, settings, Some(&m.solution)))
                .collect();
            let ids: Vec<usize> = todo.iter().map(|m| m.id).collect();
            for (id, r) in ids.into_iter().zip(solved) {
                tried.insert((i, id));
                let (b, tb) = r?;
                changed |= enter(&mut beams[i], &b, &mut next_id);
                take_resolve(&mut rows[i], b, tb, start, reference);
            }
        }
        if !changed {
            break;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::solution::Solution;

    fn converged() -> Solution {
        let p = Params::builder().mesh(3, 4).build().unwrap();
        crate::solve::solve(&p, &Settings::default(), None).unwrap()
    }

    #[test]
    fn the_beam_keeps_the_lowest_distinct_solutions_in_order() {
        let base = converged();
        let with = |j: f64| {
            let mut s = base.clone();
            s.j = j;
            s
        };
        let (mut beam, mut id) = (Vec::new(), 0);
        assert!(enter(&mut beam, &with(2.0), &mut id));
        assert!(enter(&mut beam, &with(1.0), &mut id));
        assert!(
            !enter(&mut beam, &with(1.0 + 1e-9), &mut id),
            "not distinct"
        );
        assert!(enter(&mut beam, &with(3.0), &mut id));
        assert!(!enter(&mut beam, &with(4.0), &mut id), "beyond the width");
        assert!(enter(&mut beam, &with(0.5), &mut id));
        let js: Vec<f64> = beam.iter().map(|m| m.solution.j).collect();
        assert_eq!(js, vec![0.5, 1.0, 2.0]);
        let ids: Vec<usize> = beam.iter().map(|m| m.id).collect();
        assert_eq!(
            ids,
            vec![3, 1, 0],
            "ids are unique and stay with their solution"
        );
        let mut failed = with(0.1);
        failed.status = crate::sqp::Status::MaxIterations;
        assert!(
            !enter(&mut beam, &failed, &mut id),
            "a failed solve does not enter"
        );
    }
}
