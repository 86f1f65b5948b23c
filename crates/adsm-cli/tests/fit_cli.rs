//! `adsm fit` end to end: bad input exits 2 naming it; a small fit writes fit.json
//! and history.csv.

use std::process::{Command, Output};

fn adsm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_adsm"))
        .args(args)
        .output()
        .expect("run adsm")
}

fn refused(args: &[&str], needle: &str) {
    let o = adsm(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: `{needle}` not in {err}");
}

#[test]
fn bad_fit_input_exits_2_naming_it() {
    let base = ["fit", "--reference", "wbds:1.25", "--speed", "1.25"];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        base.iter().chain(extra).copied().collect()
    };
    refused(&with(&["--fit", "k,stiffness"]), "`stiffness`");
    refused(&with(&["--bounds", "k=2e5:1e3"]), "upper bound of k");
    refused(&with(&["--bounds", "c=5:5"]), "upper bound of c");
    refused(&with(&["--bounds", "beta=0:1"]), "`beta`");
    refused(&with(&["--fit-starts", "0"]), "fit_starts");
    // the outer starts were --starts before --fit-starts: refused by name, any value
    refused(&with(&["--starts", "3"]), "--fit-starts 3");
    refused(&with(&["--starts", "1"]), "--fit-starts");
    refused(&with(&["--method", "newton"]), "interior-point");
    // removed when dropped, also when the test fails
    let tmp = tempfile::Builder::new()
        .prefix("adsm-fit-cli-")
        .tempdir()
        .unwrap();
    let dir = tmp.path();
    let short = dir.join("short.csv");
    std::fs::write(&short, "stance_pct,mean_bw\n0,0\n50,1\n100,0\n").unwrap();
    let flat = dir.join("flat.csv");
    let rows: String = (0..=20).map(|i| format!("{},1.0\n", i * 5)).collect();
    std::fs::write(&flat, format!("stance_pct,mean_bw\n{rows}")).unwrap();
    refused(
        &[
            "fit",
            "--reference",
            short.to_str().unwrap(),
            "--speed",
            "1.25",
        ],
        "at least 10",
    );
    refused(
        &[
            "fit",
            "--reference",
            flat.to_str().unwrap(),
            "--speed",
            "1.25",
        ],
        "constant",
    );
    refused(
        &["fit", "--reference", "wbds:1.3", "--speed", "1.25"],
        "wbds:1.3",
    );
}

#[test]
fn a_one_parameter_fit_writes_its_files() {
    // `--out` a directory not there yet, inside a scratch directory removed when
    // dropped (also when the test fails)
    let tmp = tempfile::Builder::new()
        .prefix("adsm-fit-cli-out-")
        .tempdir()
        .unwrap();
    let dir = tmp.path().join("out");
    let o = adsm(&[
        "fit",
        "--reference",
        "wbds:1.25",
        "--speed",
        "1.25",
        "--fit",
        "k",
        "--alpha",
        "5e-4",
        "--c",
        "300",
        "--n-ds",
        "10",
        "--n-ss",
        "20",
        "--fit-starts",
        "1",
        "--iters-per-start",
        "15",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        out.contains("stance time") && out.contains("0.5950 s reference"),
        "{out}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fit.json")).unwrap()).unwrap();
    assert_eq!(json["params"]["c"], 300.0);
    assert!(json["r"].as_f64().unwrap() > 0.9);
    let csv = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        json["evaluations"].as_u64().unwrap() as usize + 1
    );
    assert!(csv.starts_with("index,start,kind,k,c,alpha,cost,r,rmse"));
    // adsm plot --fit DIR: the fitted curve over the fit's reference
    let fig = dir.join("fit");
    let o = adsm(&[
        "plot",
        "--fit",
        dir.to_str().unwrap(),
        "--out",
        fig.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let svg = std::fs::read_to_string(dir.join("fit.svg")).unwrap();
    assert!(
        svg.contains("wbds:1.25") || svg.contains("WBDS"),
        "reference not in the figure"
    );
    assert!(std::fs::metadata(dir.join("fit.png")).unwrap().len() > 1000);
    // a directory without fit.json: exit 2 naming the file
    let o = adsm(&[
        "plot",
        "--fit",
        "/nonexistent-fit-dir",
        "--out",
        fig.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("fit.json"));
}
