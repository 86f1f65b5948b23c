//! Golden per-iteration traces of both methods: the bits of every accepted iteration
//! (f̃, feasibility, stationarity, the SQP's penalty ν or the interior point's μ, step
//! length, subproblem iterations) and of the final J, T_DS and iteration count, for
//! the three Fig. 4 best fits and three alpha = 0 stiffness points (c = 100, 1.25 m/s,
//! k = 1e4, 5e4, 1e5), each cold from the default guess and warm (k × 1.01 from the
//! cold solution, with the tangent predictor off: the warm-started solver itself, as
//! every warm start that the predictor gives up falls back to). The SQP's files are
//! `tests/golden/<case>.json`, the interior point's (the default method)
//! `tests/golden/ipm_<case>.json`.
//!
//! Code that moves or restructures the solver must reproduce these bit for bit. A
//! deliberate numerical change re-records them with
//! `ADSM_BLESS=1 cargo test --release --test golden` (then commit `tests/golden/`).
//! The time limit is set far beyond the runs so wall time never enters a trace.

use adsm::sweep::FIG4_CASES;
use adsm::{solve, Method, Params, Settings, Solution};
use serde_json::{json, Value};
use std::path::PathBuf;

fn hex(v: f64) -> String {
    format!("{:016x}", v.to_bits())
}

/// The recorded trace of one solve, as JSON with every float as its bits in hex.
fn record(sol: &Solution) -> Value {
    let iterations: Vec<Value> = sol
        .info
        .trace
        .iter()
        .map(|t| {
            json!([
                hex(t.f),
                hex(t.feasibility),
                hex(t.stationarity),
                hex(t.penalty),
                hex(t.step),
                t.qp_iterations
            ])
        })
        .collect();
    json!({
        "status": sol.status.to_string(),
        "iterations": sol.info.iterations,
        "qp_iterations": sol.info.qp_iterations,
        "rescales": sol.info.rescales,
        "j": hex(sol.j),
        "t_ds": hex(sol.t_ds),
        "trace": iterations,
    })
}

/// Cold and warm (k × 1.01) traces of `p` by `method`.
fn cold_and_warm(p: &Params, method: Method) -> Value {
    let st = Settings::builder()
        .max_time(1e6)
        .method(method)
        .build()
        .unwrap();
    let cold = solve(p, &st, None).unwrap();
    let mut p2 = p.clone();
    p2.k *= 1.01;
    // the warm start itself, without the tangent predictor (tests/predictor.rs)
    let plain = Settings {
        predictor: false,
        ..st.clone()
    };
    let warm = solve(&p2, &plain, Some(&cold)).unwrap();
    json!({ "cold": record(&cold), "warm": record(&warm) })
}

fn check(name: &str, got: Value) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}.json"));
    let text = serde_json::to_string_pretty(&got).unwrap() + "\n";
    if std::env::var_os("ADSM_BLESS").is_some() {
        std::fs::write(&path, text).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (record with ADSM_BLESS=1)", path.display()));
    let want: Value = serde_json::from_str(&want).unwrap();
    for run in ["cold", "warm"] {
        let (g, w) = (&got[run], &want[run]);
        for key in [
            "status",
            "iterations",
            "qp_iterations",
            "rescales",
            "j",
            "t_ds",
        ] {
            assert_eq!(g[key], w[key], "{name} {run}: {key}");
        }
        let (gt, wt) = (
            g["trace"].as_array().unwrap(),
            w["trace"].as_array().unwrap(),
        );
        for (i, (a, b)) in gt.iter().zip(wt).enumerate() {
            assert_eq!(
                a, b,
                "{name} {run}: iteration {i} [f, feas, stat, nu, t, qp_it]"
            );
        }
        assert_eq!(gt.len(), wt.len(), "{name} {run}: trace length");
    }
}

#[test]
fn fig4_best_fits_reproduce_their_traces() {
    for &(v, k, c, alpha, _) in &FIG4_CASES {
        let p = Params::builder()
            .speed(v)
            .k(k)
            .c(c)
            .alpha(alpha)
            .build()
            .unwrap();
        check(&format!("fig4_v{v:.2}"), cold_and_warm(&p, Method::Sqp));
        check(
            &format!("ipm_fig4_v{v:.2}"),
            cold_and_warm(&p, Method::InteriorPoint),
        );
    }
}

#[test]
fn alpha0_stiffness_points_reproduce_their_traces() {
    for k in [1e4, 5e4, 1e5] {
        let p = Params::builder()
            .speed(1.25)
            .k(k)
            .c(100.0)
            .alpha(0.0)
            .build()
            .unwrap();
        check(&format!("alpha0_k{k:.0e}"), cold_and_warm(&p, Method::Sqp));
        check(
            &format!("ipm_alpha0_k{k:.0e}"),
            cold_and_warm(&p, Method::InteriorPoint),
        );
    }
}
