//! `adsm`: solve one ADSM walking problem, or the paper's sweeps, from the command line.
//!
//! Exit codes: 0 converged or acceptable; 2 bad input (invalid parameter, unreadable
//! or invalid `--init` or `--reference` file, clap usage errors); 3 the solve (or any
//! point of a sweep) did not converge (the summary is still printed and `--out` still
//! written); 1 any other failure (e.g. the output file cannot be written).

mod fit_cmd;
mod grid_cmd;
mod grid_parquet;
mod models_cmd;
mod out;
mod plot_cmd;
mod problem;
mod summary_fmt;
mod sweep_cmd;

use adsm_core::io::write_atomic;
use adsm_core::{AdsmError, Method, Solution};
use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};
use out::{out, outln};
use problem::ProblemArgs;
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
    /// Solve (or fit) every model of the family at one speed, side by side against a
    /// measured curve: models.csv and a figure.
    Models(models_cmd::ModelsArgs),
}

#[derive(clap::Args, Debug)]
#[command(
    mut_arg("speed", |a| a.default_value(problem::DEFAULT_SPEED)),
    mut_arg("k", |a| a.default_value(problem::DEFAULT_K)),
    mut_arg("c", |a| a.default_value(problem::DEFAULT_C)),
    mut_arg("alpha", |a| a.default_value(problem::DEFAULT_ALPHA)),
    mut_arg("starts", |a| a.help(
        "Starting points (the default guess, alpha and damping homotopies, the other \
         method's solve, shaped guesses; see docs/multistart.md), solved in parallel, the \
         best kept and every distinct optimum listed; with --init the warm start is tried \
         too"
    )),
)]
struct SolveArgs {
    #[command(flatten)]
    problem: ProblemArgs,
    /// Warm start from a solution JSON file (written by `--out ... --format json`).
    #[arg(long, value_name = "FILE.json")]
    init: Option<PathBuf>,
    /// Write the result to this file (atomically: temp file, then rename).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// What `--out` holds: the full solution (json) or the stance GRF curves (csv).
    #[arg(long, value_enum, default_value_t = Format::Json)]
    format: Format,
    /// Compute the optimum's parametric sensitivities (dJ*/dp, d vgrf_101/dp,
    /// dT_stance/dp for k, c, alpha, speed, step length; docs/fit.md) into the JSON
    /// and a summary on stdout.
    #[arg(long)]
    sensitivities: bool,
    /// Print one line per iteration to stderr.
    #[arg(long)]
    verbose: bool,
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
        Command::Models(args) => models_cmd::run_models_cmd(&args),
    };
    match result {
        Ok(code) => out::status(code),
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
    let params = a.problem.params()?;
    let settings = a.problem.solver.settings(a.verbose)?;
    let starts = a.problem.solver.starts();
    let init = a.init.as_deref().map(read_init).transpose()?;
    let mut sol = if starts == 1 {
        adsm_core::solve(&params, &settings, init.as_ref())?
    } else {
        adsm_core::solve_starts(&params, &settings, init.as_ref(), starts)?
    };
    if a.sensitivities {
        sol.sensitivities = Some(adsm_core::sensitivity::sensitivities(&sol)?);
    }
    out!("{}", summary(&sol));
    if let Some(sens) = &sol.sensitivities {
        out!("{}", sensitivity_summary(sens));
    }
    for (i, o) in sol.optima.iter().enumerate() {
        outln!(
            "optimum {:<3} {}, from {} ({} of {} starts)",
            i + 1,
            summary_fmt::brief(&o.summary),
            o.start,
            o.found,
            starts + usize::from(init.is_some())
        );
    }
    if let Some(out) = &a.out {
        let text = match a.format {
            Format::Json => sol.to_json(),
            Format::Csv => sol.curves_csv(),
        };
        write_atomic(out, text.as_bytes()).with_context(|| format!("writing {}", out.display()))?;
        outln!("wrote        {}", out.display());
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

/// A model of the family and its parameters, each one it reads.
fn model_line(p: &adsm_core::Params) -> String {
    use adsm_core::ModelKind;
    let (uses_k, uses_c) = p.model.uses();
    let mut o = format!(
        "{}: speed {} m/s, step length {} m",
        p.model.name(),
        p.speed,
        p.step_length
    );
    if uses_k {
        o.push_str(&format!(", k {} N/m", p.k));
    }
    if uses_c {
        o.push_str(&format!(", c {} N·s/m²", p.c));
    }
    match p.model {
        ModelKind::KelvinVoigt { contact_rate_free } => o.push_str(if contact_rate_free {
            ", contact rate free"
        } else {
            ", contact rate fixed"
        }),
        ModelKind::Slip {
            l0,
            free_k,
            free_l0,
        } => {
            o.push_str(&format!(", l0 {l0} m"));
            if free_k || free_l0 {
                let free: Vec<&str> = [(free_k, "k"), (free_l0, "l0")]
                    .iter()
                    .filter(|f| f.0)
                    .map(|f| f.1)
                    .collect();
                o.push_str(&format!(" (free: {})", free.join(", ")));
            }
        }
        _ => {}
    }
    o.push_str(&format!(
        ", alpha {}, mesh ({}, {})",
        p.alpha, p.mesh.n_ds, p.mesh.n_ss
    ));
    o
}

/// The readable summary printed to stdout.
fn summary(s: &Solution) -> String {
    let i = &s.info;
    let p = &s.params;
    let mut o = String::new();
    let mut line = |k: &str, v: String| o.push_str(&format!("{k:<12} {v}\n"));
    if p.model.is_adsm() {
        line(
            "problem",
            format!(
                "speed {} m/s, step length {} m, k {} N/m, c {} N·s/m², alpha {}, mesh ({}, {})",
                p.speed, p.step_length, p.k, p.c, p.alpha, p.mesh.n_ds, p.mesh.n_ss
            ),
        );
    } else {
        line("model", model_line(p));
    }
    let verdict = if s.status.is_success() {
        ""
    } else {
        " (not converged)"
    };
    line("status", format!("{}{verdict}", s.status));
    if s.status == adsm_core::Status::Infeasible {
        line(
            "smallest",
            format!(
                "violation reached {:.3e} scaled: no feasible point found",
                i.smallest_violation
            ),
        );
    }
    line(
        "solved by",
        match i.solved_by {
            Method::Sqp => "SQP".into(),
            Method::InteriorPoint => "interior point on the NLP".into(),
        },
    );
    line("iterations", format!("{}", i.iterations));
    line("QP iters", format!("{}", i.qp_iterations));
    for (k, v) in summary_fmt::lines(&s.summary()) {
        line(k, v);
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// Every subcommand builds (each `mut_arg` names a flag it has) and passes clap's
    /// own checks.
    #[test]
    fn the_command_line_is_well_formed() {
        Cli::command().debug_assert();
    }

    /// Every command of the README's tour parses (without running it).
    #[test]
    fn the_readme_commands_parse() {
        let readme = include_str!("../../../README.md");
        let mut n = 0;
        let mut in_code = false;
        for line in readme.lines() {
            if line.starts_with("```") {
                in_code = !in_code;
            }
            if !in_code || !line.starts_with("adsm ") {
                continue;
            }
            let cmd = line.split(" #").next().unwrap();
            if cmd.contains("...") || cmd.contains('$') {
                continue;
            }
            let args: Vec<&str> = cmd.split_whitespace().collect();
            if let Err(e) = Cli::try_parse_from(&args) {
                panic!("{cmd}: {e}");
            }
            n += 1;
        }
        assert!(n >= 6, "{n} commands");
    }

    /// The shared flags have each subcommand's defaults.
    #[test]
    fn each_subcommand_has_its_defaults() {
        let parse = |args: &[&str]| Cli::try_parse_from(args).unwrap().command;
        let Command::Solve(s) = parse(&["adsm", "solve"]) else {
            panic!()
        };
        let p = s.problem.params().unwrap();
        assert_eq!((p.speed, p.k, p.c, p.alpha), (1.25, 5e4, 2e4, 2.2e-4));
        assert_eq!(s.problem.solver.starts(), 1);
        let Command::Sweep(s) = parse(&["adsm", "sweep", "--param", "k"]) else {
            panic!()
        };
        assert_eq!(s.problem.k, None, "held at the Table 1 value");
        let fit = ["adsm", "fit", "--reference", "wbds:1.25", "--speed", "1.5"];
        let Command::Fit(f) = parse(&fit) else {
            panic!()
        };
        let p = f.problem.params().unwrap();
        assert_eq!((p.speed, p.step_length, p.k), (1.5, 0.69, 5e4));
        assert_eq!(f.problem.solver.starts_given(), None);
        assert!(Cli::try_parse_from(["adsm", "fit", "--reference", "wbds:1.25"]).is_err());
    }
}
