//! Figures of the paper (Li et al. 2019) drawn with plotters, as SVG and PNG.
//!
//! * [`GrfFigure`]: per-leg vGRF against % stance with the reference mean ± sd band
//!   (Fig. 4);
//! * [`FamilyFigure`]: a sweep's vGRF curves for chosen points (Fig. 2);
//! * [`SummaryFigure`]: r, J_w, T_stance and peak vGRF against the swept parameter,
//!   alpha on a log axis (Fig. 3);
//! * [`OptimaFigure`]: J of every distinct optimum of a multi-start sweep against the
//!   swept parameter, the kept branch highlighted (`plot/optima.rs`);
//! * [`TrajectoryFigure`]: CoM path, actuator length, spring deflection, leg forces and
//!   leg power against time (Fig. 5).
//!
//! Every figure is drawn by one generic routine on both backends, so the SVG and the
//! PNG show the same thing. Each line series is one coloured `<polyline>` in the SVG
//! (axes and ticks are black polylines, grid lines `<line>`s, legend keys
//! rectangles; legends sit beside the plot, never over the data), so
//! [`Figure::series`] can be checked against the file. Rendering is deterministic:
//! the same input gives the same SVG bytes.
//!
//! Text is laid out with `ab_glyph` from a TrueType font read at run time: the file
//! named by the environment variable `ADSM_FONT`, else the first of [`FONT_PATHS`]
//! that exists (DejaVu Sans, from the `fonts-dejavu-core` package on Debian/Ubuntu).

use adsm_core::datasets::{self, default_reference, WBDS_PREFIX};
use adsm_core::io::write_atomic;
use adsm_core::reference::{pearson_r, rmse, template, Reference};
use adsm_core::sweep::{SweepParam, SweepResult, SweepRow};
use adsm_core::Solution;
use anyhow::{anyhow, bail, Context, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ffi::OsString;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod optima;
pub use optima::OptimaFigure;

/// Font family name the figures use (registered with plotters on first use).
pub const FONT: &str = "sans-serif";

/// Where the font is looked for when `ADSM_FONT` is not set, in order.
pub const FONT_PATHS: [&str; 6] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial Unicode.ttf",
];

/// Series colours (the Tableau 10 palette).
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Most curves a family figure draws (one colour each).
pub const MAX_CURVES: usize = PALETTE.len();
/// Curves a family figure picks when no values are given (evenly spaced rows).
pub const DEFAULT_CURVES: usize = 6;

const TITLE: u32 = 22;
const LABEL: u32 = 16;
const DESC: u32 = 18;
const LEGEND: u32 = 15;

/// Register the font with plotters once; the error (no usable font) is remembered.
pub fn ensure_font() -> Result<()> {
    static DONE: OnceLock<std::result::Result<String, String>> = OnceLock::new();
    let r = DONE.get_or_init(|| {
        let candidates: Vec<PathBuf> = match std::env::var_os("ADSM_FONT") {
            Some(p) if !p.is_empty() => vec![PathBuf::from(p)],
            _ => FONT_PATHS.iter().map(PathBuf::from).collect(),
        };
        for path in &candidates {
            let Ok(bytes) = std::fs::read(path) else {
                continue;
            };
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font(FONT, FontStyle::Normal, bytes).is_ok() {
                return Ok(path.display().to_string());
            }
        }
        Err(format!(
            "no usable TrueType font for the figures: tried {} (install fonts-dejavu-core, \
             or set ADSM_FONT to a .ttf file)",
            candidates
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ))
    });
    r.as_ref().map(|_| ()).map_err(|e| anyhow!("{e}"))
}

/// Something that can be drawn on any plotters backend.
pub trait Figure {
    /// Size in pixels (SVG user units and PNG pixels).
    fn size(&self) -> (u32, u32);
    /// Number of line series drawn (each is one `<polyline>` in the SVG).
    fn series(&self) -> usize;
    /// Draw on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// Result of drawing on backend `DB`.
pub type DrawResult<DB> =
    std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// The figure as an SVG document.
pub fn render_svg<F: Figure>(fig: &F) -> Result<String> {
    ensure_font()?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, fig.size()).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("drawing SVG: {e}"))?;
        fig.draw(&root).map_err(|e| anyhow!("drawing SVG: {e}"))?;
        root.present().map_err(|e| anyhow!("drawing SVG: {e}"))?;
    }
    Ok(s)
}

/// The figure as a PNG file's bytes (8-bit RGB, exactly [`Figure::size`]).
pub fn render_png<F: Figure>(fig: &F) -> Result<Vec<u8>> {
    ensure_font()?;
    let (w, h) = fig.size();
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("drawing PNG: {e}"))?;
        fig.draw(&root).map_err(|e| anyhow!("drawing PNG: {e}"))?;
        root.present().map_err(|e| anyhow!("drawing PNG: {e}"))?;
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().context("encoding PNG")?;
        wr.write_image_data(&rgb).context("encoding PNG")?;
        wr.finish().context("encoding PNG")?;
    }
    Ok(out)
}

/// `prefix` with `ext` appended (`out/fig4` → `out/fig4.svg`; dots in the prefix kept).
pub fn with_ext(prefix: &Path, ext: &str) -> PathBuf {
    let mut s: OsString = prefix.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Write `PREFIX.svg` and `PREFIX.png` (each atomically); returns the two paths.
pub fn write_figure<F: Figure>(fig: &F, prefix: &Path) -> Result<[PathBuf; 2]> {
    let svg = render_svg(fig)?;
    let png = render_png(fig)?;
    let (ps, pp) = (with_ext(prefix, "svg"), with_ext(prefix, "png"));
    write_atomic(&ps, svg.as_bytes()).with_context(|| format!("writing {}", ps.display()))?;
    write_atomic(&pp, &png).with_context(|| format!("writing {}", pp.display()))?;
    Ok([ps, pp])
}

// ---------------------------------------------------------------------------------
// helpers

/// A compact number: plain for ordinary magnitudes, exponent otherwise.
pub fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if !v.is_finite() {
        format!("{v}")
    } else if v.abs() < 1e-3 || v.abs() >= 1e5 {
        format!("{v:e}")
    } else {
        let s = format!("{:.4}", v);
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

/// An axis tick label: no trailing zeros, no "-0".
pub fn tick(v: &f64) -> String {
    let v = *v;
    if v.abs() < 1e-12 {
        "0".into()
    } else if (1e-3..1e6).contains(&v.abs()) {
        format!("{}", (v * 1e6).round() / 1e6 + 0.0)
    } else {
        num(v)
    }
}

/// Break `text` into lines of at most about `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for w in text.split(' ') {
        if !cur.is_empty() && cur.chars().count() + 1 + w.chars().count() > width {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur.push_str(w);
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

/// A legend entry: a line key (width in px) or a filled band key.
#[derive(Clone, Debug)]
pub struct Key {
    /// Text.
    pub label: String,
    /// Colour.
    pub color: RGBAColor,
    /// Line width (px), or `None` for a band (filled box).
    pub width: Option<u32>,
}

impl Key {
    fn line(label: impl Into<String>, color: RGBColor, width: u32) -> Key {
        Key {
            label: label.into(),
            color: color.to_rgba(),
            width: Some(width),
        }
    }
}

/// A legend drawn beside the plot (never over the data): keys stacked from the top
/// of `area`, labels wrapped to `chars` characters.
fn side_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    keys: &[Key],
    top: i32,
    chars: usize,
) -> DrawResult<DB> {
    let line_h = LEGEND as i32 + 5;
    let mut y = top;
    for k in keys {
        let yc = y + line_h / 2;
        let h = k.width.map_or(7, |w| (w as i32 + 1) / 2);
        area.draw(&Rectangle::new(
            [(8, yc - h), (40, yc + h)],
            k.color.filled(),
        ))?;
        for (i, l) in wrap(&clean(&k.label), chars).iter().enumerate() {
            area.draw(&Text::new(
                l.clone(),
                (50, y + i as i32 * line_h + 2),
                (FONT, LEGEND),
            ))?;
            if i > 0 {
                y += line_h;
            }
        }
        y += line_h + 8;
    }
    Ok(())
}

/// Keep XML-special characters out of text the SVG backend writes verbatim.
fn clean(s: &str) -> String {
    s.replace('&', "+").replace('<', "(").replace('>', ")")
}

/// A padded, non-empty axis range over the finite values (fallback `0..1`).
fn span(values: impl IntoIterator<Item = f64>, pad: f64) -> Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let w = hi - lo;
    if w > 0.0 {
        return (lo - pad * w)..(hi + pad * w);
    }
    let half = if lo != 0.0 { 0.05 * lo.abs() } else { 0.5 };
    (lo - half)..(hi + half)
}

fn line_style(c: RGBColor, width: u32) -> ShapeStyle {
    ShapeStyle {
        color: c.to_rgba(),
        filled: false,
        stroke_width: width,
    }
}

fn finite_points(xs: &[f64], ys: &[f64]) -> Vec<(f64, f64)> {
    xs.iter()
        .zip(ys)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(&x, &y)| (x, y))
        .collect()
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A panel with axes, labels and a light grid.
fn panel<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    x: Range<f64>,
    y: Range<f64>,
) -> std::result::Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let mut b = ChartBuilder::on(area);
    b.margin(12)
        .margin_right(28)
        .x_label_area_size(48)
        .y_label_area_size(72);
    if !caption.is_empty() {
        b.caption(clean(caption), (FONT, TITLE));
    }
    b.build_cartesian_2d(x, y)
}

fn mesh<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    x_desc: &str,
    y_desc: &str,
    x_fmt: Option<&dyn Fn(&f64) -> String>,
) -> DrawResult<DB> {
    let grid = BLACK.mix(0.12);
    let mut m = chart.configure_mesh();
    m.x_desc(clean(x_desc))
        .y_desc(clean(y_desc))
        .label_style((FONT, LABEL))
        .axis_desc_style((FONT, DESC))
        .bold_line_style(grid)
        .max_light_lines(0)
        .x_labels(8)
        .y_labels(7)
        .x_label_formatter(x_fmt.unwrap_or(&tick))
        .y_label_formatter(&tick);
    m.draw()
}

fn line<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    pts: Vec<(f64, f64)>,
    color: RGBColor,
    width: u32,
) -> DrawResult<DB> {
    chart.draw_series(LineSeries::new(pts, line_style(color, width)))?;
    Ok(())
}

/// The reference's mean ± 1 sd as a filled band (with its legend key), where the
/// reference has an sd column.
fn sd_band<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    rf: &Reference,
    color: RGBColor,
    keys: &mut Vec<Key>,
) -> DrawResult<DB> {
    let Some(sd) = rf.sd_bw.as_deref() else {
        return Ok(());
    };
    let at = |sign: f64| move |((&x, &m), &s): ((&f64, &f64), &f64)| (x, m + sign * s);
    let pairs = || rf.stance_pct.iter().zip(&rf.mean_bw).zip(sd);
    let mut band: Vec<(f64, f64)> = pairs().map(at(1.0)).collect();
    band.extend(pairs().rev().map(at(-1.0)));
    chart.draw_series(std::iter::once(Polygon::new(
        band,
        color.mix(0.22).filled(),
    )))?;
    keys.push(Key {
        label: "measured mean ± 1 sd".into(),
        color: color.mix(0.22),
        width: None,
    });
    Ok(())
}

fn status_note(sol: &Solution) -> String {
    if sol.status.is_success() {
        String::new()
    } else {
        format!(" [NOT CONVERGED: {}]", sol.status)
    }
}

fn params_line(sol: &Solution) -> String {
    let p = &sol.params;
    format!(
        "v = {} m/s, k = {} N/m, c = {} N·s/m², α = {}",
        num(p.speed),
        num(p.k),
        num(p.c),
        num(p.alpha)
    )
}

// ---------------------------------------------------------------------------------
// Fig. 4

/// Per-leg vGRF over % stance with the reference mean ± sd (the paper's Fig. 4).
#[derive(Clone, Debug)]
pub struct GrfFigure {
    /// Title.
    pub title: String,
    /// Model vGRF at 0, 1, …, 100 % stance (BW).
    pub model: Vec<f64>,
    /// Legend of the model curve (with r and RMSE).
    pub model_label: String,
    /// The reference drawn (a measured file or the template).
    pub reference: Reference,
    /// Legend of the reference mean.
    pub reference_label: String,
}

impl GrfFigure {
    /// From a solution and a reference; without one, the bundled measured curve at the
    /// solution's speed, or the template at other speeds (labelled as a template).
    pub fn new(sol: &Solution, reference: Option<&Reference>) -> GrfFigure {
        let reference = reference
            .cloned()
            .unwrap_or_else(|| default_reference(sol.params.speed));
        let r = pearson_r(&sol.vgrf_101, &reference);
        let e = rmse(&sol.vgrf_101, &reference);
        let reference_label = if reference.is_template() {
            format!(
                "TEMPLATE (not measured): generic vGRF at {} m/s",
                num(sol.params.speed)
            )
        } else {
            let name = Path::new(&reference.source)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| reference.source.clone());
            format!("measured mean ({name})")
        };
        GrfFigure {
            title: format!("vGRF per leg: {}{}", params_line(sol), status_note(sol)),
            model: sol.vgrf_101.clone(),
            model_label: format!("model (r = {r:.3}, RMSE = {e:.3} BW)"),
            reference,
            reference_label,
        }
    }
}

impl Figure for GrfFigure {
    fn size(&self) -> (u32, u32) {
        (1240, 640)
    }

    fn series(&self) -> usize {
        2
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (plot, side) = root.split_horizontally(900);
        let rf = &self.reference;
        let sd = rf.sd_bw.as_deref();
        let lo_hi = rf.mean_bw.iter().enumerate().flat_map(|(i, &m)| {
            let s = sd.map_or(0.0, |s| s[i]);
            [m - s, m + s]
        });
        let y = span(self.model.iter().copied().chain(lo_hi).chain([0.0]), 0.05);
        let y = y.start.min(0.0)..y.end.max(1.2);
        let mut chart = panel(&plot, &self.title, 0.0..100.0, y)?;
        mesh(&mut chart, "stance (%)", "vertical GRF per leg (BW)", None)?;
        let grey = RGBColor(90, 90, 90);
        let mut keys = Vec::new();
        sd_band(&mut chart, rf, grey, &mut keys)?;
        line(
            &mut chart,
            finite_points(&rf.stance_pct, &rf.mean_bw),
            grey,
            2,
        )?;
        keys.push(Key::line(&self.reference_label, grey, 2));
        let pct: Vec<f64> = (0..self.model.len()).map(|i| i as f64).collect();
        line(&mut chart, finite_points(&pct, &self.model), PALETTE[0], 3)?;
        keys.push(Key::line(&self.model_label, PALETTE[0], 3));
        side_legend(&side, &keys, 60, 38)
    }
}

// ---------------------------------------------------------------------------------
// sweeps

/// The rows of `results` that `param` selects (all sweeps of that parameter; without
/// `param` the file must hold sweeps of one parameter only), in sweep order.
pub fn select_rows(
    results: &[SweepResult],
    param: Option<SweepParam>,
) -> Result<(SweepParam, Vec<&SweepRow>)> {
    let chosen: Vec<&SweepResult> = results
        .iter()
        .filter(|r| param.is_none_or(|p| r.spec.param == p))
        .collect();
    let Some(first) = chosen.first() else {
        match param {
            Some(p) => bail!("no sweep over {p} in the results"),
            None => bail!("the results hold no sweep"),
        }
    };
    let p = first.spec.param;
    if chosen.iter().any(|r| r.spec.param != p) {
        let names: Vec<&str> = chosen.iter().map(|r| r.spec.param.name()).collect();
        bail!(
            "the results hold sweeps over {}: choose one with --param",
            names.join(", ")
        );
    }
    let rows: Vec<&SweepRow> = chosen.iter().flat_map(|r| &r.rows).collect();
    if rows.is_empty() {
        bail!("the selected sweep has no rows");
    }
    Ok((p, rows))
}

fn param_label(p: SweepParam) -> &'static str {
    match p {
        SweepParam::K => "k",
        SweepParam::C => "c",
        SweepParam::Alpha => "α",
    }
}

fn param_value(p: SweepParam, v: f64) -> String {
    match p {
        SweepParam::Alpha => format!("α = {}", num(v)),
        _ => format!("{} = {} {}", param_label(p), num(v), p.unit()),
    }
}

/// A sweep's vGRF curves over % stance (the paper's Fig. 2).
#[derive(Clone, Debug)]
pub struct FamilyFigure {
    /// Title.
    pub title: String,
    /// (legend, vGRF at 0..=100 % stance) per curve.
    pub curves: Vec<(String, Vec<f64>)>,
    /// A reference curve drawn thin and grey with its mean ± 1 sd band where the
    /// reference has an sd column (label, curve).
    pub reference: Option<(String, Reference)>,
}

/// The rows of `rows` (of a `p` sweep) whose value is in `values` (relative tolerance
/// 1e-9; every value must match a row), else [`DEFAULT_CURVES`] evenly spaced rows.
fn pick_rows<'a>(
    rows: &[&'a SweepRow],
    p: SweepParam,
    values: Option<&[f64]>,
) -> Result<Vec<&'a SweepRow>> {
    Ok(match values {
        Some(vs) => {
            if vs.len() > MAX_CURVES {
                bail!("at most {MAX_CURVES} curves per figure, {} asked", vs.len());
            }
            let mut out = Vec::new();
            for &v in vs {
                let row = rows
                    .iter()
                    .find(|r| (r.value - v).abs() <= 1e-9 * v.abs().max(r.value.abs()))
                    .ok_or_else(|| {
                        let have: Vec<String> = rows.iter().map(|r| num(r.value)).collect();
                        anyhow!(
                            "no point with {p} = {v} in the sweep (values: {})",
                            have.join(", ")
                        )
                    })?;
                out.push(*row);
            }
            out
        }
        None => {
            let n = rows.len();
            let m = n.min(DEFAULT_CURVES);
            if m <= 1 {
                rows[..m].to_vec()
            } else {
                (0..m).map(|i| rows[i * (n - 1) / (m - 1)]).collect()
            }
        }
    })
}

impl FamilyFigure {
    /// The curves of the rows whose value is in `values` (relative tolerance 1e-9;
    /// every value must match a row), else [`DEFAULT_CURVES`] evenly spaced rows.
    /// The reference is `reference` if given, else the curve every selected row was
    /// compared with, when they share one (a bundled curve or the template).
    pub fn new(
        results: &[SweepResult],
        param: Option<SweepParam>,
        values: Option<&[f64]>,
        reference: Option<&Reference>,
    ) -> Result<FamilyFigure> {
        let (p, rows) = select_rows(results, param)?;
        let picked = pick_rows(&rows, p, values)?;
        let speeds_differ = picked
            .windows(2)
            .any(|w| w[0].solution.params.speed != w[1].solution.params.speed);
        let curves = picked
            .iter()
            .map(|r| {
                let mut label = param_value(p, r.value);
                if speeds_differ {
                    label = format!("{} m/s, {label}", num(r.solution.params.speed));
                }
                if let Some(rr) = r.r {
                    label.push_str(&format!(" (r = {rr:.3})"));
                }
                if !r.is_success() {
                    label.push_str(&format!(" [{}]", r.status));
                }
                (label, r.solution.vgrf_101.clone())
            })
            .collect();
        let sources: Vec<&Option<String>> = results
            .iter()
            .filter(|r| r.spec.param == p)
            .map(|r| &r.reference)
            .collect();
        let reference = match reference {
            Some(rf) => Some((
                format!(
                    "reference mean ({})",
                    Path::new(&rf.source)
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_else(|| rf.source.clone())
                ),
                rf.clone(),
            )),
            None => {
                let first = picked[0];
                let same = sources.windows(2).all(|w| w[0] == w[1]);
                let source = sources[0].as_deref().unwrap_or_default();
                let v = first.solution.params.speed;
                let shared = (same && !speeds_differ)
                    .then(|| {
                        if source.starts_with(adsm_core::reference::TEMPLATE_LABEL) {
                            Some((
                                format!("TEMPLATE (not measured) at {} m/s", num(v)),
                                template(v),
                            ))
                        } else if source.starts_with(WBDS_PREFIX) {
                            datasets::reference(source)
                                .ok()
                                .map(|rf| (format!("reference mean ({source})"), rf))
                        } else {
                            None
                        }
                    })
                    .flatten();
                shared
            }
        };
        let b = &picked[0].solution.params;
        let held: Vec<String> = SweepParam::ALL
            .iter()
            .filter(|&&q| q != p)
            .map(|&q| param_value(q, q.get(b)))
            .collect();
        let title = if speeds_differ {
            format!("vGRF per leg, {} sweep", p.sweep_name())
        } else {
            format!(
                "vGRF per leg, {} sweep: v = {} m/s, {}",
                p.sweep_name(),
                num(b.speed),
                held.join(", ")
            )
        };
        Ok(FamilyFigure {
            title,
            curves,
            reference,
        })
    }
}

impl Figure for FamilyFigure {
    fn size(&self) -> (u32, u32) {
        (1240, 640)
    }

    fn series(&self) -> usize {
        self.curves.len() + usize::from(self.reference.is_some())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (title_area, body) = root.split_vertically(44);
        title_area.titled(&clean(&self.title), (FONT, TITLE))?;
        let (plot, side) = body.split_horizontally(900);
        let all = self
            .curves
            .iter()
            .flat_map(|(_, c)| c.iter().copied())
            .chain(self.reference.iter().flat_map(|(_, r)| {
                let sd = r.sd_bw.as_deref();
                r.mean_bw
                    .iter()
                    .enumerate()
                    .map(move |(i, &m)| m + sd.map_or(0.0, |s| s[i]))
            }))
            .chain([0.0]);
        let y = span(all, 0.05);
        let y = y.start.min(0.0)..y.end.max(1.2);
        let mut chart = panel(&plot, "", 0.0..100.0, y)?;
        mesh(&mut chart, "stance (%)", "vertical GRF per leg (BW)", None)?;
        let mut keys = Vec::new();
        if let Some((label, rf)) = &self.reference {
            let c = RGBColor(60, 60, 60);
            sd_band(&mut chart, rf, c, &mut keys)?;
            line(&mut chart, finite_points(&rf.stance_pct, &rf.mean_bw), c, 1)?;
            keys.push(Key::line(label, c, 1));
        }
        for (i, (label, c)) in self.curves.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let pct: Vec<f64> = (0..c.len()).map(|i| i as f64).collect();
            line(&mut chart, finite_points(&pct, c), color, 2)?;
            keys.push(Key::line(label, color, 3));
        }
        side_legend(&side, &keys, 16, 38)
    }
}

/// Sweep summaries against the swept parameter (the paper's Fig. 3): r, J_w,
/// T_stance and peak vGRF; alpha on a log axis with alpha = 0 placed one decade
/// below the smallest positive value (tick labelled 0).
#[derive(Clone, Debug)]
pub struct SummaryFigure {
    /// Title.
    pub title: String,
    /// The swept parameter.
    pub param: SweepParam,
    /// Parameter values, ascending.
    pub values: Vec<f64>,
    /// Pearson r (NaN where not computed).
    pub r: Vec<f64>,
    /// J_w (J).
    pub j_w: Vec<f64>,
    /// T_stance (s).
    pub t_stance: Vec<f64>,
    /// Peak vGRF (BW).
    pub peak_vgrf: Vec<f64>,
    /// Whether each point converged.
    pub success: Vec<bool>,
}

impl SummaryFigure {
    /// From the rows of the sweeps over `param` (see [`select_rows`]).
    pub fn new(results: &[SweepResult], param: Option<SweepParam>) -> Result<SummaryFigure> {
        let (p, mut rows) = select_rows(results, param)?;
        rows.sort_by(|a, b| a.value.total_cmp(&b.value));
        let b = &rows[0].solution.params;
        let held: Vec<String> = SweepParam::ALL
            .iter()
            .filter(|&&q| q != p)
            .map(|&q| param_value(q, q.get(b)))
            .collect();
        Ok(SummaryFigure {
            title: format!(
                "{} sweep: v = {} m/s, {}",
                p.sweep_name(),
                num(b.speed),
                held.join(", ")
            ),
            param: p,
            values: rows.iter().map(|r| r.value).collect(),
            r: rows.iter().map(|r| r.r.unwrap_or(f64::NAN)).collect(),
            j_w: rows.iter().map(|r| r.summary.j_w).collect(),
            t_stance: rows.iter().map(|r| r.summary.t_stance).collect(),
            peak_vgrf: rows.iter().map(|r| r.summary.peak_vgrf).collect(),
            success: rows.iter().map(|r| r.is_success()).collect(),
        })
    }

    /// The sweep's x axis.
    pub fn axis(&self) -> SweepAxis<'_> {
        SweepAxis {
            param: self.param,
            values: &self.values,
        }
    }

    /// Whether the x axis is logarithmic ([`SweepAxis::log_x`]).
    pub fn log_x(&self) -> bool {
        self.axis().log_x()
    }

    /// Where each value is drawn ([`SweepAxis::x_positions`]).
    pub fn x_positions(&self) -> (Vec<f64>, Option<f64>) {
        self.axis().x_positions()
    }
}

/// The x axis of a figure over a sweep's values: logarithmic for alpha (with 0 at a
/// tick of its own), linear otherwise. Shared by the summary and optima figures.
pub struct SweepAxis<'a> {
    /// The swept parameter.
    pub param: SweepParam,
    /// Its values, in the sweep's order.
    pub values: &'a [f64],
}

impl SweepAxis<'_> {
    /// Whether the x axis is logarithmic (alpha with two or more positive values).
    pub fn log_x(&self) -> bool {
        self.param == SweepParam::Alpha && self.values.iter().filter(|&&v| v > 0.0).count() >= 2
    }

    /// Where each value is drawn: log10 of it on a log axis (0 one decade below
    /// the smallest positive value's decade), else the value; and the log10 where 0
    /// is drawn, if any.
    pub fn x_positions(&self) -> (Vec<f64>, Option<f64>) {
        if !self.log_x() {
            return (self.values.to_vec(), None);
        }
        let min_pos = self
            .values
            .iter()
            .copied()
            .filter(|&v| v > 0.0)
            .fold(f64::INFINITY, f64::min);
        let zero = min_pos.log10().floor() - 1.0;
        let has_zero = self.values.iter().any(|&v| v <= 0.0);
        let xs = self
            .values
            .iter()
            .map(|&v| if v > 0.0 { v.log10() } else { zero })
            .collect();
        (xs, has_zero.then_some(zero))
    }

    /// The drawn x range for positions `xs`: whole decades and a margin on a log axis.
    pub fn x_range(&self, xs: &[f64]) -> Range<f64> {
        if self.log_x() {
            let r = span(xs.iter().copied(), 0.0);
            (r.start.floor() - 0.15)..(r.end.ceil() + 0.15)
        } else {
            span(xs.iter().copied(), 0.05)
        }
    }

    /// The x axis's description, with where 0 is drawn (`zero`, from
    /// [`Self::x_positions`]).
    pub fn x_desc(&self, zero: Option<f64>) -> String {
        match (self.log_x(), zero) {
            (true, Some(_)) => "α (log scale; α = 0 drawn at the tick labelled 0)".to_string(),
            (true, None) => "α (log scale)".to_string(),
            _ => format!("{} ({})", param_label(self.param), self.param.unit()),
        }
    }

    /// The tick labels: powers of ten on a log axis (0 at `zero`), numbers otherwise.
    pub fn tick_format(&self, zero: Option<f64>) -> Box<dyn Fn(&f64) -> String> {
        if !self.log_x() {
            return Box::new(|v: &f64| num(*v));
        }
        Box::new(move |v: &f64| {
            let rounded = v.round();
            if (v - rounded).abs() > 1e-6 {
                String::new()
            } else if zero.is_some_and(|z| (z - rounded).abs() < 1e-6) {
                "0".into()
            } else {
                format!("1e{}", rounded as i64)
            }
        })
    }
}

impl Figure for SummaryFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 860)
    }

    fn series(&self) -> usize {
        4
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (title_area, body) = root.split_vertically(44);
        title_area.titled(&clean(&self.title), (FONT, TITLE))?;
        let panels = body.split_evenly((2, 2));
        let axis = self.axis();
        let (xs, zero) = axis.x_positions();
        let x = axis.x_range(&xs);
        let x_desc = axis.x_desc(zero);
        let fmt = axis.tick_format(zero);
        let specs: [(&str, &str, &Vec<f64>); 4] = [
            ("Pearson r against the reference", "r (-)", &self.r),
            ("positive + negative work cost", "J_w (J)", &self.j_w),
            ("stance time", "T_stance (s)", &self.t_stance),
            ("peak vGRF per leg", "peak vGRF (BW)", &self.peak_vgrf),
        ];
        for (i, (area, (caption, y_desc, ys))) in panels.iter().zip(specs).enumerate() {
            let y = span(ys.iter().copied(), 0.08);
            let mut chart = panel(area, caption, x.clone(), y)?;
            mesh(&mut chart, &x_desc, y_desc, Some(&*fmt))?;
            let color = PALETTE[i];
            line(&mut chart, finite_points(&xs, ys), color, 2)?;
            let pts = xs.iter().zip(ys.iter()).zip(&self.success);
            chart.draw_series(
                pts.clone()
                    .filter(|((x, y), ok)| **ok && x.is_finite() && y.is_finite())
                    .map(|((&x, &y), _)| Circle::new((x, y), 4, color.filled())),
            )?;
            chart.draw_series(
                pts.filter(|((x, y), ok)| !**ok && x.is_finite() && y.is_finite())
                    .map(|((&x, &y), _)| Circle::new((x, y), 6, line_style(PALETTE[3], 2))),
            )?;
            if ys.iter().all(|v| !v.is_finite()) {
                area.draw(&Text::new(
                    "no reference: r not computed",
                    (100, 120),
                    (FONT, DESC),
                ))?;
            }
        }
        if self.success.iter().any(|ok| !ok) {
            title_area.draw(&Text::new(
                "open red circles: not converged",
                (12, 26),
                (FONT, LEGEND).into_font().color(&PALETTE[3]),
            ))?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------
// Fig. 5

/// The trajectory panels of the paper's Fig. 5: CoM path, actuator length, spring
/// deflection, leg forces and leg power over the step.
#[derive(Clone, Debug)]
pub struct TrajectoryFigure {
    /// Title.
    pub title: String,
    /// Node times (s).
    pub t: Vec<f64>,
    /// CoM x (m).
    pub x: Vec<f64>,
    /// CoM y (m).
    pub y: Vec<f64>,
    /// Number of double-support nodes (leg 2 is drawn on nodes 0..n2).
    pub n2: usize,
    /// T_DS (s).
    pub t_ds: f64,
    /// Actuator lengths (m).
    pub actuator_length: Vec<[f64; 2]>,
    /// Spring deflections (m).
    pub spring_deflection: Vec<[f64; 2]>,
    /// Leg forces (N).
    pub leg_forces: Vec<[f64; 2]>,
    /// Actuator powers (W).
    pub leg_power: Vec<[f64; 2]>,
}

impl TrajectoryFigure {
    /// From a solution.
    pub fn new(sol: &Solution) -> TrajectoryFigure {
        TrajectoryFigure {
            title: format!("One step: {}{}", params_line(sol), status_note(sol)),
            t: sol.t.clone(),
            x: sol.states.iter().map(|s| s[0]).collect(),
            y: sol.states.iter().map(|s| s[1]).collect(),
            n2: sol.leg2_states.len().min(sol.t.len()),
            t_ds: sol.t_ds,
            actuator_length: sol.actuator_length.clone(),
            spring_deflection: sol.spring_deflection.clone(),
            leg_forces: sol.leg_forces.clone(),
            leg_power: sol.leg_power.clone(),
        }
    }
}

impl Figure for TrajectoryFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 1100)
    }

    fn series(&self) -> usize {
        9
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (title_area, body) = root.split_vertically(44);
        title_area.titled(&clean(&self.title), (FONT, TITLE))?;
        let (top, bottom) = body.split_vertically(330);
        let (bottom_legend, bottom) = bottom.split_vertically(36);
        let mut chart = panel(
            &top,
            "centre-of-mass path",
            span(self.x.iter().copied(), 0.03),
            span(self.y.iter().copied(), 0.15),
        )?;
        mesh(&mut chart, "x (m)", "y (m)", None)?;
        line(&mut chart, finite_points(&self.x, &self.y), PALETTE[0], 3)?;
        let leg2 = format!(
            "leg 2 (trailing, until lift-off at T_DS = {:.3} s)",
            self.t_ds
        );
        let specs: [(&str, &str, &Vec<[f64; 2]>, f64); 4] = [
            ("actuator length", "a (m)", &self.actuator_length, 1.0),
            ("spring deflection", "s (mm)", &self.spring_deflection, 1e3),
            ("leg force", "F (N)", &self.leg_forces, 1.0),
            ("actuator power", "P (W)", &self.leg_power, 1.0),
        ];
        let t_range = span(self.t.iter().copied(), 0.0);
        let keys = [
            Key::line("leg 1 (leading)", PALETTE[0], 3),
            Key::line(&leg2, PALETTE[1], 3),
        ];
        let (k1, k2) = bottom_legend.split_horizontally(360);
        side_legend(&k1, &keys[..1], 8, 80)?;
        side_legend(&k2, &keys[1..], 8, 80)?;
        for (area, (caption, y_desc, data, scale)) in bottom.split_evenly((2, 2)).iter().zip(specs)
        {
            let y1: Vec<f64> = data.iter().map(|v| v[0] * scale).collect();
            let y2: Vec<f64> = data[..self.n2].iter().map(|v| v[1] * scale).collect();
            let y = span(y1.iter().chain(&y2).copied(), 0.08);
            let mut chart = panel(area, caption, t_range.clone(), y)?;
            mesh(&mut chart, "time (s)", y_desc, None)?;
            line(&mut chart, finite_points(&self.t, &y1), PALETTE[0], 2)?;
            line(
                &mut chart,
                finite_points(&self.t[..self.n2], &y2),
                PALETTE[1],
                2,
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_paths() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.25), "1.25");
        assert_eq!(num(5e4), "50000");
        assert_eq!(num(2.2e-4), "2.2e-4");
        assert_eq!(
            with_ext(Path::new("out/fig.v1"), "svg"),
            PathBuf::from("out/fig.v1.svg")
        );
        let s = span([1.0, 1.0], 0.0);
        assert!(s.start < s.end);
        assert_eq!(span([f64::NAN], 0.1), 0.0..1.0);
    }
}
