//! Multi-start solves and sweeps (`starts` > 1): a point with several optima where
//! more starts find a lower J, every recorded optimum passes the independent re-check,
//! and the results do not depend on the thread count.

use adsm::check::recheck;
use adsm::multistart::{solve_starts, DISTINCT_REL, RECHECK_TOL};
use adsm::sweep::{
    no_progress, optima_csv, optima_spread, run_sweep, summary_csv, with_threads, Start,
    SweepParam, SweepResult, SweepSpec, BACKWARD_GAIN, FAR_MIN_DISTANCE, FAR_STAGES,
    LATER_PERTURBATIONS, OPTIMA_HEADER, PERTURBATIONS, PERTURB_MIN_OPTIMA, PERTURB_STAGES,
};
use adsm::{AdsmError, Params, Settings, Solution};

fn stiff() -> Params {
    // k = 1e5, alpha = 0: many local optima (the default guess reaches J = 2.84)
    Params::builder()
        .k(1e5)
        .c(100.0)
        .alpha(0.0)
        .build()
        .unwrap()
}

#[test]
fn more_starts_find_a_lower_optimum_and_every_optimum_rechecks() {
    let p = stiff();
    let st = Settings::default();
    let one = solve_starts(&p, &st, None, 1).unwrap();
    let plain = adsm::solve(&p, &st, None).unwrap();
    assert_eq!(
        one.j.to_bits(),
        plain.j.to_bits(),
        "starts = 1 is the plain solve"
    );
    assert_eq!(one.optima.len(), 1);
    let three = solve_starts(&p, &st, None, 3).unwrap();
    assert!(three.status.is_success());
    assert!(
        three.j < one.j - 1e-3,
        "3 starts: J {} not below 1 start's {}",
        three.j,
        one.j
    );
    assert!(three.optima.len() >= 2, "{:?}", three.optima);
    assert_eq!(
        three.optima[0].summary.j, three.j,
        "the kept solve is the lowest optimum"
    );
    for w in three.optima.windows(2) {
        assert!(
            w[1].summary.j - w[0].summary.j > DISTINCT_REL * w[0].summary.j,
            "distinct and sorted"
        );
    }
    assert!(recheck(&three).max_scaled <= RECHECK_TOL);
    // every start's solve that counted as an optimum passed the re-check: re-solve
    // the family and check each one
    let fam = adsm::multistart::solve_family(&p, &st, 3).unwrap();
    let mut counted = 0;
    for (k, s, _) in &fam.solves {
        if s.status.is_success() && recheck(s).max_scaled <= RECHECK_TOL {
            counted += 1;
            assert!(
                three
                    .optima
                    .iter()
                    .any(|o| (o.summary.j - s.j).abs() <= DISTINCT_REL * s.j),
                "{k}: J {} not recorded",
                s.j
            );
        }
    }
    assert_eq!(counted, three.optima.iter().map(|o| o.found).sum::<usize>());
    // a warm start from the best optimum comes first and wins the ties
    let again = solve_starts(&p, &st, Some(&three), 1).unwrap();
    assert!(again.j <= three.j * (1.0 + 1e-9));
    assert_eq!(again.optima[0].start, "init");
}

#[test]
fn a_bad_number_of_starts_is_refused_by_name() {
    let p = stiff();
    for bad in [0usize, adsm::starts::MAX_STARTS + 1] {
        match solve_starts(&p, &Settings::default(), None, bad) {
            Err(AdsmError::InvalidParameter { field, value, .. }) => {
                assert_eq!(field, "starts");
                assert_eq!(value, bad as f64);
            }
            other => panic!("{bad}: {:?}", other.map(|s| s.j)),
        }
        let mut spec = SweepSpec::new(SweepParam::K, vec![1e5], p.clone());
        spec.starts = bad;
        let err = run_sweep(&spec, &Settings::default(), None, &no_progress).unwrap_err();
        assert!(err.to_string().contains("starts"), "{err}");
    }
}

fn small_sweep(threads: usize, starts: usize) -> SweepResult {
    let base = Params::builder()
        .k(8e4)
        .c(100.0)
        .alpha(0.0)
        .mesh(5, 10)
        .build()
        .unwrap();
    let mut spec = SweepSpec::new(SweepParam::K, vec![8e4, 9e4, 1e5], base);
    spec.starts = starts;
    with_threads(Some(threads), || {
        run_sweep(&spec, &Settings::default(), None, &no_progress)
    })
    .unwrap()
    .unwrap()
}

fn bits(r: &SweepResult) -> Vec<(u64, String, usize, Vec<u64>, usize)> {
    r.rows
        .iter()
        .map(|row| {
            (
                row.summary.j.to_bits(),
                row.start.to_string(),
                row.total_iterations,
                row.optima.iter().map(|o| o.summary.j.to_bits()).collect(),
                row.attempts.len(),
            )
        })
        .collect()
}

#[test]
fn no_point_of_a_multistart_sweep_ends_above_the_single_start_sweep() {
    let one = small_sweep(2, 1);
    let three = small_sweep(2, 3);
    for (a, b) in one.rows.iter().zip(&three.rows) {
        assert!(a.is_success() && b.is_success());
        assert!(
            b.summary.j <= a.summary.j * (1.0 + 1e-9),
            "k = {}: starts 3 J {} above starts 1 J {}",
            b.value,
            b.summary.j,
            a.summary.j
        );
        // the single-start chain's solves are among the multi-start row's attempts
        assert!(b.attempts.len() > a.attempts.len());
        assert!(
            b.optima
                .iter()
                .any(|o| (o.summary.j - a.summary.j).abs() <= DISTINCT_REL * a.summary.j),
            "k = {}: the single-start optimum {} is recorded",
            b.value,
            a.summary.j
        );
    }
}

#[test]
fn a_multistart_sweep_is_the_same_on_one_and_two_threads() {
    let a = small_sweep(1, 3);
    let b = small_sweep(2, 3);
    assert_eq!(bits(&a), bits(&b));
    let (sa, sb) = (
        summary_csv(std::slice::from_ref(&a)),
        summary_csv(std::slice::from_ref(&b)),
    );
    assert_eq!(sa, sb, "summary.csv is the same byte for byte");
    for row in &a.rows {
        assert!(row.is_success());
        assert!(!row.optima.is_empty());
        // the kept solution is the lowest optimum: no recorded solve is lower by more
        // than the gain that replaces a kept solution
        let lowest = row.optima[0].summary.j;
        assert!(
            lowest <= row.summary.j
                && row.summary.j - lowest <= BACKWARD_GAIN * row.summary.j.abs(),
            "kept {} against the lowest solve {lowest}",
            row.summary.j
        );
        assert!(recheck(&row.solution).max_scaled <= RECHECK_TOL);
    }
    // the smoothing pass's perturbation stages: each point with enough optima found is
    // re-solved from PERTURBATIONS perturbations by both methods in the first stage,
    // from LATER_PERTURBATIONS in each later one
    let perturbed: Vec<usize> = a
        .rows
        .iter()
        .map(|r| {
            r.attempts
                .iter()
                .filter(|t| t.start == Start::Perturbed)
                .count()
        })
        .collect();
    for (row, &n) in a.rows.iter().zip(&perturbed) {
        let (first, later) = (2 * PERTURBATIONS as usize, 2 * LATER_PERTURBATIONS as usize);
        // the first stage (or not), then some of the later ones
        let stages = |a: usize| {
            (0..PERTURB_STAGES).any(|b| a + b <= PERTURB_STAGES && n == a * first + b * later)
        };
        assert!(stages(0) || stages(1), "{n}");
        assert!(n == 0 || row.optima.len() >= PERTURB_MIN_OPTIMA);
    }
    assert!(perturbed.iter().any(|&n| n > 0), "{perturbed:?}");
    // files written before `optima` existed still read
    let mut v = serde_json::to_value(&a.rows[0]).unwrap();
    v.as_object_mut().unwrap().remove("optima");
    let row: adsm::sweep::SweepRow = serde_json::from_value(v).unwrap();
    assert!(row.optima.is_empty());
    let mut v = serde_json::to_value(&a.spec).unwrap();
    v.as_object_mut().unwrap().remove("starts");
    let spec: SweepSpec = serde_json::from_value(v).unwrap();
    assert_eq!(spec.starts, 1);
    let s: Solution = Solution::from_json(&a.rows[0].solution.to_json()).unwrap();
    assert_eq!(s.j, a.rows[0].summary.j);
}

/// The far stage re-solves each multimodal point from every non-neighbour point's
/// kept solution, the kept solution is never above any of them, and `optima.csv`
/// holds each row's distinct optima with their count, range and the kept one.
#[test]
fn the_far_stage_and_the_optima_report_agree_with_the_rows() {
    let base = Params::builder()
        .k(6e4)
        .c(100.0)
        .alpha(0.0)
        .mesh(5, 10)
        .build()
        .unwrap();
    let ks = vec![6e4, 7e4, 8e4, 9e4, 1e5];
    let mut spec = SweepSpec::new(SweepParam::K, ks.clone(), base);
    spec.starts = 3;
    let res = run_sweep(&spec, &Settings::default(), None, &no_progress).unwrap();
    let mut far_total = 0;
    for (i, row) in res.rows.iter().enumerate() {
        assert!(row.is_success());
        let far: Vec<f64> = row
            .attempts
            .iter()
            .filter(|t| t.start == Start::Far)
            .map(|t| t.j)
            .collect();
        let sources = (0..ks.len())
            .filter(|j| j.abs_diff(i) >= FAR_MIN_DISTANCE)
            .count();
        // each far stage solves a point once from each source whose kept solution
        // it has not been solved from
        assert!(
            far.is_empty() || (sources <= far.len() && far.len() <= FAR_STAGES * sources),
            "k = {}: {} far re-solves from {sources} points",
            row.value,
            far.len()
        );
        assert!(far.is_empty() || row.optima.len() >= PERTURB_MIN_OPTIMA);
        for j in far {
            assert!(
                row.summary.j <= j * (1.0 + BACKWARD_GAIN),
                "kept above a far solve"
            );
        }
        far_total += row
            .attempts
            .iter()
            .filter(|t| t.start == Start::Far)
            .count();
    }
    assert!(far_total > 0, "no point was re-solved from far");
    // optima.csv: per row its distinct optima, lowest first, one kept
    let csv = optima_csv(std::slice::from_ref(&res));
    let lines: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(csv.lines().next(), Some(OPTIMA_HEADER));
    for row in &res.rows {
        let mine: Vec<&Vec<&str>> = lines
            .iter()
            .filter(|l| l[1].parse::<f64>().unwrap() == row.value)
            .collect();
        let (n, lo, hi) = optima_spread(row);
        assert_eq!(mine.len(), n);
        assert!(n >= 1);
        for (rank, l) in mine.iter().enumerate() {
            assert_eq!(l[2].parse::<usize>().unwrap(), n);
            assert_eq!(l[3].parse::<f64>().unwrap(), lo);
            assert_eq!(l[4].parse::<f64>().unwrap(), hi);
            assert_eq!(l[5].parse::<f64>().unwrap(), hi - lo);
            assert_eq!(l[6].parse::<usize>().unwrap(), rank);
            assert_eq!(l[7].parse::<f64>().unwrap(), row.optima[rank].summary.j);
        }
        assert_eq!(lo, row.optima[0].summary.j);
        assert_eq!(
            mine.iter().filter(|l| l[16] == "true").count(),
            1,
            "k = {}: one kept optimum",
            row.value
        );
        assert_eq!(mine[0][16], "true", "the kept optimum is the lowest");
    }
}
