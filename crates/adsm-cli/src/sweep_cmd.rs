//! `adsm sweep` and `adsm bestfit`: the paper's Table 1 sweeps and Fig. 4 best fits.

use crate::out::{out, outln};
use crate::problem::{self, ProblemArgs, SolverArgs};
use crate::{summary_fmt, Failure};
use adsm_core::datasets;
use adsm_core::reference::{load_reference, Reference};
use adsm_core::sweep::{
    run_sweeps_checkpointed, table1_held, table1_values, with_threads, write_outputs, Checkpoint,
    Guard, PointEvent, SweepParam, SweepResult, SweepRow, SweepSpec, FIG4_CASES, TABLE1_SPEED,
    TABLE1_STEP_LENGTH,
};
use adsm_core::{Method, Params, Settings};

/// `--guard` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum GuardArg {
    /// Solve cold too when the warm solve failed or J, T_DS or T_stance jumped.
    Jumps,
    /// Solve every warm point cold too and keep the lower J.
    Always,
}

impl From<GuardArg> for Guard {
    fn from(g: GuardArg) -> Guard {
        match g {
            GuardArg::Jumps => Guard::Jumps,
            GuardArg::Always => Guard::Always,
        }
    }
}
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Continuation and thread options shared by `sweep`, `bestfit` and `grid`.
#[derive(clap::Args, Debug)]
pub struct ChainOpts {
    /// Solve every point from the default guess (no continuation); the points are
    /// independent and run in parallel.
    #[arg(long)]
    pub(crate) cold: bool,
    /// When a warm-started point is also solved from the default guess: at every point
    /// (keeps the lower J, so no point ends above its own cold solve; about twice the
    /// work of --cold), or only on a failed or jumped warm solve (faster; a chain can
    /// then follow a worse branch of local optima).
    #[arg(long, value_enum, default_value_t = GuardArg::Always)]
    pub(crate) guard: GuardArg,
    /// Worker threads for the independent chains (default: all cores).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
}

/// `--method` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum MethodArg {
    /// SQP with convexified models and interior-point subproblems.
    Sqp,
    /// Primal–dual interior point on the NLP (IPOPT's algorithm, basic form).
    InteriorPoint,
}

impl MethodArg {
    pub(crate) fn method(self) -> Method {
        match self {
            MethodArg::Sqp => Method::Sqp,
            MethodArg::InteriorPoint => Method::InteriorPoint,
        }
    }
}

/// `--starts` of `sweep` and `bestfit`.
const SWEEP_STARTS_HELP: &str = "Starting points per cold solve (the default guess, alpha \
and damping homotopies, the other method's solve, shaped guesses; see docs/multistart.md), \
solved in parallel, the best kept; above 1 the single-start chain runs too, by both \
methods, and the backward pass becomes the smoothing pass (each point re-solved from its \
neighbours' three best solutions and from seeded perturbations of its own), so no point \
ends above --starts 1. 1: the default guess only";

/// Options shared by `sweep` and `bestfit`.
#[derive(clap::Args, Debug)]
pub struct RunOpts {
    #[command(flatten)]
    chain: ChainOpts,
    /// Write summary.csv, curves.csv, timings.csv, results.json and optima.csv (every
    /// point's distinct optima) into this directory (finished
    /// points are also kept in DIR/checkpoint as they complete).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue an interrupted run into the same --out DIR: points already finished
    /// there with the same parameters and settings are reused, not solved again.
    #[arg(long, requires = "out")]
    resume: bool,
}

/// `adsm sweep`.
#[derive(clap::Args, Debug)]
#[command(
    mut_arg("speed", |a| a.default_value(problem::DEFAULT_SPEED)),
    mut_arg("step_length", |a| a.help(
        "Step length (m); default 0.62 at 1.25 m/s, the paper's at 1.0 and 1.5 m/s"
    )),
    mut_arg("k", |a| a.help("Held stiffness k (N/m); default the Table 1 value of the sweep")),
    mut_arg("c", |a| a.help("Held damping c (N·s/m²); default the Table 1 value of the sweep")),
    mut_arg("alpha", |a| a.help("Held weight alpha; default the Table 1 value of the sweep")),
    mut_arg("starts", |a| a.help(SWEEP_STARTS_HELP)),
)]
pub struct SweepArgs {
    /// The swept parameter; by default over its 20 Table 1 values.
    #[arg(long, value_parser = parse_param, required_unless_present = "table1")]
    param: Option<SweepParam>,
    /// Run all three Table 1 sweeps (stiffness, damping, weight).
    #[arg(long, conflicts_with_all = ["param", "values", "range", "k", "c", "alpha"])]
    table1: bool,
    /// Explicit values, comma separated (e.g. 5e3,1e4,1.5e4).
    #[arg(long, conflicts_with = "range", allow_hyphen_values = true)]
    values: Option<String>,
    /// START:STOP:N, N evenly spaced values (geometric with --log).
    #[arg(long, allow_hyphen_values = true)]
    range: Option<String>,
    /// Space --range geometrically.
    #[arg(long, requires = "range")]
    log: bool,
    /// Split each sweep into N independent chains (each starts cold); they run in
    /// parallel. Results depend on N, never on --threads (with --cold every point is
    /// its own chain).
    #[arg(long, default_value_t = 1)]
    segments: usize,
    /// Measured vGRF: a CSV file (stance_pct,mean_bw[,sd_bw]) or a bundled curve,
    /// wbds:1.0, wbds:1.25 or wbds:1.5; default: the bundled curve at the speed
    /// (the template curve at other speeds).
    #[arg(long, value_name = "FILE|wbds:SPEED")]
    reference: Option<String>,
    #[command(flatten)]
    pub(crate) problem: ProblemArgs,
    #[command(flatten)]
    run: RunOpts,
}

/// `adsm bestfit`.
#[derive(clap::Args, Debug)]
#[command(mut_arg("starts", |a| a.help(SWEEP_STARTS_HELP)))]
pub struct BestfitArgs {
    /// Directory with vgrf_1.0.csv, vgrf_1.25.csv and vgrf_1.5.csv (measured vGRF);
    /// default: the bundled WBDS curves (wbds:1.0, wbds:1.25, wbds:1.5).
    #[arg(long, value_name = "DIR")]
    reference_dir: Option<PathBuf>,
    #[command(flatten)]
    solver: SolverArgs,
    #[command(flatten)]
    run: RunOpts,
}

fn parse_param(s: &str) -> Result<SweepParam, String> {
    s.parse()
}

fn usage(msg: impl Into<String>) -> Failure {
    Failure::Usage(msg.into())
}

pub(crate) fn parse_values(s: &str) -> Result<Vec<f64>, Failure> {
    let mut v = Vec::new();
    for (i, part) in s.split(',').enumerate() {
        let part = part.trim();
        let x: f64 = part
            .parse()
            .map_err(|_| usage(format!("--values: item {} `{part}` is not a number", i + 1)))?;
        if !x.is_finite() {
            return Err(usage(format!(
                "--values: item {} `{part}` is not finite",
                i + 1
            )));
        }
        v.push(x);
    }
    Ok(v)
}

pub(crate) fn parse_range(s: &str, log: bool) -> Result<Vec<f64>, Failure> {
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        return Err(usage(format!("--range `{s}`: expected START:STOP:N")));
    }
    let num = |p: &str, what: &str| -> Result<f64, Failure> {
        p.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| usage(format!("--range: {what} `{p}` is not a finite number")))
    };
    let a = num(parts[0], "START")?;
    let b = num(parts[1], "STOP")?;
    let n: usize = parts[2]
        .trim()
        .parse()
        .ok()
        .filter(|&n| (1..=10_000).contains(&n))
        .ok_or_else(|| {
            usage(format!(
                "--range: N `{}` must be an integer in [1, 10000]",
                parts[2]
            ))
        })?;
    if log && !(a > 0.0 && b > 0.0) {
        return Err(usage("--range with --log: START and STOP must be > 0"));
    }
    if n == 1 {
        return Ok(vec![a]);
    }
    Ok((0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            if i == n - 1 {
                b
            } else if log {
                (a.ln() + t * (b.ln() - a.ln())).exp()
            } else {
                a + t * (b - a)
            }
        })
        .collect())
}

/// Step length at `speed` without `--step-length`: 0.62 m at 1.25 m/s (Table 1), else
/// None (the builder fills in the paper's or refuses).
fn table1_step_length(speed: f64) -> Option<f64> {
    ((speed - TABLE1_SPEED).abs() < 1e-12).then_some(TABLE1_STEP_LENGTH)
}

impl ChainOpts {
    /// Set the continuation (and the starts of `solver`) of `spec`.
    fn apply(&self, spec: &mut SweepSpec, solver: &SolverArgs) {
        spec.warm = !self.cold;
        spec.guard = self.guard.into();
        spec.starts = solver.starts();
    }
}

fn sweep_spec(a: &SweepArgs, param: SweepParam) -> Result<SweepSpec, Failure> {
    let pr = &a.problem;
    let given = match param {
        SweepParam::K => pr.k,
        SweepParam::C => pr.c,
        SweepParam::Alpha => pr.alpha,
    };
    if given.is_some() && !a.table1 {
        return Err(usage(format!(
            "--{param} is the swept parameter: give its values with --values or --range"
        )));
    }
    let speed = pr.speed.expect("--speed has a default");
    let base: Params = pr
        .builder(table1_held(param), table1_step_length(speed))?
        .build()?;
    let (uses_k, uses_c) = base.model.uses();
    if (param == SweepParam::K && !uses_k) || (param == SweepParam::C && !uses_c) {
        return Err(usage(format!(
            "--param {param}: the {} model has no {param}",
            base.model.name()
        )));
    }
    let values = match (&a.values, &a.range) {
        (Some(v), _) => parse_values(v)?,
        (None, Some(r)) => parse_range(r, a.log)?,
        (None, None) => table1_values(param),
    };
    let mut spec = SweepSpec::new(param, values, base);
    a.run.chain.apply(&mut spec, &pr.solver);
    if a.segments == 0 || a.segments > spec.values.len() {
        return Err(usage(format!(
            "--segments {}: must be in [1, {}] (the number of points)",
            a.segments,
            spec.values.len()
        )));
    }
    spec.segments = a.segments;
    // Name the flag for a bad swept value.
    for i in 0..spec.values.len() {
        if let Err(e) = spec.point_params(i) {
            let flag = if a.values.is_some() {
                "--values"
            } else {
                "--range"
            };
            return Err(usage(format!("{flag}: {e}")));
        }
    }
    Ok(spec)
}

fn load(path: &Path) -> Result<Reference, Failure> {
    Ok(load_reference(path)?)
}

/// A `--reference` value: a CSV file or `wbds:SPEED`.
pub fn load_spec(spec: &str) -> Result<Reference, Failure> {
    Ok(datasets::reference(spec)?)
}

/// `adsm sweep`.
pub fn run_sweep_cmd(a: &SweepArgs) -> Result<u8, Failure> {
    let params: Vec<SweepParam> = if a.table1 {
        SweepParam::ALL.to_vec()
    } else {
        vec![a.param.expect("clap requires --param or --table1")]
    };
    let settings = a.problem.solver.settings(false)?;
    let measured = a.reference.as_deref().map(load_spec).transpose()?;
    let mut jobs = Vec::new();
    for &p in &params {
        let spec = sweep_spec(a, p)?;
        let reference = measured
            .clone()
            .unwrap_or_else(|| datasets::default_reference(spec.base.speed));
        jobs.push((spec, Some(reference)));
    }
    run_and_report(&jobs, &settings, &a.run, false)
}

/// `adsm bestfit`.
pub fn run_bestfit_cmd(a: &BestfitArgs) -> Result<u8, Failure> {
    let settings = a.solver.settings(false)?;
    let mut jobs = Vec::new();
    let model = a.solver.model.kind()?;
    for mut spec in SweepSpec::bestfit(a.solver.mesh())? {
        spec.base.model = model;
        a.run.chain.apply(&mut spec, &a.solver);
        let v = spec.base.speed;
        let reference = match &a.reference_dir {
            Some(d) => load(&d.join(format!("vgrf_{v:?}.csv")))?,
            None => datasets::default_reference(v),
        };
        jobs.push((spec, Some(reference)));
    }
    run_and_report(&jobs, &settings, &a.run, true)
}

fn run_and_report(
    jobs: &[(SweepSpec, Option<Reference>)],
    settings: &Settings,
    o: &RunOpts,
    bestfit: bool,
) -> Result<u8, Failure> {
    let total: usize = jobs.iter().map(|(s, _)| s.values.len()).sum();
    let bar = points_bar(total);
    let failed = AtomicUsize::new(0);
    let on_point = |e: &PointEvent| {
        if !e.success {
            failed.fetch_add(1, Ordering::Relaxed);
        }
        if let Some(b) = &bar {
            b.set_message(format!("{} failed", failed.load(Ordering::Relaxed)));
            b.inc(1);
        }
    };
    let checkpoint = o.out.as_deref().map(Checkpoint::new);
    if let Some(cp) = &checkpoint {
        if !o.resume && cp.dir().exists() {
            // A fresh run never reuses an earlier run's points.
            std::fs::remove_dir_all(cp.dir())
                .with_context(|| format!("clearing {}", cp.dir().display()))?;
        }
    }
    let t0 = std::time::Instant::now();
    let results = with_threads(o.chain.threads, || {
        run_sweeps_checkpointed(jobs, settings, &on_point, checkpoint.as_ref())
    })??;
    let wall = t0.elapsed().as_secs_f64();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if bestfit {
        out!("{}", bestfit_table(&results));
    } else {
        for r in &results {
            out!("{}", sweep_table(r));
        }
    }
    let n_failed: usize = results.iter().map(|r| r.failed()).sum();
    outln!(
        "{total} points, {n_failed} failed, {:.2} s wall ({:.2} s summed over points)",
        wall,
        results.iter().map(|r| r.total_time()).sum::<f64>()
    );
    if let Some(dir) = &o.out {
        let files = write_outputs(dir, &results, settings)
            .map_err(anyhow::Error::from)
            .with_context(|| format!("writing into {}", dir.display()))?;
        for f in files {
            outln!("wrote {}", f.display());
        }
    }
    Ok(if n_failed > 0 {
        crate::EXIT_NOT_CONVERGED
    } else {
        0
    })
}

/// A progress bar over `total` points on stderr, if it is a terminal.
pub(crate) fn points_bar(total: usize) -> Option<ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} points, {msg}, ETA {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        b.set_message("0 failed");
        b
    })
}

/// A compact number: plain for ordinary magnitudes, exponent otherwise.
fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() < 1e-3 || v.abs() >= 1e6 {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn reference_line(r: &SweepResult) -> String {
    match &r.reference {
        Some(s) if s.starts_with(adsm_core::reference::TEMPLATE_LABEL) => format!(
            "r, rmse against a TEMPLATE curve (not measured data; give --reference FILE or wbds:SPEED): {s}"
        ),
        Some(s) => format!("r, rmse against measured vGRF {s}"),
        None => "no reference: r not computed".into(),
    }
}

/// The columns of a row's outcome (the header of [`row_tail`]).
fn cols() -> String {
    format!(
        "status         iters  {} r       rmse   time (s) start",
        summary_fmt::TABLE_HEADER
    )
}

fn row_tail(r: &SweepRow) -> String {
    let o = |v: Option<f64>, p: usize| v.map(|x| format!("{x:.p$}")).unwrap_or("-".into());
    format!(
        "{:<14} {:>5}  {} {:<7} {:<6} {:<8.2} {}",
        r.status.to_string(),
        r.iterations,
        summary_fmt::table_cells(&r.summary),
        o(r.r, 4),
        o(r.rmse, 3),
        r.time,
        r.start
    )
}

/// The table of one sweep, with a header naming the held parameters and the
/// reference.
pub fn sweep_table(r: &SweepResult) -> String {
    let s = &r.spec;
    let b = &s.base;
    let held: Vec<String> = SweepParam::ALL
        .iter()
        .filter(|&&p| p != s.param)
        .map(|&p| format!("{p} = {}", num(p.get(b))))
        .collect();
    let mut o = format!(
        "# {} sweep over {} ({}): {}, speed {} m/s, step {} m, mesh ({}, {}), {}\n# {}\n",
        s.param.sweep_name(),
        s.param,
        s.param.unit(),
        held.join(", "),
        b.speed,
        b.step_length,
        b.mesh.n_ds,
        b.mesh.n_ss,
        match (s.warm, s.guard) {
            (false, _) => "every point cold",
            (true, Guard::Jumps) => "warm continuation, cold retries on jumps only (--guard jumps)",
            (true, Guard::Always) => "warm continuation, every point also cold",
        },
        reference_line(r)
    );
    o.push_str(&format!("{:<9} {}\n", s.param.name(), cols()));
    for row in &r.rows {
        o.push_str(&format!("{:<9} {}\n", num(row.value), row_tail(row)));
    }
    o.push_str(&format!("{}\n", optima_line(r)));
    o
}

/// `# starts N: summed J … over k converged points; distinct optima …`.
pub fn optima_line(r: &SweepResult) -> String {
    let ok: Vec<&SweepRow> = r.rows.iter().filter(|row| row.is_success()).collect();
    let counts: Vec<usize> = r.rows.iter().map(|row| row.optima.len()).collect();
    format!(
        "# starts {}: summed J {:.4} over {} of {} converged points; distinct optima {} (per point {}–{})",
        r.spec.starts,
        ok.iter().map(|row| row.summary.j).sum::<f64>(),
        ok.len(),
        r.rows.len(),
        counts.iter().sum::<usize>(),
        counts.iter().min().unwrap_or(&0),
        counts.iter().max().unwrap_or(&0)
    )
}

/// The table of the Fig. 4 cases, with the paper's r beside ours.
pub fn bestfit_table(results: &[SweepResult]) -> String {
    let mut o = String::from("# the paper's best fits (Fig. 4)\n");
    for r in results {
        o.push_str(&format!(
            "# {} m/s: {}\n",
            r.spec.base.speed,
            reference_line(r)
        ));
    }
    o.push_str(&format!(
        "speed k      c       alpha   r_paper {}\n",
        cols()
    ));
    for r in results {
        for row in &r.rows {
            let p = &row.solution.params;
            let paper = FIG4_CASES
                .iter()
                .find(|c| (c.0 - p.speed).abs() < 1e-9)
                .map(|c| format!("{:.3}", c.4))
                .unwrap_or("-".into());
            o.push_str(&format!(
                "{:<5.2} {:<6} {:<7} {:<7} {:<7} {}\n",
                p.speed,
                num(p.k),
                num(p.c),
                num(p.alpha),
                paper,
                row_tail(row)
            ));
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        let v = parse_range("1:3:3", false).ok().unwrap();
        assert_eq!(v, vec![1.0, 2.0, 3.0]);
        let v = parse_range("1e3:1e5:3", true).ok().unwrap();
        assert!((v[1] - 1e4).abs() < 1e-6 && v[2] == 1e5);
        assert!(parse_range("1:2", false).is_err());
        assert!(parse_range("0:2:3", true).is_err());
        assert!(parse_range("1:2:0", false).is_err());
        assert!(parse_values("1,x").is_err());
        assert_eq!(parse_values("1, 2.5e3").ok().unwrap(), vec![1.0, 2500.0]);
    }
}
