//! `adsm`: solve one ADSM walking problem from the command line.
//!
//! Exit codes: 0 converged or acceptable; 2 bad input (invalid parameter, unreadable
//! or invalid `--init` file, clap usage errors); 3 the solve did not converge (the
//! summary is still printed and `--out` still written); 1 any other failure (e.g. the
//! output file cannot be written).

use adsm_core::{AdsmError, Params, Settings, Solution};
use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Exit code for bad input.
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for a solve that did not converge.
const EXIT_NOT_CONVERGED: u8 = 3;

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
    /// Maximal SQP iterations.
    #[arg(long)]
    max_iter: Option<usize>,
    /// Scaled KKT tolerance.
    #[arg(long, allow_negative_numbers = true)]
    tol: Option<f64>,
    /// Print one line per SQP iteration to stderr.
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
enum Failure {
    /// Bad user input (exit 2).
    Input(AdsmError),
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
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(Failure::Input(e)) => {
            eprintln!("error: {e}");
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
    let sol = adsm_core::solve(&params, &settings, init.as_ref())?;
    print!("{}", summary(&sol));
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

/// Write `bytes` to `path` via a temporary file in the same directory and a rename,
/// so a reader never sees a half-written file.
fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let name = path
        .file_name()
        .with_context(|| format!("{} is not a file path", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.tmp.{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> anyhow::Result<()> {
        let mut f =
            std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
