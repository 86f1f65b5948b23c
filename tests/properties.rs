//! Property tests over random valid parameters (issue: reliability): the solver never
//! panics and always returns a status; every converged solution passes the
//! independent feasibility re-check; non-finite inputs are rejected by name.
//! Tiny mesh so that each case solves in well under a second.

use adsm::check::recheck;
use adsm::{solve, Params, Settings};
use proptest::prelude::*;

fn params(k: f64, c: f64, alpha: f64, speed: f64, step: f64) -> Params {
    Params::builder()
        .k(k)
        .c(c)
        .alpha(alpha)
        .speed(speed)
        .step_length(step)
        .mesh(3, 4)
        .build()
        .expect("valid by construction")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn any_valid_problem_returns_a_status_and_converged_means_feasible(
        log_k in 3.0f64..(2e5f64).log10(),
        c in 0.0f64..1e5,
        alpha in 0.0f64..1.0,
        speed in 0.6f64..2.0,
        step in 0.3f64..0.9,
    ) {
        let p = params(10f64.powf(log_k), c, alpha, speed, step);
        let st = Settings::builder().max_iter(300).max_time(20.0).build().unwrap();
        let sol = solve(&p, &st, None).expect("valid input is never an error");
        prop_assert!(sol.j.is_finite() || !sol.status.is_success());
        if sol.status.is_success() {
            // Converged: the 1e-6 tolerance; Acceptable: the 1e-4 acceptable tolerance.
            let tol = if sol.status == adsm::Status::Converged { 1e-6 } else { 1e-4 };
            let rep = recheck(&sol);
            prop_assert!(rep.max_scaled <= tol, "{:?}: {} at {}", sol.status, rep.max_scaled, rep.worst);
        }
    }

    #[test]
    fn non_finite_inputs_are_rejected_by_name(which in 0usize..5, bad in prop::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY])) {
        let mut v = [5e4, 100.0, 0.1, 1.25, 0.62];
        v[which] = bad;
        let names = ["k", "c", "alpha", "speed", "step_length"];
        let e = Params::builder().k(v[0]).c(v[1]).alpha(v[2]).speed(v[3]).step_length(v[4]).build().unwrap_err();
        prop_assert!(e.to_string().contains(names[which]), "{}", e);
    }
}
