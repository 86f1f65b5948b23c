//! The output files of a run: `summary.csv`, `curves.csv`, `results.json`,
//! `timings.csv` and `optima.csv`. Everything but `timings.csv` (wall times) and the timings inside
//! `results.json` is identical across runs and thread counts.

use super::chain::{J_JUMP_REL, TIME_JUMP_S};
use super::optima_report::optima_csv;
use super::rows::{Retry, SweepResult};
use crate::error::AdsmError;
use crate::io::write_atomic;
use crate::sqp::Settings;
#[cfg(doc)]
use crate::summary::Summary;
use serde::Serialize;
use std::path::{Path, PathBuf};

pub(super) fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// Header of `summary.csv` (the summary's columns are [`Summary::csv_header`]).
pub const SUMMARY_HEADER: &str = "param,value,speed,step_length,k,c,alpha,status,iterations,\
total_iterations,j,j_w,j_f,t_ds,t_stance,peak_vgrf,n_peaks,r,rmse,start,retry,model";

/// Header of `timings.csv`.
pub const TIMINGS_HEADER: &str = "param,value,time_s";

/// `summary.csv`: one line per row of every sweep (header [`SUMMARY_HEADER`]).
pub fn summary_csv(results: &[SweepResult]) -> String {
    let mut s = String::from(SUMMARY_HEADER);
    s.push('\n');
    for res in results {
        for r in &res.rows {
            let p = &r.solution.params;
            let retry = match &r.retry {
                Retry::None => String::new(),
                Retry::WarmFailed => "warm_failed".into(),
                Retry::Jump(w) => format!("jump: {w}").replace(',', ";"),
                Retry::Always => "always".into(),
            };
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                r.param,
                r.value,
                p.speed,
                p.step_length,
                p.k,
                p.c,
                p.alpha,
                r.status,
                r.iterations,
                r.total_iterations,
                r.summary.csv(),
                opt(r.r),
                opt(r.rmse),
                r.start,
                retry,
                p.model.label()
            ));
        }
    }
    s
}

/// `timings.csv`: the wall time of every row (s), apart from `summary.csv` so that
/// the summary of a run is reproducible byte for byte.
pub fn timings_csv(results: &[SweepResult]) -> String {
    let mut s = String::from(TIMINGS_HEADER);
    s.push('\n');
    for res in results {
        for r in &res.rows {
            s.push_str(&format!("{},{},{}\n", r.param, r.value, r.time));
        }
    }
    s
}

/// `curves.csv`, long format: `param,value,stance_pct,vgrf_bw` (101 lines per row).
pub fn curves_csv(results: &[SweepResult]) -> String {
    let mut s = String::from("param,value,stance_pct,vgrf_bw\n");
    for res in results {
        for r in &res.rows {
            for (i, v) in r.solution.vgrf_101.iter().enumerate() {
                s.push_str(&format!("{},{},{},{}\n", r.param, r.value, i, v));
            }
        }
    }
    s
}

/// Everything needed to reproduce a run, as written to `results.json`.
#[derive(Serialize)]
pub(super) struct ResultsFile<'a> {
    version: &'static str,
    settings: &'a Settings,
    continuation: Continuation,
    sweeps: &'a [SweepResult],
}

#[derive(Serialize)]
pub(super) struct Continuation {
    j_jump_rel: f64,
    time_jump_s: f64,
}

/// `results.json`: the crate version, the settings, the continuation thresholds and
/// every sweep (spec, reference source, rows with their solutions).
pub fn results_json(results: &[SweepResult], settings: &Settings) -> String {
    serde_json::to_string_pretty(&ResultsFile {
        version: env!("CARGO_PKG_VERSION"),
        settings,
        continuation: Continuation {
            j_jump_rel: J_JUMP_REL,
            time_jump_s: TIME_JUMP_S,
        },
        sweeps: results,
    })
    .expect("results serialize")
}

/// Write `summary.csv`, `curves.csv`, `results.json`, `timings.csv` and
/// `optima.csv` ([`optima_csv`]) into `dir`
/// (created if needed), each atomically. Returns the paths written.
pub fn write_outputs(
    dir: &Path,
    results: &[SweepResult],
    settings: &Settings,
) -> Result<Vec<PathBuf>, AdsmError> {
    let files = [
        ("summary.csv", summary_csv(results)),
        ("curves.csv", curves_csv(results)),
        ("results.json", results_json(results, settings)),
        ("timings.csv", timings_csv(results)),
        ("optima.csv", optima_csv(results)),
    ];
    let mut out = Vec::new();
    for (name, text) in files {
        let p = dir.join(name);
        write_atomic(&p, text.as_bytes())?;
        out.push(p);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::summary::Summary;

    /// The header's summary columns are the summary's own, where its values go.
    #[test]
    fn the_header_holds_the_summary_columns() {
        let at = format!(",total_iterations,{},r,", Summary::csv_header());
        assert!(SUMMARY_HEADER.contains(&at), "{SUMMARY_HEADER}");
    }
}
