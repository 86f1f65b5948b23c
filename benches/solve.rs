//! Cold solves of the paper's three Fig. 4 cases at the default mesh (20, 40), one
//! warm re-solve after a 1 % change of k, and one Clarabel subproblem at a converged
//! point (the floor under an SQP iteration). Run: `cargo bench --bench solve`.
//! SQP and QP iteration counts are printed once per case next to criterion's times.
//! The sweeps are in `benches/sweep.rs`.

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
    // One subproblem at the converged point: warm start from the solution (same mesh:
    // trajectory and multipliers), a tolerance no point meets and one iteration, so
    // the run builds and solves one subproblem there (two where the line search tries
    // its second-order correction: then the mean of the two). Only Clarabel's time
    // (setup and solve, `info.times.subproblem`) is counted.
    let mut g = c.benchmark_group("subproblem_at_converged_point");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_millis(1));
    // the SQP's subproblem (the interior point, the default method, has none)
    let one = Settings::builder()
        .method(adsm::Method::Sqp)
        .tol(1e-300)
        .max_iter(1)
        .build()
        .unwrap();
    for (v, k, cc, a) in FIG4 {
        let p = Params::builder()
            .speed(v)
            .k(k)
            .c(cc)
            .alpha(a)
            .build()
            .unwrap();
        let base = solve(&p, &settings, None).unwrap();
        let s = solve(&p, &one, Some(&base)).unwrap();
        assert!(s.info.qp_solves >= 1);
        let per = |s: &adsm::Solution| s.info.times.subproblem / s.info.qp_solves as f64;
        eprintln!(
            "{v} m/s subproblem at the optimum: {} subproblem(s), {:.1} QP iterations and {:.2} ms each",
            s.info.qp_solves,
            s.info.qp_iterations as f64 / s.info.qp_solves as f64,
            1e3 * per(&s)
        );
        g.bench_function(format!("{v}"), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let s = solve(&p, &one, Some(&base)).unwrap();
                    total += Duration::from_secs_f64(per(&s));
                }
                total
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
