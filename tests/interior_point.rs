//! The NLP interior point (`Method::InteriorPoint`) checked by code separate from it:
//! the independent re-check, the energy balance, and the SQP's optimum where both
//! start in the same basin.

use adsm::check::{energy_balance, recheck};
use adsm::{solve, Method, Params, Settings, Solution, Status};

fn interior_point() -> Settings {
    Settings::builder()
        .method(Method::InteriorPoint)
        .build()
        .unwrap()
}

fn sqp_settings() -> Settings {
    Settings::builder().method(Method::Sqp).build().unwrap()
}

fn params(speed: f64, k: f64, c: f64, alpha: f64) -> Params {
    Params::builder()
        .speed(speed)
        .k(k)
        .c(c)
        .alpha(alpha)
        .build()
        .unwrap()
}

/// Converged, every constraint re-checked to 1e-6, the energy balance closed.
fn trusted(sol: &Solution, case: &str) {
    assert_eq!(sol.status, Status::Converged, "{case}: {:?}", sol.info);
    assert!(sol.info.constraint_violation <= 1e-6, "{case}");
    assert!(sol.info.stationarity <= 1e-6, "{case}");
    let rep = recheck(sol);
    assert!(
        rep.max_scaled <= 1e-6,
        "{case}: {} at {}",
        rep.max_scaled,
        rep.worst
    );
    let (w, d) = energy_balance(sol, 64);
    assert!(
        (w - d).abs() / d < 0.03,
        "{case}: work {w} vs dissipation {d}"
    );
}

/// The 1.25 m/s best fit (Fig. 4), cold and warm after k × 1.01: the SQP's optima
/// (J to 1e-6), and the warm re-solve in at most 10 iterations and half the cold
/// solve's.
#[test]
fn fig4_1_25_reaches_the_sqp_optimum_cold_and_warm() {
    let p = params(1.25, 5e4, 2e4, 2.2e-4);
    let ip = solve(&p, &interior_point(), None).unwrap();
    trusted(&ip, "cold");
    assert_eq!(ip.info.solved_by, Method::InteriorPoint);
    let sqp = solve(&p, &sqp_settings(), None).unwrap();
    assert!(
        ((ip.j - sqp.j) / sqp.j).abs() <= 1e-6,
        "J {} vs the SQP's {}",
        ip.j,
        sqp.j
    );
    let pw = params(1.25, 1.01 * 5e4, 2e4, 2.2e-4);
    let warm = solve(&pw, &interior_point(), Some(&ip)).unwrap();
    trusted(&warm, "warm");
    assert_eq!(warm.info.solved_by, Method::InteriorPoint);
    let sqp_warm = solve(&pw, &sqp_settings(), Some(&sqp)).unwrap();
    assert!(((warm.j - sqp_warm.j) / sqp_warm.j).abs() <= 1e-6);
    assert!(
        warm.info.iterations <= 10 && 2 * warm.info.iterations <= ip.info.iterations,
        "warm {} vs cold {} iterations",
        warm.info.iterations,
        ip.info.iterations
    );
    eprintln!(
        "cold {} iterations ({} factorizations), warm {}",
        ip.info.iterations, ip.info.inertia_tests, warm.info.iterations
    );
}

/// At alpha = 0 (no J_f, so no lifted curvature): the damping sweep's reference point.
#[test]
fn an_alpha0_point_converges_and_rechecks() {
    let sol = solve(&params(1.25, 2e4, 2e4, 0.0), &interior_point(), None).unwrap();
    trusted(&sol, "k 2e4, c 2e4, alpha 0");
    assert!((sol.j - sol.j_w).abs() <= 1e-9 * sol.j_w.max(1.0));
}

/// The weight at its edge alpha = 1 (no power slacks), from the default guess: the
/// interior point stalls there (its Hessian needs δ_w ≈ 0.01–1), and the SQP takes
/// over from the same start, with the SQP's own result.
#[test]
fn where_the_interior_point_stalls_the_sqp_solves() {
    let p = params(1.25, 5e4, 100.0, 1.0);
    let sol = solve(&p, &interior_point(), None).unwrap();
    assert_eq!(sol.status, Status::Converged, "{:?}", sol.info);
    assert_eq!(sol.info.solved_by, Method::Sqp);
    let rep = recheck(&sol);
    assert!(
        rep.max_scaled <= 1e-6,
        "{} at {}",
        rep.max_scaled,
        rep.worst
    );
    let sqp = solve(&p, &sqp_settings(), None).unwrap();
    assert_eq!(sol.j, sqp.j);
    assert!(
        sol.info.iterations > sqp.info.iterations,
        "the interior point's count in"
    );
}

/// An iteration limit ends the run with its status and a finite result, and the
/// SQP does not run past it.
#[test]
fn an_iteration_limit_is_a_status() {
    let st = Settings::builder()
        .method(Method::InteriorPoint)
        .max_iter(3)
        .build()
        .unwrap();
    let sol = solve(&params(1.25, 5e4, 2e4, 2.2e-4), &st, None).unwrap();
    assert_eq!(sol.status, Status::MaxIterations);
    assert_eq!(sol.info.solved_by, Method::InteriorPoint);
    assert_eq!(sol.info.iterations, 3);
    assert!(sol.j.is_finite());
    // where it stalls first (alpha = 1), the SQP gets what is left of the limit
    let st = Settings::builder()
        .method(Method::InteriorPoint)
        .max_iter(110)
        .build()
        .unwrap();
    let sol = solve(&params(1.25, 5e4, 100.0, 1.0), &st, None).unwrap();
    assert_eq!(sol.info.solved_by, Method::Sqp);
    assert!(sol.info.iterations <= 110, "{}", sol.info.iterations);
}

/// The interior point is the default; settings written before the method existed
/// read as the SQP, and so does a solution written before `solved_by` existed.
#[test]
fn settings_without_a_method_read_as_the_sqp() {
    assert_eq!(Settings::default().method, Method::InteriorPoint);
    let mut v = serde_json::to_value(Settings::default()).unwrap();
    v.as_object_mut().unwrap().remove("method");
    let back: Settings = serde_json::from_value(v).unwrap();
    assert_eq!(back.method, Method::Sqp);
    let p = Params::builder().mesh(4, 6).build().unwrap();
    let sol = solve(&p, &Settings::default(), None).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&sol.to_json()).unwrap();
    v["info"].as_object_mut().unwrap().remove("solved_by");
    let old = Solution::from_json(&v.to_string()).unwrap();
    assert_eq!(old.info.solved_by, Method::Sqp);
}
