//! The far stage of a multi-start sweep's smoothing pass (`smooth.rs`): every
//! multimodal point re-solved warm from the kept solution of every point of its chain
//! that is not a neighbour.
//!
//! Why: at alpha = 0 a branch of optima can skip a point's neighbours (their beams
//! hold other branches), so the neighbour rounds never carry it across; a point
//! further along the sweep still holds it. On `adsm sweep --table1 --starts 8` the
//! stage found new best optima at k = 3e4, 6e4 and 9.5e4 (from k = 5e3's, 3e4's and
//! 2e4's kept solutions), which the neighbour rounds then carried to 5e4 and 7.5e4 to
//! 1e5 (stiffness sum 17.9954 to 17.5117). At alpha > 0 (the weight sweep's
//! alpha ≤ 1e-4) it found nothing, for a third of that sweep's solve time; see
//! `docs/multistart.md`.

use super::bookkeeping::timed_solve;
use super::rows::{Start, SweepRow};
#[cfg(doc)]
use super::smooth::PERTURB_MIN_OPTIMA;
use super::smooth::{is_multimodal, Beams};
use crate::error::AdsmError;
use crate::reference::Reference;
use crate::solution::Solution;
use crate::sqp::Settings;
use rayon::prelude::*;

/// Least distance (in points of the chain) of a far start: the neighbours (distance
/// 1) are the neighbour rounds' work.
pub const FAR_MIN_DISTANCE: usize = 2;

/// Iterations a far re-solve may take at most (a limit instead of the settings'):
/// the re-solves that found a point's best took 28–75 on `adsm sweep --table1
/// --starts 8`, the median one 62–67, the slowest 248. At 80 in place of 100 the
/// run found the same optima at all 60 points.
pub const FAR_MAX_ITER: usize = 80;

/// Largest alpha of a far stage's target point: at the weight sweep's multimodal
/// points (alpha = 1e-6 … 1e-4) no far re-solve came below the point's J on `adsm
/// sweep --table1 --starts 8`, for a third of that sweep's solve time.
pub const FAR_MAX_ALPHA: f64 = 0.0;

/// Whether point `row` takes part in the far stage (as target): multimodal
/// ([`PERTURB_MIN_OPTIMA`] distinct optima shown) at alpha ≤ [`FAR_MAX_ALPHA`].
fn is_target(row: &SweepRow) -> bool {
    is_multimodal(row) && row.solution.params.alpha <= FAR_MAX_ALPHA
}

/// The far re-solves of `rows` not made yet: (point, source member id, source point),
/// in point then source order.
fn far_jobs(rows: &[SweepRow], beams: &Beams) -> Vec<(usize, usize, usize)> {
    let n = rows.len();
    (0..n)
        .filter(|&i| is_target(&rows[i]))
        .flat_map(|i| {
            (0..n)
                .filter(move |&j| j.abs_diff(i) >= FAR_MIN_DISTANCE)
                .filter_map(move |j| beams.beams[j].first().map(|m| (i, m.id, j)))
        })
        .filter(|&(i, id, _)| !beams.tried.contains(&(i, id)))
        .collect()
}

/// One far stage: each target point re-solved by the settings' method (at most
/// [`FAR_MAX_ITER`] iterations) from the kept solution of every non-neighbour point
/// (each once over the pass), all in parallel and reduced in point then source order
/// (row start `far`); whether a beam changed.
pub(super) fn far_stage(
    rows: &mut [SweepRow],
    beams: &mut Beams,
    settings: &Settings,
    reference: Option<&Reference>,
) -> Result<bool, AdsmError> {
    let st = Settings {
        max_iter: FAR_MAX_ITER.min(settings.max_iter),
        ..settings.clone()
    };
    let jobs = far_jobs(rows, beams);
    let kept: &[SweepRow] = rows;
    let solved: Vec<Result<(Solution, f64), AdsmError>> = jobs
        .par_iter()
        .map(|&(i, _, j)| {
            let from = &beams.beams[j][0].solution;
            timed_solve(&kept[i].solution.params, &st, Some(from))
        })
        .collect();
    let mut changed = false;
    for ((i, id, _), r) in jobs.into_iter().zip(solved) {
        beams.tried.insert((i, id));
        changed |= beams.take(rows, i, r?, Start::Far, reference);
    }
    Ok(changed)
}
