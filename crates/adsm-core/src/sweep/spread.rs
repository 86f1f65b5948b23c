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
//!
//! In a multi-start sweep (`starts` > 1) every multimodal row that took a new
//! solution so (the shared point and the rows the spread replaced) is then re-solved
//! from seeded perturbations of it, as in the smoothing pass's perturbation stage
//! (`smooth.rs`), and each row that improves is spread again, for at most
//! [`SPREAD_HOP_ROUNDS`] rounds ([`hop_spread`]). The smoothing pass perturbed
//! these rows before they took the spread solution: on `adsm sweep --table1 --starts
//! 8` the hops lowered the weight sweep's alpha = 5e-6 from 4.1262 to 4.0303 and
//! 1e-5 from 7.1306 to 6.9147 (sum 10194.6622 to 10194.3504).

#[cfg(doc)]
use super::bookkeeping::replaces;
use super::bookkeeping::{take_resolve, timed_solve};
use super::rows::{Start, SweepResult, SweepRow};
use super::smooth::{is_multimodal, perturbed_solves, PERTURBATIONS};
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
) -> Result<usize, AdsmError> {
    let mut from = from.clone();
    let mut n = 0;
    for row in rows {
        let (b, tb) = timed_solve(&row.solution.params, settings, Some(&from))?;
        if !take_resolve(row, b, tb, start, reference) {
            return Ok(n);
        }
        n += 1;
        from = row.solution.clone();
    }
    Ok(n)
}

/// Spread the solutions of the rows `changed` ((sweep, row) of `results`, each the
/// index of a row that took a shared solution) along their continuation sweeps, both
/// directions of a row in parallel. `refs`: each sweep's reference. The rows of
/// continuation sweeps that hold a new solution after it (those of `changed` and
/// the ones the spread replaced), in order.
pub(super) fn spread_shared(
    results: &mut [SweepResult],
    changed: &[(usize, usize)],
    settings: &Settings,
    refs: &[Option<&Reference>],
) -> Result<Vec<(usize, usize)>, AdsmError> {
    let mut out: Vec<(usize, usize)> = Vec::new();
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
        let (down, up) = (down?, up?);
        out.extend((i - down..=i + up).map(|r| (j, r)));
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// Rounds of the spread's perturbation re-solves at most ([`hop_spread`]).
pub const SPREAD_HOP_ROUNDS: usize = 1;

/// After [`spread_shared`]: the multimodal rows ([`is_multimodal`]) of multi-start
/// continuation sweeps among `rows` (those that took a new solution), each re-solved
/// from seeded perturbations of its solution by both methods
/// ([`perturbed_solves`]), all of a sweep in parallel and taken in row, seed and
/// method order; the rows that improved are spread again, and the rows that changed
/// are the next round's, for at most [`SPREAD_HOP_ROUNDS`] rounds.
pub(super) fn hop_spread(
    results: &mut [SweepResult],
    mut rows: Vec<(usize, usize)>,
    settings: &Settings,
    refs: &[Option<&Reference>],
) -> Result<(), AdsmError> {
    for round in 0..SPREAD_HOP_ROUNDS {
        rows.retain(|&(j, i)| {
            let r = &results[j];
            r.spec.warm && r.spec.starts > 1 && is_multimodal(&r.rows[i])
        });
        if rows.is_empty() {
            break;
        }
        let mut improved = Vec::new();
        for (j, result) in results.iter_mut().enumerate() {
            let targets: Vec<usize> = rows.iter().filter(|t| t.0 == j).map(|t| t.1).collect();
            if targets.is_empty() {
                continue;
            }
            // seeds apart from the smoothing pass's stages
            let stage = HOP_STAGE_BASE + round;
            for (i, r) in perturbed_solves(&result.rows, &targets, (stage, PERTURBATIONS), settings)
            {
                let (b, tb) = r?;
                if take_resolve(&mut result.rows[i], b, tb, Start::Perturbed, refs[j]) {
                    improved.push((j, i));
                }
            }
        }
        improved.dedup();
        rows = spread_shared(results, &improved, settings, refs)?;
    }
    Ok(())
}

/// The first perturbation stage number ([`super::smooth::perturb_seed`]) of the
/// spread's re-solves: their seeds differ from every smoothing-pass stage's.
const HOP_STAGE_BASE: usize = 1000;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Mesh, Params};
    use crate::sweep::bookkeeping::make_row;
    use crate::sweep::rows::{Attempt, Retry};
    use crate::sweep::spec::{SweepParam, SweepSpec};

    /// The cold solves of the weight sweep's k = 5e4, c = 100 at each of `alphas`, on
    /// the mesh (`n_ds`, 2·`n_ds`).
    fn solve_each(alphas: &[f64], n_ds: usize, st: &Settings) -> Vec<Solution> {
        alphas
            .iter()
            .map(|&a| {
                let p = Params::builder()
                    .k(5e4)
                    .c(100.0)
                    .alpha(a)
                    .mesh(n_ds, 2 * n_ds)
                    .build()
                    .unwrap();
                crate::solve(&p, st, None).unwrap()
            })
            .collect()
    }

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
        let sols = solve_each(&alphas, 10, &st);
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

    /// In a multi-start sweep the rows a spread changed are re-solved from seeded
    /// perturbations (both methods), only where multimodal; never left above their
    /// J; a single-start sweep's rows are not.
    #[test]
    fn the_rows_a_spread_changed_hop_where_multimodal() {
        let alphas = [0.0, 1e-6];
        let st = Settings::default();
        let sols = solve_each(&alphas, 5, &st);
        let mut spec = SweepSpec::table1(SweepParam::Alpha, Mesh { n_ds: 5, n_ss: 10 }).unwrap();
        spec.values = alphas.to_vec();
        spec.starts = 2;
        let mut rows: Vec<SweepRow> = (0..2).map(|i| row(alphas[i], &sols[i], 0.0)).collect();
        // row 1 multimodal (as many optima as the stages ask), row 0 not
        let o = crate::multistart::Optimum {
            summary: sols[1].summary(),
            start: "cold".into(),
            found: 1,
        };
        rows[1].optima = vec![o; crate::sweep::PERTURB_MIN_OPTIMA];
        let before = rows[1].summary.j;
        let mut results = vec![SweepResult {
            spec: spec.clone(),
            reference: None,
            rows,
        }];
        let single = {
            let mut r = results.clone();
            r[0].spec.starts = 1;
            r
        };
        hop_spread(&mut results, vec![(0, 0), (0, 1)], &st, &[None]).unwrap();
        let r = &results[0].rows;
        let hops = |row: &SweepRow| {
            row.attempts
                .iter()
                .filter(|a| a.start == Start::Perturbed)
                .count()
        };
        // (row 0 may be re-solved by the spread from an improved row 1)
        assert_eq!(hops(&r[0]), 0, "not multimodal: not perturbed");
        let hops = hops(&r[1]);
        assert!(hops >= 2 * crate::sweep::PERTURBATIONS as usize, "{hops}");
        assert!(r[1].summary.j <= before);
        let mut single = single;
        hop_spread(&mut single, vec![(0, 1)], &st, &[None]).unwrap();
        assert_eq!(single[0].rows[1].attempts.len(), 1, "a single-start sweep");
    }
}
