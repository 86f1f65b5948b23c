//! adsm's optima against IPOPT's: `tests/data/ipopt_optima.csv` holds the optimal J
//! that CasADi + IPOPT reach on the same NLP (`benches/compare_ipopt.py --optima`,
//! tight tolerance, started both from the default guess and from adsm's own solution;
//! its provenance is in the file's `#` lines): the three Fig. 4 cases and the Table 1
//! weight sweep's points with alpha >= 1e-4. adsm, with its default settings from its
//! default guess, must reach J within 1e-6 relative of IPOPT's, or lower.
//!
//! Except at a point the sweeps take as multimodal (alpha < `UNIMODAL_MIN_ALPHA` and
//! c < `UNIMODAL_MIN_C`; here alpha = 1e-4, c = 100): there three local optima lie
//! within 5e-4 relative of each other (J 42.9064, 42.9189, 42.9271) and which one the
//! single solve from the default guess reaches is decided by rounding (the same build
//! at speeds 1.25·(1 + e·1e-13), e = 0 … 11, reaches each of the three,
//! `docs/performance.md`). IPOPT's value there is itself the better of its solves from
//! the default guess and from adsm's solution. So at such a point the best of the
//! first `MULTIMODAL_STARTS` starts of its family (`adsm solve --starts 3`) must reach
//! IPOPT's J, and the single solve must converge to within `NEARBY_REL` of it.

use adsm::sweep::{UNIMODAL_MIN_ALPHA, UNIMODAL_MIN_C};
use adsm::{solve, solve_starts, Params, Settings};

/// The table, compiled in: the test reads nothing at run time.
const TABLE: &str = include_str!("data/ipopt_optima.csv");

/// The tolerance: adsm's J may exceed IPOPT's by this much, relative.
const REL_TOL: f64 = 1e-6;

/// Starts of the family solved at a multimodal point (the default guess, a homotopy,
/// the other method's solve of the default guess).
const MULTIMODAL_STARTS: usize = 3;

/// At a multimodal point the single solve's J may exceed IPOPT's by this much,
/// relative: it must reach one of the nearby optima.
const NEARBY_REL: f64 = 1e-3;

struct Row {
    case: String,
    speed: f64,
    step_length: f64,
    k: f64,
    c: f64,
    alpha: f64,
    j_ipopt: f64,
}

/// The table's rows: `#` lines are comments, the first other line is the header.
fn rows() -> Vec<Row> {
    let mut lines = TABLE
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'));
    let header: Vec<&str> = lines.next().expect("header line").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("column {name} missing"))
    };
    let (ic, is, il, ik, icc, ia, ij) = (
        col("case"),
        col("speed"),
        col("step_length"),
        col("k"),
        col("c"),
        col("alpha"),
        col("J_ipopt"),
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |i: usize| -> f64 {
                f[i].parse()
                    .unwrap_or_else(|e| panic!("{l}: field {i} ({:?}): {e}", f[i]))
            };
            Row {
                case: f[ic].to_string(),
                speed: num(is),
                step_length: num(il),
                k: num(ik),
                c: num(icc),
                alpha: num(ia),
                j_ipopt: num(ij),
            }
        })
        .collect()
}

#[test]
fn table_covers_fig4_and_the_weight_sweep_from_alpha_1e_4() {
    let rows = rows();
    assert_eq!(
        rows.iter().filter(|r| r.case.starts_with("fig4")).count(),
        3
    );
    // alpha = 1e-4, 2.5e-4, 5e-4, 7.5e-4, 1e-3, ..., 0.5, 1
    let weight = rows.iter().filter(|r| r.case.starts_with("alpha=")).count();
    assert_eq!(weight, 13);
    for r in &rows {
        assert!(r.j_ipopt.is_finite() && r.j_ipopt > 0.0, "{}", r.case);
    }
}

#[test]
fn adsm_reaches_ipopt_optima_or_lower() {
    let rows = rows();
    let mut failures = Vec::new();
    for r in &rows {
        let p = Params::builder()
            .speed(r.speed)
            .step_length(r.step_length)
            .k(r.k)
            .c(r.c)
            .alpha(r.alpha)
            .build()
            .unwrap();
        let settings = Settings::default();
        let sol = solve(&p, &settings, None).unwrap();
        let rel = (sol.j - r.j_ipopt) / r.j_ipopt.abs();
        println!(
            "{:<16} J adsm {:.12} IPOPT {:.12} rel {:+.2e} {} ({} iterations)",
            r.case, sol.j, r.j_ipopt, rel, sol.status, sol.info.iterations
        );
        let multimodal = r.alpha < UNIMODAL_MIN_ALPHA && r.c < UNIMODAL_MIN_C;
        let single_tol = if multimodal { NEARBY_REL } else { REL_TOL };
        if !sol.status.is_success() || rel > single_tol {
            failures.push(format!(
                "{}: {} J {} against IPOPT's {} (rel {:+.2e}, allowed {:.0e})",
                r.case, sol.status, sol.j, r.j_ipopt, rel, single_tol
            ));
        }
        if multimodal {
            let best = solve_starts(&p, &settings, None, MULTIMODAL_STARTS).unwrap();
            let rel = (best.j - r.j_ipopt) / r.j_ipopt.abs();
            println!(
                "{:<16} J adsm, best of {} starts {:.12} rel {:+.2e} {}",
                r.case, MULTIMODAL_STARTS, best.j, rel, best.status
            );
            if !best.status.is_success() || rel > REL_TOL {
                failures.push(format!(
                    "{}: best of {} starts {} J {} against IPOPT's {} (rel {:+.2e})",
                    r.case, MULTIMODAL_STARTS, best.status, best.j, r.j_ipopt, rel
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
