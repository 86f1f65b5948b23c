//! Sweeps end to end: the stiffness sweep with warm continuation (the default guard:
//! every point also cold) and with every point cold, and the whole of Table 1 (60 points, the three sweeps in parallel on
//! the rayon pool). Each run takes a minute or more, so criterion's minimum of 10
//! samples makes this a long benchmark (about 35 min here); one group at a time:
//! `cargo bench --bench sweep -- stiffness` or `-- table1`.
//! Points, statuses and summed SQP iterations are printed once per run.

use adsm::sweep::{no_progress, run_sweeps, SweepParam, SweepSpec};
use adsm::{Mesh, Settings};
use criterion::{criterion_group, criterion_main, Criterion};
use std::time::Duration;

fn report(name: &str, specs: &[SweepSpec], settings: &Settings) {
    let jobs: Vec<_> = specs.iter().map(|s| (s.clone(), None)).collect();
    let t = std::time::Instant::now();
    let out = run_sweeps(&jobs, settings, &no_progress).unwrap();
    let rows: Vec<_> = out.iter().flat_map(|r| r.rows.iter()).collect();
    let converged = rows
        .iter()
        .filter(|r| r.status == adsm::Status::Converged)
        .count();
    let iters: usize = rows.iter().map(|r| r.total_iterations).sum();
    eprintln!(
        "{name}: {} points, {converged} Converged, {iters} SQP iterations (all attempts), {:.2} s",
        rows.len(),
        t.elapsed().as_secs_f64()
    );
}

fn bench(c: &mut Criterion) {
    let settings = Settings::default();
    let mesh = Mesh::default();
    let warm = SweepSpec::table1(SweepParam::K, mesh).unwrap();
    let cold = SweepSpec {
        warm: false,
        ..warm.clone()
    };
    let mut g = c.benchmark_group("stiffness_sweep");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(1));
    for (name, spec) in [("warm", &warm), ("cold", &cold)] {
        report(
            &format!("stiffness sweep {name}"),
            std::slice::from_ref(spec),
            &settings,
        );
        let jobs = vec![(spec.clone(), None)];
        g.bench_function(name, |b| {
            b.iter(|| run_sweeps(&jobs, &settings, &no_progress).unwrap())
        });
    }
    g.finish();
    let table1: Vec<SweepSpec> = SweepParam::ALL
        .iter()
        .map(|&p| SweepSpec::table1(p, mesh).unwrap())
        .collect();
    report("Table 1", &table1, &settings);
    let jobs: Vec<_> = table1.iter().map(|s| (s.clone(), None)).collect();
    let mut g = c.benchmark_group("table1");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(1));
    g.bench_function("60_points", |b| {
        b.iter(|| run_sweeps(&jobs, &settings, &no_progress).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
