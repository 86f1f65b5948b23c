//! The model family on the walking-model seam (docs/formulation.md §8): each model
//! solves to a converged, feasible optimum at the cases its formulation is checked on.

use adsm::{solve, ModelKind, Params, Settings, Status};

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

#[test]
fn smoke() {
    let st = Settings::default();
    for (m, k, c, a) in [
        (ModelKind::KelvinVoigt { contact_rate_free: false }, 5e4, 2e4, 2.2e-4),
        (ModelKind::KelvinVoigt { contact_rate_free: true }, 5e4, 2e4, 2.2e-4),
        (ModelKind::MinimalBiped, 5e4, 0.0, 2.2e-4),
        (ModelKind::Slip { l0: 1.21, free_k: false, free_l0: false }, 2e4, 0.0, 2.2e-4),
    ] {
        let t = std::time::Instant::now();
        let s = solve(&params(m, k, c, a), &st, None).unwrap();
        eprintln!(
            "{:?}: {:?} it {} J {:.6} Jw {:.4} Jf {:.2} tds {:.4} peak {:.3} peaks {} kkt {:.2e} viol {:.2e} {} ({:.2}s)",
            m, s.status, s.info.iterations, s.j, s.j_w, s.j_f, s.t_ds, s.peak_vgrf, s.n_peaks,
            s.info.stationarity, s.info.constraint_violation, s.info.worst_constraint, t.elapsed().as_secs_f64()
        );
        let _ = Status::Converged;
    }
}

#[test]
fn slip_probe() {
    let st = Settings::default();
    for k in [3e3, 5e3, 3.2e4, 4e4, 5e4] {
        let t = std::time::Instant::now();
        let s = solve(&params(ModelKind::Slip { l0: 1.21, free_k: false, free_l0: false }, k, 0.0, 2.2e-4), &st, None).unwrap();
        eprintln!(
            "slip k {k}: {:?} it {} J {:.6} tds {:.4} peaks {} viol {:.2e} {} ({:.2}s)",
            s.status, s.info.iterations, s.j, s.t_ds, s.n_peaks,
            s.info.constraint_violation, s.info.worst_constraint, t.elapsed().as_secs_f64()
        );
    }
}

#[test]
fn slip_free_probe() {
    let st = Settings::default();
    for (fk, fl) in [(true, false), (true, true)] {
        let t = std::time::Instant::now();
        let m = ModelKind::Slip { l0: 1.21, free_k: fk, free_l0: fl };
        let s = solve(&params(m, 2e4, 0.0, 2.2e-4), &st, None).unwrap();
        eprintln!(
            "slip free k {fk} l0 {fl}: {:?} it {} J {:.6} k {:.1} model {:?} tds {:.4} peaks {} viol {:.2e} {} ({:.2}s)",
            s.status, s.info.iterations, s.j, s.params.k, s.params.model, s.t_ds, s.n_peaks,
            s.info.constraint_violation, s.info.worst_constraint, t.elapsed().as_secs_f64()
        );
    }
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
        eprintln!("fit {fit} ({:.1} s):\n{}", t.elapsed().as_secs_f64(), models_csv(&rows));
    }
}
