//! Points that several sweeps of one run share. Table 1's stiffness sweep (c = 100,
//! alpha = 0) and weight sweep (k = 5e4, c = 100) both hold k = 5e4, c = 100,
//! alpha = 0: the same NLP, reached by different chains (the stiffness sweep by
//! continuation in k, the weight sweep from the default guess), and at alpha = 0 the
//! two often end in different local optima. After the sweeps, each such point keeps
//! the best solution any of them reached ([`replaces`]: converged, and lower by more
//! than [`BACKWARD_GAIN`](super::BACKWARD_GAIN) relative), with
//! [`Start::SharedPoint`] naming the sweep it came from; every sweep's optima at the
//! point are listed at each. Its attempts, iterations and time stay the sweep's own.

use super::bookkeeping::{make_row, replaces};
use super::rows::{Start, SweepResult};
use crate::multistart::merge;
use crate::reference::Reference;

/// Share the best solution among the rows of `results` (one per job of `jobs`'
/// references) whose problems are the same: the (sweep, row) indices of the rows
/// that took another sweep's solution, in order.
pub(super) fn share_identical_points(
    results: &mut [SweepResult],
    refs: &[Option<&Reference>],
) -> Vec<(usize, usize)> {
    let mut changed = Vec::new();
    let at: Vec<(usize, usize)> = results
        .iter()
        .enumerate()
        .flat_map(|(j, r)| (0..r.rows.len()).map(move |i| (j, i)))
        .collect();
    // group by the problem: Debug prints every f64 exactly (round trip), so equal
    // strings are equal parameters
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut index: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    for (k, &(j, i)) in at.iter().enumerate() {
        let key = format!("{:?}", results[j].rows[i].solution.params);
        let g = *index.entry(key).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[g].push(k);
    }
    for group in groups.iter().filter(|g| g.len() > 1) {
        // the best: the first (in job and row order) that no later one replaces
        let mut best = group[0];
        for &b in &group[1..] {
            let (jb, ib) = at[b];
            let (jk, ik) = at[best];
            if replaces(&results[jb].rows[ib].solution, &results[jk].rows[ik]) {
                best = b;
            }
        }
        let mut optima = Vec::new();
        for &b in group {
            let (j, i) = at[b];
            merge(&mut optima, &results[j].rows[i].optima);
        }
        let (jb, ib) = at[best];
        let best_row = results[jb].rows[ib].clone();
        for &b in group {
            let (j, i) = at[b];
            let row = &results[j].rows[i];
            if b != best && replaces(&best_row.solution, row) {
                let mut shared = make_row(
                    row.param,
                    row.value,
                    best_row.solution.clone(),
                    Start::SharedPoint(best_row.param),
                    row.retry.clone(),
                    row.attempts.clone(),
                    refs[j],
                );
                shared.time = row.time;
                shared.total_iterations = row.total_iterations;
                results[j].rows[i] = shared;
                changed.push((j, i));
            }
            results[j].rows[i].optima = optima.clone();
        }
    }
    changed.sort_unstable();
    changed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Mesh, Params};
    use crate::solution::Solution;
    use crate::sqp::{Settings, Status};
    use crate::sweep::rows::{Attempt, Retry};
    use crate::sweep::spec::{SweepParam, SweepSpec};

    fn row(param: SweepParam, value: f64, sol: &Solution, start: Start) -> super::super::SweepRow {
        let attempt = Attempt {
            start,
            status: sol.status,
            iterations: sol.info.iterations,
            j: sol.j,
            time: 0.5,
        };
        make_row(
            param,
            value,
            sol.clone(),
            start,
            Retry::None,
            vec![attempt],
            None,
        )
    }

    fn result(param: SweepParam, rows: Vec<super::super::SweepRow>) -> SweepResult {
        SweepResult {
            spec: SweepSpec::table1(param, Mesh::default()).unwrap(),
            reference: None,
            rows,
        }
    }

    /// The same problem in two sweeps: the worse row takes the better solution (its
    /// own attempts and time kept, the start naming the other sweep); a failed
    /// solution replaces nothing; a row of another problem is untouched.
    #[test]
    fn a_shared_point_keeps_the_best_solution() {
        let p = Params::builder()
            .k(5e4)
            .c(100.0)
            .alpha(0.0)
            .mesh(10, 20)
            .build()
            .unwrap();
        let good = crate::solve(&p, &Settings::default(), None).unwrap();
        assert!(good.status.is_success());
        let mut worse = good.clone();
        worse.j += 1.0;
        let mut failed = good.clone();
        failed.j -= 1.0;
        failed.status = Status::MaxIterations;
        let other_p = Params::builder()
            .k(6e4)
            .c(100.0)
            .alpha(0.0)
            .mesh(10, 20)
            .build()
            .unwrap();
        let mut other = good.clone();
        other.params = other_p;
        other.j += 2.0;
        let mut results = vec![
            result(
                SweepParam::K,
                vec![
                    row(SweepParam::K, 5e4, &good, Start::Neighbour),
                    row(SweepParam::K, 6e4, &other, Start::Neighbour),
                ],
            ),
            result(
                SweepParam::Alpha,
                vec![
                    row(SweepParam::Alpha, 0.0, &worse, Start::Cold),
                    row(SweepParam::Alpha, 0.0, &failed, Start::Cold),
                ],
            ),
        ];
        let changed = share_identical_points(&mut results, &[None, None]);
        assert_eq!(changed, vec![(1, 0), (1, 1)]);
        let (k, a) = (&results[0].rows, &results[1].rows);
        assert_eq!(k[0].summary.j, good.j);
        assert_eq!(k[0].start, Start::Neighbour);
        assert_eq!(a[0].summary.j, good.j);
        assert_eq!(a[0].start, Start::SharedPoint(SweepParam::K));
        assert_eq!(a[0].start.to_string(), "shared_k");
        assert_eq!(a[0].param, SweepParam::Alpha);
        assert_eq!(a[0].attempts[0].j, worse.j);
        assert_eq!(a[0].time, 0.5);
        // the failed row takes the converged best as well
        assert_eq!(a[1].status, good.status);
        assert_eq!(a[1].summary.j, good.j);
        assert_eq!(k[1].summary.j, other.j);
        assert_eq!(k[1].start, Start::Neighbour);
    }
}
