//! Parametric sensitivities of an optimum: the transcription's exact parameter
//! derivatives against finite differences, and dJ*/dp, d vgrf_101/dp against central
//! finite differences of warm re-solves, for k, c, alpha, speed and step length.

use adsm::sensitivity::{sensitivities, SensitivityStatus, SENSITIVITY_PARAMS};
use adsm::transcription::{ConstraintEval, Transcription, N_THETA};
use adsm::{solve, LegLaw, Params, Settings, Solution};

fn fig4_125() -> Params {
    Params::builder()
        .speed(1.25)
        .k(5e4)
        .c(2e4)
        .alpha(2.2e-4)
        .build()
        .unwrap()
}

fn tight() -> Settings {
    Settings::builder().tol(1e-11).build().unwrap()
}

fn with_param(p: &Params, name: &str, v: f64) -> Params {
    let mut q = p.clone();
    match name {
        "k" => q.k = v,
        "c" => q.c = v,
        "alpha" => q.alpha = v,
        "speed" => q.speed = v,
        "step_length" => q.step_length = v,
        _ => unreachable!(),
    }
    q
}

fn value_of(p: &Params, name: &str) -> f64 {
    match name {
        "k" => p.k,
        "c" => p.c,
        "alpha" => p.alpha,
        "speed" => p.speed,
        "step_length" => p.step_length,
        _ => unreachable!(),
    }
}

/// θ = (k, c, T, L_step, alpha) moved by `d` at the transcription's own scales.
fn moved(tr: &Transcription, j: usize, d: f64) -> Transcription {
    let mut t = tr.clone();
    let [k, c, st, ls, a] = {
        let mut th = tr.theta();
        th[j] += d;
        th
    };
    t.model.law = LegLaw::HuntCrossley { k, c };
    t.model.step_length = ls;
    t.params.step_length = ls;
    t.step_time = st;
    t.params.alpha = a;
    t
}

fn lagrangian_gradient(tr: &Transcription, xs: &[f64], lam: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut ev = ConstraintEval::default();
    tr.constraints(xs, true, &mut ev);
    let mut g = tr.objective_gradient(xs);
    for ((&r, &c), &v) in ev.jac.rows.iter().zip(&ev.jac.cols).zip(&ev.jac.vals) {
        g[c] += lam[r] * v;
    }
    (g, ev.c)
}

/// ∂c̃/∂θ, ∂f̃/∂θ and ∂(∇L̃)/∂θ agree with central differences of the transcription
/// with θ moved (scales held).
#[test]
fn parameter_derivatives_match_finite_differences() {
    let p = Params::builder()
        .speed(1.25)
        .k(5e4)
        .c(2e4)
        .alpha(2.2e-4)
        .mesh(6, 10)
        .build()
        .unwrap();
    let s = solve(&p, &Settings::default(), None).unwrap();
    let mut tr = Transcription::new(&p);
    tr.set_ds_control_factor(s.ds_control_factor);
    let x = adsm::guess::warm_start(&tr, &s.trajectory);
    let xs = tr.scale(&x);
    let lam = &s.multipliers;
    let pd = tr.parameter_derivatives(&xs, lam);
    let th = tr.theta();
    for j in 0..N_THETA {
        let h = 1e-5 * th[j].abs().max(1e-6);
        let (tp, tm) = (moved(&tr, j, h), moved(&tr, j, -h));
        let (gp, cp) = lagrangian_gradient(&tp, &xs, lam);
        let (gm, cm) = lagrangian_gradient(&tm, &xs, lam);
        let fd_f = (tp.objective(&xs).0 - tm.objective(&xs).0) / (2.0 * h);
        let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-6 * scale.max(1e-300);
        let gscale = pd
            .dgrad
            .iter()
            .map(|v| v[j].abs())
            .fold(0.0, f64::max)
            .max(1e-12);
        let cscale = pd
            .dc
            .iter()
            .map(|v| v[j].abs())
            .fold(0.0, f64::max)
            .max(1e-12);
        assert!(
            close(fd_f, pd.df[j], pd.df[j].abs().max(1e-12)),
            "θ{j}: df {fd_f} vs {}",
            pd.df[j]
        );
        for i in 0..gp.len() {
            let fd = (gp[i] - gm[i]) / (2.0 * h);
            assert!(
                close(fd, pd.dgrad[i][j], gscale),
                "θ{j} var {i}: {fd} vs {}",
                pd.dgrad[i][j]
            );
        }
        for r in 0..cp.len() {
            let fd = (cp[r] - cm[r]) / (2.0 * h);
            assert!(
                close(fd, pd.dc[r][j], cscale),
                "θ{j} row {r}: {fd} vs {}",
                pd.dc[r][j]
            );
        }
    }
}

/// Central difference of a re-solve warm-started from `s`.
fn resolve(s: &Solution, p: &Params) -> Solution {
    let r = solve(p, &tight(), Some(s)).unwrap();
    assert!(r.status.is_success(), "{:?} at {p:?}", r.status);
    r
}

/// Tolerance of dT_stance/dp against the central difference of re-solves (relative).
/// Measured at the 1.25 m/s Fig. 4 optimum (mesh (20, 40), tol 1e-11, h = 2e-4·p):
/// k 7.6e-7, c 5.7e-8, alpha 6.2e-8, speed 1.9e-6, step_length 2.5e-6; the tolerance
/// is 4 times the largest. A wrong dT_DS/dp (T_stance = T + T_DS) is off by far more.
const DT_STANCE_REL_TOL: f64 = 1e-5;

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

/// dJ*/dp and d vgrf_101/dp agree with central differences of tight warm re-solves to
/// 1e-4 relative (vgrf: in the 2-norm) and dT_stance/dp to [`DT_STANCE_REL_TOL`] for
/// every parameter, at the 1.25 m/s Fig. 4 optimum; the envelope and the chain rule
/// agree.
#[test]
fn sensitivities_match_central_differences_of_resolves() {
    let p = fig4_125();
    let s = solve(&p, &tight(), None).unwrap();
    assert!(s.status.is_success());
    let t0 = std::time::Instant::now();
    let sens = sensitivities(&s).unwrap();
    eprintln!(
        "sensitivities in {:.2} s: {:?}: {}",
        t0.elapsed().as_secs_f64(),
        sens.status,
        sens.note
    );
    assert_eq!(sens.status, SensitivityStatus::Ok, "{}", sens.note);
    let mut failures = Vec::new();
    for name in SENSITIVITY_PARAMS {
        let ps = sens.get(name).unwrap();
        let v0 = value_of(&p, name);
        let h = 2e-4 * v0;
        let sp = resolve(&s, &with_param(&p, name, v0 + h));
        let sm = resolve(&s, &with_param(&p, name, v0 - h));
        let fd_j = (sp.j - sm.j) / (2.0 * h);
        let fd_v: Vec<f64> = sp
            .vgrf_101
            .iter()
            .zip(&sm.vgrf_101)
            .map(|(a, b)| (a - b) / (2.0 * h))
            .collect();
        let fd_ts = (sp.t_stance - sm.t_stance) / (2.0 * h);
        let ej = (fd_j - ps.dj).abs() / ps.dj.abs();
        let ec = (ps.dj_chain - ps.dj).abs() / ps.dj.abs();
        let diff: Vec<f64> = fd_v.iter().zip(&ps.dvgrf_101).map(|(a, b)| a - b).collect();
        let ev = norm(&diff) / norm(&ps.dvgrf_101);
        let et = (fd_ts - ps.dt_stance).abs() / ps.dt_stance.abs().max(1e-12);
        eprintln!(
            "{name}: dJ {:.6e} (fd {:.6e}, rel {ej:.1e}; chain rel {ec:.1e}); dvgrf rel {ev:.1e}; dT_stance {:.4e} (rel {et:.1e})",
            ps.dj, fd_j, ps.dt_stance
        );
        if ej > 1e-4 || ev > 1e-4 || ec > 1e-6 || et > DT_STANCE_REL_TOL {
            failures.push(format!(
                "{name}: dJ rel {ej:.1e}, dvgrf rel {ev:.1e}, chain {ec:.1e}, dT_stance rel {et:.1e}"
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// A solve that did not converge gets a status, not numbers; multipliers that do not
/// fit the mesh are an input error; a solution read back from JSON keeps them.
#[test]
fn failed_or_malformed_solutions_get_a_status_or_an_error() {
    let p = Params::builder()
        .speed(1.25)
        .k(5e4)
        .c(100.0)
        .alpha(5e-4)
        .mesh(10, 20)
        .build()
        .unwrap();
    let mut s = solve(&p, &Settings::default(), None).unwrap();
    assert!(s.status.is_success());
    let sens = sensitivities(&s).unwrap();
    assert_eq!(sens.status, SensitivityStatus::Ok, "{}", sens.note);
    assert_eq!(sens.params.len(), 5);
    s.sensitivities = Some(sens.clone());
    let back = Solution::from_json(&s.to_json()).unwrap();
    assert_eq!(back.sensitivities.as_ref(), Some(&sens));
    // absent: not written
    s.sensitivities = None;
    assert!(!s.to_json().contains("\"sensitivities\""));

    let mut failed = s.clone();
    failed.status = adsm::Status::MaxIterations;
    let f = sensitivities(&failed).unwrap();
    assert_eq!(f.status, SensitivityStatus::NotConverged);
    assert!(f.params.is_empty());

    let mut bad = s.clone();
    bad.multipliers.pop();
    assert!(matches!(
        sensitivities(&bad),
        Err(adsm::AdsmError::InvalidGuess(_))
    ));
}
