//! `adsm grid` and `adsm merge`: a parameter grid as chains (see
//! [`adsm_core::grid`]), optionally one shard of it, written as Parquet; and the check
//! and merge of a sharded run's files.
//!
//! Layout of `--out DIR`: `DIR/grid.json` (the manifest, the same for every shard),
//! `DIR/parts/chain-<j>.shard-<I>-of-<N>.parquet` (one file per finished chain, written
//! atomically when the chain is done), and after `adsm merge DIR` `DIR/grid.parquet`
//! (every point in point order).

use crate::grid_parquet::{self, batch, part_metadata, read_part, schema, PartFile};
use crate::out::outln;
use crate::problem::SolverArgs;
use crate::sweep_cmd::{load_spec, parse_range, parse_values, points_bar, ChainOpts};
use crate::Failure;
use adsm_core::grid::{
    check_parts, model_axis, run_chains, ChainResult, GridManifest, GridSpec, Part, Shard,
};
use adsm_core::io::write_atomic;
use adsm_core::sweep::{with_threads, PointEvent, SweepParam};
use anyhow::Context;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// `adsm grid`.
#[derive(clap::Args, Debug)]
#[command(mut_arg("starts", |a| a.help(
    "Starts per point; only 1 in grids (multi-start runs on solve, sweep and bestfit)"
)))]
pub struct GridArgs {
    /// Leg stiffnesses k (N/m): a list `A,B,C` or a range `START:STOP:N` (N values,
    /// ends included; `START:STOP:N:log` for geometric spacing). Required where the
    /// model reads k (not for --model minimal-biped).
    #[arg(long, value_name = "LIST|RANGE", allow_hyphen_values = true)]
    k: Option<String>,
    /// Leg dampings c (N·s/m²): a list or a range, as --k. Required where the model
    /// reads c (not for --model minimal-biped or slip).
    #[arg(long, value_name = "LIST|RANGE", allow_hyphen_values = true)]
    c: Option<String>,
    /// Objective weights alpha in [0, 1], the chain axis: a list or a range, as --k.
    #[arg(long, value_name = "LIST|RANGE", allow_hyphen_values = true)]
    alpha: String,
    /// Walking speeds (m/s), a list or a range. At 1.25 m/s the step length is 0.62 m
    /// (Table 1), at 1.0 and 1.5 the paper's.
    #[arg(
        long,
        value_name = "LIST|RANGE",
        default_value = "1.25",
        allow_hyphen_values = true
    )]
    speed: String,
    /// Step lengths (m): one for every speed, or one per speed; required at speeds
    /// other than 1.0, 1.25, 1.5.
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    step_length: Option<String>,
    /// Run only shard I of N (1 ≤ I ≤ N): the chains j with j mod N = I − 1, so the
    /// tasks 1..N of a job array cover the grid exactly once.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Output directory: grid.json and parts/*.parquet (one file per chain).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Keep the chains this shard already finished in --out (same grid.json) and solve
    /// only the others.
    #[arg(long)]
    resume: bool,
    /// Measured vGRF for the r and rmse columns: a CSV file (stance_pct, mean_bw[,
    /// sd_bw]) or `wbds:SPEED`, a bundled curve (without it they are empty).
    #[arg(long, value_name = "FILE|wbds:SPEED")]
    reference: Option<String>,
    #[command(flatten)]
    chain: ChainOpts,
    #[command(flatten)]
    solver: SolverArgs,
}

/// `adsm merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The --out DIR of the shards.
    #[arg(value_name = "DIR")]
    dir: PathBuf,
    /// The merged file (default DIR/grid.parquet).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

fn usage(msg: impl Into<String>) -> Failure {
    Failure::Usage(msg.into())
}

/// A `LIST|RANGE` value of flag `--name`.
fn parse_axis(name: &str, s: &str) -> Result<Vec<f64>, Failure> {
    let rename = |f: Failure| match f {
        Failure::Usage(m) => usage(
            m.replace("--values", &format!("--{name}"))
                .replace("--range with --log", &format!("--{name} START:STOP:N:log"))
                .replace("--range", &format!("--{name}")),
        ),
        other => other,
    };
    if s.trim().is_empty() {
        return Err(usage(format!(
            "--{name}: empty list (give one or more values, A,B,C, or START:STOP:N)"
        )));
    }
    if s.contains(':') {
        let (range, log) = match s.strip_suffix(":log") {
            Some(r) => (r, true),
            None => (s, false),
        };
        parse_range(range, log).map_err(rename)
    } else {
        parse_values(s).map_err(rename)
    }
}

/// `I/N` of `--shard` for a grid of `n_chains` chains.
fn parse_shard(s: &str, n_chains: usize) -> Result<Shard, Failure> {
    let bad = || {
        usage(format!(
            "--shard `{s}`: expected I/N with integers 1 <= I <= N <= {n_chains} (the number of chains)"
        ))
    };
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let i: usize = i.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    Shard::new(i, n, n_chains).map_err(|e| usage(format!("--shard {s}: {e}")))
}

fn part_path(dir: &Path, chain: usize, shard: Shard) -> PathBuf {
    dir.join("parts").join(format!(
        "chain-{chain:06}.shard-{}-of-{}.parquet",
        shard.index, shard.count
    ))
}

/// The grid of the flags (with its settings and reference), validated.
fn manifest(a: &GridArgs) -> Result<GridManifest, Failure> {
    if a.solver.starts() != 1 {
        return Err(usage(format!(
            "--starts {}: only 1 is supported in grids (multi-start runs on solve, sweep and bestfit)",
            a.solver.starts()
        )));
    }
    let model = a.solver.model.kind()?;
    let axis = |p: SweepParam, given: &Option<String>| -> Result<Vec<f64>, Failure> {
        let values = given
            .as_deref()
            .map(|s| parse_axis(p.name(), s))
            .transpose()?;
        Ok(model_axis(&model, p, values).map_err(|e| usage(format!("--{e}")))?)
    };
    let k = axis(SweepParam::K, &a.k)?;
    let c = axis(SweepParam::C, &a.c)?;
    let alpha = parse_axis("alpha", &a.alpha)?;
    let speed = parse_axis("speed", &a.speed)?;
    let step_length = a
        .step_length
        .as_deref()
        .map(|s| parse_axis("step-length", s))
        .transpose()?;
    let mut spec = GridSpec::new(k, c, alpha, speed, step_length, a.solver.mesh())?;
    spec.warm = !a.chain.cold;
    spec.guard = a.chain.guard.into();
    spec.model = model;
    let settings = a.solver.settings(false)?;
    let reference = a.reference.as_deref().map(load_spec).transpose()?;
    Ok(GridManifest::new(&spec, &settings, reference.as_ref()))
}

/// Write `DIR/grid.json`, or check that the one there is the same grid.
fn claim_dir(dir: &Path, m: &GridManifest) -> Result<(), Failure> {
    let path = dir.join("grid.json");
    if let Ok(text) = std::fs::read_to_string(&path) {
        let Some(old) = GridManifest::from_json(&text) else {
            return Err(usage(format!(
                "{} is not an adsm grid manifest: use another --out",
                path.display()
            )));
        };
        if let Some(field) = old.difference(m) {
            return Err(usage(format!(
                "{} holds another grid (its {field} differs): use another --out, or the \
                 same flags as the run that wrote it",
                path.display()
            )));
        }
        return Ok(());
    }
    write_atomic(&path, m.to_json().as_bytes())
        .map_err(anyhow::Error::from)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// A finished chain file of this run (None: absent or from another grid).
fn finished(path: &Path, m: &GridManifest, chain: usize) -> Option<PartFile> {
    let p = read_part(path).ok()?;
    (p.manifest == *m && p.chain == chain).then_some(p)
}

/// `adsm grid`.
pub fn run_grid_cmd(a: &GridArgs) -> Result<u8, Failure> {
    let m = manifest(a)?;
    let n_chains = m.chains.len();
    let shard = match &a.shard {
        Some(s) => parse_shard(s, n_chains)?,
        None => Shard::all(),
    };
    claim_dir(&a.out, &m)?;
    let mine = shard.chains(n_chains);
    let mut resumed_failed = 0;
    let mut todo = Vec::new();
    for &j in &mine {
        match a
            .resume
            .then(|| finished(&part_path(&a.out, j, shard), &m, j))
            .flatten()
        {
            Some(p) => resumed_failed += p.failed(),
            None => todo.push(j),
        }
    }
    let na = m.spec.alpha.len();
    let n_resumed = mine.len() - todo.len();
    let bar = points_bar(todo.len() * na);
    let failed = AtomicUsize::new(resumed_failed);
    let on_point = |e: &PointEvent| {
        if !e.success {
            failed.fetch_add(1, Ordering::Relaxed);
        }
        if let Some(b) = &bar {
            b.set_message(format!("{} failed", failed.load(Ordering::Relaxed)));
            b.inc(1);
        }
    };
    let manifest_json = m.to_json();
    let write_chain = |c: &ChainResult| -> Result<(), adsm_core::AdsmError> {
        let path = part_path(&a.out, c.chain, shard);
        let s = schema(part_metadata(&manifest_json, c.chain, shard));
        batch(&c.rows, s.clone())
            .and_then(|b| grid_parquet::write(&path, s, &[b]))
            .map_err(|e| adsm_core::AdsmError::Io {
                path: path.display().to_string(),
                source: std::io::Error::other(format!("{e:#}")),
            })
    };
    let t0 = std::time::Instant::now();
    let results = with_threads(a.chain.threads, || {
        run_chains(
            &m.spec,
            &todo,
            &m.settings,
            m.reference.as_ref(),
            &on_point,
            &write_chain,
        )
    })?;
    let results = results.map_err(|e| match e {
        e @ adsm_core::AdsmError::Io { .. } => Failure::Other(e.into()),
        e => Failure::Input(e),
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let n_failed = failed.load(Ordering::Relaxed);
    let solved: usize = results.iter().map(|c| c.rows.len()).sum();
    outln!(
        "grid of {} points in {n_chains} chains along alpha; shard {shard}: {} chains, {} points \
         ({solved} solved, {} from finished chains), {n_failed} failed, {:.2} s wall",
        m.n_points,
        mine.len(),
        mine.len() * na,
        n_resumed * na,
        t0.elapsed().as_secs_f64()
    );
    outln!(
        "wrote {} and {} chain file(s) in {}",
        a.out.join("grid.json").display(),
        results.len(),
        a.out.join("parts").display()
    );
    Ok(if n_failed > 0 {
        crate::EXIT_NOT_CONVERGED
    } else {
        0
    })
}

/// The chain files in `DIR/parts` (temporary files, whose names start with `.`, are
/// never results).
fn part_files(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let parts = dir.join("parts");
    let mut files = Vec::new();
    let entries = match std::fs::read_dir(&parts) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(files),
        Err(e) => return Err(e).with_context(|| format!("listing {}", parts.display())),
    };
    for e in entries {
        let p = e?.path();
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
        if let Some(n) = name {
            if !n.starts_with('.') && n.ends_with(".parquet") {
                files.push(p);
            }
        }
    }
    files.sort();
    Ok(files)
}

/// `adsm merge`.
pub fn run_merge_cmd(a: &MergeArgs) -> Result<u8, Failure> {
    let mpath = a.dir.join("grid.json");
    let text = std::fs::read_to_string(&mpath).map_err(|e| {
        usage(format!(
            "{}: {e} (not an `adsm grid --out` directory?)",
            mpath.display()
        ))
    })?;
    let m = GridManifest::from_json(&text)
        .ok_or_else(|| usage(format!("{} is not an adsm grid manifest", mpath.display())))?;
    let files = part_files(&a.dir)?;
    let mut read = Vec::with_capacity(files.len());
    for f in &files {
        read.push(read_part(f).map_err(|e| usage(format!("{e:#}")))?);
    }
    let parts: Vec<Part> = files
        .iter()
        .zip(&read)
        .map(|(f, p)| Part {
            file: f.display().to_string(),
            manifest: p.manifest.clone(),
            chain: p.chain,
            shard: p.shard,
            points: p.points(),
        })
        .collect();
    let order = check_parts(&m, &parts, &a.dir.join("parts").display().to_string())
        .map_err(|e| usage(e.to_string()))?;
    let merged = schema(HashMap::from([(
        grid_parquet::META_GRID.to_string(),
        m.to_json(),
    )]));
    let mut batches = Vec::new();
    for &i in &order {
        for b in &read[i].batches {
            batches.push(
                arrow_array::RecordBatch::try_new(merged.clone(), b.columns().to_vec())
                    .with_context(|| format!("{}: unexpected columns", files[i].display()))?,
            );
        }
    }
    let out = a.out.clone().unwrap_or_else(|| a.dir.join("grid.parquet"));
    grid_parquet::write(&out, merged, &batches)
        .with_context(|| format!("writing {}", out.display()))?;
    let mut shards: Vec<Shard> = read.iter().map(|p| p.shard).collect();
    shards.sort();
    shards.dedup();
    let names: Vec<String> = shards.iter().map(|s| s.to_string()).collect();
    let n_failed: usize = read.iter().map(|p| p.failed()).sum();
    outln!(
        "{} points in {} chains from shard(s) {}: complete, {n_failed} failed",
        m.n_points,
        m.chains.len(),
        names.join(", ")
    );
    outln!("wrote {}", out.display());
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_and_shards() {
        assert_eq!(parse_axis("k", "1,2").ok().unwrap(), vec![1.0, 2.0]);
        assert_eq!(parse_axis("k", "1:3:3").ok().unwrap(), vec![1.0, 2.0, 3.0]);
        let v = parse_axis("k", "1e3:1e5:3:log").ok().unwrap();
        assert!((v[1] - 1e4).abs() < 1e-6);
        for bad in ["", "1:2", "x", "1,,2", "0:1:3:log"] {
            match parse_axis("k", bad) {
                Err(Failure::Usage(m)) => assert!(m.contains("--k"), "{bad}: {m}"),
                _ => panic!("{bad} accepted"),
            }
        }
        assert_eq!(
            parse_shard("2/3", 16).ok().unwrap(),
            Shard { index: 2, count: 3 }
        );
        for bad in ["0/3", "4/3", "1/17", "x/3", "3"] {
            assert!(parse_shard(bad, 16).is_err(), "{bad}");
        }
    }
}
