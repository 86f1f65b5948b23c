//! The far stage of a multi-start sweep's smoothing pass (`smooth.rs`): every
//! multimodal point re-solved warm from the kept solution of every point of its chain
//! that is not a neighbour.
//!
//! Why: at alpha = 0 a branch of optima can skip a point's neighbours (their beams
//! hold other branches), so the neighbour rounds never carry it across; a point
//! further along the sweep still holds it. See `docs/multistart.md` for what it found.

use super::bookkeeping::timed_solve;
use super::knobs::knob;
use super::rows::{Start, SweepRow};
use super::smooth::{Beams, PERTURB_MIN_OPTIMA};
use crate::error::AdsmError;
use crate::reference::Reference;
use crate::solution::Solution;
use crate::sqp::Settings;
use rayon::prelude::*;

/// Least distance (in points of the chain) of a far start: the neighbours (distance
/// 1) are the neighbour rounds' work.
pub const FAR_MIN_DISTANCE: usize = 2;

/// The far re-solves of `rows` not made yet: (point, source point, source member id),
/// in point then source order. A point takes part (as target) when it converged and
/// showed at least [`PERTURB_MIN_OPTIMA`] distinct optima.
fn far_jobs(rows: &[SweepRow], beams: &Beams) -> Vec<(usize, usize, usize)> {
    let n = rows.len();
    let multimodal = |i: usize| rows[i].is_success() && rows[i].optima.len() >= PERTURB_MIN_OPTIMA;
    (0..n)
        .filter(|&i| multimodal(i))
        .flat_map(|i| {
            (0..n)
                .filter(move |&j| j.abs_diff(i) >= FAR_MIN_DISTANCE)
                .filter_map(move |j| beams.beams[j].first().map(|m| (i, j, m.id)))
        })
        .filter(|&(i, _, id)| !beams.tried.contains(&(i, id)))
        .collect()
}

/// One far stage: each multimodal point re-solved by the settings' method from the
/// kept solution of every non-neighbour point (each once over the pass), all in
/// parallel and reduced in point then source order (row start `far`); whether a beam
/// changed.
pub(super) fn far_stage(
    rows: &mut [SweepRow],
    beams: &mut Beams,
    settings: &Settings,
    reference: Option<&Reference>,
) -> Result<bool, AdsmError> {
    let other = settings.with_other_method();
    let methods: Vec<&Settings> = match knob("FAR", 1) {
        2 => vec![&other],
        3 => vec![settings, &other],
        _ => vec![settings],
    };
    let jobs: Vec<(usize, usize, usize, &Settings)> = far_jobs(rows, beams)
        .into_iter()
        .flat_map(|(i, j, id)| methods.iter().map(move |m| (i, j, id, *m)))
        .collect();
    let kept: &[SweepRow] = rows;
    let solved: Vec<Result<(Solution, f64), AdsmError>> = jobs
        .par_iter()
        .map(|&(i, j, _, st)| {
            let from = &beams.beams[j][0].solution;
            timed_solve(&kept[i].solution.params, st, Some(from))
        })
        .collect();
    let mut changed = false;
    for ((i, _, id, _), r) in jobs.into_iter().zip(solved) {
        beams.tried.insert((i, id));
        changed |= beams.take(rows, i, r?, Start::Far, reference);
    }
    Ok(changed)
}
