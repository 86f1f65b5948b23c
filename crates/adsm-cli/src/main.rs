//! `adsm`: solve one ADSM walking problem, or the paper's sweeps, from the command line.
//!
//! Exit codes: 0 converged or acceptable; 2 bad input (invalid parameter, unreadable
//! or invalid `--init` or `--reference` file, clap usage errors); 3 the solve (or any
//! point of a sweep) did not converge (the summary is still printed and `--out` still
//! written); 1 any other failure (e.g. the output file cannot be written).

mod fit_cmd;
mod grid_cmd;
mod grid_parquet;
mod plot_cmd;
mod sweep_cmd;

use adsm_core::io::write_atomic;
use adsm_core::{AdsmError, Globalization, Method, Params, Settings, Solution};
use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Exit code for bad input.
pub(crate) const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for a solve that did not converge.
pub(crate) const EXIT_NOT_CONVERGED: u8 = 3;

#[derive(Parser, Debug)]
#[command(
    name = "adsm",
    version,
    about = "Actuated dissipative spring-mass (ADSM) walking model: trajectory optimization"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Solve one optimal-control problem and print a summary.
    Solve(SolveArgs),
    /// Sweep k, c or alpha (default: the paper's Table 1 values), or all three (--table1).
    Sweep(sweep_cmd::SweepArgs),
    /// Solve the paper's three Fig. 4 best fits (1.0, 1.25, 1.5 m/s) and their r.
    Bestfit(sweep_cmd::BestfitArgs),
    /// Fit k, c and alpha to a measured vGRF curve (fit.json, history.csv).
    Fit(fit_cmd::FitArgs),
    /// Draw a figure (SVG and PNG): vGRF with the reference, trajectory panels, a
    /// sweep's vGRF family or its summary.
    Plot(plot_cmd::PlotArgs),
    /// Solve a product grid k × c × alpha × speed as chains along alpha (or one shard
    /// of it, --shard I/N) into Parquet files.
    Grid(grid_cmd::GridArgs),
    /// Check that a sharded grid run is complete and write it as one Parquet file.
    Merge(grid_cmd::MergeArgs),
}

#[derive(clap::Args, Debug)]
struct SolveArgs {
    /// Walking speed v (m/s). 1.0, 1.25 and 1.5 fill in the paper's step length.
    #[arg(long, default_value_t = 1.25, allow_negative_numbers = true)]
    speed: f64,
    /// Leg stiffness k (N/m).
    #[arg(long, default_value_t = 5e4, allow_negative_numbers = true)]
    k: f64,
    /// Leg damping c (N·s/m²).
    #[arg(long, default_value_t = 2e4, allow_negative_numbers = true)]
    c: f64,
    /// Objective weight alpha in [0, 1]: J = (1 − alpha)·J_w + alpha·J_f.
    #[arg(long, default_value_t = 2.2e-4, allow_negative_numbers = true)]
    alpha: f64,
    /// Step length (m); required at speeds other than 1.0, 1.25, 1.5.
    #[arg(long, allow_negative_numbers = true)]
    step_length: Option<f64>,
    /// Collocation intervals in double support.
    #[arg(long, default_value_t = 20)]
    n_ds: usize,
    /// Collocation intervals in single support.
    #[arg(long, default_value_t = 40)]
    n_ss: usize,
    /// Warm start from a solution JSON file (written by `--out ... --format json`).
    #[arg(long, value_name = "FILE.json")]
    init: Option<PathBuf>,
    /// Write the result to this file (atomically: temp file, then rename).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// What `--out` holds: the full solution (json) or the stance GRF curves (csv).
    #[arg(long, value_enum, default_value_t = Format::Json)]
    format: Format,
    /// Maximal iterations.
    #[arg(long)]
    max_iter: Option<usize>,
    /// Scaled KKT tolerance.
    #[arg(long, allow_negative_numbers = true)]
    tol: Option<f64>,
    /// Step acceptance of the SQP line search.
    #[arg(long, value_enum, default_value_t = GlobalizationArg::Filter)]
    globalization: GlobalizationArg,
    /// Working sets each subproblem tries on the previous one's active set (one LDLᵀ
    /// solve each) before the interior-point solver takes it, where alpha > 0; 0 turns
    /// this off.
    #[arg(long)]
    active_set_rounds: Option<usize>,
    /// The NLP solver: the primal–dual interior point on the NLP itself (one Newton
    /// step per iteration; where it stalls the SQP takes over), or the SQP
    /// (docs/solver.md).
    #[arg(long, value_enum, default_value_t = sweep_cmd::MethodArg::InteriorPoint)]
    method: sweep_cmd::MethodArg,
    /// Starting points (the default guess, alpha and damping homotopies, the other
    /// method's solve, shaped guesses; see docs/multistart.md), solved in parallel, the best kept and every distinct
    /// optimum listed; with --init the warm start is tried too.
    #[arg(long, default_value_t = 1)]
    starts: usize,
    /// Compute the optimum's parametric sensitivities (dJ*/dp, d vgrf_101/dp,
    /// dT_stance/dp for k, c, alpha, speed, step length; docs/fit.md) into the JSON
    /// and a summary on stdout.
    #[arg(long)]
    sensitivities: bool,
    /// Print one line per iteration to stderr.
    #[arg(long)]
    verbose: bool,
}

/// `--globalization` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum GlobalizationArg {
    /// Filter (IPOPT's rules), the l1 merit where the filter rejects.
    Filter,
    /// l1 merit function with Armijo backtracking only.
    Merit,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Format {
    /// Full solution (Solution::to_json).
    Json,
    /// Stance curves: stance_pct,time_s,vgrf_bw,hgrf_bw.
    Csv,
}

/// A failure that maps to an exit code.
pub(crate) enum Failure {
    /// Bad user input (exit 2).
    Input(AdsmError),
    /// A bad flag value, with a message naming the flag (exit 2).
    Usage(String),
    /// Anything else (exit 1).
    Other(anyhow::Error),
}

impl From<AdsmError> for Failure {
    fn from(e: AdsmError) -> Self {
        Failure::Input(e)
    }
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Other(e)
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Solve(args) => run_solve(&args),
        Command::Sweep(args) => sweep_cmd::run_sweep_cmd(&args),
        Command::Bestfit(args) => sweep_cmd::run_bestfit_cmd(&args),
        Command::Fit(args) => fit_cmd::run_fit_cmd(&args),
        Command::Plot(args) => plot_cmd::run_plot_cmd(&args),
        Command::Grid(args) => grid_cmd::run_grid_cmd(&args),
        Command::Merge(args) => grid_cmd::run_merge_cmd(&args),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(Failure::Input(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
        Err(Failure::Usage(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
        Err(Failure::Other(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn build_params(a: &SolveArgs) -> Result<Params, AdsmError> {
    Params::builder()
        .speed(a.speed)
        .k(a.k)
        .c(a.c)
        .alpha(a.alpha)
        .step_length_opt(a.step_length)
        .mesh(a.n_ds, a.n_ss)
        .build()
}

fn build_settings(a: &SolveArgs) -> Result<Settings, AdsmError> {
    let d = Settings::default();
    Settings::builder()
        .max_iter(a.max_iter.unwrap_or(d.max_iter))
        .tol(a.tol.unwrap_or(d.tol))
        .active_set_rounds(a.active_set_rounds.unwrap_or(d.active_set_rounds))
        .globalization(match a.globalization {
            GlobalizationArg::Filter => Globalization::Filter,
            GlobalizationArg::Merit => Globalization::Merit,
        })
        .method(a.method.method())
        .verbose(a.verbose)
        .build()
}

fn read_init(path: &Path) -> Result<Solution, AdsmError> {
    let text = std::fs::read_to_string(path).map_err(|source| AdsmError::Io {
        path: path.display().to_string(),
        source,
    })?;
    Solution::from_json(&text).map_err(|e| match e {
        AdsmError::InvalidGuess(m) => AdsmError::InvalidGuess(format!("{}: {m}", path.display())),
        other => other,
    })
}

fn run_solve(a: &SolveArgs) -> Result<u8, Failure> {
    let params = build_params(a)?;
    let settings = build_settings(a)?;
    let init = a.init.as_deref().map(read_init).transpose()?;
    let mut sol = if a.starts == 1 {
        adsm_core::solve(&params, &settings, init.as_ref())?
    } else {
        adsm_core::solve_starts(&params, &settings, init.as_ref(), a.starts)?
    };
    if a.sensitivities {
        sol.sensitivities = Some(adsm_core::sensitivity::sensitivities(&sol)?);
    }
    print!("{}", summary(&sol));
    if let Some(sens) = &sol.sensitivities {
        print!("{}", sensitivity_summary(sens));
    }
    for (i, o) in sol.optima.iter().enumerate() {
        println!(
            "optimum {:<3} J {:.6}, T_DS {:.4} s, T_stance {:.4} s, peak {:.3} BW, {} peaks, from {} ({} of {} starts)",
            i + 1,
            o.j,
            o.t_ds,
            o.t_stance,
            o.peak_vgrf,
            o.n_peaks,
            o.start,
            o.found,
            a.starts + usize::from(init.is_some())
        );
    }
    if let Some(out) = &a.out {
        let text = match a.format {
            Format::Json => sol.to_json(),
            Format::Csv => sol.curves_csv(),
        };
        write_atomic(out, text.as_bytes()).with_context(|| format!("writing {}", out.display()))?;
        println!("wrote        {}", out.display());
    }
    Ok(if sol.status.is_success() {
        0
    } else {
        EXIT_NOT_CONVERGED
    })
}

/// The sensitivities' lines on stdout: status, then per parameter dJ*/dp, the
/// elasticity (p/J)·dJ/dp, dT_stance/dp and the largest |d vgrf_101/dp|·p.
fn sensitivity_summary(s: &adsm_core::sensitivity::Sensitivities) -> String {
    let mut o = format!(
        "{:<12} {}: {}\n",
        "sensitivity",
        serde_json::to_value(s.status)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default(),
        s.note
    );
    for p in &s.params {
        let vmax = p.dvgrf_101.iter().fold(0.0f64, |a, v| a.max(v.abs())) * p.value;
        o.push_str(&format!(
            "  d/d{:<12} dJ {:+.4e} (chain {:+.4e}), dT_stance {:+.3e} s, max|dvGRF|·{} {:.3e} BW\n",
            p.param, p.dj, p.dj_chain, p.dt_stance, p.param, vmax
        ));
    }
    o
}

/// The readable summary printed to stdout.
fn summary(s: &Solution) -> String {
    let i = &s.info;
    let p = &s.params;
    let mut o = String::new();
    let mut line = |k: &str, v: String| o.push_str(&format!("{k:<12} {v}\n"));
    line(
        "problem",
        format!(
            "speed {} m/s, step length {} m, k {} N/m, c {} N·s/m², alpha {}, mesh ({}, {})",
            p.speed, p.step_length, p.k, p.c, p.alpha, p.mesh.n_ds, p.mesh.n_ss
        ),
    );
    let verdict = if s.status.is_success() {
        ""
    } else {
        " (not converged)"
    };
    line("status", format!("{}{verdict}", s.status));
    line(
        "solved by",
        match i.solved_by {
            Method::Sqp => "SQP".into(),
            Method::InteriorPoint => "interior point on the NLP".into(),
        },
    );
    line("iterations", format!("{}", i.iterations));
    line("QP iters", format!("{}", i.qp_iterations));
    line("J", format!("{:.6}", s.j));
    line("J_w", format!("{:.6} J", s.j_w));
    line("J_f", format!("{:.6} N/s^1.5", s.j_f));
    line("T_DS", format!("{:.4} s", s.t_ds));
    line("T_stance", format!("{:.4} s", s.t_stance));
    line("peak vGRF", format!("{:.4} BW", s.peak_vgrf));
    line("peaks", format!("{}", s.n_peaks));
    line(
        "violation",
        format!(
            "{:.3e} scaled; worst {} = {:.3e} {}",
            i.constraint_violation,
            i.worst_constraint,
            i.worst_violation_physical,
            i.worst_violation_unit
        ),
    );
    line("stationarity", format!("{:.3e}", i.stationarity));
    line("wall time", format!("{:.3} s", i.times.total));
    o
}
