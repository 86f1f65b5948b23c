//! `adsm sweep` refuses bad input with exit code 2 and a message naming it, before
//! any solve.

use std::process::Command;

fn sweep(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_adsm"))
        .arg("sweep")
        .args(args)
        .args(["--n-ds", "3", "--n-ss", "4"])
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

#[test]
fn bad_sweep_input_exits_2_naming_it() {
    let cases: &[(&[&str], &str)] = &[
        (&["--param", "x"], "x"),
        (&["--param", "k", "--values", "1e4,abc"], "abc"),
        (&["--param", "k", "--values", "-5"], "k"),
        (&["--param", "c", "--values", "-1"], "c"),
        (&["--param", "alpha", "--values", "2"], "alpha"),
        (&["--param", "k", "--range", "1e4:2e4"], "range"),
        (&["--param", "k", "--range", "0:1e4:3", "--log"], "log"),
        (&["--param", "k", "--segments", "0"], "segments"),
        (&["--param", "k", "--threads", "0"], "threads"),
        (&["--param", "k", "--starts", "0"], "starts"),
        (&["--param", "k", "--starts", "257"], "[1, 256]"),
        (&["--param", "k", "--resume"], "out"),
        (&["--param", "k", "--guard", "sometimes"], "guard"),
        (
            &["--param", "k", "--reference", "/nonexistent/ref.csv"],
            "ref.csv",
        ),
        (
            &["--param", "k", "--reference", "wbds:2"],
            "1.0, 1.25 and 1.5",
        ),
        (&["--param", "k", "--reference", "wbds:"], "wbds:"),
    ];
    for (args, needle) in cases {
        let (code, err) = sweep(args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(
            err.to_lowercase().contains(&needle.to_lowercase()),
            "{args:?}: stderr does not name {needle}: {err}"
        );
    }
}

/// Run `adsm sweep` on the tiny mesh with `head` then `args`; assert it succeeds and
/// that its stdout contains each `(args, says)` pair's text.
fn sweep_announces(head: &[&str], cases: &[(&[&str], &str)]) {
    for (args, says) in cases {
        let out = Command::new(env!("CARGO_BIN_EXE_adsm"))
            .arg("sweep")
            .args(head)
            .args(*args)
            .args(["--n-ds", "3", "--n-ss", "4"])
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(0), "{stdout}");
        assert!(stdout.contains(says), "{args:?}: {stdout}");
    }
}

#[test]
fn guard_policy_is_announced() {
    // the default (always) and --guard jumps each name their policy in the header
    sweep_announces(
        &["--param", "k", "--values", "1e4,1.5e4"],
        &[
            (&[], "every point also cold"),
            (&["--guard", "always"], "every point also cold"),
            (&["--guard", "jumps"], "--guard jumps"),
        ],
    );
}

#[test]
fn the_bundled_curves_are_the_default_and_a_named_reference() {
    // default at 1.25 m/s: the bundled measured curve; --reference wbds:1.0 names another;
    // at a speed without bundled data: the template, said so in the header
    sweep_announces(
        &["--param", "k", "--values", "1e4", "--cold"],
        &[
            (&[], "wbds:1.25"),
            (&["--reference", "wbds:1.0"], "wbds:1.0"),
            (&["--speed", "1.1", "--step-length", "0.6"], "TEMPLATE"),
        ],
    );
}
