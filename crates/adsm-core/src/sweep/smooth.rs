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
//! rounds. Every re-solve's optimum is recorded in the point's `optima`. At most
//! [`MAX_SMOOTH_ROUNDS`] rounds.
//!
//! Then a **perturbation stage** (at most [`PERTURB_STAGES`]): every converged point
//! that has shown at least [`PERTURB_MIN_OPTIMA`] distinct optima is re-solved from
//! [`PERTURBATIONS`] seeded perturbations of its kept solution
//! ([`crate::perturb`]), each by both methods, all in parallel and reduced in point,
//! seed and method order, and taken as the neighbours' re-solves are; where a beam
//! changed, the rounds run again. The interior point mostly returns to the optimum it
//! starts near; the SQP's boxed steps leave its basin. On `adsm sweep --table1
//! --starts 8` the stage lowered the stiffness sum from 18.3793 to 17.9954 (k = 1e5:
//! 1.5247 to 1.3967). The stages take the points at alpha ≤ [`PERTURB_MAX_ALPHA`].
//! After each of the first [`FAR_STAGES`] stages a far stage (`far.rs`) and its
//! rounds; each later stage perturbs only the points whose kept solution changed
//! since they were last perturbed, from [`LATER_PERTURBATIONS`] perturbations.
//!
//! Why a beam: at alpha = 0 a neighbour's second- or third-best optimum often leads to
//! a point's best. On `adsm sweep --table1 --starts 8` a beam of 3 in place of the
//! kept solution alone lowered the stiffness sum from 19.0044 to 18.6505 and the
//! weight sum from 10196.0858 to 10195.6142, for 11 % more wall time; a beam of 5 gave
//! 18.4441 and 10195.6086 for 36 % more.

#[cfg(doc)]
use super::bookkeeping::BACKWARD_GAIN;
use super::bookkeeping::{take_resolve, timed_solve};
use super::far::far_stage;
use super::rows::{Start, SweepRow};
use crate::error::AdsmError;
use crate::multistart::same_optimum;
#[cfg(doc)]
use crate::multistart::DISTINCT_REL;
use crate::perturb::{perturbed_start, perturbed_states_start};
use crate::reference::Reference;
use crate::solution::Solution;
use crate::solve::solve_from_point;
use crate::sqp::Settings;
use crate::transcription::Transcription;
use rayon::prelude::*;
use std::collections::HashSet;
use std::time::Instant;

/// Rounds of the smoothing pass at most.
pub const MAX_SMOOTH_ROUNDS: usize = 20;

/// Distinct solutions a point passes on to its neighbours in the smoothing pass (its
/// lowest-J ones): a neighbour's second-best optimum can lead to a point's best.
pub const BEAM_WIDTH: usize = 3;

/// Perturbation stages of the smoothing pass at most: after the neighbour rounds
/// settle, every point is re-solved from perturbations of its kept solution, and the
/// rounds run again from what that found. The first stage perturbs every multimodal
/// point at alpha ≤ [`PERTURB_MAX_ALPHA`]; each later one (after a far stage,
/// [`FAR_STAGES`]) only those whose kept solution changed since they were last
/// perturbed (or that the first did not take), with new seeds. On `adsm sweep
/// --table1 --starts 8` the second stage lowered the stiffness sum from 17.5117 to
/// 16.8625 (k = 6e4 … 1e5; 7e4, 8e4 … 9.5e4 onto the best-known optima), and a third
/// one, after a second far stage, to 16.4123 (k = 1e5: 1.1569 to 0.9817, carried
/// down to 8e4); see `docs/multistart.md`.
pub const PERTURB_STAGES: usize = 3;

/// Far stages (`far.rs`) of the smoothing pass: after perturbation stage s (s <
/// `FAR_STAGES`) and its neighbour rounds, every multimodal point is re-solved from
/// the kept solutions of the points of its chain that are not its neighbours (only
/// the pairs not solved before: the second stage solves a point from the far points
/// whose kept solution changed since the first, and the points that became
/// multimodal since from all of them). On `adsm sweep --table1 --starts 8` the second
/// far stage and the third perturbation stage after it (of 6 perturbations) moved
/// k = 7.5e4 and 1e5 onto the optima then best known.
pub const FAR_STAGES: usize = 2;

/// Largest alpha of a point that the perturbation stages take. At alpha = 0 the
/// SQP's perturbation solves are cheap and find new optima; at the weight sweep's
/// alpha = 1e-6 … 1e-4 one costs 0.24–3.4 s, and on `adsm sweep --table1 --starts
/// 8` they found none of that sweep's final optima (the ones after the spread of the
/// shared point, whose rows are re-solved from perturbations then, `spread.rs`).
pub const PERTURB_MAX_ALPHA: f64 = 0.0;

/// Seeded perturbations per point in the first perturbation stage and in the hops
/// after the spread of shared points (each solved by both methods).
pub const PERTURBATIONS: u64 = 6;

/// Seeded perturbations per point in each later perturbation stage (each solved by
/// both methods): the [`PERTURBATIONS`] and, after them, control-only ones. On `adsm
/// sweep --table1 --starts 8` two more in the second and third stages moved the
/// stiffness sweep's k = 8e4 … 1e5 onto a lower branch (k = 1e5: 0.9817, against
/// 1.0383 with 6), from one of the two; see `docs/multistart.md`.
pub const LATER_PERTURBATIONS: u64 = 8;

/// Of a point's [`PERTURBATIONS`], how many (the last ones) move the states as well
/// as the controls ([`crate::perturb::perturbed_states`]).
pub const STATE_PERTURBATIONS: u64 = 2;

/// Distinct optima a point must have shown (over all its solves so far) to be
/// re-solved from perturbations: a point where the family and the neighbours found
/// fewer is taken as unimodal enough.
pub const PERTURB_MIN_OPTIMA: usize = 4;

/// One solution of a point's beam, with an id unique within the pass.
pub(super) struct Member {
    pub(super) id: usize,
    pub(super) solution: Solution,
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

/// The beams of a smoothing pass, and which (point, member) re-solves it has made.
pub(super) struct Beams {
    pub(super) beams: Vec<Vec<Member>>,
    pub(super) tried: HashSet<(usize, usize)>,
    next_id: usize,
}

impl Beams {
    /// Each point's beam holding its kept solution; the forward pass counts as having
    /// solved every point from its previous neighbour's kept solution.
    fn new(rows: &[SweepRow]) -> Beams {
        let mut next_id = 0;
        let beams: Vec<Vec<Member>> = rows
            .iter()
            .map(|r| {
                let mut b = Vec::new();
                enter(&mut b, &r.solution, &mut next_id);
                b
            })
            .collect();
        let tried = (1..rows.len())
            .filter(|&i| rows[i - 1].is_success())
            .filter_map(|i| beams[i - 1].first().map(|m| (i, m.id)))
            .collect();
        Beams {
            beams,
            tried,
            next_id,
        }
    }

    /// Take re-solve `b` of point `i` into its beam and its row; whether the beam
    /// changed.
    pub(super) fn take(
        &mut self,
        rows: &mut [SweepRow],
        i: usize,
        (b, tb): (Solution, f64),
        start: Start,
        reference: Option<&Reference>,
    ) -> bool {
        let changed = enter(&mut self.beams[i], &b, &mut self.next_id);
        take_resolve(&mut rows[i], b, tb, start, reference);
        changed
    }
}

/// The smoothing pass over one chain's rows, in place: the neighbour rounds, then up
/// to [`PERTURB_STAGES`] perturbation stages, each followed by the neighbour rounds
/// again where it changed a beam.
pub(super) fn smooth_pass(
    rows: &mut [SweepRow],
    settings: &Settings,
    reference: Option<&Reference>,
) -> Result<(), AdsmError> {
    let mut beams = Beams::new(rows);
    neighbour_rounds(rows, &mut beams, settings, reference)?;
    // per point, the J (its bits) of the kept solution its last perturbation stage
    // started from
    let mut perturbed_at: Vec<Option<u64>> = vec![None; rows.len()];
    for stage in 0..PERTURB_STAGES {
        let targets: Vec<usize> = (0..rows.len())
            .filter(|&i| {
                is_multimodal(&rows[i]) && rows[i].solution.params.alpha <= PERTURB_MAX_ALPHA
            })
            .filter(|&i| stage == 0 || perturbed_at[i] != Some(rows[i].summary.j.to_bits()))
            .collect();
        for &i in &targets {
            perturbed_at[i] = Some(rows[i].summary.j.to_bits());
        }
        let count = if stage == 0 {
            PERTURBATIONS
        } else {
            LATER_PERTURBATIONS
        };
        if perturb_stage(
            rows,
            &mut beams,
            &targets,
            (stage, count),
            settings,
            reference,
        )? {
            neighbour_rounds(rows, &mut beams, settings, reference)?;
        }
        if stage < FAR_STAGES && far_stage(rows, &mut beams, settings, reference)? {
            neighbour_rounds(rows, &mut beams, settings, reference)?;
        }
    }
    Ok(())
}

/// Rounds of re-solves from the neighbours' beams until a round changes no beam (at
/// most [`MAX_SMOOTH_ROUNDS`]).
fn neighbour_rounds(
    rows: &mut [SweepRow],
    beams: &mut Beams,
    settings: &Settings,
    reference: Option<&Reference>,
) -> Result<(), AdsmError> {
    let n = rows.len();
    for _ in 0..MAX_SMOOTH_ROUNDS {
        let mut changed = false;
        let order = (0..n.saturating_sub(1))
            .rev()
            .map(|i| (i, i + 1, Start::NextNeighbour))
            .chain((1..n).map(|i| (i, i - 1, Start::Neighbour)));
        for (i, j, start) in order {
            let todo: Vec<(usize, Solution)> = beams.beams[j]
                .iter()
                .filter(|m| !beams.tried.contains(&(i, m.id)))
                .map(|m| (m.id, m.solution.clone()))
                .collect();
            if todo.is_empty() {
                continue;
            }
            let p = rows[i].solution.params.clone();
            // the beam's re-solves in parallel, reduced in beam order
            let solved: Vec<Result<(Solution, f64), AdsmError>> = todo
                .par_iter()
                .map(|(_, m)| timed_solve(&p, settings, Some(m)))
                .collect();
            for ((id, _), r) in todo.into_iter().zip(solved) {
                beams.tried.insert((i, id));
                changed |= beams.take(rows, i, r?, start, reference);
            }
        }
        if !changed {
            break;
        }
    }
    Ok(())
}

/// Whether point `row` is multimodal enough for the perturbation and far stages:
/// converged, with at least [`PERTURB_MIN_OPTIMA`] distinct optima shown.
pub(super) fn is_multimodal(row: &SweepRow) -> bool {
    row.is_success() && row.optima.len() >= PERTURB_MIN_OPTIMA
}

/// One perturbation stage: the points `targets` re-solved from their perturbations
/// ([`perturbed_solves`]) and taken into their beams and rows; whether a beam
/// changed.
fn perturb_stage(
    rows: &mut [SweepRow],
    beams: &mut Beams,
    targets: &[usize],
    stage: (usize, u64),
    settings: &Settings,
    reference: Option<&Reference>,
) -> Result<bool, AdsmError> {
    let mut changed = false;
    for (i, r) in perturbed_solves(rows, targets, stage, settings) {
        changed |= beams.take(rows, i, r?, Start::Perturbed, reference);
    }
    Ok(changed)
}

/// A re-solve with its wall time (s), or the error of invalid input.
pub(super) type TimedSolve = Result<(Solution, f64), AdsmError>;

/// The re-solves of the points `targets` of `rows` from `count` seeded perturbations
/// of their kept solutions ([`crate::perturb`]) in stage `stage` (`(stage, count)`),
/// each by both methods, all in parallel, in point, seed and method order. Of the
/// first [`PERTURBATIONS`], the last [`STATE_PERTURBATIONS`] move the states as well;
/// the ones after them only the controls.
pub(super) fn perturbed_solves(
    rows: &[SweepRow],
    targets: &[usize],
    (stage, count): (usize, u64),
    settings: &Settings,
) -> Vec<(usize, TimedSolve)> {
    let other = settings.with_other_method();
    let methods = [settings, &other];
    let jobs: Vec<(usize, u64, &Settings)> = targets
        .iter()
        .flat_map(|&i| (0..count).flat_map(move |k| methods.map(|st| (i, k, st))))
        .collect();
    let kept: &[SweepRow] = rows;
    let solved: Vec<Result<(Solution, f64), AdsmError>> = jobs
        .par_iter()
        .map(|&(i, k, st)| {
            let t0 = Instant::now();
            let p = &kept[i].solution.params;
            let seed = perturb_seed(stage, i, k);
            let (tr, traj) = (Transcription::new(p), &kept[i].solution.trajectory);
            let x0 = if (PERTURBATIONS - STATE_PERTURBATIONS..PERTURBATIONS).contains(&k) {
                perturbed_states_start(&tr, traj, seed)
            } else {
                perturbed_start(&tr, traj, seed)
            };
            let b = solve_from_point(p, st, &x0)?;
            Ok((b, t0.elapsed().as_secs_f64()))
        })
        .collect();
    jobs.into_iter().map(|(i, _, _)| i).zip(solved).collect()
}

/// The seed of perturbation `k` of point `i` (its index in the chain) in `stage`.
pub(super) fn perturb_seed(stage: usize, i: usize, k: u64) -> u64 {
    ((stage as u64) << 40) | ((i as u64) << 20) | k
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
