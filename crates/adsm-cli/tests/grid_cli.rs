//! `adsm grid` and `adsm merge` end to end (tiny mesh): bad input, shards and their
//! merge, a missing and a duplicated shard, a killed shard resumed.

use arrow_array::{Array, Float64Array, Int64Array, RecordBatch};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};
use tempfile::TempDir;

/// A 2 × 2 × 3 grid: four chains of three points.
const GRID: &[&str] = &[
    "grid",
    "--k",
    "4e4,5e4",
    "--c",
    "1.5e4:2.5e4:2",
    "--alpha",
    "1e-4,2.2e-4,5e-4",
    "--n-ds",
    "3",
    "--n-ss",
    "4",
    "--max-iter",
    "60",
];

fn adsm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_adsm"))
        .args(args)
        .output()
        .expect("run adsm")
}

fn grid(out: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<&str> = GRID.to_vec();
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    args.extend_from_slice(extra);
    adsm(&args)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A directory for one test's `--out`, not there yet, inside a scratch directory under
/// the system temp directory that is removed when dropped (also when the test fails).
fn scratch(name: &str) -> (TempDir, PathBuf) {
    let tmp = tempfile::Builder::new()
        .prefix(&format!("adsm-grid-test-{name}-"))
        .tempdir()
        .unwrap();
    let d = tmp.path().join("out");
    (tmp, d)
}

fn ok(o: &Output) {
    assert!(
        matches!(o.status.code(), Some(0) | Some(3)),
        "exit {:?}: {}{}",
        o.status.code(),
        text(&o.stdout),
        text(&o.stderr)
    );
}

fn read(path: &Path) -> Vec<RecordBatch> {
    let f = std::fs::File::open(path).unwrap();
    ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap()
}

/// (point, J, T_DS, vgrf_101[50]) of every row.
fn rows(path: &Path) -> Vec<(i64, f64, f64, f64)> {
    let mut v = Vec::new();
    for b in read(path) {
        let col = |n: &str| b.column_by_name(n).unwrap().clone();
        let p = col("point");
        let p = p.as_any().downcast_ref::<Int64Array>().unwrap();
        let j = col("J");
        let j = j.as_any().downcast_ref::<Float64Array>().unwrap();
        let t = col("T_DS");
        let t = t.as_any().downcast_ref::<Float64Array>().unwrap();
        let curves = col("vgrf_101");
        let curves = curves
            .as_any()
            .downcast_ref::<arrow_array::ListArray>()
            .unwrap();
        for i in 0..b.num_rows() {
            let c = curves.value(i);
            let c = c.as_any().downcast_ref::<Float64Array>().unwrap();
            assert_eq!(c.len(), 101);
            v.push((p.value(i), j.value(i), t.value(i), c.value(50)));
        }
    }
    v
}

fn parts(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("parts"))
        .map(|it| it.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    v.retain(|p| p.extension().is_some_and(|e| e == "parquet"));
    v.sort();
    v
}

#[test]
fn bad_input_exits_2_naming_the_value() {
    let (_tmp, d) = scratch("bad");
    let dir = d.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--k", ""], "--k"),
        (&["--k", "1:2"], "--k"),
        (&["--k", "1e4,x"], "--k"),
        (&["--k", "-1"], "k = -1"),
        (&["--alpha", "1.5"], "alpha = 1.5"),
        (&["--c", "1:2:0"], "--c"),
        (&["--speed", "1.1"], "step length"),
        (&["--shard", "0/3"], "0/3"),
        (&["--shard", "4/3"], "4/3"),
        (&["--shard", "1/5"], "1/5"),
        (&["--shard", "two"], "--shard"),
        (&["--starts", "2"], "--starts 2"),
        (&["--n-ds", "1"], "n_ds"),
    ];
    for (extra, needle) in cases {
        let mut args: Vec<&str> = GRID.to_vec();
        // later flags override the grid's
        args.extend_from_slice(&["--out", dir]);
        let mut a: Vec<&str> = Vec::new();
        let mut i = 0;
        while i < args.len() {
            if args[i] == extra[0] {
                i += 2;
                continue;
            }
            a.push(args[i]);
            i += 1;
        }
        a.extend_from_slice(extra);
        let o = adsm(&a);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(needle), "{extra:?}: no {needle} in {err}");
    }
    assert!(parts(&d).is_empty());
}

#[test]
fn shards_merge_to_the_single_run_and_incomplete_sets_are_refused() {
    let (_whole_tmp, whole) = scratch("whole");
    ok(&grid(&whole, &[]));
    let m = adsm(&["merge", whole.to_str().unwrap()]);
    assert_eq!(m.status.code(), Some(0), "{}", text(&m.stderr));
    let reference = rows(&whole.join("grid.parquet"));
    assert_eq!(
        reference.iter().map(|r| r.0).collect::<Vec<_>>(),
        (0..12).collect::<Vec<_>>()
    );

    let (_sharded_tmp, sharded) = scratch("sharded");
    for s in ["1/3", "2/3", "3/3"] {
        ok(&grid(&sharded, &["--shard", s, "--threads", "1"]));
    }
    assert_eq!(parts(&sharded).len(), 4);
    let m = adsm(&["merge", sharded.to_str().unwrap()]);
    assert_eq!(m.status.code(), Some(0), "{}", text(&m.stderr));
    let merged = rows(&sharded.join("grid.parquet"));
    assert_eq!(merged.len(), 12);
    for (a, b) in merged.iter().zip(&reference) {
        // bit-identical, whatever the shard and the thread count
        assert_eq!(
            (a.0, a.1.to_bits(), a.2.to_bits(), a.3.to_bits()),
            (b.0, b.1.to_bits(), b.2.to_bits(), b.3.to_bits())
        );
    }

    // a missing shard: 2/3 holds chain 1 only
    let (_missing_tmp, missing) = scratch("missing");
    for s in ["1/3", "3/3"] {
        ok(&grid(&missing, &["--shard", s]));
    }
    let m = adsm(&["merge", missing.to_str().unwrap()]);
    let err = text(&m.stderr);
    assert_eq!(m.status.code(), Some(2), "{err}");
    assert!(
        err.contains("shard 2/3 is missing") && err.contains("chain(s) 1 "),
        "{err}"
    );
    assert!(!missing.join("grid.parquet").exists());

    // a duplicated shard: shard 2/3's file once more (e.g. copied from another run)
    let p = parts(&sharded)
        .into_iter()
        .find(|p| p.to_string_lossy().contains("shard-2-of-3"))
        .unwrap();
    std::fs::copy(&p, sharded.join("parts").join("copy-of-shard-2.parquet")).unwrap();
    let m = adsm(&["merge", sharded.to_str().unwrap()]);
    let err = text(&m.stderr);
    assert_eq!(m.status.code(), Some(2), "{err}");
    assert!(
        err.contains("shard 2/3 is duplicated") && err.contains("copy-of-shard-2"),
        "{err}"
    );

    // another grid in the same directory is refused, naming what differs
    let o = grid(&whole, &["--tol", "1e-7"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("settings.tol"), "{err}");
}

#[test]
fn killed_shard_resumes_from_its_finished_chains() {
    let (_tmp, dir) = scratch("killed");
    let mut args: Vec<&str> = GRID.to_vec();
    args.extend_from_slice(&["--out", dir.to_str().unwrap(), "--threads", "1"]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_adsm"))
        .args(&args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while parts(&dir).is_empty() {
        assert!(t0.elapsed() < Duration::from_secs(120), "no chain finished");
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.kill();
    let _ = child.wait();
    let finished = parts(&dir);
    assert!(!finished.is_empty());
    // what the killed run left is whole: every file reads
    for p in &finished {
        assert_eq!(rows(p).len(), 3);
    }
    let before: Vec<_> = finished
        .iter()
        .map(|p| std::fs::metadata(p).unwrap().modified().unwrap())
        .collect();
    let o = grid(&dir, &["--resume"]);
    ok(&o);
    let out = text(&o.stdout);
    assert!(
        out.contains(&format!("{} from finished chains", finished.len() * 3)),
        "{out}"
    );
    for (p, t) in finished.iter().zip(before) {
        assert_eq!(
            std::fs::metadata(p).unwrap().modified().unwrap(),
            t,
            "{p:?} rewritten"
        );
    }
    assert_eq!(
        adsm(&["merge", dir.to_str().unwrap()]).status.code(),
        Some(0)
    );
    let resumed = rows(&dir.join("grid.parquet"));
    let (_fresh_tmp, fresh) = scratch("fresh");
    ok(&grid(&fresh, &[]));
    assert_eq!(
        adsm(&["merge", fresh.to_str().unwrap()]).status.code(),
        Some(0)
    );
    let fresh_rows = rows(&fresh.join("grid.parquet"));
    assert_eq!(resumed.len(), 12);
    for (a, b) in resumed.iter().zip(&fresh_rows) {
        assert_eq!((a.0, a.1.to_bits()), (b.0, b.1.to_bits()));
    }
}

/// `--model`: a grid over the model's own parameters (the minimal biped without --k and
/// --c, the SLIP without --c), its model in every row; axes the model does not read
/// refused by name, axes it reads required.
#[test]
fn a_grid_of_another_model_is_over_its_own_parameters() {
    let (_tmp, d) = scratch("models");
    let run = |args: &[&str]| {
        let mut a = vec!["grid", "--n-ds", "3", "--n-ss", "4", "--max-iter", "60"];
        a.extend_from_slice(args);
        a.extend_from_slice(&["--out", d.to_str().unwrap()]);
        let o = adsm(&a);
        let _ = std::fs::remove_dir_all(&d);
        o
    };
    let refused: &[(&[&str], &str)] = &[
        (
            &["--model", "minimal-biped", "--k", "5e4", "--alpha", "0"],
            "--k has no meaning for the minimal-biped model",
        ),
        (
            &["--model", "slip", "--k", "2e4", "--c", "10", "--alpha", "0"],
            "--c has no meaning for the slip model",
        ),
        (
            &["--model", "slip", "--alpha", "0"],
            "--k is required for the slip model",
        ),
        (
            &["--c", "2e4", "--alpha", "0"],
            "--k is required for the adsm model",
        ),
    ];
    for (args, needle) in refused {
        let o = run(args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: no {needle} in {err}");
    }
    let mut a = vec!["grid", "--model", "minimal-biped", "--alpha", "2.2e-4,1e-3"];
    a.extend_from_slice(&["--n-ds", "3", "--n-ss", "4", "--max-iter", "60"]);
    a.extend_from_slice(&["--out", d.to_str().unwrap()]);
    let o = adsm(&a);
    ok(&o);
    let files = parts(&d);
    assert_eq!(files.len(), 1, "one chain along alpha");
    let batches = read(&files[0]);
    let b = &batches[0];
    let model = b.column_by_name("model").unwrap();
    let model = model
        .as_any()
        .downcast_ref::<arrow_array::StringArray>()
        .unwrap();
    assert_eq!(model.len(), 2);
    assert!((0..2).all(|i| model.value(i) == "minimal-biped"));
    let c = b.column_by_name("c").unwrap();
    let c = c.as_any().downcast_ref::<Float64Array>().unwrap();
    assert_eq!(c.value(0), 0.0, "the minimal biped's rows hold c = 0");
    let manifest = std::fs::read_to_string(d.join("grid.json")).unwrap();
    assert!(manifest.contains("\"minimal-biped\""));
}
