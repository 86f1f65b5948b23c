//! The model family on the walking-model seam (docs/formulation.md §8): each model
//! solves to a converged, feasible optimum at the cases its formulation is checked on,
//! a SLIP without a periodic gait ends infeasible, and the variants show the features
//! they exist for (the Kelvin–Voigt leg's force jump, the SLIP's free stiffness).

use adsm::{solve, ModelKind, Params, Settings, Solution, Status};

fn params(model: ModelKind, k: f64, c: f64, alpha: f64) -> Params {
    Params::builder()
        .speed(1.25)
        .k(k)
        .c(c)
        .alpha(alpha)
        .model(model)
        .build()
        .unwrap()
}

const KV: ModelKind = ModelKind::KelvinVoigt {
    contact_rate_free: false,
};
const KV_FREE: ModelKind = ModelKind::KelvinVoigt {
    contact_rate_free: true,
};

fn slip(free_k: bool, free_l0: bool) -> ModelKind {
    ModelKind::Slip {
        l0: 1.21,
        free_k,
        free_l0,
    }
}

fn solved(m: ModelKind, k: f64, c: f64, alpha: f64) -> Solution {
    let s = solve(&params(m, k, c, alpha), &Settings::default(), None).unwrap();
    eprintln!(
        "{} k {} c {} alpha {alpha}: {:?}, {} iterations, J {:.6}, T_DS {:.4}, peak {:.3}, {} peaks, heel strike {:.3} BW, violation {:.1e}, stationarity {:.1e}",
        m.name(), s.params.k, s.params.c, s.status, s.info.iterations, s.j, s.t_ds, s.peak_vgrf,
        s.n_peaks, s.vgrf[0], s.info.constraint_violation, s.info.stationarity
    );
    s
}

fn assert_converged(s: &Solution) {
    assert_eq!(s.status, Status::Converged, "{:?}", s.info.worst_constraint);
    assert!(
        s.info.constraint_violation <= 1e-6,
        "{}",
        s.info.constraint_violation
    );
    assert!(s.info.stationarity <= 1e-6, "{}", s.info.stationarity);
    assert!(s.vgrf.iter().all(|v| v.is_finite() && *v >= -1e-6));
}

#[test]
fn each_model_converges_at_its_check_case() {
    for (m, k, c, a) in [
        (KV, 5e4, 2e4, 2.2e-4),
        (KV_FREE, 5e4, 2e4, 2.2e-4),
        (ModelKind::MinimalBiped, 5e4, 0.0, 2.2e-4),
        (slip(false, false), 2e4, 0.0, 2.2e-4),
    ] {
        assert_converged(&solved(m, k, c, a));
    }
}

/// The Kelvin–Voigt leg lands at rest (F₁(0) = 0) unless its contact rate is free;
/// then the optimum chooses a force jump at heel strike.
#[test]
fn a_free_contact_rate_lets_the_kelvin_voigt_leg_land_with_a_force_jump() {
    let fixed = solved(KV, 5e4, 2e4, 2.2e-4);
    let free = solved(KV_FREE, 5e4, 2e4, 2.2e-4);
    assert!(fixed.vgrf[0].abs() <= 1e-9, "{}", fixed.vgrf[0]);
    assert!(free.vgrf[0] >= 0.5, "heel-strike vGRF {} BW", free.vgrf[0]);
    // freeing a bound can only lower the optimum found from the same start
    assert!(
        free.j <= fixed.j * (1.0 + 1e-9),
        "{} vs {}",
        free.j,
        fixed.j
    );
}

/// Outside its walking range the SLIP has no periodic gait: the solve says so, with
/// the smallest violation it reached, and nothing else.
#[test]
fn a_slip_without_a_periodic_gait_ends_infeasible() {
    let s = solved(slip(false, false), 5e4, 0.0, 2.2e-4);
    assert_eq!(s.status, Status::Infeasible);
    assert!(
        s.info.smallest_violation > 1e-3,
        "{}",
        s.info.smallest_violation
    );
}

/// With k free the SLIP finds a smoother gait than at its start's stiffness, at a k
/// within its bounds, reported as the solution's k.
#[test]
fn a_free_stiffness_gives_the_smoothest_slip_gait() {
    let fixed = solved(slip(false, false), 2e4, 0.0, 2.2e-4);
    let free = solved(slip(true, false), 2e4, 0.0, 2.2e-4);
    assert_converged(&free);
    assert!(free.j < fixed.j, "{} vs {}", free.j, fixed.j);
    assert!(free.params.k > 1e3 && free.params.k < 2e5 && free.params.k != 2e4);
    let both = solved(slip(true, true), 2e4, 0.0, 2.2e-4);
    assert_converged(&both);
    assert!(both.j <= free.j * (1.0 + 1e-6), "{} vs {}", both.j, free.j);
    let ModelKind::Slip { l0, .. } = both.params.model else {
        panic!("a slip solution")
    };
    assert!((0.5..=1.21).contains(&l0), "{l0}");
}

#[test]
#[ignore = "a probe: prints the family side by side (cargo test --release --test model_family -- --ignored --nocapture)"]
fn models_probe() {
    use adsm::models::{default_cases, models_csv, run_models, ModelsSpec};
    for fit in [false, true] {
        let spec = ModelsSpec {
            speed: 1.25,
            step_length: None,
            mesh: adsm::Mesh::default(),
            reference: adsm::datasets::wbds(1.25).unwrap(),
            fit,
            settings: Settings::default(),
        };
        let t = std::time::Instant::now();
        let rows = run_models(&spec, &default_cases(1.25, 1.21)).unwrap();
        let rows: Vec<_> = rows.into_iter().map(|r| r.0).collect();
        eprintln!(
            "fit {fit} ({:.1} s):\n{}",
            t.elapsed().as_secs_f64(),
            models_csv(&rows)
        );
    }
}

#[test]
#[ignore = "a probe: the issue's check cases with r against WBDS 1.25 m/s"]
fn check_cases_probe() {
    let reference = adsm::datasets::wbds(1.25).unwrap();
    let cases = [
        (KV, 5e4, 2e4, 2.2e-4),
        (KV, 2e4, 1e4, 2.2e-4),
        (KV, 5e4, 100.0, 0.0),
        (KV_FREE, 5e4, 2e4, 2.2e-4),
        (KV_FREE, 2e4, 1e4, 2.2e-4),
        (KV_FREE, 5e4, 100.0, 0.0),
        (ModelKind::MinimalBiped, 5e4, 0.0, 5e-5),
        (ModelKind::MinimalBiped, 5e4, 0.0, 2.2e-4),
        (ModelKind::MinimalBiped, 5e4, 0.0, 1e-3),
        (ModelKind::MinimalBiped, 5e4, 0.0, 1e-2),
        (slip(false, false), 2e4, 0.0, 2.2e-4),
        (slip(false, false), 5e4, 0.0, 2.2e-4),
        (slip(true, false), 2e4, 0.0, 2.2e-4),
        (slip(true, true), 2e4, 0.0, 2.2e-4),
    ];
    for (m, k, c, a) in cases {
        let s = solved(m, k, c, a);
        eprintln!(
            "  r = {:.4}",
            adsm::reference::pearson_r(&s.vgrf_101, &reference)
        );
    }
}
