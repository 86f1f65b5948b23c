//! `adsm models`: every model of the family at one speed, side by side, against a
//! measured curve (docs/formulation.md §8): `models.csv` and a figure of each model's
//! vGRF over the reference.

use crate::out::outln;
use crate::problem::SolverArgs;
use crate::sweep_cmd::load_spec;
use crate::{Failure, EXIT_NOT_CONVERGED};
use adsm_cli::plot::{write_figure, FamilyFigure};
use adsm_core::datasets;
use adsm_core::io::write_atomic;
use adsm_core::models::{default_cases, models_csv, run_models, ModelsSpec};
use anyhow::Context;
use std::path::PathBuf;

/// `adsm models`.
#[derive(clap::Args, Debug)]
pub struct ModelsArgs {
    /// Walking speed v (m/s).
    #[arg(long, default_value_t = 1.25, allow_negative_numbers = true)]
    speed: f64,
    /// Step length (m); required at speeds other than 1.0, 1.25, 1.5.
    #[arg(long, allow_negative_numbers = true)]
    step_length: Option<f64>,
    /// The measured curve: a CSV file or wbds:SPEED (default: the bundled curve at the
    /// speed, or the template elsewhere).
    #[arg(long)]
    reference: Option<String>,
    /// Fit each model's own parameters to the reference (adsm, kelvin-voigt: k, c,
    /// alpha; minimal-biped: alpha; slip: k), else solve at each model's default case.
    #[arg(long)]
    fit: bool,
    /// Output directory (models.csv, models.json, models.svg and models.png).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    solver: SolverArgs,
}

/// `adsm models`.
pub fn run_models_cmd(a: &ModelsArgs) -> Result<u8, Failure> {
    if a.solver.model.model.is_some() {
        return Err(Failure::Usage(
            "--model: `adsm models` solves every model of the family".into(),
        ));
    }
    let reference = match &a.reference {
        Some(r) => load_spec(r)?,
        None => datasets::default_reference(a.speed),
    };
    let spec = ModelsSpec {
        speed: a.speed,
        step_length: a.step_length,
        mesh: a.solver.mesh(),
        reference: reference.clone(),
        fit: a.fit,
        settings: a.solver.settings(false)?,
    };
    let results = run_models(&spec, &default_cases(a.speed, adsm_core::L_MAX_DEFAULT))?;
    let rows: Vec<_> = results.iter().map(|(r, _)| r.clone()).collect();
    let csv = models_csv(&rows);
    for r in &rows {
        outln!(
            "{:<14} {:<12} J {:>11.4}  T_DS {:.4} s  peak {:.3} BW  peaks {}  heel strike {:.3} BW  r {:.4}  RMSE {:.4}  ({:.1} s)",
            r.model, r.status.to_string(), r.j, r.t_ds, r.peak_vgrf, r.n_peaks,
            r.heel_strike_vgrf, r.r, r.rmse, r.wall_s
        );
    }
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join("models.csv");
        write_atomic(&path, csv.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        let json =
            serde_json::to_string_pretty(&results.iter().map(|(r, s)| (r, s)).collect::<Vec<_>>())
                .context("serializing the models")?;
        let jpath = dir.join("models.json");
        write_atomic(&jpath, json.as_bytes())
            .with_context(|| format!("writing {}", jpath.display()))?;
        let fig = FamilyFigure {
            title: format!(
                "vGRF per leg, the model family at {} m/s{}",
                a.speed,
                if a.fit {
                    ", each fitted to the reference"
                } else {
                    ""
                }
            ),
            curves: rows
                .iter()
                .zip(&results)
                .map(|(r, (_, s))| {
                    let mut label = format!("{} (r = {:.3})", r.model, r.r);
                    if !r.status.is_success() {
                        label.push_str(&format!(" [{}]", r.status));
                    }
                    (label, s.vgrf_101.clone())
                })
                .collect(),
            reference: Some((format!("reference mean ({})", reference.source), reference)),
        };
        write_figure(&fig, &dir.join("models"))?;
        outln!("wrote        {}", dir.display());
    }
    Ok(if rows.iter().all(|r| r.status.is_success()) {
        0
    } else {
        EXIT_NOT_CONVERGED
    })
}
