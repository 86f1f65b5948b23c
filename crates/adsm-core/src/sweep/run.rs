//! Running sweeps: chains in parallel on a rayon pool, with or without checkpoints.

use super::chain::run_chain;
use super::checkpoint::Checkpoint;
use super::rows::{Progress, SweepResult, SweepRow};
use super::spec::SweepSpec;
use crate::error::{AdsmError, Range};
use crate::reference::Reference;
use crate::sqp::Settings;
use rayon::prelude::*;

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
