//! The counters behind `docs/performance.md`'s cost model: for the three Fig. 4 cases
//! (cold, and warm after k × 1.01), three alpha = 0 points (cold) and the 1.25 m/s
//! case on three meshes, one line per solve with its status, J, SQP and interior-point
//! iterations, active-set factorizations, inertia tests and phase times.
//!
//! Run: `cargo run --release --example cost_model [-- --fine] [--active-set-rounds N]
//! [--qp-tol T] [--trust-box R] [--interior-point] [--verbose]`
//! (`--fine` adds the (80, 160) mesh; the SQP unless `--interior-point`, which solves
//! by the NLP interior point (the library's default method), its iterations counted as both SQP and interior-point
//! iterations, its factorizations as inertia tests). Counters and J are exact; times depend on the
//! machine's load.

use adsm::{solve, Method, Params, Settings, Solution};

const FIG4: [(f64, f64, f64, f64); 3] = [
    (1.0, 4e4, 1e4, 2.2e-4),
    (1.25, 5e4, 2e4, 2.2e-4),
    (1.5, 7e4, 4.2e4, 1.9e-4),
];

fn params(v: f64, k: f64, c: f64, a: f64, mesh: (usize, usize)) -> Params {
    Params::builder()
        .speed(v)
        .k(k)
        .c(c)
        .alpha(a)
        .mesh(mesh.0, mesh.1)
        .build()
        .expect("valid case")
}

#[derive(Default)]
struct Sum {
    solves: usize,
    sqp: usize,
    ipm: usize,
    kkt: usize,
    inertia: usize,
    hessian: f64,
    sub: f64,
    total: f64,
}

fn line(name: &str, s: &Solution, sum: &mut Sum) {
    let i = &s.info;
    let t = &i.times;
    println!(
        "{name:<28} {:<12} J {:<18.12e} sqp {:>4} ipm {:>5} as-kkt {:>4} inertia {:>4} hess {:>7.1} ms sub {:>7.1} ms total {:>7.1} ms",
        format!("{:?}", s.status),
        s.j,
        i.iterations,
        i.qp_iterations,
        i.kkt_factorizations,
        i.inertia_tests,
        1e3 * t.hessian,
        1e3 * t.subproblem,
        1e3 * t.total
    );
    sum.solves += 1;
    sum.sqp += i.iterations;
    sum.ipm += i.qp_iterations as usize;
    sum.kkt += i.kkt_factorizations as usize;
    sum.inertia += i.inertia_tests;
    sum.hessian += t.hessian;
    sum.sub += t.subproblem;
    sum.total += t.total;
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let fine = args.iter().any(|a| a == "--fine");

    let mut st = Settings::default();
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .map(|i| args[i + 1].parse::<f64>().expect("a number"))
    };
    if let Some(v) = arg("--active-set-rounds") {
        st.active_set_rounds = v as usize;
    }
    if let Some(v) = arg("--qp-tol") {
        st.qp_tol = v;
    }
    st.verbose = args.iter().any(|a| a == "--verbose");
    // the SQP unless asked (the cost model's SQP figures keep their command)
    st.method = if args.iter().any(|a| a == "--interior-point") {
        Method::InteriorPoint
    } else {
        Method::Sqp
    };
    if let Some(v) = arg("--trust-box") {
        st.trust_box = v;
    }
    let mut sum = Sum::default();
    for (v, k, c, a) in FIG4 {
        let p = params(v, k, c, a, (20, 40));
        let cold = solve(&p, &st, None).expect("valid");
        line(&format!("fig4 {v} cold"), &cold, &mut sum);
        let pw = params(v, 1.01 * k, c, a, (20, 40));
        let warm = solve(&pw, &st, Some(&cold)).expect("valid");
        line(&format!("fig4 {v} warm k*1.01"), &warm, &mut sum);
    }
    for k in [1e4, 5e4, 1e5] {
        let p = params(1.25, k, 100.0, 0.0, (20, 40));
        let s = solve(&p, &st, None).expect("valid");
        line(&format!("alpha=0 k={k:e} cold"), &s, &mut sum);
    }
    let (_, k, c, a) = FIG4[1];
    let mut meshes = vec![(10, 20), (40, 80)];
    if fine {
        meshes.push((80, 160));
    }
    for m in meshes {
        let s = solve(&params(1.25, k, c, a, m), &st, None).expect("valid");
        line(&format!("mesh {m:?} cold"), &s, &mut sum);
    }
    println!(
        "sum of {} solves: sqp {} ipm {} as-kkt {} inertia {} hess {:.1} ms sub {:.1} ms total {:.1} ms",
        sum.solves,
        sum.sqp,
        sum.ipm,
        sum.kkt,
        sum.inertia,
        1e3 * sum.hessian,
        1e3 * sum.sub,
        1e3 * sum.total
    );
}
