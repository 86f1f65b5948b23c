//! The figures, rendered from small solves: PNG decodes at the figure's size, SVG is
//! well-formed XML with one coloured polyline per series, rendering is
//! deterministic, and `adsm plot` writes PREFIX.svg and PREFIX.png.

use adsm_cli::plot::{
    render_png, render_svg, write_figure, FamilyFigure, Figure, GrfFigure, OptimaFigure,
    SummaryFigure, TrajectoryFigure,
};
use adsm_core::reference::{parse_reference, template};
use adsm_core::sweep::{no_progress, run_sweep, write_outputs, SweepParam, SweepResult, SweepSpec};
use adsm_core::{solve, Params, Settings, Solution};
use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;
use tempfile::TempDir;

fn settings() -> Settings {
    Settings::builder().max_iter(15).build().unwrap()
}

fn tiny(alpha: f64) -> Params {
    Params::builder().alpha(alpha).mesh(3, 4).build().unwrap()
}

fn solution() -> &'static Solution {
    static S: OnceLock<Solution> = OnceLock::new();
    S.get_or_init(|| solve(&tiny(2.2e-4), &settings(), None).unwrap())
}

/// An alpha sweep (0 included, for the log axis) on the tiny mesh, with the template.
fn sweep() -> &'static SweepResult {
    static S: OnceLock<SweepResult> = OnceLock::new();
    S.get_or_init(|| {
        let spec = SweepSpec::new(SweepParam::Alpha, vec![0.0, 1e-4, 1e-3], tiny(0.0));
        let rf = adsm_core::reference::template(1.25);
        run_sweep(&spec, &settings(), Some(&rf), &no_progress).unwrap()
    })
}

/// A fresh scratch directory for one test, under the system temp directory; removed
/// when dropped, also when the test fails.
fn scratch(name: &str) -> TempDir {
    tempfile::Builder::new()
        .prefix(&format!("adsm-plot-test-{name}-"))
        .tempdir()
        .unwrap()
}

/// Coloured polylines (series); black ones are axes and ticks.
fn series_in(svg: &str) -> usize {
    let doc = roxmltree::Document::parse(svg).expect("SVG is well-formed XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.tag_name().name() == "polyline")
        .filter(|n| n.attribute("stroke").is_some_and(|s| s != "#000000"))
        .count()
}

fn texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.tag_name().name() == "text")
        .filter_map(|n| n.text().map(|t| t.trim().to_string()))
        .collect()
}

fn check<F: Figure>(fig: &F, expected_series: usize) -> String {
    let svg = render_svg(fig).unwrap();
    assert_eq!(svg, render_svg(fig).unwrap(), "SVG not deterministic");
    assert_eq!(fig.series(), expected_series);
    assert_eq!(series_in(&svg), expected_series, "series in the SVG");
    let (w, h) = fig.size();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(
        doc.root_element().attribute("width"),
        Some(w.to_string().as_str())
    );
    let png = render_png(fig).unwrap();
    let dec = png::Decoder::new(std::io::Cursor::new(png));
    let mut reader = dec.read_info().expect("PNG decodes");
    let info = reader.info();
    assert_eq!((info.width, info.height), (w, h));
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let frame = reader.next_frame(&mut buf).expect("PNG frame decodes");
    // not blank: some pixels are not white
    assert!(buf[..frame.buffer_size()].iter().any(|&b| b < 200));
    svg
}

#[test]
fn grf_with_template_and_with_measured_band() {
    let s = solution();
    // without a reference at 1.25 m/s: the bundled measured curve, with its band
    let svg = check(&GrfFigure::new(s, None), 2);
    assert!(texts(&svg).iter().any(|t| t.contains("wbds:1.25")));
    assert!(!texts(&svg).iter().any(|t| t.contains("TEMPLATE")));
    let svg = check(&GrfFigure::new(s, Some(&template(1.25))), 2);
    assert!(texts(&svg).iter().any(|t| t.contains("TEMPLATE")));
    assert!(texts(&svg).iter().any(|t| t.contains("stance (%)")));
    let rf = parse_reference(
        "stance_pct,mean_bw,sd_bw\n0,0,0\n25,1.1,0.05\n50,0.75,0.05\n75,1.05,0.05\n100,0,0\n",
        "data/vgrf_1.25.csv",
    )
    .unwrap();
    let svg = check(&GrfFigure::new(s, Some(&rf)), 2);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let bands = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polygon")
        .count();
    assert_eq!(bands, 1, "the mean ± sd band");
    assert!(texts(&svg).iter().any(|t| t.contains("vgrf_1.25.csv")));
    assert!(!texts(&svg).iter().any(|t| t.contains("TEMPLATE")));
}

#[test]
fn trajectory_panels() {
    let svg = check(&TrajectoryFigure::new(solution()), 9);
    let t = texts(&svg);
    for label in [
        "x (m)", "y (m)", "a (m)", "s (mm)", "F (N)", "P (W)", "time (s)",
    ] {
        assert!(t.iter().any(|s| s == label), "axis label {label}");
    }
}

#[test]
fn sweep_family_default_and_chosen_points() {
    let r = std::slice::from_ref(sweep());
    // default: every point (3 ≤ 6) and the template
    check(&FamilyFigure::new(r, None, None, None).unwrap(), 4);
    check(
        &FamilyFigure::new(r, Some(SweepParam::Alpha), Some(&[1e-3, 0.0]), None).unwrap(),
        3,
    );
    assert!(FamilyFigure::new(r, None, Some(&[0.5]), None).is_err());
    assert!(FamilyFigure::new(r, Some(SweepParam::K), None, None).is_err());
}

#[test]
fn sweep_summary_on_a_log_axis_with_alpha_zero() {
    let r = std::slice::from_ref(sweep());
    let fig = SummaryFigure::new(r, None).unwrap();
    assert!(fig.log_x());
    let (xs, zero) = fig.x_positions();
    assert_eq!(zero, Some(-5.0), "0 one decade below 1e-4's decade");
    assert_eq!(xs, vec![-5.0, -4.0, -3.0]);
    let svg = check(&fig, 4);
    let t = texts(&svg);
    for label in [
        "0",
        "1e-4",
        "1e-3",
        "r (-)",
        "J_w (J)",
        "T_stance (s)",
        "peak vGRF (BW)",
    ] {
        assert!(t.iter().any(|s| s == label), "label {label}: {t:?}");
    }
}

#[test]
fn sweep_optima_every_distinct_optimum_and_the_kept_branch() {
    let r = std::slice::from_ref(sweep());
    let fig = OptimaFigure::new(r, None).unwrap();
    assert_eq!(fig.values, vec![0.0, 1e-4, 1e-3]);
    for (row, (js, kept)) in sweep().rows.iter().zip(fig.optima.iter().zip(&fig.kept)) {
        let mine: Vec<f64> = row.optima.iter().map(|o| o.summary.j).collect();
        assert_eq!(js, &mine);
        assert_eq!(kept.is_finite(), row.is_success());
    }
    let svg = check(&fig, 1);
    let circles = roxmltree::Document::parse(&svg)
        .unwrap()
        .descendants()
        .filter(|n| n.tag_name().name() == "circle")
        .count();
    let distinct: usize = fig.optima.iter().map(Vec::len).sum();
    let kept = fig.kept.iter().filter(|j| j.is_finite()).count();
    assert_eq!(
        circles,
        distinct + kept,
        "a circle per optimum and per kept point"
    );
}

#[test]
fn write_figure_writes_svg_and_png() {
    let tmp = scratch("write");
    let d = tmp.path();
    let [svg, png] = write_figure(&GrfFigure::new(solution(), None), &d.join("fig.v1")).unwrap();
    assert_eq!(svg, d.join("fig.v1.svg"));
    assert_eq!(png, d.join("fig.v1.png"));
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
}

fn adsm(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_adsm"))
        .args(args)
        .output()
        .expect("run adsm")
}

#[test]
fn cli_plot_every_kind() {
    let tmp = scratch("cli");
    let d = tmp.path();
    let sol = d.join("sol.json");
    std::fs::write(&sol, solution().to_json()).unwrap();
    write_outputs(&d.join("sw"), std::slice::from_ref(sweep()), &settings()).unwrap();
    let results = d.join("sw").join("results.json");
    let s = |p: &PathBuf| p.to_str().unwrap().to_string();
    let cases: [(&str, &str, usize); 5] = [
        ("--solution", "grf", 2),
        ("--solution", "trajectory", 9),
        ("--sweep", "family", 4),
        ("--sweep", "summary", 4),
        ("--sweep", "optima", 1),
    ];
    for (input, kind, n) in cases {
        let file = if input == "--solution" {
            s(&sol)
        } else {
            s(&results)
        };
        let prefix = s(&d.join(kind));
        let out = adsm(&["plot", input, &file, "--kind", kind, "--out", &prefix]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{kind}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let svg = std::fs::read_to_string(format!("{prefix}.svg")).unwrap();
        assert_eq!(series_in(&svg), n, "{kind}");
        let png = std::fs::read(format!("{prefix}.png")).unwrap();
        let info = png::Decoder::new(std::io::Cursor::new(png))
            .read_info()
            .unwrap();
        assert!(info.info().width > 0);
    }
    // a sweep directory works as well as its results.json; explicit values
    let out = adsm(&[
        "plot",
        "--sweep",
        &s(&d.join("sw")),
        "--values",
        "0,1e-3",
        "--out",
        &s(&d.join("fam2")),
    ]);
    assert_eq!(out.status.code(), Some(0));
    let svg = std::fs::read_to_string(d.join("fam2.svg")).unwrap();
    assert_eq!(series_in(&svg), 3);
    // bad input exits 2 with a message
    for args in [
        vec![
            "plot",
            "--solution",
            &s(&sol),
            "--kind",
            "family",
            "--out",
            "x",
        ],
        vec![
            "plot",
            "--sweep",
            &s(&results),
            "--kind",
            "grf",
            "--out",
            "x",
        ],
        vec!["plot", "--solution", &s(&results), "--out", "x"],
        vec!["plot", "--solution", "/nonexistent/sol.json", "--out", "x"],
        vec![
            "plot",
            "--sweep",
            &s(&results),
            "--values",
            "7",
            "--out",
            "x",
        ],
    ] {
        let out = adsm(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(!out.stderr.is_empty());
    }
}
