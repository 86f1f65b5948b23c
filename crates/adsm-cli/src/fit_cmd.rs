//! `adsm fit`: identify k, c and alpha from a measured vGRF curve.

use crate::out::outln;
use crate::problem::{self, ProblemArgs};
use crate::{Failure, EXIT_NOT_CONVERGED};
use adsm_core::datasets;
use adsm_core::fit::{
    fit, reference_stance_time_of, Bounds, Evaluation, FitParam, FitSpec, FitStatus, Metric,
};
use adsm_core::io::write_atomic;
use adsm_core::reference::Reference;
use adsm_core::{AdsmError, Solution};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// `--metric` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MetricArg {
    /// Pearson r (the curve's shape).
    R,
    /// RMSE in BW (shape and magnitude).
    Rmse,
}

/// `adsm fit`.
#[derive(clap::Args, Debug)]
#[command(
    mut_arg("speed", |a| a.required(true)),
    mut_arg("k", |a| a
        .help("Leg stiffness k (N/m) where not fitted")
        .default_value(problem::DEFAULT_K)),
    mut_arg("c", |a| a
        .help("Leg damping c (N·s/m²) where not fitted")
        .default_value(problem::DEFAULT_C)),
    mut_arg("alpha", |a| a
        .help("Objective weight alpha where not fitted")
        .default_value(problem::DEFAULT_ALPHA)),
    // no inner multi-start: `--starts` (the outer starts before --fit-starts) is refused
    mut_arg("starts", |a| a.default_value(None).hide(true)),
)]
pub struct FitArgs {
    /// The measured curve: a CSV file (stance_pct, mean_bw[, sd_bw]) or wbds:SPEED.
    #[arg(long, value_name = "FILE|wbds:SPEED")]
    reference: String,
    /// The parameters fitted, comma-separated (k, c, alpha).
    #[arg(long, default_value = "k,c,alpha")]
    fit: String,
    /// Bounds NAME=LO:HI, comma-separated, over the defaults k=1e3:2e5,c=0:1e5,alpha=0:1e-2.
    #[arg(long, default_value = "")]
    bounds: String,
    /// The match: Pearson r or RMSE.
    #[arg(long, value_enum, default_value_t = MetricArg::R)]
    metric: MetricArg,
    /// Starts of the fit's outer loop (Nelder–Mead; 1..=8, a fixed deterministic list).
    #[arg(long, default_value_t = 3)]
    fit_starts: usize,
    /// Nelder–Mead iterations per start at most.
    #[arg(long, default_value_t = 40)]
    iters_per_start: u64,
    /// Directory for fit.json and history.csv (written atomically).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) problem: ProblemArgs,
}

fn spec_from(a: &FitArgs) -> Result<FitSpec, Failure> {
    let fit = a
        .fit
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(FitParam::parse)
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::Usage)?;
    let bounds = Bounds::parse(&a.bounds).map_err(Failure::Usage)?;
    let solver = &a.problem.solver;
    if let Some(n) = solver.starts_given() {
        return Err(Failure::Usage(format!(
            "--starts {n}: adsm fit has no multi-start of its inner solves; the fit's \
             outer (Nelder–Mead) starts are --fit-starts (formerly --starts), e.g. \
             --fit-starts {n}"
        )));
    }
    let base = a.problem.params()?;
    let reference = datasets::reference(&a.reference)?;
    let mut spec = FitSpec::new(reference, base);
    spec.reference_stance_time = reference_stance_time_of(&spec.reference.source);
    spec.fit = fit;
    spec.bounds = bounds;
    spec.metric = match a.metric {
        MetricArg::R => Metric::R,
        MetricArg::Rmse => Metric::Rmse,
    };
    spec.starts = a.fit_starts;
    spec.iters_per_start = a.iters_per_start;
    spec.settings = solver.settings(false)?;
    spec.validate()?;
    Ok(spec)
}

/// Run `adsm fit`.
pub fn run_fit_cmd(a: &FitArgs) -> Result<u8, Failure> {
    let spec = spec_from(a)?;
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template("{elapsed_precise} {spinner} {pos} solves, {msg}")
                .expect("valid template"),
        );
        b
    });
    let mut best = f64::NEG_INFINITY;
    let mut on_eval = |e: &Evaluation| {
        if e.r > best {
            best = e.r;
        }
        if let Some(b) = &bar {
            b.inc(1);
            b.set_message(format!("start {}, best r {best:.4}", e.start + 1));
        }
    };
    let res = fit(&spec, &mut on_eval).map_err(|e: AdsmError| Failure::Input(e))?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let p = &res.params;
    outln!("reference    {}", res.reference);
    outln!(
        "status       {:?} (inner solve {})",
        res.status,
        res.solve_status
    );
    outln!("k            {:.6e} N/m", p.k);
    outln!("c            {:.6e} N·s/m²", p.c);
    outln!("alpha        {:.6e}", p.alpha);
    outln!("r            {:.4}", res.r);
    outln!("RMSE         {:.4} BW", res.rmse);
    match res.t_stance_reference {
        Some(t) => outln!(
            "stance time  {:.4} s model, {t:.4} s reference",
            res.t_stance_model
        ),
        None => outln!("stance time  {:.4} s model", res.t_stance_model),
    }
    outln!(
        "KKT          violation {:.3e}, stationarity {:.3e} (scaled)",
        res.constraint_violation,
        res.stationarity
    );
    for u in &res.uncertainty {
        outln!(
            "r − 0.001    {} in [{:.4e}, {:.4e}]{}",
            u.param.name(),
            u.lower,
            u.upper,
            if u.identifiable {
                ""
            } else {
                " (not identifiable)"
            }
        );
    }
    if let Some(lin) = &res.sensitivity_uncertainty {
        for u in &lin.params {
            outln!(
                "sensitivity  {} in [{:.4e}, {:.4e}] others re-fitted, [{:.4e}, {:.4e}] held{}",
                u.param.name(),
                u.lower,
                u.upper,
                u.lower_held,
                u.upper_held,
                if u.identifiable {
                    ""
                } else {
                    " (not identifiable)"
                }
            );
        }
    }
    outln!("solves       {} in {:.1} s", res.evaluations, res.wall_s);
    if let Some(dir) = &a.out {
        let j = dir.join("fit.json");
        write_atomic(&j, res.to_json().as_bytes())
            .with_context(|| format!("writing {}", j.display()))?;
        let h = dir.join("history.csv");
        write_atomic(&h, res.history_csv().as_bytes())
            .with_context(|| format!("writing {}", h.display()))?;
        outln!("wrote        {} and {}", j.display(), h.display());
    }
    Ok(if res.status == FitStatus::NoSolution {
        EXIT_NOT_CONVERGED
    } else {
        0
    })
}

/// For `adsm plot --fit DIR`: the fitted solution of `DIR/fit.json` and the fit's
/// reference.
pub fn read_fit(dir: &Path) -> Result<(Solution, Reference), Failure> {
    let file = dir.join("fit.json");
    let text = std::fs::read_to_string(&file).map_err(|source| {
        Failure::Input(AdsmError::Io {
            path: file.display().to_string(),
            source,
        })
    })?;
    let bad = |m: String| Failure::Usage(format!("{}: not a fit.json: {m}", file.display()));
    let mut v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let sol = v
        .get_mut("solution")
        .map(serde_json::Value::take)
        .filter(|s| !s.is_null())
        .ok_or_else(|| bad("no fitted solution (status no_solution)".into()))?;
    let sol: Solution = serde_json::from_value(sol).map_err(|e| bad(e.to_string()))?;
    let spec = v["reference"]
        .as_str()
        .ok_or_else(|| bad("no `reference` field".into()))?;
    Ok((sol, datasets::reference(spec)?))
}
