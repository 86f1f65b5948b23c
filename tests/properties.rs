//! Property tests over random valid parameters (issue: reliability): the solver never
//! panics and always returns a status; every converged solution passes the
//! independent feasibility re-check; non-finite inputs are rejected by name.
//! Tiny mesh so that each case solves in well under a second.

use adsm::check::recheck;
use adsm::{solve, Params, Settings, Status};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestRunner};
use std::cell::RefCell;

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

/// The random cases' seed: fixed, so that the cases, and how many of them converge,
/// are the same on every run (proptest's default seed is random).
const SEED: u64 = 0x5EED_AD5A;

/// Cases of the first property.
const CASES: u32 = 24;

/// Least number of those cases that must converge (`Status::Converged`). Without it,
/// "every converged solution is feasible" would also pass if nothing converged.
/// Measured (2 runs, identical): 17 of the 24 cases converge with this seed; the 7
/// others stop with NumericalError, all at k < 1.1e4 with c > 1.8e4. The margin of 2
/// leaves room for a solver change that moves a hard case, not for a broken solver.
const MIN_CONVERGED: usize = 15;

/// The solver never panics and always returns a status, and every success passes the
/// independent re-check; at least [`MIN_CONVERGED`] of the cases converge.
#[test]
fn any_valid_problem_returns_a_status_and_converged_means_feasible() {
    let config = ProptestConfig {
        cases: CASES,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(SEED),
        ..ProptestConfig::default()
    };
    let mut runner = TestRunner::new(config);
    let strategy = (
        3.0f64..(2e5f64).log10(),
        0.0f64..1e5,
        0.0f64..1.0,
        0.6f64..2.0,
        0.3f64..0.9,
    );
    let statuses = RefCell::new(Vec::new());
    let outcome = runner.run(&strategy, |(log_k, c, alpha, speed, step)| {
        let p = params(10f64.powf(log_k), c, alpha, speed, step);
        let st = Settings::builder()
            .max_iter(300)
            .max_time(20.0)
            .build()
            .unwrap();
        let sol = solve(&p, &st, None).expect("valid input is never an error");
        statuses
            .borrow_mut()
            .push((sol.status, p.k, p.c, p.alpha, p.speed, p.step_length));
        prop_assert!(sol.j.is_finite() || !sol.status.is_success());
        if sol.status.is_success() {
            // Converged: the 1e-6 tolerance; Acceptable: the 1e-4 acceptable tolerance.
            let tol = if sol.status == Status::Converged {
                1e-6
            } else {
                1e-4
            };
            let rep = recheck(&sol);
            prop_assert!(
                rep.max_scaled <= tol,
                "{:?}: {} at {}",
                sol.status,
                rep.max_scaled,
                rep.worst
            );
        }
        Ok(())
    });
    if let Err(e) = outcome {
        panic!("{e}");
    }
    let statuses = statuses.into_inner();
    let converged = statuses.iter().filter(|s| s.0 == Status::Converged).count();
    eprintln!("{converged} of {} cases converged", statuses.len());
    for s in statuses.iter().filter(|s| s.0 != Status::Converged) {
        eprintln!(
            "  {:?} at k {:.4e}, c {:.4e}, alpha {:.4}, speed {:.3}, step {:.3}",
            s.0, s.1, s.2, s.3, s.4, s.5
        );
    }
    assert_eq!(statuses.len(), CASES as usize);
    let all: Vec<Status> = statuses.iter().map(|s| s.0).collect();
    assert!(
        converged >= MIN_CONVERGED,
        "only {converged} of {CASES} cases converged, at least {MIN_CONVERGED} expected \
         (17 measured): {all:?}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn non_finite_inputs_are_rejected_by_name(which in 0usize..5, bad in prop::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY])) {
        let mut v = [5e4, 100.0, 0.1, 1.25, 0.62];
        v[which] = bad;
        let names = ["k", "c", "alpha", "speed", "step_length"];
        let e = Params::builder().k(v[0]).c(v[1]).alpha(v[2]).speed(v[3]).step_length(v[4]).build().unwrap_err();
        prop_assert!(e.to_string().contains(names[which]), "{}", e);
    }
}
