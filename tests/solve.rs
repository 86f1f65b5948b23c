//! End-to-end solves checked by code separate from the transcription.

use adsm::check::{energy_balance, recheck};
use adsm::{solve, Method, Params, Settings, Status};

/// The SQP's settings (the tests of its own machinery: rescaling, the active-set
/// subproblems, the secant correction, the globalizations).
fn sqp() -> Settings {
    Settings::builder().method(Method::Sqp).build().unwrap()
}

/// The damping sweep's reference point at c = 2e4 (alpha = 0): converges from the
/// default guess at the default mesh.
fn damped_case(st: &Settings) -> adsm::Solution {
    let p = Params::builder()
        .speed(1.25)
        .k(2e4)
        .c(2e4)
        .alpha(0.0)
        .build()
        .unwrap();
    solve(&p, st, None).unwrap()
}

/// With either method (the interior point, the default, and the SQP).
#[test]
fn damped_case_converges_feasible_periodic_and_balances_energy() {
    for st in [Settings::default(), sqp()] {
        damped_case_with(&st);
    }
}

fn damped_case_with(st: &Settings) {
    let sol = damped_case(st);
    assert_eq!(sol.info.solved_by, st.method);
    assert_eq!(sol.status, Status::Converged, "{:?}", sol.info);
    assert!(sol.info.constraint_violation <= 1e-6);
    let rep = recheck(&sol);
    assert!(
        rep.max_scaled <= 1e-6,
        "independent re-check: {} at {}",
        rep.max_scaled,
        rep.worst
    );
    // J_w recomputed from the trajectory (not the slacks) matches the objective
    assert!((sol.j - sol.j_w).abs() <= 1e-9 * sol.j_w.max(1.0));
    // energy: net actuator work equals damper dissipation over the periodic step
    let (w, d) = energy_balance(&sol, 64);
    assert!(d > 0.0);
    let rel = (w - d).abs() / d;
    eprintln!("work {w} J, dissipation {d} J, relative gap {rel:e}");
    assert!(rel < 0.03, "work {w} vs dissipation {d}");
    // GRF sanity: stance = T + T_DS, curves start and end near zero load
    assert!((sol.t_stance - (sol.t_step + sol.t_ds)).abs() < 1e-12);
    assert_eq!(sol.vgrf_101.len(), 101);
    assert!(sol.vgrf[0].abs() < 1e-9 && sol.vgrf.last().unwrap().abs() < 1e-9);
    // JSON round trip and warm start from itself converges at once
    let back = adsm::Solution::from_json(&sol.to_json()).unwrap();
    assert_eq!(back.j, sol.j);
    let warm = solve(&sol.params, st, Some(&back)).unwrap();
    assert_eq!(warm.status, Status::Converged);
    assert!(
        warm.info.iterations <= 3,
        "warm start took {} iterations",
        warm.info.iterations
    );
    assert!(((warm.j - sol.j) / sol.j).abs() < 1e-6);
}

#[test]
fn failed_solve_is_a_status_not_a_panic() {
    // A 2-iteration budget cannot converge: the result must say so.
    let p = Params::builder().mesh(4, 6).build().unwrap();
    let st = Settings::builder().max_iter(2).build().unwrap();
    let sol = solve(&p, &st, None).unwrap();
    assert!(!sol.status.is_success());
    assert!(sol.j.is_finite());
}

#[test]
fn every_invalid_setting_is_rejected_by_name() {
    let b = Settings::builder;
    let cases: Vec<(adsm::sqp::SettingsBuilder, &str)> = vec![
        (b().tol(0.0), "tol"),
        (b().tol(f64::NAN), "tol"),
        (b().acceptable_tol(-1.0), "acceptable_tol"),
        (b().max_time(f64::INFINITY), "max_time"),
        (b().trust_box(0.0), "trust_box"),
        (b().qp_tol(-1e-9), "qp_tol"),
        (b().hessian_reg(-1.0), "hessian_reg"),
        (b().hessian_reg(f64::NAN), "hessian_reg"),
        (b().armijo(0.5), "armijo"),
        (b().armijo(0.0), "armijo"),
        (b().max_iter(0), "max_iter"),
        (b().max_iter(200_000), "max_iter"),
        (b().qp_max_iter(0), "qp_max_iter"),
        (b().qp_max_iter(20_000), "qp_max_iter"),
        (b().active_set_rounds(1001), "active_set_rounds"),
    ];
    for (builder, field) in cases {
        let e = builder.build().unwrap_err().to_string();
        assert!(e.contains(&format!("invalid {field} =")), "{field}: {e}");
    }
}

#[test]
fn invalid_settings_are_rejected_by_name() {
    let e = Settings::builder()
        .tol(-1.0)
        .build()
        .unwrap_err()
        .to_string();
    assert!(e.contains("tol"), "{e}");
    let e = Settings::builder()
        .max_iter(0)
        .build()
        .unwrap_err()
        .to_string();
    assert!(e.contains("max_iter"), "{e}");
}

/// Solve (speed, k, c, alpha) from the default guess at the default mesh and require
/// Converged with every constraint re-checked independently to 1e-6 (periodicity
/// included).
fn converged_and_rechecked(
    st: &Settings,
    speed: f64,
    k: f64,
    c: f64,
    alpha: f64,
) -> adsm::Solution {
    let p = Params::builder()
        .speed(speed)
        .k(k)
        .c(c)
        .alpha(alpha)
        .build()
        .unwrap();
    let sol = solve(&p, st, None).unwrap();
    let case = format!("{speed} m/s, k {k}, c {c}, alpha {alpha}");
    assert_eq!(sol.status, Status::Converged, "{case}: {:?}", sol.info);
    let rep = recheck(&sol);
    assert!(
        rep.max_scaled <= 1e-6,
        "{case}: {} at {}",
        rep.max_scaled,
        rep.worst
    );
    sol
}

/// The paper's three best fits (Fig. 4): converged and re-checked, the energy balance
/// closed, and a Newton end game.
fn fig4(speed: f64, k: f64, c: f64, alpha: f64) {
    let sol = converged_and_rechecked(&Settings::default(), speed, k, c, alpha);
    let (w, d) = energy_balance(&sol, 64);
    assert!(
        (w - d).abs() / d < 0.03,
        "{speed} m/s: work {w} vs dissipation {d}"
    );
    // With J_f's exact Hessian (the lifted rank-one term) the end game is Newton's:
    // 11 / 15 / 20 iterations; without that term the rate was linear (35 / 50 / 61).
    assert!(
        sol.info.iterations <= 30,
        "{speed} m/s: {} iterations: the quadratic model is no longer exact?",
        sol.info.iterations
    );
    eprintln!(
        "{speed} m/s: {} iterations, J {:.6}, J_w {:.4}, J_f {:.1}, T_DS {:.4}, T_stance {:.4}, peak {:.4} BW, {} peaks, {:.1} s",
        sol.info.iterations, sol.j, sol.j_w, sol.j_f, sol.t_ds, sol.t_stance, sol.peak_vgrf, sol.n_peaks, sol.info.times.total
    );
}

/// A stiffness-sweep point at alpha = 0 from the default guess: the exact model is
/// indefinite for most of the way, and the clipped fallback over-estimates the
/// curvature along the drift of T_DS and the double-support controls. With the secant
/// correction along the last step it converges in 70 iterations (309 without it), to
/// a point that passes the independent re-check.
#[test]
fn alpha0_clipped_drift_is_cut_by_the_secant_correction() {
    let sol = converged_and_rechecked(&sqp(), 1.25, 4e4, 100.0, 0.0);
    assert!(sol.info.secant_models > 0, "{:?}", sol.info);
    assert!(
        sol.info.iterations <= 150,
        "{} SQP iterations ({} clipped, {} with the secant correction)",
        sol.info.iterations,
        sol.info.clipped_models,
        sol.info.secant_models
    );
}

/// The active-set solve of the subproblems (on by default) changes the cost, not the
/// answer: the same J and T_DS as with every subproblem solved by Clarabel, with
/// fewer interior-point iterations, and both pass the re-check.
#[test]
fn active_set_subproblems_agree_with_interior_point_ones() {
    let p = Params::builder()
        .speed(1.25)
        .k(5e4)
        .c(2e4)
        .alpha(2.2e-4)
        .build()
        .unwrap();
    let off = Settings::builder()
        .method(Method::Sqp)
        .active_set_rounds(0)
        .build()
        .unwrap();
    let a = solve(&p, &sqp(), None).unwrap();
    let b = solve(&p, &off, None).unwrap();
    assert_eq!(a.status, Status::Converged);
    assert_eq!(b.status, Status::Converged);
    assert!((a.j - b.j).abs() <= 1e-6 * b.j, "J {} vs {}", a.j, b.j);
    assert!(
        (a.t_ds - b.t_ds).abs() <= 1e-5,
        "T_DS {} vs {}",
        a.t_ds,
        b.t_ds
    );
    assert!(a.info.active_set_solves > 0 && b.info.active_set_solves == 0);
    assert!(
        a.info.qp_iterations < b.info.qp_iterations,
        "{} vs {} interior-point iterations",
        a.info.qp_iterations,
        b.info.qp_iterations
    );
    for s in [&a, &b] {
        let rep = recheck(s);
        assert!(
            rep.max_scaled <= 1e-6,
            "{} at {}",
            rep.max_scaled,
            rep.worst
        );
    }
}

/// A bound the last step left (within 1e-7, no multiplier) is not in the augmented
/// term: with ρ on it, exact (active-set) subproblem solves pinned the variable and
/// the first stiffness point (k = 5e3, alpha = 0) crept for 1000 iterations at steps
/// of 4e-9. (Active-set solves are now used only at alpha > 0; this point takes 28
/// iterations either way.)
#[test]
fn a_bound_left_by_the_last_step_does_not_pin_its_variable() {
    let sol = converged_and_rechecked(&sqp(), 1.25, 5e3, 100.0, 0.0);
    assert!(
        sol.info.iterations <= 100,
        "{} SQP iterations",
        sol.info.iterations
    );
}

/// A stiff spring at alpha = 0 (k = 1e5): T_DS falls from the default guess's 0.1 s to
/// 0.012 s, where the double-support controls act over intervals 8× shorter than their
/// scale was set for; the solve drifted along them at the step box and took 269
/// iterations. It now restarts with those controls rescaled and converges in ~44, to
/// the same J (2.8419). Its multipliers are stored in the final scaling: the warm
/// re-solve from its own solution converges at once.
#[test]
fn a_short_double_support_rescales_its_controls() {
    let sol = converged_and_rechecked(&sqp(), 1.25, 1e5, 100.0, 0.0);
    assert!(sol.info.rescales >= 1, "{:?}", sol.info);
    assert!(sol.ds_control_factor > 4.0, "{}", sol.ds_control_factor);
    assert!(
        sol.info.iterations <= 120,
        "{} SQP iterations",
        sol.info.iterations
    );
    let again = solve(&sol.params, &sqp(), Some(&sol)).unwrap();
    assert_eq!(again.status, Status::Converged);
    assert!(
        again.info.iterations <= 2,
        "{} iterations",
        again.info.iterations
    );
    assert!(
        (again.j - sol.j).abs() <= 1e-8 * sol.j,
        "{} vs {}",
        again.j,
        sol.j
    );
    // the factor travels with the written solution; a file written before it was
    // stored reads as 1
    let back = adsm::Solution::from_json(&sol.to_json()).unwrap();
    assert_eq!(back.ds_control_factor, sol.ds_control_factor);
    let mut v: serde_json::Value = serde_json::from_str(&sol.to_json()).unwrap();
    v.as_object_mut().unwrap().remove("ds_control_factor");
    let old = adsm::Solution::from_json(&v.to_string()).unwrap();
    assert_eq!(old.ds_control_factor, 1.0);
    // an iteration limit counts every run of the solve
    let capped = Settings::builder()
        .method(Method::Sqp)
        .max_iter(20)
        .build()
        .unwrap();
    let short = solve(&sol.params, &capped, None).unwrap();
    assert_eq!(short.status, Status::MaxIterations);
    assert_eq!(short.info.iterations, 20);
}

#[test]
fn fig4_1_00() {
    fig4(1.0, 4e4, 1e4, 2.2e-4);
}

#[test]
fn fig4_1_25() {
    fig4(1.25, 5e4, 2e4, 2.2e-4);
}

#[test]
fn fig4_1_50() {
    fig4(1.5, 7e4, 4.2e4, 1.9e-4);
}

#[test]
fn reintegration_error_shrinks_as_the_mesh_is_refined() {
    use adsm::check::reintegrate;
    let mut errs = Vec::new();
    for (a, b) in [(10, 20), (20, 40)] {
        let p = Params::builder()
            .speed(1.25)
            .k(2e4)
            .c(2e4)
            .alpha(0.0)
            .mesh(a, b)
            .build()
            .unwrap();
        let sol = solve(&p, &Settings::default(), None).unwrap();
        assert_eq!(
            sol.status,
            Status::Converged,
            "mesh ({a}, {b}): {:?}",
            sol.info
        );
        // RK4 with 50 sub-steps per interval is far more accurate than the mesh
        let e = reintegrate(&sol, 50);
        let e_fine = reintegrate(&sol, 100);
        assert!(
            (e - e_fine).abs() < 1e-3 * e.max(1e-9) + 1e-12,
            "RK4 not resolved: {e} vs {e_fine}"
        );
        eprintln!("mesh ({a}, {b}): re-integration error {e:.3e} m");
        errs.push(e);
    }
    assert!(
        errs[1] < 0.6 * errs[0],
        "errors {errs:?} do not shrink with the mesh"
    );
    assert!(errs[1] < 0.01, "CoM path off by {} m", errs[1]);
}

/// Mesh convergence on the 1.25 m/s Fig. 4 case: every mesh converges cold, passes
/// the independent re-check, and J changes monotonically and by less than 1.5 % from
/// (20, 40) to (80, 160).
/// J converges monotonically over three meshes, and the iterations grow less than the
/// mesh, with either method (the SQP's step box scales with the mesh:
/// `Settings::trust_box`): (40, 80) takes at most 1.5×, (80, 160) at most 2.5× the
/// iterations of (20, 40).
#[test]
fn mesh_convergence_1_25() {
    for st in [Settings::default(), sqp()] {
        mesh_convergence_with(&st);
    }
}

fn mesh_convergence_with(st: &Settings) {
    let mut js = Vec::new();
    let mut its = Vec::new();
    for (a, b) in [(20, 40), (40, 80), (80, 160)] {
        let p = Params::builder()
            .speed(1.25)
            .k(5e4)
            .c(2e4)
            .alpha(2.2e-4)
            .mesh(a, b)
            .build()
            .unwrap();
        let sol = solve(&p, st, None).unwrap();
        assert_eq!(
            sol.status,
            Status::Converged,
            "mesh ({a}, {b}): {:?}",
            sol.info
        );
        assert_eq!(sol.info.solved_by, st.method, "mesh ({a}, {b})");
        let rep = recheck(&sol);
        assert!(
            rep.max_scaled <= 1e-6,
            "mesh ({a}, {b}): {} at {}",
            rep.max_scaled,
            rep.worst
        );
        eprintln!(
            "mesh ({a}, {b}): J {:.6} in {} iterations, {:.1} s",
            sol.j, sol.info.iterations, sol.info.times.total
        );
        js.push(sol.j);
        its.push(sol.info.iterations as f64);
    }
    assert!(
        its[1] <= 1.5 * its[0],
        "{:?} iterations over the meshes: {its:?}",
        st.method
    );
    assert!(
        its[2] <= 2.5 * its[0],
        "{:?} iterations over the meshes: {its:?}",
        st.method
    );
    let (d1, d2) = (js[1] - js[0], js[2] - js[1]);
    assert!(d1 * d2 > 0.0, "J not monotone over the meshes: {js:?}");
    let rel = ((js[2] - js[0]) / js[0]).abs();
    assert!(
        rel < 0.015,
        "J changes by {:.2} % from (20, 40) to (80, 160): {js:?}",
        100.0 * rel
    );
}

/// The ℓ1-merit globalization (the alternative to the default filter) reaches the
/// same optimum on the 1.00 m/s Fig. 4 case (coarse mesh). (At alpha = 0 the two
/// may stop at different local optima.)
#[test]
fn merit_and_filter_globalization_agree() {
    let p = Params::builder()
        .speed(1.0)
        .k(4e4)
        .c(1e4)
        .alpha(2.2e-4)
        .mesh(10, 20)
        .build()
        .unwrap();
    let filter = solve(&p, &sqp(), None).unwrap();
    let st = Settings::builder()
        .method(Method::Sqp)
        .globalization(adsm::Globalization::Merit)
        .build()
        .unwrap();
    let merit = solve(&p, &st, None).unwrap();
    assert_eq!(filter.status, Status::Converged, "{:?}", filter.info);
    assert_eq!(merit.status, Status::Converged, "{:?}", merit.info);
    assert!(recheck(&merit).max_scaled <= 1e-6);
    assert!(
        ((filter.j - merit.j) / filter.j).abs() < 1e-6,
        "filter J {} vs merit J {}",
        filter.j,
        merit.j
    );
}
