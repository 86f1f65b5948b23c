//! Parameter sweeps (SPEC §7, the paper's Table 1) with continuation, run as
//! independent deterministic chains in parallel, and their output files.
//!
//! # Continuation policy
//!
//! A sweep is split into `segments` contiguous chains (default 1). In a chain the
//! first point is solved from the default guess ("cold"). With `warm = true` every
//! later point is first solved warm from the chain's most recent converged solution
//! (normally the previous point: trajectory and multipliers, [`crate::solve`]'s
//! `init`). That result is *checked*; the point is also solved cold when
//!
//! * the warm solve did not succeed ([`Status::is_success`]), or
//! * it jumped against the previous converged point: J changed by more than
//!   [`J_JUMP_REL`] (50 %) relative, or T_DS or T_stance by more than
//!   [`TIME_JUMP_S`] (0.05 s), or
//! * the spec's [`Guard`] is [`Guard::Always`] (the default): every warm point is also
//!   solved cold (and so every point gets the backward pass), because at alpha = 0 a
//!   warm and a cold start often end in different local optima without any jump. (With
//!   [`Guard::Jumps`] the stiffness chain once followed a branch of J ≈ 7–8.6 from
//!   k = 1e4 to 1e5, where the cold solves reach 0.3–2.8.)
//!
//! Of the attempts, a successful one beats a failed one, and among successful ones
//! the lower J wins (ties: the neighbour). Between failures the lower constraint
//! violation wins.
//!
//! After the forward pass a backward pass tries the *other* neighbour: point i is
//! re-solved warm from point i+1's kept solution when i failed, when i+1 was
//! checked (a cold retry was made there) or when i+1 was itself improved by the
//! backward pass; the result replaces i's only if it is better by more than
//! [`BACKWARD_GAIN`] relative in J (or converges where i had failed). This repairs
//! a chain that followed a worse local optimum before a jump.
//!
//! The row records which start won ([`Start`]), why a cold retry was made
//! ([`Retry`]) and every attempt. Cost: one extra cold solve per checked point (the
//! `--cold` cost at those points only) plus one warm solve per backward try; points
//! that pass the check cost one warm solve. With `warm = false` every point is
//! solved cold once, with no backward pass.
//!
//! A point never aborts the sweep: a failed solve is a row with its status.
//!
//! # Determinism
//!
//! Each chain is sequential and depends only on its spec and settings, so results
//! (all but wall times) are the same whatever the number of threads; chains run on
//! the current rayon pool. Without continuation every point is a chain of its own.

use crate::error::{AdsmError, Range};
use crate::io::write_atomic;
use crate::params::{Mesh, Params};
use crate::reference::{pearson_r, rmse, Reference};
use crate::solution::Solution;
use crate::solve::solve;
use crate::sqp::{Settings, Status};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Relative change of J against the previous converged point that counts as a jump.
pub const J_JUMP_REL: f64 = 0.5;
/// Change of T_DS or T_stance (s) against the previous converged point that counts
/// as a jump.
pub const TIME_JUMP_S: f64 = 0.05;

/// Relative J decrease that makes a backward (next-neighbour) re-solve replace a
/// point's solution.
pub const BACKWARD_GAIN: f64 = 1e-9;

/// Speed of the paper's Table 1 sweeps (m/s).
pub const TABLE1_SPEED: f64 = 1.25;
/// Step length of the paper's Table 1 sweeps (m).
pub const TABLE1_STEP_LENGTH: f64 = 0.62;

/// The swept parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SweepParam {
    /// Leg stiffness k (N/m): the stiffness sweep.
    K,
    /// Leg damping c (N·s/m²): the damping sweep.
    C,
    /// Objective weight alpha: the weight sweep.
    Alpha,
}

impl SweepParam {
    /// The three sweeps of Table 1, in the paper's order.
    pub const ALL: [SweepParam; 3] = [SweepParam::K, SweepParam::C, SweepParam::Alpha];

    /// Name as on the command line: `k`, `c`, `alpha`.
    pub fn name(self) -> &'static str {
        match self {
            SweepParam::K => "k",
            SweepParam::C => "c",
            SweepParam::Alpha => "alpha",
        }
    }

    /// The paper's name of the sweep.
    pub fn sweep_name(self) -> &'static str {
        match self {
            SweepParam::K => "stiffness",
            SweepParam::C => "damping",
            SweepParam::Alpha => "weight",
        }
    }

    /// Unit of the parameter.
    pub fn unit(self) -> &'static str {
        match self {
            SweepParam::K => "N/m",
            SweepParam::C => "N·s/m²",
            SweepParam::Alpha => "-",
        }
    }

    /// The parameter's value in `p`.
    pub fn get(self, p: &Params) -> f64 {
        match self {
            SweepParam::K => p.k,
            SweepParam::C => p.c,
            SweepParam::Alpha => p.alpha,
        }
    }

    /// Set the parameter in `p`.
    pub fn set(self, p: &mut Params, v: f64) {
        match self {
            SweepParam::K => p.k = v,
            SweepParam::C => p.c = v,
            SweepParam::Alpha => p.alpha = v,
        }
    }
}

impl std::fmt::Display for SweepParam {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for SweepParam {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "k" => Ok(SweepParam::K),
            "c" => Ok(SweepParam::C),
            "alpha" => Ok(SweepParam::Alpha),
            _ => Err(format!("unknown sweep parameter `{s}`: use k, c or alpha")),
        }
    }
}

/// The 20 values of a Table 1 sweep (SPEC §7).
pub fn table1_values(param: SweepParam) -> Vec<f64> {
    match param {
        SweepParam::K => (1..=20).map(|i| 5e3 * i as f64).collect(),
        SweepParam::C => {
            let mut v = vec![0.0, 1e3];
            v.extend((1..=16).map(|i| 2.5e3 * i as f64));
            v.extend([5e4, 6e4]);
            v
        }
        SweepParam::Alpha => vec![
            0.0, 1e-6, 5e-6, 1e-5, 2.5e-5, 5e-5, 7.5e-5, 1e-4, 2.5e-4, 5e-4, 7.5e-4, 1e-3, 2.5e-3,
            5e-3, 7.5e-3, 1e-2, 5e-2, 1e-1, 5e-1, 1.0,
        ],
    }
}

/// The held (k, c, alpha) of a Table 1 sweep; the swept one is its first value.
/// Stiffness: c = 100, alpha = 0; damping: k = 2e4, alpha = 0; weight: k = 5e4, c = 100.
pub fn table1_held(param: SweepParam) -> (f64, f64, f64) {
    match param {
        SweepParam::K => (5e3, 100.0, 0.0),
        SweepParam::C => (2e4, 0.0, 0.0),
        SweepParam::Alpha => (5e4, 100.0, 0.0),
    }
}

/// Base parameters of a Table 1 sweep: the paper's subject, 1.25 m/s, step 0.62 m,
/// the held values of [`table1_held`], on `mesh` (error: an invalid mesh).
pub fn table1_base(param: SweepParam, mesh: Mesh) -> Result<Params, AdsmError> {
    let (k, c, alpha) = table1_held(param);
    Params::builder()
        .speed(TABLE1_SPEED)
        .step_length(TABLE1_STEP_LENGTH)
        .k(k)
        .c(c)
        .alpha(alpha)
        .mesh(mesh.n_ds, mesh.n_ss)
        .build()
}

/// The paper's best fits (Fig. 4, SPEC §7): (speed m/s, k, c, alpha, the paper's r).
pub const FIG4_CASES: [(f64, f64, f64, f64, f64); 3] = [
    (1.00, 4e4, 1e4, 2.2e-4, 0.983),
    (1.25, 5e4, 2e4, 2.2e-4, 0.982),
    (1.50, 7e4, 4.2e4, 1.9e-4, 0.966),
];

/// One sweep to run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// The swept parameter.
    pub param: SweepParam,
    /// Its values, in sweep order.
    pub values: Vec<f64>,
    /// Everything else (the swept field is overwritten per point).
    pub base: Params,
    /// Continuation from the neighbour (true) or every point cold (false).
    pub warm: bool,
    /// Number of independent contiguous chains the values are split into (≥ 1).
    pub segments: usize,
    /// When a warm point is also solved cold (default: at every point).
    #[serde(default = "Guard::before_field")]
    pub guard: Guard,
}

/// When the continuation also solves a warm-started point from the default guess.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Guard {
    /// Only when the warm solve failed or jumped (J, T_DS or T_stance): fast, but a
    /// chain can follow a worse branch of local optima without any jump.
    Jumps,
    /// At every warm point (the default): the row keeps the lower of the warm and the
    /// cold J (then the backward pass), so no point ends above its own cold solve, at
    /// the cost of a cold and a second warm solve per point.
    #[default]
    Always,
}

impl Guard {
    /// The policy of files written before the field existed (it was the only one).
    fn before_field() -> Guard {
        Guard::Jumps
    }
}

impl std::fmt::Display for Guard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Guard::Jumps => "jumps",
            Guard::Always => "always",
        })
    }
}

impl SweepSpec {
    /// A warm, one-chain sweep of `param` over `values` around `base`.
    pub fn new(param: SweepParam, values: Vec<f64>, base: Params) -> SweepSpec {
        SweepSpec {
            param,
            values,
            base,
            warm: true,
            segments: 1,
            guard: Guard::Always,
        }
    }

    /// The paper's Table 1 sweep of `param` on `mesh` (error: an invalid mesh).
    pub fn table1(param: SweepParam, mesh: Mesh) -> Result<SweepSpec, AdsmError> {
        Ok(SweepSpec::new(
            param,
            table1_values(param),
            table1_base(param, mesh)?,
        ))
    }

    /// The paper's Fig. 4 best fits, each a one-point alpha sweep, on `mesh`
    /// (error: an invalid mesh).
    pub fn bestfit(mesh: Mesh) -> Result<Vec<SweepSpec>, AdsmError> {
        FIG4_CASES
            .iter()
            .map(|&(v, k, c, a, _)| {
                let base = Params::builder()
                    .speed(v)
                    .k(k)
                    .c(c)
                    .alpha(a)
                    .mesh(mesh.n_ds, mesh.n_ss)
                    .build()?;
                Ok(SweepSpec::new(SweepParam::Alpha, vec![a], base))
            })
            .collect()
    }

    /// Parameters of point `i` (validated).
    pub fn point_params(&self, i: usize) -> Result<Params, AdsmError> {
        let mut p = self.base.clone();
        self.param.set(&mut p, self.values[i]);
        p.validate()?;
        Ok(p)
    }

    /// Check the spec: at least one value, every point valid, 1 ≤ segments ≤ points.
    pub fn validate(&self) -> Result<(), AdsmError> {
        if self.values.is_empty() {
            return Err(AdsmError::InvalidParameter {
                field: "values".into(),
                value: 0.0,
                range: Range::IntClosed(1, usize::MAX),
            });
        }
        for i in 0..self.values.len() {
            self.point_params(i)?;
        }
        if self.segments == 0 || self.segments > self.values.len() {
            return Err(AdsmError::InvalidParameter {
                field: "segments".into(),
                value: self.segments as f64,
                range: Range::IntClosed(1, self.values.len()),
            });
        }
        Ok(())
    }

    /// Index ranges of the chains. Without continuation every point is its own
    /// chain: the points are independent and run in parallel (the same results as one
    /// sequential chain, whatever `segments` and the thread count).
    pub fn chains(&self) -> Vec<std::ops::Range<usize>> {
        let n = self.values.len();
        if !self.warm {
            return (0..n).map(|i| i..i + 1).collect();
        }
        let s = self.segments.clamp(1, n.max(1));
        (0..s).map(|j| j * n / s..(j + 1) * n / s).collect()
    }
}

/// Where a solve started.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Start {
    /// The default initial guess.
    Cold,
    /// The chain's previous converged solution.
    Neighbour,
    /// The next point's solution (the backward pass).
    NextNeighbour,
}

impl std::fmt::Display for Start {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Start::Cold => "cold",
            Start::Neighbour => "neighbour",
            Start::NextNeighbour => "next_neighbour",
        })
    }
}

/// Why a warm-started point was also solved cold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Retry {
    /// No retry (or no warm start to check).
    None,
    /// The warm solve did not succeed.
    WarmFailed,
    /// The warm solve jumped against the previous point (what jumped).
    Jump(String),
    /// Every warm point is checked ([`Guard::Always`]).
    Always,
}

/// One solve of a point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// Where it started.
    pub start: Start,
    /// How it ended.
    pub status: Status,
    /// SQP iterations.
    pub iterations: usize,
    /// Objective J.
    pub j: f64,
    /// Wall time (s).
    pub time: f64,
}

/// One point of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// The swept parameter.
    pub param: SweepParam,
    /// Its value at this point.
    pub value: f64,
    /// Status of the kept solution.
    pub status: Status,
    /// SQP iterations of the kept solution.
    pub iterations: usize,
    /// SQP iterations of all attempts.
    pub total_iterations: usize,
    /// J.
    pub j: f64,
    /// J_w (J).
    pub j_w: f64,
    /// J_f.
    pub j_f: f64,
    /// T_DS (s).
    pub t_ds: f64,
    /// T_stance (s).
    pub t_stance: f64,
    /// Peak per-leg vertical GRF (BW).
    pub peak_vgrf: f64,
    /// Number of vGRF peaks.
    pub n_peaks: usize,
    /// Pearson r against the reference (None without reference or if undefined).
    pub r: Option<f64>,
    /// RMSE (BW) against the reference.
    pub rmse: Option<f64>,
    /// Wall time of all attempts (s).
    pub time: f64,
    /// Which start the kept solution came from.
    pub start: Start,
    /// Why a cold retry was made.
    pub retry: Retry,
    /// Every solve made for this point, in order.
    pub attempts: Vec<Attempt>,
    /// The kept solution.
    pub solution: Solution,
}

impl SweepRow {
    /// Whether the kept solution converged (or is acceptable).
    pub fn is_success(&self) -> bool {
        self.status.is_success()
    }
}

/// A finished sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepResult {
    /// What was run.
    pub spec: SweepSpec,
    /// The reference compared with (its `source`), if any.
    pub reference: Option<String>,
    /// One row per value, in the spec's order.
    pub rows: Vec<SweepRow>,
}

impl SweepResult {
    /// Number of points that did not succeed.
    pub fn failed(&self) -> usize {
        self.rows.iter().filter(|r| !r.is_success()).count()
    }

    /// Sum of the points' wall times (s).
    pub fn total_time(&self) -> f64 {
        self.rows.iter().map(|r| r.time).sum()
    }
}

/// Reported after each finished point.
#[derive(Clone, Debug)]
pub struct PointEvent {
    /// The sweep's parameter.
    pub param: SweepParam,
    /// Index of the point in its sweep.
    pub index: usize,
    /// The value.
    pub value: f64,
    /// Whether it succeeded.
    pub success: bool,
}

impl PointEvent {
    /// The event for finished row `row`, point `index` of its sweep.
    pub fn of(row: &SweepRow, index: usize) -> PointEvent {
        PointEvent {
            param: row.param,
            index,
            value: row.value,
            success: row.is_success(),
        }
    }
}

/// A progress callback (called from worker threads).
pub type Progress<'a> = &'a (dyn Fn(&PointEvent) + Sync);

/// A progress callback that does nothing.
pub fn no_progress(_: &PointEvent) {}

fn timed_solve(
    p: &Params,
    settings: &Settings,
    init: Option<&Solution>,
) -> Result<(Solution, f64), AdsmError> {
    let t0 = Instant::now();
    let s = solve(p, settings, init)?;
    Ok((s, t0.elapsed().as_secs_f64()))
}

fn attempt(start: Start, s: &Solution, time: f64) -> Attempt {
    Attempt {
        start,
        status: s.status,
        iterations: s.info.iterations,
        j: s.j,
        time,
    }
}

/// What jumped between `prev` and `s` (None: no jump), per [`J_JUMP_REL`] and
/// [`TIME_JUMP_S`].
pub fn jump(prev: &Solution, s: &Solution) -> Option<String> {
    let rel = (s.j - prev.j).abs() / prev.j.abs().max(1e-12);
    if !(rel <= J_JUMP_REL) {
        return Some(format!("J {:.4} -> {:.4}", prev.j, s.j));
    }
    if !((s.t_ds - prev.t_ds).abs() <= TIME_JUMP_S) {
        return Some(format!("T_DS {:.4} -> {:.4} s", prev.t_ds, s.t_ds));
    }
    if !((s.t_stance - prev.t_stance).abs() <= TIME_JUMP_S) {
        return Some(format!(
            "T_stance {:.4} -> {:.4} s",
            prev.t_stance, s.t_stance
        ));
    }
    None
}

/// Whether candidate `a` is better than `b` (success first, then lower J; between
/// failures the lower constraint violation).
fn better(a: &Solution, b: &Solution) -> bool {
    match (a.status.is_success(), b.status.is_success()) {
        (true, false) => true,
        (false, true) => false,
        (true, true) => a.j < b.j,
        (false, false) => a.info.constraint_violation < b.info.constraint_violation,
    }
}

fn make_row(
    param: SweepParam,
    value: f64,
    sol: Solution,
    start: Start,
    retry: Retry,
    attempts: Vec<Attempt>,
    reference: Option<&Reference>,
) -> SweepRow {
    let finite = |v: f64| v.is_finite().then_some(v);
    let r = reference.and_then(|rf| finite(pearson_r(&sol.vgrf_101, rf)));
    let e = reference.and_then(|rf| finite(rmse(&sol.vgrf_101, rf)));
    SweepRow {
        param,
        value,
        status: sol.status,
        iterations: sol.info.iterations,
        total_iterations: attempts.iter().map(|a| a.iterations).sum(),
        j: sol.j,
        j_w: sol.j_w,
        j_f: sol.j_f,
        t_ds: sol.t_ds,
        t_stance: sol.t_stance,
        peak_vgrf: sol.peak_vgrf,
        n_peaks: sol.n_peaks,
        r,
        rmse: e,
        time: attempts.iter().map(|a| a.time).sum(),
        start,
        retry,
        attempts,
        solution: sol,
    }
}

/// Where a sweep keeps finished points so that an interrupted run can resume:
/// `DIR/checkpoint/<param>-<index>.json` per point of the forward pass and
/// `DIR/checkpoint/<param>-<first>-<last>.chain.json` once a chain (backward pass
/// included) is final. Each file is written atomically and holds the row together with
/// its exact parameters and settings; a file that does not match the run is ignored.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    dir: PathBuf,
}

#[derive(Serialize, Deserialize)]
struct Saved<T> {
    settings: Settings,
    warm: bool,
    #[serde(default)]
    guard: Guard,
    item: T,
}

impl Checkpoint {
    /// Checkpoints under `out_dir/checkpoint`.
    pub fn new(out_dir: &Path) -> Checkpoint {
        Checkpoint {
            dir: out_dir.join("checkpoint"),
        }
    }

    fn point_path(&self, param: SweepParam, i: usize) -> PathBuf {
        self.dir.join(format!("{}-{i}.json", param.name()))
    }

    fn chain_path(&self, param: SweepParam, r: &std::ops::Range<usize>) -> PathBuf {
        self.dir
            .join(format!("{}-{}-{}.chain.json", param.name(), r.start, r.end))
    }

    fn save<T: Serialize>(
        &self,
        path: &Path,
        settings: &Settings,
        (warm, guard): (bool, Guard),
        item: T,
    ) -> Result<(), AdsmError> {
        std::fs::create_dir_all(&self.dir).map_err(|e| AdsmError::Io {
            path: self.dir.display().to_string(),
            source: e,
        })?;
        let text = serde_json::to_string(&Saved {
            settings: settings.clone(),
            warm,
            guard,
            item,
        })
        .expect("rows serialize");
        write_atomic(path, text.as_bytes())
    }

    fn load<T: for<'de> Deserialize<'de>>(
        &self,
        path: &Path,
        settings: &Settings,
        (warm, guard): (bool, Guard),
    ) -> Option<T> {
        let text = std::fs::read_to_string(path).ok()?;
        let saved: Saved<T> = serde_json::from_str(&text).ok()?;
        (saved.settings == *settings && saved.warm == warm && saved.guard == guard)
            .then_some(saved.item)
    }

    /// The checkpoint directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

/// Run one chain (points `range` of `spec`) sequentially.
fn run_chain(
    spec: &SweepSpec,
    range: std::ops::Range<usize>,
    settings: &Settings,
    reference: Option<&Reference>,
    progress: Progress,
    checkpoint: Option<&Checkpoint>,
) -> Result<Vec<SweepRow>, AdsmError> {
    let matches = |row: &SweepRow, i: usize| -> bool {
        spec.point_params(i).is_ok_and(|p| row.solution.params == p)
            && row.value.to_bits() == spec.values[i].to_bits()
            && row.param == spec.param
    };
    if let Some(cp) = checkpoint {
        let path = cp.chain_path(spec.param, &range);
        if let Some(rows) = cp.load::<Vec<SweepRow>>(&path, settings, (spec.warm, spec.guard)) {
            if rows.len() == range.len()
                && rows.iter().zip(range.clone()).all(|(r, i)| matches(r, i))
            {
                for (row, i) in rows.iter().zip(range.clone()) {
                    progress(&PointEvent::of(row, i));
                }
                return Ok(rows);
            }
        }
    }
    let mut rows: Vec<SweepRow> = Vec::with_capacity(range.len());
    let mut last_good: Option<Solution> = None;
    let chain_range = range.clone();
    for i in range {
        let saved = checkpoint.and_then(|cp| {
            cp.load::<SweepRow>(
                &cp.point_path(spec.param, i),
                settings,
                (spec.warm, spec.guard),
            )
            .filter(|r| matches(r, i))
        });
        let resumed = saved.is_some();
        let p = spec.point_params(i)?;
        let neighbour = if spec.warm { last_good.as_ref() } else { None };
        let row = if let Some(row) = saved {
            row
        } else {
            match neighbour {
                None => {
                    let (s, t) = timed_solve(&p, settings, None)?;
                    let a = vec![attempt(Start::Cold, &s, t)];
                    make_row(
                        spec.param,
                        spec.values[i],
                        s,
                        Start::Cold,
                        Retry::None,
                        a,
                        reference,
                    )
                }
                Some(prev) => {
                    // Guard::Always needs the cold solve at every point: run it beside
                    // the warm one (rayon::join; the same results on one thread).
                    let (warm, cold) = if spec.guard == Guard::Always {
                        let (w, c) = rayon::join(
                            || timed_solve(&p, settings, Some(prev)),
                            || timed_solve(&p, settings, None),
                        );
                        (w, Some(c))
                    } else {
                        (timed_solve(&p, settings, Some(prev)), None)
                    };
                    let (w, tw) = warm?;
                    let mut attempts = vec![attempt(Start::Neighbour, &w, tw)];
                    let retry = if !w.status.is_success() {
                        Retry::WarmFailed
                    } else if let Some(what) = jump(prev, &w) {
                        Retry::Jump(what)
                    } else if spec.guard == Guard::Always {
                        Retry::Always
                    } else {
                        Retry::None
                    };
                    if retry == Retry::None {
                        make_row(
                            spec.param,
                            spec.values[i],
                            w,
                            Start::Neighbour,
                            retry,
                            attempts,
                            reference,
                        )
                    } else {
                        let (c, tc) = match cold {
                            Some(c) => c?,
                            None => timed_solve(&p, settings, None)?,
                        };
                        attempts.push(attempt(Start::Cold, &c, tc));
                        let (s, start) = if better(&c, &w) {
                            (c, Start::Cold)
                        } else {
                            (w, Start::Neighbour)
                        };
                        make_row(
                            spec.param,
                            spec.values[i],
                            s,
                            start,
                            retry,
                            attempts,
                            reference,
                        )
                    }
                }
            }
        };
        if row.is_success() {
            last_good = Some(row.solution.clone());
        }
        if let (Some(cp), false) = (checkpoint, resumed) {
            cp.save(
                &cp.point_path(spec.param, i),
                settings,
                (spec.warm, spec.guard),
                &row,
            )?;
        }
        progress(&PointEvent::of(&row, i));
        rows.push(row);
    }
    if spec.warm {
        backward_pass(spec, &mut rows, settings, reference)?;
    }
    if let Some(cp) = checkpoint {
        cp.save(
            &cp.chain_path(spec.param, &chain_range),
            settings,
            (spec.warm, spec.guard),
            &rows,
        )?;
    }
    Ok(rows)
}

/// The backward (next-neighbour) pass of the continuation policy, in place.
fn backward_pass(
    spec: &SweepSpec,
    rows: &mut [SweepRow],
    settings: &Settings,
    reference: Option<&Reference>,
) -> Result<(), AdsmError> {
    let n = rows.len();
    let mut improved_next = false;
    for i in (0..n.saturating_sub(1)).rev() {
        let next = &rows[i + 1];
        let suspect = !rows[i].is_success() || next.retry != Retry::None || improved_next;
        improved_next = false;
        if !(suspect && next.is_success()) {
            continue;
        }
        let p = rows[i].solution.params.clone();
        let (b, tb) = timed_solve(&p, settings, Some(&next.solution))?;
        let cur = &rows[i];
        let wins = b.status.is_success()
            && (!cur.is_success() || b.j < cur.j - BACKWARD_GAIN * cur.j.abs());
        let mut attempts = cur.attempts.clone();
        attempts.push(attempt(Start::NextNeighbour, &b, tb));
        if wins {
            let retry = cur.retry.clone();
            rows[i] = make_row(
                spec.param,
                cur.value,
                b,
                Start::NextNeighbour,
                retry,
                attempts,
                reference,
            );
            improved_next = true;
        } else {
            let row = &mut rows[i];
            row.total_iterations += b.info.iterations;
            row.time += tb;
            row.attempts = attempts;
        }
    }
    Ok(())
}

/// Run one sweep (its chains in parallel on the current rayon pool). The only
/// error is invalid input, found before any solve.
pub fn run_sweep(
    spec: &SweepSpec,
    settings: &Settings,
    reference: Option<&Reference>,
    progress: Progress,
) -> Result<SweepResult, AdsmError> {
    let mut out = run_sweeps(&[(spec.clone(), reference.cloned())], settings, progress)?;
    Ok(out.remove(0))
}

/// Run several sweeps, each with its own optional reference; every chain of every
/// sweep is an independent task on the current rayon pool. Results are in input
/// order and do not depend on the number of threads.
pub fn run_sweeps(
    jobs: &[(SweepSpec, Option<Reference>)],
    settings: &Settings,
    progress: Progress,
) -> Result<Vec<SweepResult>, AdsmError> {
    run_sweeps_checkpointed(jobs, settings, progress, None)
}

/// [`run_sweeps`] that keeps every finished point in `checkpoint` and reuses the
/// points (and final chains) found there from an earlier, interrupted run of the same
/// sweep with the same settings: nothing finished is solved again.
pub fn run_sweeps_checkpointed(
    jobs: &[(SweepSpec, Option<Reference>)],
    settings: &Settings,
    progress: Progress,
    checkpoint: Option<&Checkpoint>,
) -> Result<Vec<SweepResult>, AdsmError> {
    settings.validate()?;
    for (spec, _) in jobs {
        spec.validate()?;
    }
    let tasks: Vec<(usize, std::ops::Range<usize>)> = jobs
        .iter()
        .enumerate()
        .flat_map(|(j, (spec, _))| spec.chains().into_iter().map(move |r| (j, r)))
        .collect();
    let chains: Vec<Result<Vec<SweepRow>, AdsmError>> = tasks
        .par_iter()
        .map(|(j, r)| {
            let (spec, reference) = &jobs[*j];
            run_chain(
                spec,
                r.clone(),
                settings,
                reference.as_ref(),
                progress,
                checkpoint,
            )
        })
        .collect();
    let mut results: Vec<SweepResult> = jobs
        .iter()
        .map(|(spec, reference)| SweepResult {
            spec: spec.clone(),
            reference: reference.as_ref().map(|r| r.source.clone()),
            rows: Vec::with_capacity(spec.values.len()),
        })
        .collect();
    for ((j, _), rows) in tasks.iter().zip(chains) {
        results[*j].rows.extend(rows?);
    }
    Ok(results)
}

/// Run `f` on a rayon pool of `threads` threads (None: rayon's default, all cores).
pub fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, AdsmError> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 || n > 1024 {
            return Err(AdsmError::InvalidParameter {
                field: "threads".into(),
                value: n as f64,
                range: Range::IntClosed(1, 1024),
            });
        }
        b = b.num_threads(n);
    }
    let pool = b.build().map_err(|e| AdsmError::Io {
        path: "<thread pool>".into(),
        source: std::io::Error::other(e.to_string()),
    })?;
    Ok(pool.install(f))
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// Header of `summary.csv`.
pub const SUMMARY_HEADER: &str = "param,value,speed,step_length,k,c,alpha,status,iterations,\
total_iterations,j,j_w,j_f,t_ds,t_stance,peak_vgrf,n_peaks,r,rmse,time_s,start,retry";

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
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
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
                r.j,
                r.j_w,
                r.j_f,
                r.t_ds,
                r.t_stance,
                r.peak_vgrf,
                r.n_peaks,
                opt(r.r),
                opt(r.rmse),
                r.time,
                r.start,
                retry
            ));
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
struct ResultsFile<'a> {
    version: &'static str,
    settings: &'a Settings,
    continuation: Continuation,
    sweeps: &'a [SweepResult],
}

#[derive(Serialize)]
struct Continuation {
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

/// Write `summary.csv`, `curves.csv` and `results.json` into `dir` (created if
/// needed), each atomically. Returns the paths written.
pub fn write_outputs(
    dir: &Path,
    results: &[SweepResult],
    settings: &Settings,
) -> Result<Vec<PathBuf>, AdsmError> {
    let files = [
        ("summary.csv", summary_csv(results)),
        ("curves.csv", curves_csv(results)),
        ("results.json", results_json(results, settings)),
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

    #[test]
    fn table1_has_twenty_values_each() {
        for p in SweepParam::ALL {
            let v = table1_values(p);
            assert_eq!(v.len(), 20, "{p}");
            assert!(v.windows(2).all(|w| w[0] < w[1]), "{p}: {v:?}");
        }
        let k = table1_values(SweepParam::K);
        assert_eq!((k[0], k[19]), (5e3, 1e5));
        let c = table1_values(SweepParam::C);
        assert_eq!(&c[..4], &[0.0, 1e3, 2.5e3, 5e3]);
        assert_eq!(&c[16..], &[3.75e4, 4e4, 5e4, 6e4]);
        let a = table1_values(SweepParam::Alpha);
        assert_eq!((a[0], a[8], a[19]), (0.0, 2.5e-4, 1.0));
    }

    #[test]
    fn table1_base_holds_the_table_values() {
        let m = Mesh { n_ds: 3, n_ss: 4 };
        let b = table1_base(SweepParam::C, m).unwrap();
        assert_eq!(
            (b.k, b.alpha, b.speed, b.step_length),
            (2e4, 0.0, 1.25, 0.62)
        );
        let b = table1_base(SweepParam::Alpha, m).unwrap();
        assert_eq!((b.k, b.c), (5e4, 100.0));
        let b = table1_base(SweepParam::K, m).unwrap();
        assert_eq!((b.c, b.alpha), (100.0, 0.0));
    }

    #[test]
    fn chains_cover_all_points_in_order() {
        let mut s = SweepSpec::table1(SweepParam::K, Mesh::default()).unwrap();
        s.segments = 3;
        let c = s.chains();
        assert_eq!(c, vec![0..6, 6..13, 13..20]);
        s.segments = 0;
        assert!(s.validate().is_err());
        s.segments = 1;
        s.values.push(-1.0);
        assert!(matches!(
            s.validate(),
            Err(AdsmError::InvalidParameter { field, .. }) if field == "k"
        ));
    }
}
