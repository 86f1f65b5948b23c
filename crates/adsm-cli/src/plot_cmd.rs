//! `adsm plot`: the paper's figures from a solution JSON or a sweep's results.json.

use crate::out::outln;
use crate::sweep_cmd::load_spec;
use crate::Failure;
use adsm_cli::plot::{
    write_figure, FamilyFigure, GrfFigure, OptimaFigure, SummaryFigure, TrajectoryFigure,
    MAX_CURVES,
};
use adsm_core::sweep::{SweepParam, SweepResult};
use adsm_core::{AdsmError, Solution};
use clap::ValueEnum;
use std::path::{Path, PathBuf};

/// `adsm plot`.
#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// A solution JSON (`adsm solve --out FILE.json`): kinds grf and trajectory.
    #[arg(long, value_name = "FILE.json", required_unless_present_any = ["sweep", "fit"])]
    solution: Option<PathBuf>,
    /// A fit's directory (`adsm fit --out DIR`): the fitted vGRF over the fit's
    /// reference (mean ± sd).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["solution", "sweep", "kind", "param", "values"])]
    fit: Option<PathBuf>,
    /// A sweep's results.json (or its directory; `adsm sweep --out DIR`): kinds
    /// family, summary and optima.
    #[arg(long, value_name = "DIR/results.json", conflicts_with = "solution")]
    sweep: Option<PathBuf>,
    /// Which figure: grf (Fig. 4), trajectory (Fig. 5), family (Fig. 2), summary
    /// (Fig. 3), optima (J of every distinct optimum per point). Default: grf for --solution, family for --sweep.
    #[arg(long, value_enum)]
    kind: Option<Kind>,
    /// Measured vGRF for grf and family: a CSV file (stance_pct,mean_bw[,sd_bw]) or a
    /// bundled curve, wbds:1.0, wbds:1.25 or wbds:1.5; default: the bundled curve at
    /// the solution's speed (the template curve, labelled as one, at other speeds).
    #[arg(long, value_name = "FILE|wbds:SPEED")]
    reference: Option<String>,
    /// Which sweep of results.json (needed when it holds sweeps of several
    /// parameters, e.g. from --table1).
    #[arg(long, value_parser = parse_param)]
    param: Option<SweepParam>,
    /// family: the parameter values whose curves to draw, comma separated (default:
    /// 6 evenly spaced points).
    #[arg(long, allow_hyphen_values = true)]
    values: Option<String>,
    /// Write PREFIX.svg and PREFIX.png.
    #[arg(long, value_name = "PREFIX")]
    out: PathBuf,
}

/// The figure kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Kind {
    /// vGRF over % stance with the reference (Fig. 4), from --solution.
    Grf,
    /// CoM path, actuator length, spring deflection, leg force, power (Fig. 5), from --solution.
    Trajectory,
    /// The vGRF curves of chosen sweep points (Fig. 2), from --sweep.
    Family,
    /// r, J_w, T_stance, peak vGRF against the swept parameter (Fig. 3), from --sweep.
    Summary,
    /// J of every distinct optimum a multi-start sweep found at each point against the
    /// swept parameter, the kept branch highlighted, from --sweep.
    Optima,
}

fn parse_param(s: &str) -> Result<SweepParam, String> {
    s.parse()
}

fn usage(msg: impl Into<String>) -> Failure {
    Failure::Usage(msg.into())
}

fn read(path: &Path) -> Result<String, Failure> {
    std::fs::read_to_string(path).map_err(|source| {
        Failure::Input(AdsmError::Io {
            path: path.display().to_string(),
            source,
        })
    })
}

fn read_solution(path: &Path) -> Result<Solution, Failure> {
    serde_json::from_str(&read(path)?)
        .map_err(|e| usage(format!("{}: not a solution JSON: {e}", path.display())))
}

/// The sweeps of a results.json (`sweeps` array), or of a directory holding one.
fn read_sweeps(path: &Path) -> Result<Vec<SweepResult>, Failure> {
    let file = if path.is_dir() {
        path.join("results.json")
    } else {
        path.to_path_buf()
    };
    let bad = |e: String| usage(format!("{}: not a sweep results.json: {e}", file.display()));
    let mut v: serde_json::Value =
        serde_json::from_str(&read(&file)?).map_err(|e| bad(e.to_string()))?;
    let sweeps = v
        .get_mut("sweeps")
        .map(serde_json::Value::take)
        .ok_or_else(|| bad("no `sweeps` field".into()))?;
    serde_json::from_value(sweeps).map_err(|e| bad(e.to_string()))
}

fn parse_values(s: &str) -> Result<Vec<f64>, Failure> {
    let v: Vec<f64> = s
        .split(',')
        .enumerate()
        .map(|(i, part)| {
            let part = part.trim();
            part.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    usage(format!(
                        "--values: item {} `{part}` is not a finite number",
                        i + 1
                    ))
                })
        })
        .collect::<Result<_, _>>()?;
    if v.len() > MAX_CURVES {
        return Err(usage(format!(
            "--values: at most {MAX_CURVES} curves per figure, {} given",
            v.len()
        )));
    }
    Ok(v)
}

/// `adsm plot`.
pub fn run_plot_cmd(a: &PlotArgs) -> Result<u8, Failure> {
    let kind = a.kind.unwrap_or(if a.sweep.is_some() {
        Kind::Family
    } else {
        Kind::Grf
    });
    let reference = a.reference.as_deref().map(load_spec).transpose()?;
    if let Some(dir) = &a.fit {
        let (sol, fit_ref) = crate::fit_cmd::read_fit(dir)?;
        let r = reference.unwrap_or(fit_ref);
        for p in write_figure(&GrfFigure::new(&sol, Some(&r)), &a.out)? {
            outln!("wrote {}", p.display());
        }
        return Ok(0);
    }
    let written = match (kind, &a.solution, &a.sweep) {
        (Kind::Grf | Kind::Trajectory, Some(path), _) => {
            if a.param.is_some() || a.values.is_some() {
                return Err(usage("--param and --values apply to --sweep figures only"));
            }
            let sol = read_solution(path)?;
            if kind == Kind::Grf {
                write_figure(&GrfFigure::new(&sol, reference.as_ref()), &a.out)?
            } else {
                if a.reference.is_some() {
                    return Err(usage("--reference applies to --kind grf and family"));
                }
                write_figure(&TrajectoryFigure::new(&sol), &a.out)?
            }
        }
        (Kind::Optima, _, Some(path)) => {
            if a.values.is_some() || a.reference.is_some() {
                return Err(usage("--values and --reference apply to --kind family"));
            }
            let f = OptimaFigure::new(&read_sweeps(path)?, a.param)
                .map_err(|e| usage(format!("{}: {e}", path.display())))?;
            write_figure(&f, &a.out)?
        }
        (Kind::Family | Kind::Summary, _, Some(path)) => {
            let sweeps = read_sweeps(path)?;
            let fig = |e: anyhow::Error| usage(format!("{}: {e}", path.display()));
            if kind == Kind::Family {
                let values = a.values.as_deref().map(parse_values).transpose()?;
                let f = FamilyFigure::new(&sweeps, a.param, values.as_deref(), reference.as_ref())
                    .map_err(fig)?;
                write_figure(&f, &a.out)?
            } else {
                if a.values.is_some() || a.reference.is_some() {
                    return Err(usage(
                        "--values and --reference apply to --kind family (summary uses the sweep's r)",
                    ));
                }
                let f = SummaryFigure::new(&sweeps, a.param).map_err(fig)?;
                write_figure(&f, &a.out)?
            }
        }
        (Kind::Grf | Kind::Trajectory, None, _) => {
            return Err(usage(format!(
                "--kind {}: needs --solution FILE.json",
                kind.to_possible_value().expect("named").get_name()
            )))
        }
        (Kind::Family | Kind::Summary | Kind::Optima, _, None) => {
            return Err(usage(format!(
                "--kind {}: needs --sweep DIR/results.json",
                kind.to_possible_value().expect("named").get_name()
            )))
        }
    };
    for p in written {
        outln!("wrote {}", p.display());
    }
    Ok(0)
}
