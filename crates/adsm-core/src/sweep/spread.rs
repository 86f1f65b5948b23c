//! Spreading a shared point's better solution along its sweep. When a point that
//! several sweeps share takes another sweep's better solution (`shared.rs`), its
//! neighbours were solved from the worse one. In a continuation sweep
//! ([`SweepSpec::warm`](super::SweepSpec::warm)) each neighbour is then re-solved
//! warm from it, outwards in both directions, for as long as the re-solve
//! [`replaces`] the neighbour's solution (converged, and lower in J by more than
//! [`BACKWARD_GAIN`](super::BACKWARD_GAIN) relative): the first re-solve that does
//! not ends that direction. Every re-solve is one of the row's attempts and its
//! optimum is recorded; a row it replaces names the start (`neighbour` going up the
//! sweep, `next_neighbour` going down).
//!
//! Why: Table 1's weight sweep reaches k = 5e4, c = 100, alpha = 0 cold, while the
//! stiffness sweep's continuation can end in a lower optimum there; the weight sweep's
//! alpha = 1e-6, 5e-6, … then start from that optimum too.

#[cfg(doc)]
use super::bookkeeping::replaces;
use super::bookkeeping::{take_resolve, timed_solve};
use super::rows::{Start, SweepResult, SweepRow};
use crate::error::AdsmError;
use crate::reference::Reference;
use crate::solution::Solution;
use crate::sqp::Settings;

/// Re-solve, in order, the rows of `rows` (walking away from the point whose new
/// solution is `from`), each warm from the one before, while each re-solve replaces
/// its row.
fn walk<'a>(
    rows: impl Iterator<Item = &'a mut SweepRow>,
    from: &Solution,
    start: Start,
    settings: &Settings,
    reference: Option<&Reference>,
) -> Result<(), AdsmError> {
    let mut from = from.clone();
    for row in rows {
        let (b, tb) = timed_solve(&row.solution.params, settings, Some(&from))?;
        if !take_resolve(row, b, tb, start, reference) {
            return Ok(());
        }
        from = row.solution.clone();
    }
    Ok(())
}

/// Spread the solutions of the rows `changed` ((sweep, row) of `results`, each the
/// index of a row that took a shared solution) along their continuation sweeps, both
/// directions of a row in parallel. `refs`: each sweep's reference.
pub(super) fn spread_shared(
    results: &mut [SweepResult],
    changed: &[(usize, usize)],
    settings: &Settings,
    refs: &[Option<&Reference>],
) -> Result<(), AdsmError> {
    for &(j, i) in changed {
        let result = &mut results[j];
        if !result.spec.warm {
            continue;
        }
        let (below, rest) = result.rows.split_at_mut(i);
        let (point, above) = rest.split_first_mut().expect("a changed row exists");
        let from = &point.solution;
        let (down, up) = rayon::join(
            || {
                walk(
                    below.iter_mut().rev(),
                    from,
                    Start::NextNeighbour,
                    settings,
                    refs[j],
                )
            },
            || walk(above.iter_mut(), from, Start::Neighbour, settings, refs[j]),
        );
        down?;
        up?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Mesh, Params};
    use crate::sweep::bookkeeping::make_row;
    use crate::sweep::rows::{Attempt, Retry};
    use crate::sweep::spec::{SweepParam, SweepSpec};

    /// A row holding `sol` with J raised by `extra` (a stand-in for a worse optimum).
    fn row(value: f64, sol: &Solution, extra: f64) -> SweepRow {
        let mut s = sol.clone();
        s.j += extra;
        let attempt = Attempt {
            start: Start::Cold,
            status: s.status,
            iterations: s.info.iterations,
            j: s.j,
            time: 0.5,
        };
        make_row(
            SweepParam::Alpha,
            value,
            s,
            Start::Cold,
            Retry::None,
            vec![attempt],
            None,
        )
    }

    /// A shared point's solution goes on to each neighbour whose J the warm re-solve
    /// lowers, and stops at the first it does not (recording that attempt); a sweep
    /// without continuation is left alone.
    #[test]
    fn a_shared_solution_spreads_while_it_improves() {
        let alphas = [0.0, 1e-6, 2e-6, 3e-6];
        let st = Settings::default();
        let sols: Vec<Solution> = alphas
            .iter()
            .map(|&a| {
                let p = Params::builder()
                    .k(5e4)
                    .c(100.0)
                    .alpha(a)
                    .mesh(10, 20)
                    .build()
                    .unwrap();
                crate::solve(&p, &st, None).unwrap()
            })
            .collect();
        assert!(sols.iter().all(|s| s.status.is_success()));
        // rows 1 and 2 hold J raised by 1 (the re-solves land lower), row 3 J lowered
        // by 1 (no re-solve can beat it)
        let extra = [0.0, 1.0, 1.0, -1.0];
        let mut spec = SweepSpec::table1(SweepParam::Alpha, Mesh { n_ds: 10, n_ss: 20 }).unwrap();
        spec.values = alphas.to_vec();
        let rows: Vec<SweepRow> = (0..4).map(|i| row(alphas[i], &sols[i], extra[i])).collect();
        let result = SweepResult {
            spec: spec.clone(),
            reference: None,
            rows,
        };
        let mut results = vec![result.clone()];
        spread_shared(&mut results, &[(0, 0)], &st, &[None]).unwrap();
        let r = &results[0].rows;
        assert_eq!(r[0].attempts.len(), 1, "the shared point is not re-solved");
        for i in [1, 2] {
            assert_eq!(r[i].start, Start::Neighbour);
            assert!(
                r[i].summary.j < sols[i].j + 1.0,
                "row {i}: J {}",
                r[i].summary.j
            );
            assert!(r[i].status.is_success());
            assert_eq!(r[i].attempts.len(), 2);
            assert_eq!(r[i].attempts[1].start, Start::Neighbour);
            assert!(!r[i].optima.is_empty());
        }
        // the walk stopped at row 3: tried once, kept
        assert_eq!(r[3].start, Start::Cold);
        assert_eq!(r[3].summary.j, sols[3].j - 1.0);
        assert_eq!(r[3].attempts.len(), 2);
        assert_eq!(r[3].time, 0.5 + r[3].attempts[1].time);
        // from the last point the walk goes down
        let mut down = vec![result.clone()];
        down[0].rows[3] = row(alphas[3], &sols[3], 0.0);
        spread_shared(&mut down, &[(0, 3)], &st, &[None]).unwrap();
        assert_eq!(down[0].rows[2].start, Start::NextNeighbour);
        assert!(down[0].rows[2].summary.j < sols[2].j + 1.0);
        // no continuation: untouched
        let mut cold = vec![result];
        cold[0].spec.warm = false;
        spread_shared(&mut cold, &[(0, 0)], &st, &[None]).unwrap();
        assert_eq!(cold[0].rows[1].summary.j, sols[1].j + 1.0);
        assert_eq!(cold[0].rows[1].attempts.len(), 1);
    }
}
