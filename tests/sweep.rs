//! Sweeps on a tiny mesh (fast): one row per point, warm vs cold, failed points,
//! thread-count independence, and the output files.

use adsm::reference::template;
use adsm::sweep::{
    no_progress, run_sweep, run_sweeps, with_threads, write_outputs, Guard, Retry, Start,
    SweepParam, SweepResult, SweepSpec, SUMMARY_HEADER, TIMINGS_HEADER,
};
use adsm::{AdsmError, Params, Settings, Solution, Status};
use std::sync::atomic::{AtomicUsize, Ordering};

fn tiny_base() -> Params {
    Params::builder()
        .speed(1.25)
        .step_length(0.62)
        .k(2e4)
        .c(100.0)
        .alpha(0.0)
        .mesh(3, 4)
        .build()
        .unwrap()
}

fn k_spec(warm: bool) -> SweepSpec {
    let mut s = SweepSpec::new(SweepParam::K, vec![1e4, 1.5e4, 2e4], tiny_base());
    s.warm = warm;
    s
}

fn same_numbers(a: &SweepResult, b: &SweepResult) {
    assert_eq!(a.rows.len(), b.rows.len());
    for (x, y) in a.rows.iter().zip(&b.rows) {
        assert_eq!(x.value, y.value);
        assert_eq!(x.status, y.status);
        assert_eq!(x.total_iterations, y.total_iterations);
        assert_eq!(x.summary.j, y.summary.j);
        assert_eq!(x.start, y.start);
        assert_eq!(x.solution.vgrf_101, y.solution.vgrf_101);
    }
}

#[test]
fn three_point_sweep_warm_and_cold() {
    assert_eq!(k_spec(true).guard, Guard::Always, "the default guard");
    for guard in [Guard::Always, Guard::Jumps] {
        three_point_sweep(guard);
    }
}

fn three_point_sweep(guard: Guard) {
    let settings = Settings::default();
    let reference = template(1.25);
    let count = AtomicUsize::new(0);
    let progress = |_: &adsm::sweep::PointEvent| {
        count.fetch_add(1, Ordering::Relaxed);
    };
    let mut spec = k_spec(true);
    spec.guard = guard;
    let warm = run_sweep(&spec, &settings, Some(&reference), &progress).unwrap();
    assert_eq!(count.load(Ordering::Relaxed), 3);
    let cold = run_sweep(&k_spec(false), &settings, Some(&reference), &no_progress).unwrap();
    assert_eq!(warm.rows.len(), 3);
    assert_eq!(cold.rows.len(), 3);
    for (w, c) in warm.rows.iter().zip(&cold.rows) {
        assert_eq!(w.value, c.value);
        assert_eq!(w.solution.params.k, w.value);
        assert_eq!(w.param, SweepParam::K);
        // same points converge either way
        assert_eq!(w.is_success(), c.is_success(), "k = {}", w.value);
        assert!(w.is_success(), "k = {}: {}", w.value, w.status);
        // continuation never ends above the cold solve
        assert!(
            w.summary.j <= c.summary.j * (1.0 + 1e-6),
            "k = {}: warm J {} vs cold J {}",
            w.value,
            w.summary.j,
            c.summary.j
        );
        assert_eq!(c.start, Start::Cold);
        assert_eq!(c.attempts.len(), 1);
        let r = w.r.expect("r against the template");
        assert!((-1.0..=1.0).contains(&r));
        assert!(w.rmse.unwrap() >= 0.0);
        assert_eq!(w.attempts.last().unwrap().time <= w.time, true);
        // a retry is recorded iff a cold attempt follows the warm one; with the
        // default guard at every warm point
        let cold_retry = w.attempts.iter().skip(1).any(|a| a.start == Start::Cold);
        assert_eq!(cold_retry, w.retry != Retry::None);
        if guard == Guard::Always && w.attempts[0].start == Start::Neighbour {
            assert!(cold_retry, "k = {}", w.value);
        }
        assert!(w.attempts.iter().any(|a| a.start == w.start));
    }
    assert_eq!(
        warm.rows[0].attempts[0].start,
        Start::Cold,
        "the first point has no previous neighbour"
    );
    assert_eq!(warm.rows[1].attempts[0].start, Start::Neighbour);
    assert_eq!(warm.failed(), 0);
    // the backward pass tries the next neighbour before a checked point
    for i in 0..2 {
        if warm.rows[i + 1].retry != Retry::None {
            assert!(
                warm.rows[i]
                    .attempts
                    .iter()
                    .any(|a| a.start == Start::NextNeighbour),
                "point {i}"
            );
        }
    }
}

#[test]
fn a_failed_point_is_a_row_with_its_status() {
    // One SQP iteration cannot converge: every point fails, the sweep goes on.
    let settings = Settings::builder().max_iter(1).build().unwrap();
    let res = run_sweep(&k_spec(true), &settings, None, &no_progress).unwrap();
    assert_eq!(res.rows.len(), 3);
    assert_eq!(res.failed(), 3);
    for row in &res.rows {
        assert_eq!(row.status, Status::MaxIterations);
        assert!(!row.is_success());
        assert!(row.r.is_none(), "no reference, no r");
        // no converged neighbour to start from
        assert_eq!(row.start, Start::Cold);
        assert_eq!(row.attempts.len(), 1);
    }
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let settings = Settings::default();
    let mut c = SweepSpec::new(SweepParam::C, vec![0.0, 1e3], tiny_base());
    c.segments = 2;
    let jobs = vec![(k_spec(true), Some(template(1.25))), (c, None)];
    let one = with_threads(Some(1), || run_sweeps(&jobs, &settings, &no_progress))
        .unwrap()
        .unwrap();
    let two = with_threads(Some(2), || run_sweeps(&jobs, &settings, &no_progress))
        .unwrap()
        .unwrap();
    assert_eq!(one.len(), 2);
    for (a, b) in one.iter().zip(&two) {
        same_numbers(a, b);
    }
    // two segments: each chain starts cold
    assert!(one[1].rows.iter().all(|r| r.start == Start::Cold));
    assert!(one[1].reference.is_none());
    assert!(matches!(
        with_threads(Some(0), || ()),
        Err(AdsmError::InvalidParameter { field, .. }) if field == "threads"
    ));
}

/// Single-start continuation sweeps run scheduled (a thread per chain, the solves
/// through a priority gate); with a `--cold` sweep among the jobs, every chain runs
/// on the rayon pool instead. The schedule must not change a row.
#[test]
fn the_schedule_does_not_change_the_rows() {
    let settings = Settings::default();
    let mut jumps = SweepSpec::new(SweepParam::C, vec![0.0, 1e3, 2e3], tiny_base());
    jumps.guard = Guard::Jumps;
    let warm = vec![(k_spec(true), None), (jumps, None)];
    let mut on_pool = warm.clone();
    on_pool.push((k_spec(false), None));
    for threads in [1, 2] {
        let scheduled = with_threads(Some(threads), || run_sweeps(&warm, &settings, &no_progress))
            .unwrap()
            .unwrap();
        let pooled = with_threads(Some(threads), || {
            run_sweeps(&on_pool, &settings, &no_progress)
        })
        .unwrap()
        .unwrap();
        for (a, b) in scheduled.iter().zip(&pooled) {
            same_numbers(a, b);
        }
        assert!(scheduled
            .iter()
            .flat_map(|r| &r.rows)
            .all(|r| r.is_success()));
    }
}

#[test]
fn invalid_specs_are_refused_before_solving() {
    let settings = Settings::default();
    let mut s = k_spec(true);
    s.values = vec![];
    assert!(run_sweep(&s, &settings, None, &no_progress).is_err());
    let mut s = k_spec(true);
    s.values = vec![1e4, -5.0];
    match run_sweep(&s, &settings, None, &no_progress) {
        Err(AdsmError::InvalidParameter { field, value, .. }) => {
            assert_eq!((field.as_str(), value), ("k", -5.0))
        }
        other => panic!("expected an invalid k, got {other:?}"),
    }
    let mut s = SweepSpec::new(SweepParam::Alpha, vec![0.5, 1.5], tiny_base());
    s.warm = false;
    assert!(run_sweep(&s, &settings, None, &no_progress).is_err());
}

#[test]
fn outputs_are_written_atomically_and_parse_back() {
    let settings = Settings::default();
    let res = run_sweep(
        &k_spec(true),
        &settings,
        Some(&template(1.25)),
        &no_progress,
    )
    .unwrap();
    // a directory not there yet, inside a scratch directory removed when dropped (also
    // when the test fails)
    let tmp = tempfile::Builder::new()
        .prefix("adsm-sweep-test-")
        .tempdir()
        .unwrap();
    let dir = tmp.path().join("out");
    let files = write_outputs(&dir, std::slice::from_ref(&res), &settings).unwrap();
    assert_eq!(files.len(), 5);
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "curves.csv",
            "optima.csv",
            "results.json",
            "summary.csv",
            "timings.csv"
        ],
        "no temp files left"
    );

    // summary.csv: header and one line per point, numbers round-trip
    let summary = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let lines: Vec<&str> = summary.lines().collect();
    assert_eq!(lines[0], SUMMARY_HEADER);
    assert_eq!(lines.len(), 4);
    let cols: Vec<&str> = SUMMARY_HEADER.split(',').collect();
    for (line, row) in lines[1..].iter().zip(&res.rows) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), cols.len(), "{line}");
        let get = |name: &str| f[cols.iter().position(|c| *c == name).unwrap()];
        assert_eq!(get("param"), "k");
        assert_eq!(get("value").parse::<f64>().unwrap(), row.value);
        assert_eq!(get("j").parse::<f64>().unwrap(), row.summary.j);
        assert_eq!(get("status"), row.status.to_string());
        assert_eq!(get("r").parse::<f64>().unwrap(), row.r.unwrap());
        assert_eq!(get("start"), row.start.to_string());
        assert_eq!(get("model"), "adsm");
    }

    // timings.csv: one wall time per row, apart from the reproducible summary
    let timings = std::fs::read_to_string(dir.join("timings.csv")).unwrap();
    let lines: Vec<&str> = timings.lines().collect();
    assert_eq!(lines[0], TIMINGS_HEADER);
    for (line, row) in lines[1..].iter().zip(&res.rows) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[1].parse::<f64>().unwrap(), row.value);
        assert_eq!(f[2].parse::<f64>().unwrap(), row.time);
    }
    assert!(!SUMMARY_HEADER.contains("time"));

    // curves.csv: long format, 101 points per row
    let curves = std::fs::read_to_string(dir.join("curves.csv")).unwrap();
    let lines: Vec<&str> = curves.lines().collect();
    assert_eq!(lines[0], "param,value,stance_pct,vgrf_bw");
    assert_eq!(lines.len(), 1 + 3 * 101);
    let f: Vec<&str> = lines[1 + 101 + 50].split(',').collect();
    assert_eq!(f[1].parse::<f64>().unwrap(), 1.5e4);
    assert_eq!(f[2], "50");
    assert_eq!(
        f[3].parse::<f64>().unwrap(),
        res.rows[1].solution.vgrf_101[50]
    );

    // results.json: version, settings, every row's solution
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(json["settings"]["max_iter"], settings.max_iter);
    let rows = json["sweeps"][0]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(json["sweeps"][0]["spec"]["param"], "k");
    for (v, row) in rows.iter().zip(&res.rows) {
        let sol: Solution = serde_json::from_value(v["solution"].clone()).unwrap();
        assert_eq!(sol.j, row.summary.j);
        assert_eq!(sol.vgrf_101, row.solution.vgrf_101);
    }
}

/// `Guard::Always`: every warm point is also solved cold and the row keeps the lower
/// J, so no point ends above its own cold solve; each such point is marked.
#[test]
fn guard_always_keeps_the_lower_of_warm_and_cold() {
    let settings = Settings::default();
    let mut spec = SweepSpec::new(
        SweepParam::K,
        vec![1e4, 1.5e4, 2e4, 2.5e4, 3e4],
        tiny_base(),
    );
    spec.guard = Guard::Always;
    let always = run_sweep(&spec, &settings, None, &no_progress).unwrap();
    spec.warm = false;
    let cold = run_sweep(&spec, &settings, None, &no_progress).unwrap();
    for (i, (w, c)) in always.rows.iter().zip(&cold.rows).enumerate() {
        assert!(w.is_success() && c.is_success(), "k = {}", w.value);
        // the cold attempt inside the guarded row is the cold sweep's solve
        let cold_attempt = w.attempts.iter().find(|a| a.start == Start::Cold).unwrap();
        assert_eq!(cold_attempt.j, c.summary.j, "k = {}", w.value);
        assert!(
            w.summary.j <= c.summary.j,
            "k = {}: kept J {} above cold J {}",
            w.value,
            w.summary.j,
            c.summary.j
        );
        if i > 0 {
            assert_ne!(w.retry, Retry::None, "k = {}", w.value);
            assert!(w.attempts.iter().any(|a| a.start == Start::Neighbour));
        }
    }
}

/// Without continuation every point is its own chain (so the points run in parallel):
/// each row is exactly the point's own cold solve, in order, on 1 or 2 threads and
/// whatever `segments` says.
#[test]
fn cold_points_are_independent_chains() {
    let settings = Settings::default();
    let mut spec = k_spec(false);
    assert_eq!(spec.chains(), vec![0..1, 1..2, 2..3]);
    spec.segments = 2;
    assert_eq!(spec.chains().len(), 3);
    let one = with_threads(Some(1), || run_sweep(&spec, &settings, None, &no_progress))
        .unwrap()
        .unwrap();
    let two = with_threads(Some(2), || run_sweep(&spec, &settings, None, &no_progress))
        .unwrap()
        .unwrap();
    same_numbers(&one, &two);
    for (i, row) in one.rows.iter().enumerate() {
        let p = spec.point_params(i).unwrap();
        let own = adsm::solve(&p, &settings, None).unwrap();
        assert_eq!(row.value, spec.values[i]);
        assert_eq!(row.start, Start::Cold);
        assert_eq!(row.summary.j, own.j, "k = {}", row.value);
        assert_eq!(row.solution.vgrf_101, own.vgrf_101);
    }
}

/// Files written before the summary was one struct (`tests/fixtures/*-before-summary*`:
/// `adsm sweep --param k --values 5e4 --n-ds 3 --n-ss 4 --starts 2` of that code, and
/// a grid row in that code's field order) read as they did, and are written again byte
/// for byte: `results.json` and `summary.csv` the same text, the rows' and optima's
/// summary fields at the top level in their old order.
#[test]
fn files_written_before_the_summary_struct_read_and_write_the_same() {
    use adsm::grid::GridRow;
    use adsm::sweep::{results_json, summary_csv};
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures");
    let text = std::fs::read_to_string(format!("{dir}/results-before-summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let sweeps: Vec<SweepResult> = serde_json::from_value(v["sweeps"].clone()).unwrap();
    let settings: Settings = serde_json::from_value(v["settings"].clone()).unwrap();
    let row = &sweeps[0].rows[0];
    assert_eq!(row.summary, row.solution.summary());
    assert_eq!(
        row.summary.j,
        v["sweeps"][0]["rows"][0]["j"].as_f64().unwrap()
    );
    assert_eq!(row.summary.n_peaks, 2);
    assert!(!row.optima.is_empty());
    assert_eq!(
        row.optima[0].summary.t_ds,
        v["sweeps"][0]["rows"][0]["optima"][0]["t_ds"]
    );
    // written again byte for byte, but for what files now record beside: the model
    // of every problem's parameters (`"model": {"name": "adsm"}` after the mesh; read
    // as the ADSM) and each solve's smallest violation (read as 0)
    let written = results_json(&sweeps, &settings);
    let written: String = written
        .split_inclusive('\n')
        .filter(|l| !l.trim_start().starts_with("\"smallest_violation\": "))
        .collect();
    let model = |indent: &str| {
        format!(",\n{indent}\"model\": {{\n{indent}  \"name\": \"adsm\"\n{indent}}}")
    };
    let mut stripped = written.clone();
    let mut n_models = 0;
    for depth in 1..40 {
        let m = model(&" ".repeat(2 * depth));
        n_models += stripped.matches(&m).count();
        stripped = stripped.replace(&m, "");
    }
    assert_eq!(
        stripped, text,
        "results.json byte for byte, but for the model"
    );
    assert!(n_models > 0 && n_models == written.matches("\"mesh\"").count());
    let csv = std::fs::read_to_string(format!("{dir}/summary-before-summary.csv")).unwrap();
    // summary.csv byte for byte, but for its last column, the model (read as the ADSM)
    let written = summary_csv(&sweeps);
    let (header, rows) = written.split_once('\n').unwrap();
    let header = header
        .strip_suffix(",model")
        .expect("model is the last column");
    let rows: String = rows
        .lines()
        .map(|l| format!("{}\n", l.strip_suffix(",adsm").expect("the model, adsm")))
        .collect();
    assert_eq!(
        format!("{header}\n{rows}"),
        csv,
        "summary.csv byte for byte"
    );

    let text = std::fs::read_to_string(format!("{dir}/grid-row-before-summary.json")).unwrap();
    let old: serde_json::Value = serde_json::from_str(&text).unwrap();
    let g: GridRow = serde_json::from_str(&text).unwrap();
    assert_eq!(g.summary, row.summary);
    assert_eq!(g.model, "adsm", "a row without a model reads as the ADSM's");
    let again = serde_json::to_string(&g).unwrap();
    let mut again_v = serde_json::from_str::<serde_json::Value>(&again).unwrap();
    again_v.as_object_mut().unwrap().remove("model");
    assert_eq!(again_v, old);
    // the fields in the old order (the fixture's, as serde derived it)
    let order: Vec<usize> = text
        .split("\": ")
        .filter_map(|k| k.rsplit('"').next())
        .filter(|k| old.get(*k).is_some())
        .map(|k| again.find(&format!("\"{k}\":")).unwrap())
        .collect();
    assert_eq!(order.len(), old.as_object().unwrap().len());
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{again}");
}
