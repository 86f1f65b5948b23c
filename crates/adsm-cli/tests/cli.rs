//! End-to-end tests of the `adsm` binary: exit codes, error messages, `--out`.

use std::process::{Command, Output};
use tempfile::TempDir;

fn adsm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_adsm"))
        .args(args)
        .output()
        .expect("run adsm")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A fresh scratch directory for one test, under the system temp directory; removed
/// when dropped, also when the test fails.
fn scratch(name: &str) -> TempDir {
    tempfile::Builder::new()
        .prefix(&format!("adsm-cli-test-{name}-"))
        .tempdir()
        .unwrap()
}

#[test]
fn every_invalid_parameter_exits_2_naming_the_field() {
    // (arguments, field the message must name)
    let cases: &[(&[&str], &str)] = &[
        (&["--k", "0"], "k"),
        (&["--k", "-1"], "k"),
        (&["--c", "-1"], "c"),
        (&["--alpha", "1.5"], "alpha"),
        (&["--alpha", "nan"], "alpha"),
        (&["--speed", "0"], "speed"),
        (&["--speed", "1.1"], "step length"),
        (&["--step-length", "3.0"], "step_length"),
        (&["--n-ds", "1"], "n_ds"),
        (&["--n-ss", "1"], "n_ss"),
    ];
    for (extra, field) in cases {
        let mut args = vec!["solve"];
        args.extend_from_slice(extra);
        let out = adsm(&args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: stderr {err}");
        assert!(
            err.contains(field),
            "{extra:?}: stderr does not name {field}: {err}"
        );
        assert!(out.stdout.is_empty(), "{extra:?}: no summary expected");
    }
}

#[test]
fn message_names_value_and_range() {
    let out = adsm(&["solve", "--alpha", "1.5"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        err.contains("alpha") && err.contains("1.5") && err.contains("[0, 1]"),
        "{err}"
    );
}

#[test]
fn invalid_settings_exit_2() {
    let out = adsm(&["solve", "--max-iter", "0"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("max_iter"));
    let out = adsm(&["solve", "--tol", "-1"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("tol"));
    for bad in ["0", "257"] {
        let out = adsm(&["solve", "--starts", bad]);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains("starts") && err.contains(bad) && err.contains("[1, 256]"),
            "{err}"
        );
    }
}

#[test]
fn bad_init_file_exits_2() {
    let tmp = scratch("bad-init");
    let d = tmp.path();
    let f = d.join("init.json");
    std::fs::write(&f, "this is not JSON").unwrap();
    let out = adsm(&["solve", "--init", f.to_str().unwrap()]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr {err}");
    assert!(err.contains("initial guess"), "{err}");

    let missing = d.join("missing.json");
    let out = adsm(&["solve", "--init", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
}

#[test]
fn usage_error_exits_2() {
    let out = adsm(&["solve", "--no-such-flag"]);
    assert_eq!(out.status.code(), Some(2));
    let out = adsm(&["solve", "--format", "xml"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn tiny_solve_writes_json_and_csv() {
    let tmp = scratch("tiny");
    let d = tmp.path();
    let json = d.join("sub/solution.json");
    let tiny = ["solve", "--n-ds", "3", "--n-ss", "4", "--max-iter", "3"];
    let mut args = tiny.to_vec();
    args.extend(["--out", json.to_str().unwrap()]);
    let out = adsm(&args);
    let stdout = text(&out.stdout);
    let code = out.status.code();
    assert!(
        code == Some(0) || code == Some(3),
        "exit {code:?}\nstdout {stdout}\nstderr {}",
        text(&out.stderr)
    );
    let status_line = stdout
        .lines()
        .find(|l| l.starts_with("status"))
        .unwrap_or_else(|| panic!("no status line in {stdout}"));
    let success = ["Converged", "Acceptable"]
        .iter()
        .any(|s| status_line.split_whitespace().nth(1) == Some(s));
    assert_eq!(code == Some(0), success, "exit {code:?} vs {status_line}");
    for key in [
        "iterations",
        "J_w",
        "J_f",
        "T_DS",
        "T_stance",
        "peak vGRF",
        "violation",
    ] {
        assert!(stdout.contains(key), "summary lacks {key}: {stdout}");
    }

    let body = std::fs::read_to_string(&json).expect("--out written");
    let v: serde_json::Value = serde_json::from_str(&body).expect("valid JSON");
    assert!(v.get("status").is_some(), "no status in the JSON");
    let leftovers: Vec<_> = std::fs::read_dir(json.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n != "solution.json")
        .collect();
    assert!(leftovers.is_empty(), "temp files left: {leftovers:?}");

    // csv output has the curve header.
    let csv = d.join("curves.csv");
    let mut args = tiny.to_vec();
    args.extend(["--out", csv.to_str().unwrap(), "--format", "csv"]);
    let out = adsm(&args);
    let code = out.status.code();
    assert!(code == Some(0) || code == Some(3), "{}", text(&out.stderr));
    let body = std::fs::read_to_string(&csv).expect("csv written");
    assert!(
        body.starts_with("stance_pct,time_s,vgrf_bw,hgrf_bw\n"),
        "{body}"
    );
}

/// A solution written with `--out` must be accepted back by `--init`.
/// Ignored: adsm-core serializes the NaN entries of `actuator_length` and
/// `spring_deflection` (leg 2 after lift-off) as JSON `null`, which
/// `Solution::from_json` then rejects ("invalid type: null, expected f64").
/// Un-ignore once adsm-core's solution JSON round-trips.
#[test]
fn written_solution_is_a_valid_warm_start() {
    let tmp = scratch("roundtrip");
    let d = tmp.path();
    let json = d.join("solution.json");
    let tiny = ["solve", "--n-ds", "3", "--n-ss", "4", "--max-iter", "3"];
    let mut args = tiny.to_vec();
    args.extend(["--out", json.to_str().unwrap()]);
    let code = adsm(&args).status.code();
    assert!(code == Some(0) || code == Some(3));
    let mut args = tiny.to_vec();
    args.extend(["--init", json.to_str().unwrap()]);
    let out = adsm(&args);
    let code = out.status.code();
    assert!(code == Some(0) || code == Some(3), "{}", text(&out.stderr));
}

#[test]
fn the_interior_point_method_solves_and_says_so() {
    let out = adsm(&["solve", "--method", "interior-point"]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", text(&out.stderr));
    assert!(stdout.contains("Converged"), "{stdout}");
    assert!(
        stdout.contains("solved by    interior point on the NLP"),
        "{stdout}"
    );
    let sqp = text(&adsm(&["solve", "--method", "sqp"]).stdout);
    assert!(sqp.contains("solved by    SQP"), "{sqp}");
    let default = text(&adsm(&["solve"]).stdout);
    assert!(
        default.contains("solved by    interior point on the NLP"),
        "the default: {default}"
    );
    let bad = adsm(&["solve", "--method", "newton"]);
    assert_eq!(bad.status.code(), Some(2));
    let err = text(&bad.stderr);
    assert!(
        err.contains("newton") && err.contains("interior-point"),
        "{err}"
    );
}

/// `adsm solve ... | head -3`: a reader that closes early ends the output quietly, no
/// panic; the command still finishes its work (`--out` written) with its usual status.
#[test]
fn a_closed_stdout_ends_quietly() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    let tmp = scratch("closed-stdout");
    let dir = tmp.path();
    let file = dir.join("sol.json");
    let run = |lines: usize| {
        let mut child = Command::new(env!("CARGO_BIN_EXE_adsm"))
            .args(["solve", "--n-ds", "5", "--n-ss", "10", "--starts", "2"])
            .args(["--out", file.to_str().unwrap()])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run adsm");
        // read `lines` lines (0: none; the reader is gone before the first write)
        let mut reader = BufReader::new(child.stdout.take().unwrap());
        for _ in 0..lines {
            let mut l = String::new();
            reader.read_line(&mut l).unwrap();
            assert!(!l.is_empty());
        }
        drop(reader);
        child.wait_with_output().unwrap()
    };
    for lines in [0, 3] {
        let _ = std::fs::remove_file(&file);
        let out = run(lines);
        let err = text(&out.stderr);
        assert!(!err.contains("panicked"), "{lines} lines read: {err}");
        assert!(
            err.is_empty(),
            "{lines} lines read: nothing on stderr: {err}"
        );
        assert_eq!(out.status.code(), Some(0), "{lines} lines read: {err}");
        assert!(file.exists(), "{lines} lines read: --out is written");
    }
}
