//! Cold solves of the paper's three Fig. 4 cases at the default mesh (20, 40), and one
//! warm re-solve after a 1 % change of k. Run: `cargo bench --bench solve`.
//! SQP and QP iteration counts are printed once per case next to criterion's times.

use adsm::{solve, Params, Settings};
use criterion::{criterion_group, criterion_main, Criterion};
use std::time::Duration;

const FIG4: [(f64, f64, f64, f64); 3] = [
    (1.0, 4e4, 1e4, 2.2e-4),
    (1.25, 5e4, 2e4, 2.2e-4),
    (1.5, 7e4, 4.2e4, 1.9e-4),
];

fn bench(c: &mut Criterion) {
    let settings = Settings::default();
    let mut g = c.benchmark_group("fig4_cold");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_millis(1));
    for (v, k, cc, a) in FIG4 {
        let p = Params::builder()
            .speed(v)
            .k(k)
            .c(cc)
            .alpha(a)
            .build()
            .unwrap();
        let s = solve(&p, &settings, None).unwrap();
        eprintln!(
            "{v} m/s cold: {:?}, {} SQP iterations, {} QP iterations, {:.3} s",
            s.status, s.info.iterations, s.info.qp_iterations, s.info.times.total
        );
        g.bench_function(format!("{v}"), |b| {
            b.iter(|| solve(&p, &settings, None).unwrap())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("warm_k_plus_1pct");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_millis(1));
    for (v, k, cc, a) in FIG4 {
        let p = Params::builder()
            .speed(v)
            .k(k)
            .c(cc)
            .alpha(a)
            .build()
            .unwrap();
        let base = solve(&p, &settings, None).unwrap();
        let p2 = Params::builder()
            .speed(v)
            .k(1.01 * k)
            .c(cc)
            .alpha(a)
            .build()
            .unwrap();
        let s = solve(&p2, &settings, Some(&base)).unwrap();
        eprintln!(
            "{v} m/s warm (k +1 %): {:?}, {} SQP iterations, {} QP iterations, {:.3} s",
            s.status, s.info.iterations, s.info.qp_iterations, s.info.times.total
        );
        g.bench_function(format!("{v}"), |b| {
            b.iter(|| solve(&p2, &settings, Some(&base)).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
