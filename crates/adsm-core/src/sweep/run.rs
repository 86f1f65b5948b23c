//! Running sweeps: chains in parallel on a rayon pool, with or without checkpoints.

use super::chain::{next_ahead, run_chain, solve_ahead, Gated};
use super::checkpoint::Checkpoint;
use super::gate::{Gate, Kind, Priority};
use super::rows::{Progress, SweepResult, SweepRow};
use super::shared::share_identical_points;
use super::single_start::DefaultSolves;
use super::spec::Guard;
use super::spec::SweepSpec;
use super::spread::{hop_spread, spread_shared};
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
    let chains = if jobs.iter().all(|(spec, _)| scheduled(spec)) {
        run_scheduled(jobs, &tasks, settings, progress, checkpoint)
    } else {
        tasks
            .par_iter()
            .map(|t| run_task(jobs, t, settings, progress, checkpoint, None))
            .collect()
    };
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
    let refs: Vec<Option<&Reference>> = jobs.iter().map(|(_, r)| r.as_ref()).collect();
    let changed = share_identical_points(&mut results, &refs);
    let spread = spread_shared(&mut results, &changed, settings, &refs)?;
    hop_spread(&mut results, spread, settings, &refs)?;
    Ok(results)
}

/// Run chain `task` (job index, point range) of `jobs`, gated or not.
fn run_task(
    jobs: &[(SweepSpec, Option<Reference>)],
    task: &(usize, std::ops::Range<usize>),
    settings: &Settings,
    progress: Progress,
    checkpoint: Option<&Checkpoint>,
    gated: Option<Gated>,
) -> Result<Vec<SweepRow>, AdsmError> {
    let (spec, reference) = &jobs[task.0];
    run_chain(
        spec,
        task.1.clone(),
        settings,
        reference.as_ref(),
        progress,
        checkpoint,
        gated,
    )
}

/// Whether a sweep's chains run scheduled ([`run_scheduled`]): single-start
/// continuation chains, whose every solve but the default-guess ones waits on the one
/// before.
fn scheduled(spec: &SweepSpec) -> bool {
    spec.warm && spec.starts == 1
}

/// Run continuation chains `tasks` each on a thread of its own, with as many helper
/// threads computing the default guard's default-guess solves ahead of them; every
/// solve passes one [`Gate`] of as many slots as the current rayon pool has threads,
/// so no more solves run at once than on the pool, and a free core goes to the
/// chain with the most work left ([`super::gate`]). Results in task order, the same
/// as on the pool.
fn run_scheduled(
    jobs: &[(SweepSpec, Option<Reference>)],
    tasks: &[(usize, std::ops::Range<usize>)],
    settings: &Settings,
    progress: Progress,
    checkpoint: Option<&Checkpoint>,
) -> Vec<Result<Vec<SweepRow>, AdsmError>> {
    let n = rayon::current_num_threads();
    let always = |j: usize| jobs[j].0.guard == Guard::Always;
    // the solves a chain of m points is expected to run: its warm solves and, under
    // the default guard, its cold ones and a backward pass over every point
    let solves: Vec<usize> = tasks
        .iter()
        .map(|(j, r)| {
            let m = r.len();
            if always(*j) {
                3 * m.max(1) - 2
            } else {
                m
            }
        })
        .collect();
    let gate = Gate::new(n, &solves);
    let defaults: Vec<Option<DefaultSolves>> = tasks
        .iter()
        .map(|(j, r)| always(*j).then(|| DefaultSolves::new(r.len())))
        .collect();
    // the next default-guess solve that no thread has taken on, of the chain with the
    // most work left that has one
    let next = || {
        gate.by_work_left().into_iter().find_map(|c| {
            let ((j, r), d) = (&tasks[c], defaults[c].as_ref()?);
            next_ahead(&jobs[*j].0, r.clone(), settings, checkpoint, d).map(|i| (c, i))
        })
    };
    let helper = || {
        while let Some((c, i)) = next() {
            let priority = Priority {
                kind: Kind::Ahead,
                chain: c,
                point: i,
            };
            let slot = gate.acquire(priority);
            // what is first may have changed while waiting for the slot
            if let Some((c, i)) = next() {
                let ((j, r), d) = (&tasks[c], &defaults[c]);
                let d = d.as_ref().expect("a chain with default-guess cells");
                slot.run(c, || solve_ahead(&jobs[*j].0, r.start, i, settings, d));
            }
        }
    };
    std::thread::scope(|sc| {
        for _ in 0..n {
            sc.spawn(helper);
        }
        let handles: Vec<_> = tasks
            .iter()
            .zip(&defaults)
            .enumerate()
            .map(|(c, (t, d))| {
                let gated = Gated {
                    gate: &gate,
                    chain: c,
                    defaults: d.as_ref(),
                };
                sc.spawn(move || run_task(jobs, t, settings, progress, checkpoint, Some(gated)))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    })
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
