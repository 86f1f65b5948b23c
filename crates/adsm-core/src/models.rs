//! The model family side by side (`adsm models`, docs/formulation.md §8): every model
//! solved at one speed on the same mesh and solver, at given parameters or fitted to a
//! measured curve, with each one's summary and its match to the curve.

use crate::error::AdsmError;
use crate::fit::{fit, Bounds, FitParam, FitSpec};
use crate::model::ModelKind;
use crate::params::{Mesh, Params};
use crate::reference::{pearson_r, rmse, Reference};
use crate::solution::Solution;
use crate::sqp::{Settings, Status};
use crate::sweep::FIG4_CASES;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What to run.
#[derive(Clone, Debug)]
pub struct ModelsSpec {
    /// Speed (m/s).
    pub speed: f64,
    /// Step length (m; the paper's at its speeds where `None`).
    pub step_length: Option<f64>,
    /// Mesh.
    pub mesh: Mesh,
    /// The measured curve each model is compared with (and fitted to).
    pub reference: Reference,
    /// Fit each model's own parameters to the reference (else solve at [`default_case`]).
    pub fit: bool,
    /// The solves' settings.
    pub settings: Settings,
}

/// One model's problem: the model and the (k, c, alpha) it reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelCase {
    /// The model.
    pub model: ModelKind,
    /// Stiffness (N/m; ignored by the minimal biped).
    pub k: f64,
    /// Damping (ignored by the minimal biped and the SLIP).
    pub c: f64,
    /// Objective weight.
    pub alpha: f64,
}

/// The parameters each model is solved at without `--fit`: the paper's Fig. 4 best fit
/// at its speeds (k = 5e4, c = 2e4, alpha = 2.2e-4 elsewhere) for the ADSM and the
/// Kelvin–Voigt leg, alpha of the same for the minimal biped, and k = 2e4 (inside the
/// SLIP's walking range at 1.25 m/s) for the SLIP, at rest length L_max.
pub fn default_cases(speed: f64, l_max: f64) -> Vec<ModelCase> {
    let (k, c, alpha) = FIG4_CASES
        .iter()
        .find(|f| (f.0 - speed).abs() < 1e-9)
        .map_or((5e4, 2e4, 2.2e-4), |f| (f.1, f.2, f.3));
    let case = |model, k, c| ModelCase { model, k, c, alpha };
    vec![
        case(ModelKind::Adsm, k, c),
        case(
            ModelKind::KelvinVoigt {
                contact_rate_free: false,
            },
            k,
            c,
        ),
        case(ModelKind::MinimalBiped, k, 0.0),
        case(
            ModelKind::Slip {
                l0: l_max,
                free_k: false,
                free_l0: false,
            },
            2e4,
            0.0,
        ),
    ]
}

/// What a model's fit varies: its own parameters, within bounds where the model walks.
pub fn fit_params(model: &ModelKind) -> (Vec<FitParam>, Bounds) {
    let mut b = Bounds::default();
    match model {
        ModelKind::Adsm | ModelKind::KelvinVoigt { .. } => (FitParam::ALL.to_vec(), b),
        ModelKind::MinimalBiped => (vec![FitParam::Alpha], b),
        // J = alpha·J_f: alpha does not move the optimum; k inside the walking range
        ModelKind::Slip { .. } => {
            b.set(FitParam::K, 4e3, 3.2e4);
            (vec![FitParam::K], b)
        }
    }
}

/// One model's row of `models.csv`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ModelRow {
    /// Model name.
    pub model: String,
    /// The parameters solved (fitted ones at their fitted values).
    pub params: Params,
    /// Solver status.
    pub status: Status,
    /// J.
    pub j: f64,
    /// J_w (J).
    pub j_w: f64,
    /// J_f (N/s^1.5).
    pub j_f: f64,
    /// T_DS (s).
    pub t_ds: f64,
    /// T_stance (s).
    pub t_stance: f64,
    /// Peak vGRF (BW).
    pub peak_vgrf: f64,
    /// vGRF peaks.
    pub n_peaks: usize,
    /// vGRF at heel strike (BW): the force jump a contact may choose.
    pub heel_strike_vgrf: f64,
    /// Pearson r against the reference.
    pub r: f64,
    /// RMSE against the reference (BW).
    pub rmse: f64,
    /// Wall time of the model's solve or fit (s).
    pub wall_s: f64,
}

/// Solve (or fit) every case; a failed model is a row with its status.
pub fn run_models(
    spec: &ModelsSpec,
    cases: &[ModelCase],
) -> Result<Vec<(ModelRow, Solution)>, AdsmError> {
    let mut out = Vec::new();
    for case in cases {
        let t0 = Instant::now();
        let base = Params::builder()
            .speed(spec.speed)
            .step_length_opt(spec.step_length)
            .mesh(spec.mesh.n_ds, spec.mesh.n_ss)
            .k(case.k)
            .c(case.c)
            .alpha(case.alpha)
            .model(case.model)
            .build()?;
        let sol = if spec.fit {
            let (params, bounds) = fit_params(&case.model);
            let fs = FitSpec {
                fit: params,
                bounds,
                settings: spec.settings.clone(),
                ..FitSpec::new(spec.reference.clone(), base.clone())
            };
            match fit(&fs, &mut |_| {})?.solution {
                Some(s) => s,
                None => crate::solve(&base, &spec.settings, None)?,
            }
        } else {
            crate::solve(&base, &spec.settings, None)?
        };
        let row = ModelRow {
            model: case.model.name().to_string(),
            params: sol.params.clone(),
            status: sol.status,
            j: sol.j,
            j_w: sol.j_w,
            j_f: sol.j_f,
            t_ds: sol.t_ds,
            t_stance: sol.t_stance,
            peak_vgrf: sol.peak_vgrf,
            n_peaks: sol.n_peaks,
            // exactly 0 where the leg lands at rest (rounding's ±1e-12 shown as 0)
            heel_strike_vgrf: sol.vgrf.first().map_or(f64::NAN, |&v| {
                if v.abs() < 1e-9 {
                    0.0
                } else {
                    v
                }
            }),
            r: pearson_r(&sol.vgrf_101, &spec.reference),
            rmse: rmse(&sol.vgrf_101, &spec.reference),
            wall_s: t0.elapsed().as_secs_f64(),
        };
        out.push((row, sol));
    }
    Ok(out)
}

/// `models.csv`: one line per model.
pub fn models_csv(rows: &[ModelRow]) -> String {
    let mut s = String::from(
        "model,k,c,alpha,l0,status,j,j_w,j_f,t_ds,t_stance,peak_vgrf,n_peaks,heel_strike_vgrf,r,rmse,wall_s\n",
    );
    for r in rows {
        let (uk, uc) = r.params.model.uses();
        let opt = |used: bool, v: f64| {
            if used {
                format!("{v:e}")
            } else {
                String::new()
            }
        };
        let l0 = match r.params.model {
            ModelKind::Slip { l0, .. } => format!("{l0}"),
            _ => String::new(),
        };
        s.push_str(&format!(
            "{},{},{},{:e},{},{},{},{},{},{},{},{},{},{},{},{},{:.3}\n",
            r.model,
            opt(uk, r.params.k),
            opt(uc, r.params.c),
            r.params.alpha,
            l0,
            r.status,
            r.j,
            r.j_w,
            r.j_f,
            r.t_ds,
            r.t_stance,
            r.peak_vgrf,
            r.n_peaks,
            r.heel_strike_vgrf,
            r.r,
            r.rmse,
            r.wall_s
        ));
    }
    s
}
