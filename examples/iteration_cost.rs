//! The cost of one interior-point solve by phase, repeated: for profiling
//! (`perf record`, `valgrind --tool=callgrind`) and instruction counts at one mesh.
//! The 1.25 m/s Fig. 4 case cold at (N, 2N), or the three Fig. 4 cases cold at the
//! default mesh; each solve's iterations, factorizations and phase times (evaluation,
//! Hessian, Newton system, line search, total), and the best total over the repeats.
//!
//! Run: `cargo run --release --example iteration_cost -- [--mesh N | --fig4]
//! [--repeat R] [--warm]` (default: `--mesh 20 --repeat 5`). With `--warm` each case
//! is solved cold once and then, repeated, re-solved warm from that solution after
//! k × 1.01 (the benchmarks' warm case). The first solve of a process also orders and
//! analyses the Newton system; later ones reuse that analysis.

use adsm::{solve, Params, Settings, Solution};

const FIG4: [(f64, f64, f64, f64); 3] = [
    (1.0, 4e4, 1e4, 2.2e-4),
    (1.25, 5e4, 2e4, 2.2e-4),
    (1.5, 7e4, 4.2e4, 1.9e-4),
];

fn params(v: f64, k: f64, c: f64, a: f64, n_ds: usize) -> Params {
    Params::builder()
        .speed(v)
        .k(k)
        .c(c)
        .alpha(a)
        .mesh(n_ds, 2 * n_ds)
        .build()
        .expect("valid case")
}

fn line(name: &str, s: &Solution) -> f64 {
    let (i, t) = (&s.info, &s.info.times);
    println!(
        "{name:<22} J {:.12e} it {:>3} fact {:>4} eval {:>7.2} hess {:>7.2} newton {:>7.2} ls {:>7.2} total {:>7.2} ms",
        s.j,
        i.iterations,
        i.inertia_tests,
        1e3 * t.evaluation,
        1e3 * t.hessian,
        1e3 * t.subproblem,
        1e3 * t.line_search,
        1e3 * t.total
    );
    t.total
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .map(|i| args[i + 1].parse::<usize>().expect("a count"))
    };
    let repeat = arg("--repeat").unwrap_or(5);
    let cases: Vec<(String, Params)> = if args.iter().any(|a| a == "--fig4") {
        FIG4.iter()
            .map(|&(v, k, c, a)| (format!("fig4 {v}"), params(v, k, c, a, 20)))
            .collect()
    } else {
        let n = arg("--mesh").unwrap_or(20);
        let (_, k, c, a) = FIG4[1];
        vec![(format!("mesh ({n}, {})", 2 * n), params(1.25, k, c, a, n))]
    };
    let st = Settings::default();
    let warm = args.iter().any(|a| a == "--warm");
    for (name, p) in &cases {
        let (p, init) = if warm {
            let from = solve(p, &st, None).expect("valid");
            let mut q = p.clone();
            q.k *= 1.01;
            (q, Some(from))
        } else {
            (p.clone(), None)
        };
        let best = (0..repeat)
            .map(|_| line(name, &solve(&p, &st, init.as_ref()).expect("valid")))
            .fold(f64::INFINITY, f64::min);
        println!("{name:<22} best total {:.2} ms", 1e3 * best);
    }
}
