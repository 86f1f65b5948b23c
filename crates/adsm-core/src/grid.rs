//! Parameter grids: the product k × c × alpha × speed, solved as warm-started chains
//! along alpha, split into shards for batch schedulers, and the completeness check of
//! a sharded run.
//!
//! # Chains
//!
//! A grid point is `(speed, k, c, alpha)`; the points are numbered with alpha the
//! fastest index, then c, then k, then speed. One **chain** holds every alpha at one
//! `(speed, k, c)`: it is a one-chain alpha sweep ([`crate::sweep`]) with that sweep's
//! continuation policy (warm start from the neighbour, the guard, the backward pass),
//! so a chain's rows are those `adsm sweep --param alpha` gives for the same values.
//! The chain axis is alpha because alpha changes only the objective, not the
//! dynamics: the previous point's trajectory is feasible for the next one, so the warm
//! start is always a feasible point (a step in k or c changes the dynamics and makes it
//! infeasible). Chain `j` holds points `j·n_alpha .. (j + 1)·n_alpha`.
//!
//! # Shards
//!
//! [`Shard`] `I/N` (1-based) takes the chains `j` with `j mod N = I − 1`: a
//! deterministic partition, so the tasks of a job array `1..=N` cover every chain
//! exactly once. Round robin rather than contiguous blocks, because the solve time
//! varies smoothly along k and c: neighbouring chains cost about the same, and dealing
//! them out balances the shards.
//!
//! # Determinism
//!
//! A chain depends only on the spec, its index, the settings and the reference, never
//! on the threads, the shard or the worker that ran it: rows (all but wall times) are
//! identical whichever way the grid is run.

use crate::error::{AdsmError, Range};
use crate::model::ModelKind;
use crate::params::{paper_step_length, Mesh, Params};
use crate::reference::{Reference, TEMPLATE_LABEL};
use crate::sqp::{Settings, Status};
use crate::summary::Summary;
use crate::sweep::{
    run_sweep, Guard, Progress, Start, SweepParam, SweepRow, SweepSpec, TABLE1_SPEED,
    TABLE1_STEP_LENGTH,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The parameter each chain runs along.
pub const CHAIN_AXIS: SweepParam = SweepParam::Alpha;

/// Largest number of points a grid may have.
pub const MAX_POINTS: usize = 10_000_000;

/// Format tag of the manifest ([`GridManifest::format`]).
pub const MANIFEST_FORMAT: &str = "adsm-grid/1";

/// The shard rule, as recorded in the manifest.
pub const SHARD_RULE: &str = "shard I/N holds the chains j (0-based) with j mod N = I - 1";

/// Columns of a grid's table (Parquet dataset, `GridResult.to_pandas()`), in order.
/// `vgrf_101` is a list of 101 floats (BW at 0, 1, ..., 100 % stance); `r` and `rmse`
/// are null without a reference (or when undefined).
pub const COLUMNS: [&str; 23] = [
    "point",
    "chain",
    "speed",
    "step_length",
    "k",
    "c",
    "alpha",
    "model",
    "status",
    "iterations",
    "total_iterations",
    "J",
    "J_w",
    "J_f",
    "T_DS",
    "T_stance",
    "peak_vgrf",
    "n_peaks",
    "r",
    "rmse",
    "time",
    "start",
    "vgrf_101",
];

/// A product grid: every combination of the listed values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    /// Walking speeds v (m/s).
    pub speed: Vec<f64>,
    /// Step length (m) at each speed (same length as `speed`).
    pub step_length: Vec<f64>,
    /// Leg stiffnesses k (N/m).
    pub k: Vec<f64>,
    /// Leg dampings c (N·s/m²).
    pub c: Vec<f64>,
    /// Objective weights alpha, in chain order.
    pub alpha: Vec<f64>,
    /// The collocation mesh of every point.
    pub mesh: Mesh,
    /// Continuation along each chain (true) or every point cold (false).
    pub warm: bool,
    /// When a warm point is also solved cold ([`crate::sweep::Guard`]).
    pub guard: Guard,
    /// The walking model of every point (manifests written before the model family
    /// read as the ADSM).
    #[serde(default)]
    pub model: ModelKind,
}

/// The k, c or alpha axis of a grid of `model`: the values given,
/// required where the model reads the parameter; where it does not (k of the minimal
/// biped, c of it and the SLIP) the axis must not be given and is the single value the
/// point's parameters hold (k 5e4, c 0), so that every chain still has its (k, c).
pub fn model_axis(
    model: &ModelKind,
    param: SweepParam,
    given: Option<Vec<f64>>,
) -> Result<Vec<f64>, AdsmError> {
    let (uses_k, uses_c) = model.uses();
    let (used, unused_value) = match param {
        SweepParam::K => (uses_k, 5e4),
        SweepParam::C => (uses_c, 0.0),
        SweepParam::Alpha => (true, 0.0),
    };
    let name = param.name();
    match (given, used) {
        (Some(v), true) => Ok(v),
        (None, false) => Ok(vec![unused_value]),
        (None, true) => Err(AdsmError::Model(format!(
            "{name} is required for the {} model (give its values)",
            model.name()
        ))),
        (Some(_), false) => Err(AdsmError::Model(format!(
            "{name} has no meaning for the {} model",
            model.name()
        ))),
    }
}

fn count_error(field: &str, n: usize, range: Range) -> AdsmError {
    AdsmError::InvalidParameter {
        field: format!("{field} (number of values)"),
        value: n as f64,
        range,
    }
}

impl GridSpec {
    /// A warm grid (guard [`Guard::Always`]), validated. `step_length`: None gives
    /// 0.62 m at 1.25 m/s (Table 1) and the paper's step length at 1.0 and 1.5 m/s
    /// (an error at any other speed); one value applies to every speed; otherwise one
    /// value per speed.
    pub fn new(
        k: Vec<f64>,
        c: Vec<f64>,
        alpha: Vec<f64>,
        speed: Vec<f64>,
        step_length: Option<Vec<f64>>,
        mesh: Mesh,
    ) -> Result<GridSpec, AdsmError> {
        if speed.is_empty() {
            return Err(count_error("speed", 0, Range::IntClosed(1, MAX_POINTS)));
        }
        let step_length = match step_length {
            None => speed
                .iter()
                .map(|&v| {
                    if (v - TABLE1_SPEED).abs() < 1e-12 {
                        Ok(TABLE1_STEP_LENGTH)
                    } else {
                        // The builder reports a bad speed, then a missing step length.
                        Params::builder().speed(v).build()?;
                        paper_step_length(v).ok_or(AdsmError::MissingStepLength { speed: v })
                    }
                })
                .collect::<Result<Vec<f64>, AdsmError>>()?,
            Some(l) if l.len() == 1 => vec![l[0]; speed.len()],
            Some(l) if l.len() == speed.len() => l,
            Some(l) => {
                return Err(count_error(
                    "step_length",
                    l.len(),
                    Range::IntClosed(speed.len(), speed.len()),
                ))
            }
        };
        let spec = GridSpec {
            speed,
            step_length,
            k,
            c,
            alpha,
            mesh,
            warm: true,
            guard: Guard::Always,
            model: ModelKind::Adsm,
        };
        spec.validate()?;
        Ok(spec)
    }

    /// Check the spec: every list non-empty, at most [`MAX_POINTS`] points, every
    /// value valid (the error names the first bad one).
    pub fn validate(&self) -> Result<(), AdsmError> {
        for (name, v) in [
            ("speed", &self.speed),
            ("k", &self.k),
            ("c", &self.c),
            ("alpha", &self.alpha),
        ] {
            if v.is_empty() {
                return Err(count_error(name, 0, Range::IntClosed(1, MAX_POINTS)));
            }
        }
        if self.step_length.len() != self.speed.len() {
            return Err(count_error(
                "step_length",
                self.step_length.len(),
                Range::IntClosed(self.speed.len(), self.speed.len()),
            ));
        }
        let n = [
            self.speed.len(),
            self.k.len(),
            self.c.len(),
            self.alpha.len(),
        ]
        .iter()
        .try_fold(1usize, |a, &b| a.checked_mul(b))
        .unwrap_or(usize::MAX);
        if n > MAX_POINTS {
            return Err(count_error(
                "grid points",
                n,
                Range::IntClosed(1, MAX_POINTS),
            ));
        }
        // Each axis on its own (the first value of the others), so the error names the
        // bad value; then the speeds with their step lengths.
        let first = |i_s: usize, k: f64, c: f64, a: f64| self.params(i_s, k, c, a);
        for &k in &self.k {
            first(0, k, self.c[0], self.alpha[0])?;
        }
        for &c in &self.c {
            first(0, self.k[0], c, self.alpha[0])?;
        }
        for &a in &self.alpha {
            first(0, self.k[0], self.c[0], a)?;
        }
        for i_s in 0..self.speed.len() {
            first(i_s, self.k[0], self.c[0], self.alpha[0])?;
        }
        Ok(())
    }

    fn params(&self, i_speed: usize, k: f64, c: f64, alpha: f64) -> Result<Params, AdsmError> {
        Params::builder()
            .speed(self.speed[i_speed])
            .step_length(self.step_length[i_speed])
            .k(k)
            .c(c)
            .alpha(alpha)
            .mesh(self.mesh.n_ds, self.mesh.n_ss)
            .model(self.model)
            .build()
    }

    /// Number of points.
    pub fn n_points(&self) -> usize {
        self.n_chains() * self.alpha.len()
    }

    /// Number of chains (one per (speed, k, c)).
    pub fn n_chains(&self) -> usize {
        self.speed.len() * self.k.len() * self.c.len()
    }

    /// Indices (speed, k, c) of chain `j`.
    fn chain_indices(&self, j: usize) -> (usize, usize, usize) {
        let (nk, nc) = (self.k.len(), self.c.len());
        (j / (nk * nc), (j / nc) % nk, j % nc)
    }

    /// The chain `j` as an entry of the manifest.
    pub fn chain(&self, j: usize) -> ChainEntry {
        let (s, k, c) = self.chain_indices(j);
        let na = self.alpha.len();
        ChainEntry {
            id: j,
            speed: self.speed[s],
            step_length: self.step_length[s],
            k: self.k[k],
            c: self.c[c],
            points: [j * na, (j + 1) * na - 1],
        }
    }

    /// Chain `j` as the alpha sweep that solves it (one chain, the spec's policy).
    pub fn chain_sweep(&self, j: usize) -> Result<SweepSpec, AdsmError> {
        let (s, k, c) = self.chain_indices(j);
        let base = self.params(s, self.k[k], self.c[c], self.alpha[0])?;
        let mut spec = SweepSpec::new(CHAIN_AXIS, self.alpha.clone(), base);
        spec.warm = self.warm;
        spec.guard = self.guard;
        spec.segments = 1;
        Ok(spec)
    }
}

/// One chain of the partition, as the manifest lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChainEntry {
    /// Chain index (0-based).
    pub id: usize,
    /// Its speed (m/s).
    pub speed: f64,
    /// Its step length (m).
    pub step_length: f64,
    /// Its stiffness (N/m).
    pub k: f64,
    /// Its damping (N·s/m²).
    pub c: f64,
    /// First and last point index (inclusive).
    pub points: [usize; 2],
}

/// Shard `index` of `count` (1-based): the chains `j` with `j mod count = index − 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based shard number.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Shard `index`/`count` of a grid of `n_chains` chains: 1 ≤ count ≤ n_chains (no
    /// shard is empty) and 1 ≤ index ≤ count.
    pub fn new(index: usize, count: usize, n_chains: usize) -> Result<Shard, AdsmError> {
        if count == 0 || count > n_chains {
            return Err(AdsmError::InvalidParameter {
                field: "shard count N (of I/N; at most the number of chains)".into(),
                value: count as f64,
                range: Range::IntClosed(1, n_chains.max(1)),
            });
        }
        if index == 0 || index > count {
            return Err(AdsmError::InvalidParameter {
                field: format!("shard index I (of I/N = {index}/{count})"),
                value: index as f64,
                range: Range::IntClosed(1, count),
            });
        }
        Ok(Shard { index, count })
    }

    /// The whole grid as one shard.
    pub fn all() -> Shard {
        Shard { index: 1, count: 1 }
    }

    /// The shard holding chain `j` among `count` shards.
    pub fn of(j: usize, count: usize) -> Shard {
        Shard {
            index: j % count + 1,
            count,
        }
    }

    /// Its chains, in increasing order, of a grid of `n_chains` chains.
    pub fn chains(&self, n_chains: usize) -> Vec<usize> {
        (self.index - 1..n_chains).step_by(self.count).collect()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// One point of a grid: its parameters, outcome and vGRF (the columns of [`COLUMNS`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridRow {
    /// Point index (alpha fastest, then c, k, speed).
    pub point: usize,
    /// Chain index.
    pub chain: usize,
    /// Speed (m/s).
    pub speed: f64,
    /// Step length (m).
    pub step_length: f64,
    /// Stiffness k (N/m).
    pub k: f64,
    /// Damping c (N·s/m²).
    pub c: f64,
    /// Weight alpha.
    pub alpha: f64,
    /// The walking model ([`ModelKind::label`]; rows written before the model family
    /// read as the ADSM).
    #[serde(default = "adsm_label")]
    pub model: String,
    /// Status of the kept solution.
    pub status: Status,
    /// SQP iterations of the kept solution.
    pub iterations: usize,
    /// SQP iterations of all the point's solves.
    pub total_iterations: usize,
    /// The kept solution's J, J_w, J_f, T_DS, T_stance, peak vGRF and peaks (the
    /// columns [`Summary::COLUMNS`]; their fields at the top level of the JSON).
    #[serde(flatten)]
    pub summary: Summary,
    /// Pearson r against the reference.
    pub r: Option<f64>,
    /// RMSE (BW) against the reference.
    pub rmse: Option<f64>,
    /// Wall time of all the point's solves (s); the only column that differs between
    /// runs.
    pub time: f64,
    /// Which start the kept solution came from.
    pub start: Start,
    /// vGRF at 0, 1, ..., 100 % stance (BW).
    pub vgrf_101: Vec<f64>,
}

fn adsm_label() -> String {
    ModelKind::Adsm.label()
}

impl GridRow {
    fn of(point: usize, chain: usize, r: &SweepRow) -> GridRow {
        let p = &r.solution.params;
        GridRow {
            point,
            chain,
            speed: p.speed,
            step_length: p.step_length,
            k: p.k,
            c: p.c,
            alpha: p.alpha,
            model: p.model.label(),
            status: r.status,
            iterations: r.iterations,
            total_iterations: r.total_iterations,
            summary: r.summary,
            r: r.r,
            rmse: r.rmse,
            time: r.time,
            start: r.start,
            vgrf_101: r.solution.vgrf_101.clone(),
        }
    }

    /// Whether the point converged (or is acceptable).
    pub fn is_success(&self) -> bool {
        self.status.is_success()
    }
}

/// The rows of one finished chain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChainResult {
    /// Chain index.
    pub chain: usize,
    /// Its rows, in alpha order.
    pub rows: Vec<GridRow>,
}

/// Solve chain `j` of `spec` (sequentially; the guard's cold solve runs beside the
/// warm one on the current rayon pool). A failed point is a row with its status; the
/// only error is invalid input, found before any solve.
pub fn run_chain(
    spec: &GridSpec,
    j: usize,
    settings: &Settings,
    reference: Option<&Reference>,
    progress: Progress,
) -> Result<ChainResult, AdsmError> {
    if j >= spec.n_chains() {
        return Err(AdsmError::InvalidParameter {
            field: "chain".into(),
            value: j as f64,
            range: Range::IntClosed(0, spec.n_chains().saturating_sub(1)),
        });
    }
    let sweep = spec.chain_sweep(j)?;
    let res = run_sweep(&sweep, settings, reference, progress)?;
    let first = j * spec.alpha.len();
    Ok(ChainResult {
        chain: j,
        rows: res
            .rows
            .iter()
            .enumerate()
            .map(|(i, r)| GridRow::of(first + i, j, r))
            .collect(),
    })
}

/// Solve the chains `chains` of `spec`, in parallel on the current rayon pool;
/// results in the order of `chains`. `done` is called with each finished chain (from
/// worker threads; e.g. to write it out at once): an error it returns stops the run.
pub fn run_chains(
    spec: &GridSpec,
    chains: &[usize],
    settings: &Settings,
    reference: Option<&Reference>,
    progress: Progress,
    done: &(dyn Fn(&ChainResult) -> Result<(), AdsmError> + Sync),
) -> Result<Vec<ChainResult>, AdsmError> {
    spec.validate()?;
    settings.validate()?;
    chains
        .par_iter()
        .map(|&j| {
            let c = run_chain(spec, j, settings, reference, progress)?;
            done(&c)?;
            Ok(c)
        })
        .collect()
}

/// What a grid run is, written as `grid.json` beside its results and into every
/// result file's metadata: two runs with equal manifests solve the same points the
/// same way.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridManifest {
    /// [`MANIFEST_FORMAT`].
    pub format: String,
    /// adsm version that ran the grid.
    pub version: String,
    /// The grid.
    pub spec: GridSpec,
    /// Solver settings.
    pub settings: Settings,
    /// The reference r and RMSE are computed against (None: no r).
    pub reference: Option<Reference>,
    /// The parameter the chains run along ([`CHAIN_AXIS`]).
    pub chain_axis: SweepParam,
    /// Number of points.
    pub n_points: usize,
    /// The chain partition.
    pub chains: Vec<ChainEntry>,
    /// How `--shard I/N` picks chains ([`SHARD_RULE`]).
    pub shard_rule: String,
}

impl GridManifest {
    /// The manifest of running `spec` with `settings` and `reference`.
    pub fn new(spec: &GridSpec, settings: &Settings, reference: Option<&Reference>) -> Self {
        GridManifest {
            format: MANIFEST_FORMAT.into(),
            version: env!("CARGO_PKG_VERSION").into(),
            spec: spec.clone(),
            settings: settings.clone(),
            reference: reference.cloned(),
            chain_axis: CHAIN_AXIS,
            n_points: spec.n_points(),
            chains: (0..spec.n_chains()).map(|j| spec.chain(j)).collect(),
            shard_rule: SHARD_RULE.into(),
        }
    }

    /// As pretty JSON (`grid.json`).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("manifest serializes")
    }

    /// From JSON text (None: not a manifest).
    pub fn from_json(text: &str) -> Option<GridManifest> {
        serde_json::from_str::<GridManifest>(text)
            .ok()
            .filter(|m| m.format == MANIFEST_FORMAT)
    }

    /// Whether the reference is a template (r against a template is not a fit).
    pub fn reference_is_template(&self) -> bool {
        self.reference
            .as_ref()
            .is_some_and(|r| r.source.starts_with(TEMPLATE_LABEL))
    }

    /// The first top-level field where `other` differs (None: equal), e.g.
    /// `"settings"`; for the spec and the settings, the field inside (`"spec.k"`).
    pub fn difference(&self, other: &GridManifest) -> Option<String> {
        let a = serde_json::to_value(self).expect("manifest serializes");
        let b = serde_json::to_value(other).expect("manifest serializes");
        let (a, b) = (a.as_object()?, b.as_object()?);
        for (key, va) in a {
            let vb = b.get(key);
            if vb == Some(va) {
                continue;
            }
            if let (Some(oa), Some(ob)) = (va.as_object(), vb.and_then(|v| v.as_object())) {
                if let Some(inner) = oa.keys().find(|k| oa.get(*k) != ob.get(*k)) {
                    return Some(format!("{key}.{inner}"));
                }
            }
            return Some(key.clone());
        }
        None
    }
}

/// One result file of a sharded run, as [`check_parts`] sees it.
#[derive(Clone, Debug)]
pub struct Part {
    /// The file (for messages).
    pub file: String,
    /// The manifest the file was written under.
    pub manifest: GridManifest,
    /// Its chain.
    pub chain: usize,
    /// The shard that wrote it.
    pub shard: Shard,
    /// Its point indices, in row order.
    pub points: Vec<usize>,
}

/// Why the result files of a sharded run do not make one grid.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// No result file at all.
    #[error("no result files in {0}: run `adsm grid ... --out DIR` first")]
    NoParts(String),
    /// A file from another grid or other settings.
    #[error("{file} belongs to another run than grid.json: its {field} differs")]
    Mismatch {
        /// The file.
        file: String,
        /// The first field that differs.
        field: String,
    },
    /// A file whose rows are not its chain's points.
    #[error("{file}: its rows are not the points of chain {chain}")]
    BadChain {
        /// The file.
        file: String,
        /// Its chain.
        chain: usize,
    },
    /// A chain in two files.
    #[error("shard {shard} is duplicated: chain {chain} (points {first}..={last}) is in {files}")]
    Duplicate {
        /// The shard (I/N) of the second file.
        shard: String,
        /// The chain.
        chain: usize,
        /// Its first point.
        first: usize,
        /// Its last point.
        last: usize,
        /// The files holding it.
        files: String,
    },
    /// Chains with no file.
    #[error(
        "shard {shard} is missing: no result for chain(s) {chains} of {n_chains} \
         (run `adsm grid ... --shard {shard} --out DIR --resume`)"
    )]
    Missing {
        /// The shard(s) (I/N) that should have written them.
        shard: String,
        /// The chains.
        chains: String,
        /// Number of chains of the grid.
        n_chains: usize,
    },
}

/// Check that `parts` cover the grid of `manifest` exactly once, all with the same
/// manifest; returns the parts' indices in chain order. Shards are named with the
/// shard count the files were written with (the most common one for a chain no file
/// has).
pub fn check_parts(
    manifest: &GridManifest,
    parts: &[Part],
    dir: &str,
) -> Result<Vec<usize>, MergeError> {
    if parts.is_empty() {
        return Err(MergeError::NoParts(dir.into()));
    }
    let n_chains = manifest.chains.len();
    let na = manifest.spec.alpha.len();
    let mut by_chain: Vec<Vec<usize>> = vec![Vec::new(); n_chains];
    for (i, p) in parts.iter().enumerate() {
        if let Some(field) = manifest.difference(&p.manifest) {
            return Err(MergeError::Mismatch {
                file: p.file.clone(),
                field,
            });
        }
        let expected: Vec<usize> = (p.chain * na..(p.chain + 1) * na).collect();
        if p.chain >= n_chains || p.points != expected {
            return Err(MergeError::BadChain {
                file: p.file.clone(),
                chain: p.chain,
            });
        }
        by_chain[p.chain].push(i);
    }
    for (j, holders) in by_chain.iter().enumerate() {
        if holders.len() > 1 {
            let files: Vec<String> = holders
                .iter()
                .map(|&i| format!("{} (shard {})", parts[i].file, parts[i].shard))
                .collect();
            return Err(MergeError::Duplicate {
                shard: parts[holders[1]].shard.to_string(),
                chain: j,
                first: j * na,
                last: (j + 1) * na - 1,
                files: files.join(" and "),
            });
        }
    }
    let missing: Vec<usize> = (0..n_chains).filter(|&j| by_chain[j].is_empty()).collect();
    if !missing.is_empty() {
        let mut counts: BTreeMap<usize, usize> = BTreeMap::new();
        for p in parts {
            *counts.entry(p.shard.count).or_default() += 1;
        }
        let n = counts
            .iter()
            .max_by_key(|(n, c)| (**c, std::cmp::Reverse(**n)))
            .map(|(n, _)| *n)
            .unwrap_or(1);
        let mut shards: Vec<Shard> = missing.iter().map(|&j| Shard::of(j, n)).collect();
        shards.sort();
        shards.dedup();
        let names: Vec<String> = shards.iter().map(|s| s.to_string()).collect();
        let chains: Vec<String> = missing.iter().map(|j| j.to_string()).collect();
        return Err(MergeError::Missing {
            shard: names.join(", "),
            chains: chains.join(", "),
            n_chains,
        });
    }
    Ok(by_chain.iter().map(|h| h[0]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> GridSpec {
        GridSpec::new(
            vec![4e4, 5e4],
            vec![1e4, 2e4, 3e4],
            vec![1e-4, 2e-4],
            vec![1.25],
            None,
            Mesh { n_ds: 3, n_ss: 4 },
        )
        .unwrap()
    }

    /// k and c are required where the model reads them, refused where it does not,
    /// and otherwise the one value the point's parameters hold.
    #[test]
    fn a_models_axes_are_its_own_parameters() {
        let slip = ModelKind::Slip {
            l0: 1.21,
            free_k: false,
            free_l0: false,
        };
        let mb = ModelKind::MinimalBiped;
        let adsm = ModelKind::Adsm;
        let v = Some(vec![1e4, 2e4]);
        assert_eq!(
            model_axis(&slip, SweepParam::K, v.clone()).unwrap(),
            vec![1e4, 2e4]
        );
        assert_eq!(model_axis(&slip, SweepParam::C, None).unwrap(), vec![0.0]);
        assert_eq!(model_axis(&mb, SweepParam::K, None).unwrap(), vec![5e4]);
        let msg = |r: Result<Vec<f64>, AdsmError>| r.unwrap_err().to_string();
        assert!(msg(model_axis(&mb, SweepParam::K, v.clone())).contains("minimal-biped"));
        assert!(msg(model_axis(&slip, SweepParam::C, v)).contains("c has no meaning"));
        assert!(msg(model_axis(&adsm, SweepParam::K, None)).contains("k is required"));
        assert!(model_axis(&adsm, SweepParam::Alpha, None).is_err());
    }

    /// The grid's summary columns are the summary's, in its order.
    #[test]
    fn the_columns_hold_the_summary_columns() {
        let at = COLUMNS
            .iter()
            .position(|&c| c == Summary::COLUMNS[0])
            .unwrap();
        assert_eq!(COLUMNS[at..at + Summary::LEN], Summary::COLUMNS);
    }

    #[test]
    fn chains_and_points() {
        let s = spec();
        assert_eq!((s.n_chains(), s.n_points()), (6, 12));
        let c = s.chain(4);
        assert_eq!((c.k, c.c, c.points), (5e4, 2e4, [8, 9]));
        assert_eq!(s.step_length, vec![0.62]);
        let sw = s.chain_sweep(4).unwrap();
        assert_eq!((sw.base.k, sw.base.c, &sw.values), (5e4, 2e4, &s.alpha));
    }

    #[test]
    fn shards_partition_the_chains() {
        for n in 1..=6 {
            let mut all: Vec<usize> = (1..=n)
                .flat_map(|i| Shard::new(i, n, 6).unwrap().chains(6))
                .collect();
            all.sort();
            assert_eq!(all, (0..6).collect::<Vec<_>>());
            for j in 0..6 {
                assert!(Shard::of(j, n).chains(6).contains(&j));
            }
        }
        assert!(Shard::new(0, 3, 6).is_err());
        assert!(Shard::new(4, 3, 6).is_err());
        assert!(Shard::new(1, 7, 6).is_err());
        assert!(Shard::new(1, 0, 6).is_err());
    }

    #[test]
    fn bad_input_names_the_value() {
        let m = Mesh { n_ds: 3, n_ss: 4 };
        let e = GridSpec::new(vec![], vec![1.0], vec![0.0], vec![1.25], None, m).unwrap_err();
        assert!(e.to_string().contains("k (number of values) = 0"), "{e}");
        let e = GridSpec::new(vec![-1.0], vec![1.0], vec![0.0], vec![1.25], None, m).unwrap_err();
        assert!(e.to_string().contains("k = -1"), "{e}");
        let e = GridSpec::new(vec![1e4], vec![1.0], vec![0.0], vec![1.1], None, m).unwrap_err();
        assert!(matches!(e, AdsmError::MissingStepLength { .. }), "{e}");
        let e = GridSpec::new(
            vec![1e4],
            vec![1.0],
            vec![0.0],
            vec![1.0, 1.5],
            Some(vec![1.0; 3]),
            m,
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("step_length (number of values) = 3"),
            "{e}"
        );
    }

    fn parts(m: &GridManifest, n: usize) -> Vec<Part> {
        let na = m.spec.alpha.len();
        (1..=n)
            .flat_map(|i| {
                Shard::new(i, n, m.chains.len())
                    .unwrap()
                    .chains(m.chains.len())
                    .into_iter()
                    .map(move |j| (i, j))
            })
            .map(|(i, j)| Part {
                file: format!("c{j}-s{i}"),
                manifest: m.clone(),
                chain: j,
                shard: Shard { index: i, count: n },
                points: (j * na..(j + 1) * na).collect(),
            })
            .collect()
    }

    #[test]
    fn merge_check_names_missing_and_duplicated_shards() {
        let m = GridManifest::new(&spec(), &Settings::default(), None);
        let ok = parts(&m, 3);
        let order = check_parts(&m, &ok, "d").unwrap();
        let chains: Vec<usize> = order.iter().map(|&i| ok[i].chain).collect();
        assert_eq!(chains, (0..6).collect::<Vec<_>>());
        let missing: Vec<Part> = ok.iter().filter(|p| p.shard.index != 2).cloned().collect();
        let e = check_parts(&m, &missing, "d").unwrap_err().to_string();
        assert!(
            e.contains("shard 2/3 is missing") && e.contains("chain(s) 1, 4"),
            "{e}"
        );
        let mut dup = ok.clone();
        dup.push(Part {
            file: "copy".into(),
            ..ok[1].clone()
        });
        let e = check_parts(&m, &dup, "d").unwrap_err().to_string();
        assert!(e.contains("is duplicated") && e.contains("copy"), "{e}");
        let mut other = ok.clone();
        other[0].manifest.settings.max_iter += 1;
        let e = check_parts(&m, &other, "d").unwrap_err().to_string();
        assert!(e.contains("settings.max_iter"), "{e}");
        assert!(matches!(
            check_parts(&m, &[], "d"),
            Err(MergeError::NoParts(_))
        ));
    }
}
