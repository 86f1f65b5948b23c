//! The best-known optimum of every Table 1 point (`tests/data/table1_best_known.csv`,
//! how it was found in its header) and the multi-start search measured against it.
//!
//! The fast test checks the table itself: one line per Table 1 point, and nowhere
//! above the IPOPT optimum of the same point (`tests/data/ipopt_optima.csv`). The
//! measurement is `#[ignore]`d (a Table 1 run takes minutes):
//!
//! ```text
//! adsm sweep --table1 --starts 8 --out runs/t1
//! ADSM_TABLE1_RUN=runs/t1 cargo test --release --test table1_best_known -- --ignored
//! ```

use adsm::sweep::{table1_values, SweepParam};
use std::collections::HashMap;

/// Relative gap above the best-known J within which a point counts as found.
const HIT_REL: f64 = 1e-3;
/// Points of the 60 that must be found.
const MIN_HITS: usize = 57;
/// Largest summed J per sweep (stiffness, damping, weight).
const MAX_SUMS: [(SweepParam, f64); 3] = [
    (SweepParam::K, 17.85),
    (SweepParam::C, 664.33),
    (SweepParam::Alpha, 10194.65),
];

/// Lines of a CSV file without its `#` comments, header first.
fn csv_lines(path: &str) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{path}: {e}"))
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

/// Rows of a CSV file as maps from column name to field.
fn records(path: &str) -> Vec<HashMap<String, String>> {
    let lines = csv_lines(path);
    let (head, rest) = lines.split_first().expect("a header");
    rest.iter()
        .map(|r| head.iter().cloned().zip(r.iter().cloned()).collect())
        .collect()
}

fn num(r: &HashMap<String, String>, col: &str) -> f64 {
    r[col]
        .parse()
        .unwrap_or_else(|_| panic!("{col}: {}", r[col]))
}

/// The best-known J per (sweep, value).
fn best_known() -> Vec<(SweepParam, f64, f64, HashMap<String, String>)> {
    records(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/table1_best_known.csv"
    ))
    .into_iter()
    .map(|r| {
        let p: SweepParam = r["param"].parse().expect("a sweep parameter");
        (p, num(&r, "value"), num(&r, "j_best"), r)
    })
    .collect()
}

#[test]
fn the_best_known_table_covers_table1_and_is_not_above_ipopt() {
    let table = best_known();
    for p in SweepParam::ALL {
        let values: Vec<f64> = table.iter().filter(|t| t.0 == p).map(|t| t.1).collect();
        assert_eq!(values, table1_values(p), "{p}: one line per Table 1 point");
    }
    for (_, _, j, _) in &table {
        assert!(j.is_finite() && *j > 0.0);
    }
    let ipopt = records(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/ipopt_optima.csv"
    ));
    let mut matched = 0;
    for r in &ipopt {
        let (k, c, a) = (num(r, "k"), num(r, "c"), num(r, "alpha"));
        for (_, _, j, t) in &table {
            if num(t, "k") == k && num(t, "c") == c && num(t, "alpha") == a {
                matched += 1;
                assert!(
                    *j <= num(r, "J_ipopt"),
                    "k {k}, c {c}, alpha {a}: best known {j} above IPOPT's {}",
                    r["J_ipopt"]
                );
            }
        }
    }
    assert!(
        matched >= 10,
        "the IPOPT optima are Table 1 points: {matched}"
    );
}

/// A Table 1 run (`ADSM_TABLE1_RUN=DIR`, its summary.csv) against the table: every
/// point converged, at least [`MIN_HITS`] within [`HIT_REL`] of the best-known J
/// (lower is fine), and the sums at most [`MAX_SUMS`].
#[test]
#[ignore = "measures a Table 1 run: ADSM_TABLE1_RUN=DIR (adsm sweep --table1 --starts 8 --out DIR)"]
fn a_table1_run_finds_the_best_known_optima() {
    let dir = std::env::var("ADSM_TABLE1_RUN").expect("ADSM_TABLE1_RUN=DIR");
    let rows = records(&format!("{dir}/summary.csv"));
    assert_eq!(rows.len(), 60);
    let table = best_known();
    let (mut hits, mut misses) = (0, Vec::new());
    let mut sums: HashMap<SweepParam, f64> = HashMap::new();
    for r in &rows {
        assert!(
            r["status"] == "Converged" || r["status"] == "Acceptable",
            "{} = {}: {}",
            r["param"],
            r["value"],
            r["status"]
        );
        let (p, v, j): (SweepParam, f64, f64) =
            (r["param"].parse().unwrap(), num(r, "value"), num(r, "j"));
        *sums.entry(p).or_default() += j;
        let best = table
            .iter()
            .find(|t| t.0 == p && t.1 == v)
            .map(|t| t.2)
            .expect("a best-known J");
        if j - best <= HIT_REL * best {
            hits += 1;
        } else {
            misses.push(format!("{p} = {v}: J {j} against {best}"));
        }
    }
    eprintln!("{hits} of 60 within {HIT_REL}; misses: {misses:#?}; sums {sums:?}");
    assert!(hits >= MIN_HITS, "{hits} hits; {misses:#?}");
    for (p, max) in MAX_SUMS {
        assert!(sums[&p] <= max, "{p}: summed J {} above {max}", sums[&p]);
    }
}
