//! The wide, expensive search behind `tests/data/table1_best_known.csv`: the best
//! optimum known at every Table 1 point, far beyond the budget of `adsm sweep
//! --table1 --starts N`, for measuring that search against.
//!
//! ```text
//! [BEST_KNOWN_SWEEPS=k,alpha] cargo run --release --example best_known -- OUT.csv RUN1/results.json [RUN2/results.json ...]
//! ```
//!
//! The inputs are Table 1 runs (`adsm sweep --table1 --starts N --out RUN`). Per
//! sweep, every point starts from the lowest J any input run kept there; the pool
//! is every kept solution of that sweep in every input run. The points searched are
//! those where some input run saw at least `MIN_OPTIMA` distinct optima (the others
//! keep the lowest input J). Then, `PASSES` times:
//!
//! 1. **Cross restarts**: every point solved warm from every pool member (every other
//!    point of the sweep, near or far, and its own solutions in the other runs), by
//!    the interior point;
//! 2. **Basin hopping**: every point solved from `HOPS` seeded perturbations of its
//!    best (controls σ 0.2 and 0.5, controls with smooth state bumps of 3 %;
//!    `adsm_core::perturb`), by both methods, repeated while it improves (at most
//!    `HOP_ROUNDS` rounds);
//! 3. the pool becomes the points' new bests.
//!
//! A solve counts where it succeeded and its independent re-check finds no scaled
//! violation above `RECHECK_TOL` (as an optimum of the multi-start search). The output
//! holds per point the best J and how it was found; `OUT.results.json` holds the best
//! solutions as sweeps' rows, an input of a later search.

use adsm_core::check::recheck;
use adsm_core::multistart::RECHECK_TOL;
use adsm_core::perturb::{perturbed, perturbed_states, STATE_SIGMA};
use adsm_core::sweep::SweepResult;
use adsm_core::{solve, Settings, Solution};
use rayon::prelude::*;
use std::fmt::Write as _;

const PASSES: usize = 2;
const HOPS: u64 = 6;
const HOP_ROUNDS: usize = 2;
/// Distinct optima a point must have shown in some input run to be searched (the
/// others keep the lowest input J: the runs found one optimum or very few there).
const MIN_OPTIMA: usize = 4;

/// A point's best solution and how it was found.
#[derive(Clone)]
struct Best {
    sol: Solution,
    how: String,
}

fn read_sweeps(path: &str) -> Vec<SweepResult> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("a results.json");
    serde_json::from_value(v["sweeps"].take()).expect("sweeps")
}

fn counts(s: &Solution) -> bool {
    s.status.is_success() && s.j.is_finite() && recheck(s).max_scaled <= RECHECK_TOL
}

/// The method's name for the record.
fn method_name(st: &Settings) -> String {
    format!("{:?}", st.method).to_lowercase()
}

/// Solve every job (point, start, label) in parallel; per point the lowest counting J
/// below its best replaces it (ties: job order). Whether any point improved.
fn improve(bests: &mut [Best], jobs: Vec<(usize, Solution, String)>, methods: &[Settings]) -> bool {
    let all: Vec<(usize, &Solution, &String, &Settings)> = jobs
        .iter()
        .flat_map(|(i, s, l)| methods.iter().map(move |m| (*i, s, l, m)))
        .collect();
    let params: Vec<_> = bests.iter().map(|b| b.sol.params.clone()).collect();
    let solved: Vec<Option<Solution>> = all
        .par_iter()
        .map(|(i, s, _, m)| solve(&params[*i], m, Some(s)).ok().filter(counts))
        .collect();
    let mut changed = false;
    for ((i, _, label, m), r) in all.iter().zip(solved) {
        let Some(s) = r else { continue };
        if s.j < bests[*i].sol.j * (1.0 - 1e-9) {
            eprintln!(
                "  point {i}: J {:.6} -> {:.6} ({label}, {})",
                bests[*i].sol.j,
                s.j,
                method_name(m)
            );
            bests[*i] = Best {
                how: format!("{label}, {}", method_name(m)),
                sol: s,
            };
            changed = true;
        }
    }
    changed
}

/// The perturbed starts of point `i`'s best, as solutions to warm-start from (no
/// multipliers handed over).
fn hops(i: usize, b: &Best, round: usize) -> Vec<(usize, Solution, String)> {
    (0..HOPS)
        .map(|k| {
            let seed = ((round as u64) << 40) | ((i as u64) << 20) | k;
            let traj = match k % 3 {
                0 => perturbed(&b.sol.trajectory, 0.2, seed),
                1 => perturbed(&b.sol.trajectory, 0.5, seed),
                _ => perturbed_states(&b.sol.trajectory, 0.2, STATE_SIGMA, seed),
            };
            let mut s = b.sol.clone();
            s.trajectory = traj;
            s.multipliers.clear();
            s.bound_multipliers.clear();
            (i, s, format!("perturbation {k} of round {round}"))
        })
        .collect()
}

/// The first pool of sweep `w`: every kept solution of that sweep in every run, one
/// per point and J.
fn first_pool(runs: &[Vec<SweepResult>], w: usize) -> Vec<(String, Solution)> {
    let mut pool: Vec<(String, Solution)> = Vec::new();
    for (r, run) in runs.iter().enumerate() {
        for (v, sw) in run.iter().enumerate() {
            if v != w {
                continue;
            }
            for row in &sw.rows {
                let s = &row.solution;
                let dup = pool
                    .iter()
                    .any(|(_, q)| q.params == s.params && (q.j - s.j).abs() <= 1e-9 * s.j.abs());
                if counts(s) && !dup {
                    pool.push((format!("run {r} {}={}", row.param, row.value), s.clone()));
                }
            }
        }
    }
    pool
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    assert!(
        args.len() >= 2,
        "usage: best_known OUT.csv RUN/results.json..."
    );
    let runs: Vec<Vec<SweepResult>> = args[1..].iter().map(|p| read_sweeps(p)).collect();
    let st = Settings::default();
    let methods = [st.clone(), st.with_other_method()];
    let mut csv = String::from("param,value,k,c,alpha,j_best,found_by\n");
    let mut out_sweeps = runs[0].clone();
    let only = std::env::var("BEST_KNOWN_SWEEPS").unwrap_or_else(|_| "k,c,alpha".into());
    let out = std::path::Path::new(&args[0]);
    for (w, sweep) in runs[0].iter().enumerate() {
        let n = sweep.rows.len();
        let searched = only.split(',').any(|p| p == sweep.spec.param.name());
        eprintln!("sweep {} ({n} points)", sweep.spec.param);
        let mut bests: Vec<Best> = (0..n)
            .map(|i| {
                runs.iter()
                    .enumerate()
                    .map(|(r, run)| (r, &run[w].rows[i].solution))
                    .filter(|(_, s)| counts(s))
                    .min_by(|a, b| a.1.j.total_cmp(&b.1.j))
                    .map(|(r, s)| Best {
                        sol: s.clone(),
                        how: format!("input run {r}"),
                    })
                    .expect("a converged row")
            })
            .collect();
        let mut pool = first_pool(&runs, w);
        let targets: Vec<bool> = (0..n)
            .map(|i| {
                searched
                    && runs
                        .iter()
                        .any(|run| run[w].rows[i].optima.len() >= MIN_OPTIMA)
            })
            .collect();
        for pass in 0..PASSES {
            eprintln!(" pass {pass}: cross restarts from {} solutions", pool.len());
            let jobs: Vec<(usize, Solution, String)> = (0..n)
                .filter(|&i| targets[i])
                .flat_map(|i| {
                    let p = bests[i].sol.params.clone();
                    pool.iter()
                        .filter(move |(_, s)| s.params != p)
                        .map(move |(l, s)| (i, s.clone(), format!("pass {pass}, from {l}")))
                })
                .collect();
            let mut changed = improve(&mut bests, jobs, &methods[..1]);
            for round in 0..HOP_ROUNDS {
                eprintln!(" pass {pass}: basin hopping, round {round}");
                let jobs = (0..n)
                    .filter(|&i| targets[i])
                    .flat_map(|i| hops(i, &bests[i], pass * HOP_ROUNDS + round))
                    .collect();
                if !improve(&mut bests, jobs, &methods) {
                    break;
                }
                changed = true;
            }
            if !changed {
                break;
            }
            pool = bests
                .iter()
                .map(|b| (format!("pass {pass} best"), b.sol.clone()))
                .collect();
        }
        for (i, b) in bests.iter().enumerate() {
            let row = &mut out_sweeps[w].rows[i];
            row.summary = b.sol.summary();
            row.solution = b.sol.clone();
            let p = &b.sol.params;
            writeln!(
                csv,
                "{},{},{},{},{},{},{}",
                sweep.spec.param,
                sweep.rows[i].value,
                p.k,
                p.c,
                p.alpha,
                b.sol.j,
                b.how.replace(',', ";")
            )
            .expect("a string");
        }
        // what is found so far, after every sweep
        adsm_core::io::write_atomic(out, csv.as_bytes()).expect("written");
    }
    // the best solutions as a results.json, an input of a later search
    let json = serde_json::json!({ "sweeps": out_sweeps });
    let path = out.with_extension("results.json");
    adsm_core::io::write_atomic(&path, json.to_string().as_bytes()).expect("written");
}
