//! Reference vGRF files, Pearson r and RMSE, checked against computations written
//! here independently of `adsm::reference`. The measured curves are the bundled
//! WBDS files in the repository's `data/wbds/`.

use adsm::datasets;
use adsm::reference::{load_reference, parse_reference, pearson, pearson_r, rmse, template};
use adsm::sweep::{no_progress, run_sweep, SweepSpec};
use adsm::{AdsmError, Mesh, Settings};
use std::path::PathBuf;

fn reference_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/wbds")
}

fn reference_file(speed: &str) -> PathBuf {
    reference_dir().join(format!("vgrf_{speed}.csv"))
}

/// A plain reading of a reference file: (stance_pct, mean_bw) by column name.
fn naive_read(path: &PathBuf) -> (Vec<f64>, Vec<f64>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let ip = header.iter().position(|h| *h == "stance_pct").unwrap();
    let im = header.iter().position(|h| *h == "mean_bw").unwrap();
    let (mut x, mut y) = (vec![], vec![]);
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        x.push(f[ip].parse::<f64>().unwrap());
        y.push(f[im].parse::<f64>().unwrap());
    }
    (x, y)
}

/// Pearson r by the one-pass sums formula (a different formula from the library's
/// centred two-pass one).
fn r_sums(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (sa, sb): (f64, f64) = (a.iter().sum(), b.iter().sum());
    let sab: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let saa: f64 = a.iter().map(|x| x * x).sum();
    let sbb: f64 = b.iter().map(|x| x * x).sum();
    (n * sab - sa * sb) / ((n * saa - sa * sa).sqrt() * (n * sbb - sb * sb).sqrt())
}

#[test]
fn measured_files_load_with_101_rows() {
    for v in ["1.0", "1.25", "1.5"] {
        let path = reference_file(v);
        let r = load_reference(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(r.stance_pct.len(), 101, "{v}");
        assert_eq!(r.mean_bw.len(), 101);
        assert_eq!(r.sd_bw.as_ref().map(|s| s.len()), Some(101));
        assert_eq!(r.stance_pct[0], 0.0);
        assert_eq!(r.stance_pct[100], 100.0);
        assert!(!r.is_template());
        let (x, y) = naive_read(&path);
        assert_eq!(x, r.stance_pct);
        assert_eq!(y, r.mean_bw);
        // the measured shape: two peaks near 1 BW
        let peak = r.mean_bw.iter().cloned().fold(0.0, f64::max);
        assert!((0.9..1.3).contains(&peak), "{v}: peak {peak}");
    }
}

#[test]
fn bundled_curves_are_the_data_files() {
    for (v, name) in [(1.0, "1.0"), (1.25, "1.25"), (1.5, "1.5")] {
        let path = reference_file(name);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(datasets::wbds_csv(v).unwrap(), text, "{name}");
        let bundled = datasets::reference(&format!("wbds:{name}")).unwrap();
        let file = datasets::reference(path.to_str().unwrap()).unwrap();
        assert_eq!(bundled.source, format!("wbds:{name}"));
        assert_eq!(file.source, path.to_str().unwrap());
        assert_eq!(
            (bundled.stance_pct, bundled.mean_bw, bundled.sd_bw),
            (file.stance_pct, file.mean_bw, file.sd_bw)
        );
    }
}

#[test]
fn pearson_r_against_independent_computations() {
    let r = load_reference(reference_file("1.25")).unwrap();
    let own = r.resampled_101();
    assert_eq!(
        own, r.mean_bw,
        "rows are at 0..100 %: resampling is the identity"
    );
    assert!((pearson_r(&own, &r) - 1.0).abs() < 1e-12);
    let lin: Vec<f64> = own.iter().map(|v| 2.5 * v - 0.3).collect();
    assert!((pearson_r(&lin, &r) - 1.0).abs() < 1e-12);
    let neg: Vec<f64> = own.iter().map(|v| 1.0 - v).collect();
    assert!((pearson_r(&neg, &r) + 1.0).abs() < 1e-12);
    // a hand-computed example: r = 3.5 / sqrt(5 * 4.75)
    let hand = pearson(&[1.0, 2.0, 3.0, 4.0], &[2.0, 4.0, 5.0, 4.0]);
    assert!(
        (hand - 3.5 / (5.0f64 * 4.75).sqrt()).abs() < 1e-14,
        "{hand}"
    );
    // the template vs the measurement, by the sums formula
    for v in [1.0, 1.25, 1.5] {
        let meas = load_reference(reference_file(&format!("{v:?}"))).unwrap();
        let t = template(v);
        let got = pearson_r(&t.mean_bw, &meas);
        let want = r_sums(
            &t.mean_bw,
            &naive_read(&reference_file(&format!("{v:?}"))).1,
        );
        assert!((got - want).abs() < 1e-12, "{v}: {got} vs {want}");
        assert!(got > 0.9, "template resembles normal walking: r = {got}");
    }
    // wrong length or a constant curve: undefined
    assert!(pearson_r(&own[..100], &r).is_nan());
    assert!(pearson_r(&[0.5; 101], &r).is_nan());
}

#[test]
fn resampling_a_coarse_reference_is_linear() {
    // 0, 10, ..., 100 % with y = (x / 100)^2: linear interpolation between rows
    let mut text = String::from("# coarse\nstance_pct,mean_bw\n");
    for i in 0..=10 {
        let x = 10.0 * i as f64;
        text.push_str(&format!("{x},{}\n", (x / 100.0).powi(2)));
    }
    let r = parse_reference(&text, "coarse").unwrap();
    let y = r.resampled_101();
    let want = |p: f64| {
        let i = ((p / 10.0).floor() as usize).min(9);
        let (x0, x1) = (10.0 * i as f64, 10.0 * (i + 1) as f64);
        let (y0, y1) = ((x0 / 100.0).powi(2), (x1 / 100.0).powi(2));
        y0 + (p - x0) / (x1 - x0) * (y1 - y0)
    };
    for (p, v) in y.iter().enumerate() {
        assert!((v - want(p as f64)).abs() < 1e-12, "{p}");
    }
    // RMSE against itself 0, against a constant offset that offset
    assert!(rmse(&y, &r).abs() < 1e-15);
    let up: Vec<f64> = y.iter().map(|v| v + 0.1).collect();
    assert!((rmse(&up, &r) - 0.1).abs() < 1e-12);
}

#[test]
fn malformed_files_are_rejected_with_line_and_reason() {
    // removed when dropped, also when the test fails
    let tmp = tempfile::Builder::new()
        .prefix("adsm-ref-test-")
        .tempdir()
        .unwrap();
    let dir = tmp.path();
    // A real file with the value at 50 % stance corrupted: its line number counts
    // the comment lines.
    let real = std::fs::read_to_string(reference_file("1.25")).unwrap();
    let lines: Vec<&str> = real.lines().collect();
    let at = lines.iter().position(|l| l.starts_with("50,")).unwrap();
    let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    let f: Vec<String> = lines[at].split(',').map(String::from).collect();
    bad[at] = std::iter::once(f[0].clone())
        .chain(std::iter::once("oops".to_string()))
        .chain(f[2..].iter().cloned())
        .collect::<Vec<_>>()
        .join(",");
    let corrupted = bad.join("\n");
    let cases: Vec<(&str, String, usize, &str)> = vec![
        ("empty", String::new(), 0, "empty file"),
        (
            "comments_only",
            "# nothing\n# here\n".into(),
            0,
            "empty file",
        ),
        (
            "missing_mean",
            "# c\nstance_pct,sd_bw\n0,0\n100,0\n".into(),
            2,
            "missing column `mean_bw`",
        ),
        (
            "missing_pct",
            "pct,mean_bw\n0,0\n100,0\n".into(),
            1,
            "missing column `stance_pct`",
        ),
        (
            "non_numeric",
            "# c\nstance_pct,mean_bw\n0,0\n50,abc\n100,0\n".into(),
            4,
            "`abc` is not a number",
        ),
        (
            "nan",
            "stance_pct,mean_bw\n0,0\n50,NaN\n100,0\n".into(),
            3,
            "not finite",
        ),
        (
            "inf_pct",
            "stance_pct,mean_bw\n0,0\ninf,1\n".into(),
            3,
            "not finite",
        ),
        (
            "decreasing",
            "stance_pct,mean_bw\n0,0\n50,1\n40,1\n100,0\n".into(),
            4,
            "not greater than the previous",
        ),
        (
            "repeated",
            "stance_pct,mean_bw\n0,0\n50,1\n50,1\n".into(),
            4,
            "not greater than the previous",
        ),
        (
            "below_0",
            "stance_pct,mean_bw\n-1,0\n50,1\n".into(),
            2,
            "outside [0, 100]",
        ),
        (
            "above_100",
            "stance_pct,mean_bw\n0,0\n\n100.5,1\n".into(),
            4,
            "outside [0, 100]",
        ),
        (
            "one_row",
            "stance_pct,mean_bw\n0,0\n".into(),
            2,
            "1 data row(s); at least 2",
        ),
        (
            "header_only",
            "stance_pct,mean_bw\n".into(),
            1,
            "0 data row(s)",
        ),
        (
            "short_row",
            "stance_pct,mean_bw\n0,0\n50\n".into(),
            3,
            "1 fields, but the header has 2",
        ),
        (
            "negative_sd",
            "stance_pct,mean_bw,sd_bw\n0,0,0\n50,1,-0.1\n".into(),
            3,
            "sd_bw = -0.1 is negative",
        ),
        (
            "duplicate_column",
            "stance_pct,mean_bw,mean_bw\n0,0,0\n100,0,0\n".into(),
            1,
            "more than once",
        ),
        (
            "corrupted_real",
            corrupted,
            at + 1,
            "`oops` is not a number",
        ),
    ];
    for (name, text, line, fragment) in cases {
        let path = dir.join(format!("{name}.csv"));
        std::fs::write(&path, &text).unwrap();
        match load_reference(&path) {
            Err(e @ AdsmError::Reference { .. }) => {
                let AdsmError::Reference { line: got, .. } = &e else {
                    unreachable!()
                };
                let msg = e.to_string();
                assert_eq!(*got, line, "{name}: {msg}");
                assert!(
                    msg.contains(&format!("line {line}:")) && msg.contains(fragment),
                    "{name}: {msg}"
                );
                assert!(msg.contains(&path.display().to_string()), "{name}: {msg}");
            }
            other => panic!("{name}: expected a reference error, got {other:?}"),
        }
    }
    assert!(matches!(
        load_reference(dir.join("does_not_exist.csv")),
        Err(AdsmError::Io { .. })
    ));
}

/// The paper's three Fig. 4 cases (on a tiny mesh, so the test is fast): the r the
/// sweep reports equals r computed here from the solution's curve and the file.
#[test]
fn fig4_cases_r_matches_an_independent_computation() {
    let specs = SweepSpec::bestfit(Mesh { n_ds: 3, n_ss: 4 }).unwrap();
    for spec in specs {
        let v = spec.base.speed;
        let path = reference_file(&format!("{v:?}"));
        let reference = load_reference(&path).unwrap();
        let res = run_sweep(&spec, &Settings::default(), Some(&reference), &no_progress).unwrap();
        let row = &res.rows[0];
        assert!(row.is_success(), "{v} m/s: {}", row.status);
        let (_, measured) = naive_read(&path);
        let want = r_sums(&row.solution.vgrf_101, &measured);
        let got = row.r.expect("r computed");
        assert!((got - want).abs() < 1e-12, "{v} m/s: {got} vs {want}");
        let want_rmse = (row
            .solution
            .vgrf_101
            .iter()
            .zip(&measured)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            / 101.0)
            .sqrt();
        assert!((row.rmse.unwrap() - want_rmse).abs() < 1e-12);
        eprintln!("{v} m/s: r = {got:.4}, rmse = {want_rmse:.4} BW (mesh 3, 4)");
    }
}
