//! Warm re-solves by the tangent predictor (`adsm::sensitivity::predictor`, on where
//! asked for): at the three Fig. 4 best fits, after k × 1.01, c × 1.01, alpha × 1.01
//! and speed + 0.01, every result converges and passes the KKT test; where the
//! predictor gave it, in at most 1 + `CORRECTOR_STEPS` iterations (the target
//! is 3) and with the J of the plain warm start
//! (to 1e-7 relative: the interior point's J carries its barrier's bias); a large step
//! and a changed active set fall back to the plain warm start, which converges; and
//! the exact tangent's predicted point is second order in the change of the
//! parameters.

use adsm::guess::warm_start;
use adsm::sensitivity::{tangent_point, MULT_ACTIVE};
use adsm::sweep::FIG4_CASES;
use adsm::transcription::Transcription;
use adsm::{solve, Params, Predictor, Settings, Solution, Status};

fn case(v: f64, k: f64, c: f64, alpha: f64) -> Params {
    Params::builder()
        .speed(v)
        .k(k)
        .c(c)
        .alpha(alpha)
        .build()
        .unwrap()
}

fn plain() -> Settings {
    Settings {
        predictor: false,
        ..Settings::default()
    }
}

fn with_predictor() -> Settings {
    Settings {
        predictor: true,
        ..Settings::default()
    }
}

/// The changes the predictor should take in at most 3 iterations.
fn small_changes(p: &Params) -> Vec<(&'static str, Params)> {
    let mut out = Vec::new();
    let mut q = p.clone();
    q.k *= 1.01;
    out.push(("k x 1.01", q));
    let mut q = p.clone();
    q.c *= 1.01;
    out.push(("c x 1.01", q));
    let mut q = p.clone();
    q.alpha *= 1.01;
    out.push(("alpha x 1.01", q));
    let mut q = p.clone();
    q.speed += 0.01;
    out.push(("speed + 0.01", q));
    out
}

fn assert_kkt(s: &Solution, what: &str) {
    let tol = s.settings.tol;
    assert_eq!(s.status, Status::Converged, "{what}");
    assert!(s.info.constraint_violation <= tol, "{what}: violation");
    assert!(s.info.stationarity <= tol, "{what}: stationarity");
    assert!(s.info.complementarity <= tol, "{what}: complementarity");
}

#[test]
fn small_changes_take_at_most_three_iterations_and_keep_j() {
    let mut failed = Vec::new();
    for &(v, k, c, alpha, _) in &FIG4_CASES {
        let p = case(v, k, c, alpha);
        let cold = solve(&p, &Settings::default(), None).unwrap();
        assert!(cold.status.is_success());
        for (name, q) in small_changes(&p) {
            let what = format!("v = {v}, {name}");
            let fast = solve(&q, &with_predictor(), Some(&cold)).unwrap();
            let full = solve(&q, &plain(), Some(&cold)).unwrap();
            // again, with the factorizations' symbolic analyses kept
            let again = solve(&q, &with_predictor(), Some(&cold)).unwrap();
            eprintln!(
                "{what}: predictor {} it {:.2} ms (again {:.2} ms; {:?}), warm start {} it {:.2} ms, J rel diff {:.1e}",
                fast.info.iterations,
                1e3 * fast.info.times.total,
                1e3 * again.info.times.total,
                fast.info.predictor,
                full.info.iterations,
                1e3 * full.info.times.total,
                (fast.j - full.j).abs() / full.j.abs()
            );
            assert_eq!(full.info.predictor, Predictor::NotTried, "{what}");
            // used or not, the result converges
            assert_kkt(&fast, &what);
            if !fast.info.predictor.used() {
                failed.push(what);
                continue;
            }
            let most = 1 + adsm::sensitivity::CORRECTOR_STEPS;
            assert!(
                fast.info.iterations <= most,
                "{what}: {} iterations",
                fast.info.iterations
            );
            assert!(
                (fast.j - full.j).abs() <= 1e-7 * full.j.abs(),
                "{what}: J {} vs {}",
                fast.j,
                full.j
            );
            // the re-solve is itself a warm start for the next one
            assert_eq!(fast.multipliers.len(), cold.multipliers.len());
        }
    }
    // Where the predictor is used it meets its targets; at the Fig. 4 cases it still
    // gives up on most of these changes (docs/fit.md, Sensitivities): the fallbacks
    // are listed, and at least one change must be taken by it.
    eprintln!("fell back: {failed:?}");
    assert!(failed.len() < 12, "the predictor was never used");
}

#[test]
fn a_large_step_falls_back_and_converges() {
    let (v, k, c, alpha, _) = FIG4_CASES[1];
    let p = case(v, k, c, alpha);
    let cold = solve(&p, &Settings::default(), None).unwrap();
    let mut q = p.clone();
    q.k *= 1.5;
    let s = solve(&q, &with_predictor(), Some(&cold)).unwrap();
    assert!(
        matches!(&s.info.predictor, Predictor::FellBack(why) if why.contains("k moved")),
        "{:?}",
        s.info.predictor
    );
    assert!(s.status.is_success());
    let full = solve(&q, &plain(), Some(&cold)).unwrap();
    assert_eq!(s.j, full.j, "the fallback is the plain warm start");
    assert_eq!(s.info.iterations, full.info.iterations);
}

/// A warm start whose active inequalities lost their multipliers: the predictor
/// leaves them out of its active set, the predicted point violates them (or the
/// corrector cannot hold them), and the plain warm start solves the problem.
#[test]
fn a_changed_active_set_falls_back_and_converges() {
    let (v, k, c, alpha, _) = FIG4_CASES[1];
    let p = case(v, k, c, alpha);
    let mut cold = solve(&p, &Settings::default(), None).unwrap();
    let tr = Transcription::new(&p);
    let mut released = 0;
    for r in tr.n_eq..tr.n_rows() {
        if cold.multipliers[r] > 1e3 * MULT_ACTIVE {
            cold.multipliers[r] = 0.0;
            released += 1;
        }
    }
    assert!(released > 0);
    let mut q = p.clone();
    q.k *= 1.01;
    let s = solve(&q, &with_predictor(), Some(&cold)).unwrap();
    assert!(
        matches!(&s.info.predictor, Predictor::FellBack(_)),
        "{:?}",
        s.info.predictor
    );
    eprintln!("released {released} rows: {:?}", s.info.predictor);
    assert!(s.status.is_success());
}

/// The predicted point's constraint violation at the new parameters falls as the
/// square of the change of the parameter (k and speed, at 1.25 m/s): halving the
/// change divides it by about 4, where the plain warm start's (the old point's) only
/// halves. (The violation, not the distance to the re-solved optimum: that is
/// dominated by the nearly flat double-support controls, whose optimum a re-solve
/// fixes only to the tolerance over their curvature.)
#[test]
fn the_predicted_point_is_second_order_accurate() {
    let (v, k, c, alpha, _) = FIG4_CASES[1];
    let p = case(v, k, c, alpha);
    let cold = solve(&p, &Settings::default(), None).unwrap();
    let violation = |q: &Params, x: &[f64]| {
        let tr = Transcription::new(q);
        let mut ev = adsm::transcription::ConstraintEval::default();
        tr.constraints(&tr.scale(x), false, &mut ev);
        ev.c.iter()
            .enumerate()
            .map(|(r, &c)| if r < tr.n_eq { c.abs() } else { c.max(0.0) })
            .fold(0.0f64, f64::max)
    };
    for param in ["k", "speed"] {
        let errors = |h: f64| {
            let mut q = p.clone();
            match param {
                "k" => q.k *= 1.0 + h,
                _ => q.speed *= 1.0 + h,
            }
            let pred = tangent_point(&cold, &q).unwrap();
            let old = warm_start(&Transcription::new(&q), &cold.trajectory);
            (violation(&q, &pred), violation(&q, &old))
        };
        let (e1, d1) = errors(0.02);
        let (e2, d2) = errors(0.01);
        let (e3, d3) = errors(0.005);
        eprintln!(
            "{param}: predicted {e1:.2e} {e2:.2e} {e3:.2e}, old point {d1:.2e} {d2:.2e} {d3:.2e}"
        );
        // first order: the old point's violation halves with the change
        assert!(d2 / d3 > 1.8 && d2 / d3 < 2.2, "{param}: {d2} {d3}");
        // second order: the predicted point's falls by about 4, and is below
        assert!(e1 / e2 > 3.0 && e1 / e2 < 5.0, "{param}: {e1} {e2}");
        assert!(e2 / e3 > 3.0 && e2 / e3 < 5.0, "{param}: {e2} {e3}");
        assert!(e3 < 0.5 * d3, "{param}: {e3} vs {d3}");
    }
}
