//! Measured (or template) per-leg vertical GRF over stance, and the comparison of a
//! model curve with it (docs/formulation.md §6): Pearson r and RMSE over 101 points of % stance.
//!
//! A reference file is CSV: lines starting with `#` are comments, blank lines are
//! skipped, the first other line is the header, which must name the columns
//! `stance_pct` and `mean_bw` and may name `sd_bw` (other columns are ignored).
//! `stance_pct` must be strictly increasing within [0, 100]; every value used must be
//! a finite number; at least two data rows are needed. This is the shape of the
//! bundled treadmill data in `data/wbds/vgrf_*.csv` ([`crate::datasets`]).
//!
//! Where no reference is given the project uses the bundled measured curve at that
//! speed ([`crate::datasets::default_reference`]), and at other speeds [`template`]:
//! a curve per speed built from documented landmarks of normal walking, labelled as
//! a template.

use crate::error::AdsmError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A per-leg vertical GRF curve over stance, in body weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// % stance, strictly increasing, within [0, 100].
    pub stance_pct: Vec<f64>,
    /// Mean vertical GRF (BW) at each `stance_pct`.
    pub mean_bw: Vec<f64>,
    /// Standard deviation (BW), if the file has the column.
    pub sd_bw: Option<Vec<f64>>,
    /// Where the curve comes from (a file path, or the template's description).
    pub source: String,
}

impl Reference {
    /// Whether this is a generated template rather than a measurement.
    pub fn is_template(&self) -> bool {
        self.source.starts_with(TEMPLATE_LABEL)
    }

    /// The mean curve resampled linearly at 0, 1, …, 100 % stance (clamped to the
    /// first / last value outside the file's range).
    pub fn resampled_101(&self) -> Vec<f64> {
        let at: Vec<f64> = (0..=100).map(f64::from).collect();
        crate::solution::resample(&self.stance_pct, &self.mean_bw, &at)
    }
}

fn err(path: &str, line: usize, message: impl Into<String>) -> AdsmError {
    AdsmError::Reference {
        path: path.to_string(),
        line,
        message: message.into(),
    }
}

/// Read a reference CSV file (see the module documentation for the format).
pub fn load_reference(path: impl AsRef<Path>) -> Result<Reference, AdsmError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| AdsmError::Io {
        path: path.display().to_string(),
        source,
    })?;
    parse_reference(&text, &path.display().to_string())
}

/// The header's columns: stance_pct, mean_bw and (optional) sd_bw.
fn header_columns(
    fields: &[String],
    source: &str,
    line_no: usize,
) -> Result<(usize, usize, Option<usize>), AdsmError> {
    let find = |name: &str| -> Result<Option<usize>, AdsmError> {
        let hits: Vec<usize> = fields
            .iter()
            .enumerate()
            .filter(|(_, f)| f.as_str() == name)
            .map(|(j, _)| j)
            .collect();
        match hits.len() {
            0 => Ok(None),
            1 => Ok(Some(hits[0])),
            _ => Err(err(
                source,
                line_no,
                format!("header names column `{name}` more than once"),
            )),
        }
    };
    let need = |name: &str| -> Result<usize, AdsmError> {
        find(name)?.ok_or_else(|| {
            err(
                source,
                line_no,
                format!(
                    "missing column `{name}` in header (found: {}); \
                     need stance_pct, mean_bw and optionally sd_bw",
                    fields.join(", ")
                ),
            )
        })
    };
    Ok((need("stance_pct")?, need("mean_bw")?, find("sd_bw")?))
}

/// One data row: (stance_pct, mean_bw, sd_bw), checked against the header and the
/// previous row's stance_pct.
fn data_row(
    fields: &[String],
    names: &[String],
    cols: (usize, usize, Option<usize>),
    prev: Option<f64>,
    source: &str,
    line_no: usize,
) -> Result<(f64, f64, Option<f64>), AdsmError> {
    if fields.len() != names.len() {
        return Err(err(
            source,
            line_no,
            format!(
                "{} fields, but the header has {} columns",
                fields.len(),
                names.len()
            ),
        ));
    }
    let num = |j: usize| -> Result<f64, AdsmError> {
        let s = &fields[j];
        let v: f64 = s.parse().map_err(|_| {
            err(
                source,
                line_no,
                format!("column `{}`: `{s}` is not a number", names[j]),
            )
        })?;
        if !v.is_finite() {
            return Err(err(
                source,
                line_no,
                format!("column `{}`: `{s}` is not finite", names[j]),
            ));
        }
        Ok(v)
    };
    let p = num(cols.0)?;
    let m = num(cols.1)?;
    if !(0.0..=100.0).contains(&p) {
        return Err(err(
            source,
            line_no,
            format!("stance_pct = {p} is outside [0, 100]"),
        ));
    }
    if let Some(prev) = prev {
        if p <= prev {
            return Err(err(
                source,
                line_no,
                format!("stance_pct = {p} is not greater than the previous row's {prev}"),
            ));
        }
    }
    let s = match cols.2 {
        Some(js) => {
            let s = num(js)?;
            if s < 0.0 {
                return Err(err(source, line_no, format!("sd_bw = {s} is negative")));
            }
            Some(s)
        }
        None => None,
    };
    Ok((p, m, s))
}

/// Parse reference CSV text; `source` names it in errors and in [`Reference::source`].
pub fn parse_reference(text: &str, source: &str) -> Result<Reference, AdsmError> {
    let mut header: Option<(usize, Vec<String>)> = None;
    let mut cols = (0usize, 0usize, None::<usize>);
    let mut pct = Vec::new();
    let mut mean = Vec::new();
    let mut sd = Vec::new();
    let mut last_line = 0;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<String> = line
            .split(',')
            .map(|f| f.trim().trim_matches('"').to_string())
            .collect();
        let Some((_, names)) = &header else {
            cols = header_columns(&fields, source, line_no)?;
            header = Some((line_no, fields));
            continue;
        };
        let (p, m, s) = data_row(&fields, names, cols, pct.last().copied(), source, line_no)?;
        if let Some(s) = s {
            sd.push(s);
        }
        pct.push(p);
        mean.push(m);
        last_line = line_no;
    }
    let Some((header_line, _)) = header else {
        return Err(err(
            source,
            0,
            "empty file: no header line (expected stance_pct,mean_bw[,sd_bw])",
        ));
    };
    if pct.len() < 2 {
        return Err(err(
            source,
            if pct.is_empty() {
                header_line
            } else {
                last_line
            },
            format!("{} data row(s); at least 2 are needed", pct.len()),
        ));
    }
    Ok(Reference {
        stance_pct: pct,
        mean_bw: mean,
        sd_bw: cols.2.map(|_| sd),
        source: source.to_string(),
    })
}

/// Pearson correlation of two equally long series (NaN if a series is constant or
/// the lengths differ or are below 2).
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() || a.len() < 2 {
        return f64::NAN;
    }
    let n = a.len() as f64;
    let ma = a.iter().sum::<f64>() / n;
    let mb = b.iter().sum::<f64>() / n;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (x - ma, y - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    if saa <= 0.0 || sbb <= 0.0 {
        return f64::NAN;
    }
    sab / (saa.sqrt() * sbb.sqrt())
}

/// Pearson r between a model curve at 0, 1, …, 100 % stance (e.g.
/// [`crate::Solution::vgrf_101`]) and the reference resampled to the same points.
/// NaN if `model_101` does not have 101 points or a curve is constant.
pub fn pearson_r(model_101: &[f64], reference: &Reference) -> f64 {
    if model_101.len() != 101 {
        return f64::NAN;
    }
    pearson(model_101, &reference.resampled_101())
}

/// Root-mean-square difference (BW) between a 101-point model curve and the
/// reference resampled to 0, 1, …, 100 % stance. NaN if `model_101` is not 101 long.
pub fn rmse(model_101: &[f64], reference: &Reference) -> f64 {
    if model_101.len() != 101 {
        return f64::NAN;
    }
    let r = reference.resampled_101();
    let ss: f64 = model_101.iter().zip(&r).map(|(m, y)| (m - y).powi(2)).sum();
    (ss / 101.0).sqrt()
}

/// Prefix of every template's [`Reference::source`].
pub const TEMPLATE_LABEL: &str = "TEMPLATE, not measured";

/// Landmarks of the template at one speed: (% stance, BW) of the first peak, the
/// mid-stance trough and the second peak.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landmarks {
    /// Speed (m/s).
    pub speed: f64,
    /// First (loading) peak: (% stance, BW).
    pub peak1: (f64, f64),
    /// Mid-stance trough: (% stance, BW).
    pub trough: (f64, f64),
    /// Second (push-off) peak: (% stance, BW).
    pub peak2: (f64, f64),
}

/// The template landmarks at the paper's three speeds. Textbook values for the
/// per-leg vertical GRF of normal adult walking (the familiar "M" shape: two peaks
/// of about 1.0–1.2 BW near 20–25 % and 75–80 % of stance and a trough of about
/// 0.65–0.8 BW near mid-stance). With speed the peaks rise, move outwards, and the
/// trough deepens. Rounded, generic figures (not fitted to any dataset); the
/// curve is 0 BW at 0 % and 100 %.
pub const TEMPLATE_LANDMARKS: [Landmarks; 3] = [
    Landmarks {
        speed: 1.00,
        peak1: (25.0, 1.03),
        trough: (50.0, 0.80),
        peak2: (75.0, 1.03),
    },
    Landmarks {
        speed: 1.25,
        peak1: (24.0, 1.08),
        trough: (50.0, 0.76),
        peak2: (76.0, 1.06),
    },
    Landmarks {
        speed: 1.50,
        peak1: (22.0, 1.15),
        trough: (50.0, 0.68),
        peak2: (78.0, 1.10),
    },
];

/// Landmarks at `speed`: linear interpolation between [`TEMPLATE_LANDMARKS`],
/// clamped to the first / last speed outside 1.0–1.5 m/s.
pub fn template_landmarks(speed: f64) -> Landmarks {
    let t = &TEMPLATE_LANDMARKS;
    if !(speed > t[0].speed) {
        return Landmarks { speed, ..t[0] };
    }
    if speed >= t[2].speed {
        return Landmarks { speed, ..t[2] };
    }
    let i = if speed < t[1].speed { 0 } else { 1 };
    let a = (speed - t[i].speed) / (t[i + 1].speed - t[i].speed);
    let mix = |p: (f64, f64), q: (f64, f64)| (p.0 + a * (q.0 - p.0), p.1 + a * (q.1 - p.1));
    Landmarks {
        speed,
        peak1: mix(t[i].peak1, t[i + 1].peak1),
        trough: mix(t[i].trough, t[i + 1].trough),
        peak2: mix(t[i].peak2, t[i + 1].peak2),
    }
}

/// The template curve at `speed` on 0, 1, …, 100 % stance: a monotone piecewise
/// cubic Hermite interpolant (Fritsch–Carlson, as PCHIP) through (0 %, 0),
/// the first peak, the trough, the second peak and (100 %, 0). Being monotone
/// between landmarks it has zero slope at the peaks and the trough, is C¹, and
/// has no overshoot. Its `source` starts with [`TEMPLATE_LABEL`].
pub fn template(speed: f64) -> Reference {
    let l = template_landmarks(speed);
    let xs = [0.0, l.peak1.0, l.trough.0, l.peak2.0, 100.0];
    let ys = [0.0, l.peak1.1, l.trough.1, l.peak2.1, 0.0];
    let stance_pct: Vec<f64> = (0..=100).map(f64::from).collect();
    let mean_bw = pchip(&xs, &ys, &stance_pct);
    Reference {
        stance_pct,
        mean_bw,
        sd_bw: None,
        source: format!(
            "{TEMPLATE_LABEL}: generic normal-walking vGRF at {speed} m/s, PCHIP through \
             0 BW at 0 %, peak {:.2} BW at {:.0} %, trough {:.2} BW at {:.0} %, \
             peak {:.2} BW at {:.0} %, 0 BW at 100 %",
            l.peak1.1, l.peak1.0, l.trough.1, l.trough.0, l.peak2.1, l.peak2.0
        ),
    }
}

/// Monotone piecewise cubic Hermite interpolation (Fritsch–Carlson slopes with the
/// usual three-point end conditions), evaluated at `at` (clamped to the ends).
fn pchip(xs: &[f64], ys: &[f64], at: &[f64]) -> Vec<f64> {
    let n = xs.len();
    let h: Vec<f64> = (0..n - 1).map(|i| xs[i + 1] - xs[i]).collect();
    let del: Vec<f64> = (0..n - 1).map(|i| (ys[i + 1] - ys[i]) / h[i]).collect();
    let mut d = vec![0.0; n];
    for i in 1..n - 1 {
        if del[i - 1] * del[i] > 0.0 {
            let w1 = 2.0 * h[i] + h[i - 1];
            let w2 = h[i] + 2.0 * h[i - 1];
            d[i] = (w1 + w2) / (w1 / del[i - 1] + w2 / del[i]);
        }
    }
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if s * d0 <= 0.0 {
            0.0
        } else if d0 * d1 <= 0.0 && s.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            s
        }
    };
    d[0] = end(h[0], h[1], del[0], del[1]);
    d[n - 1] = end(h[n - 2], h[n - 3], del[n - 2], del[n - 3]);
    at.iter()
        .map(|&q| {
            let q = q.clamp(xs[0], xs[n - 1]);
            let i = (xs.partition_point(|&v| v <= q).max(1) - 1).min(n - 2);
            let t = (q - xs[i]) / h[i];
            let (t2, t3) = (t * t, t * t * t);
            let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
            let h10 = t3 - 2.0 * t2 + t;
            let h01 = -2.0 * t3 + 3.0 * t2;
            let h11 = t3 - t2;
            h00 * ys[i] + h10 * h[i] * d[i] + h01 * ys[i + 1] + h11 * h[i] * d[i + 1]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn template_has_the_landmarks() {
        for l in TEMPLATE_LANDMARKS {
            let t = template(l.speed);
            assert!(t.is_template());
            assert_eq!(t.mean_bw.len(), 101);
            assert_eq!(t.mean_bw[0], 0.0);
            assert!(t.mean_bw[100].abs() < 1e-12);
            for (x, y) in [l.peak1, l.trough, l.peak2] {
                assert!((t.mean_bw[x as usize] - y).abs() < 1e-12);
            }
            // two peaks, never negative, never above the higher peak
            assert_eq!(crate::solution::count_peaks(&t.mean_bw, 0.02), 2);
            let top = l.peak1.1.max(l.peak2.1);
            assert!(t.mean_bw.iter().all(|&v| (0.0..=top + 1e-12).contains(&v)));
        }
    }

    #[test]
    fn template_between_speeds_interpolates() {
        let l = template_landmarks(1.125);
        assert!((l.peak1.1 - 0.5 * (1.03 + 1.08)).abs() < 1e-12);
        assert_eq!(template_landmarks(0.5).peak1, TEMPLATE_LANDMARKS[0].peak1);
        assert_eq!(template_landmarks(2.0).peak2, TEMPLATE_LANDMARKS[2].peak2);
    }

    #[test]
    fn parse_minimal() {
        let r = parse_reference("# c\nstance_pct,mean_bw\n0,0\n100,1\n", "x").unwrap();
        assert_eq!(r.stance_pct, vec![0.0, 100.0]);
        assert!(r.sd_bw.is_none());
        let v = r.resampled_101();
        assert!((v[37] - 0.37).abs() < 1e-12);
    }
}
