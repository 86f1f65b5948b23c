//! Killing `adsm sweep --out DIR` mid-run leaves no truncated file, and `--resume`
//! continues without solving the finished points again.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const VALUES: &str = "1e4,1.5e4,2e4,2.5e4,3e4,3.5e4,4e4,4.5e4,5e4,5.5e4,6e4,6.5e4";

fn sweep(dir: &Path, resume: bool) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_adsm"));
    c.args([
        "sweep",
        "--param",
        "k",
        "--values",
        VALUES,
        "--n-ds",
        "6",
        "--n-ss",
        "10",
        "--threads",
        "1",
    ]);
    c.arg("--out").arg(dir);
    if resume {
        c.arg("--resume");
    }
    c
}

fn point_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("checkpoint"))
        .map(|it| it.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    v.retain(|p| {
        let n = p.file_name().unwrap().to_string_lossy().to_string();
        !n.starts_with('.') && n.ends_with(".json") && !n.ends_with(".chain.json")
    });
    v.sort();
    v
}

/// Every visible file parses completely (temporary files are hidden dot-files).
fn assert_no_truncated_file(dir: &Path) {
    for entry in walk(dir) {
        let name = entry.file_name().unwrap().to_string_lossy().to_string();
        if name.starts_with('.') {
            continue;
        }
        let text = std::fs::read_to_string(&entry).unwrap();
        if name.ends_with(".json") {
            serde_json::from_str::<serde_json::Value>(&text)
                .unwrap_or_else(|e| panic!("{} is truncated: {e}", entry.display()));
        } else if name.ends_with(".csv") {
            assert!(text.ends_with('\n'), "{} is truncated", entry.display());
        }
    }
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(it) = std::fs::read_dir(dir) {
        for e in it.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(walk(&p));
            } else {
                out.push(p);
            }
        }
    }
    out
}

#[test]
fn killed_sweep_resumes_without_recomputing() {
    // `--out` a directory not there yet, inside a scratch directory removed when
    // dropped (also when the test fails)
    let tmp = tempfile::Builder::new()
        .prefix("adsm-resume-")
        .tempdir()
        .unwrap();
    let dir = tmp.path().join("out");
    let mut child = sweep(&dir, false)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    // kill as soon as a few points are done (well before all twelve)
    while point_files(&dir).len() < 3 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no checkpoint appeared"
        );
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.kill();
    let _ = child.wait();
    let done = point_files(&dir);
    assert!(!done.is_empty());
    assert!(!dir.join("results.json").exists() || done.len() == 12);
    assert_no_truncated_file(&dir);
    // what the killed run finished, per point: its recorded attempts
    let before: Vec<(f64, serde_json::Value)> = done
        .iter()
        .map(|p| {
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
            (
                v["item"]["value"].as_f64().unwrap(),
                v["item"]["attempts"].clone(),
            )
        })
        .collect();
    let out = sweep(&dir, true).output().unwrap();
    assert!(
        out.status.code() == Some(0) || out.status.code() == Some(3),
        "{out:?}"
    );
    assert_no_truncated_file(&dir);
    let res: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let rows = res["sweeps"][0]["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 12);
    for (value, attempts) in before {
        let row = rows
            .iter()
            .find(|r| r["value"].as_f64() == Some(value))
            .unwrap();
        // a resumed point keeps its forward-pass attempts exactly (a backward-pass
        // attempt may follow them); nothing was solved again for it
        let now = row["attempts"].as_array().unwrap();
        let then = attempts.as_array().unwrap();
        assert!(now.len() >= then.len());
        assert_eq!(
            &now[..then.len()],
            &then[..],
            "point {value} was recomputed"
        );
    }
}
