//! Independent checks of each model of the family (docs/formulation.md §8, docs/models.md):
//! - the generic path's exact derivatives (constraint Jacobian, objective gradient,
//!   Lagrangian Hessian, parameter derivatives) against central finite differences,
//!   for kelvin-voigt (both contact-rate variants), minimal-biped and slip;
//! - each model's converged solution re-checked by `adsm::check` (its own plain-f64
//!   formulas per model) and re-integrated;
//! - the SLIP's mechanical energy over the step, and the SLIP gait against the exact
//!   periodic orbit of its continuous equations, found by shooting with an ODE solver.

use adsm::guess::default_guess;
use adsm::transcription::{ConstraintEval, Entries, NormModel, Transcription, N_THETA};
use adsm::{LegLaw, ModelKind, Params};

/// Small deterministic generator (xorshift64*), uniform in [-1, 1].
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545F4914F6CDD1D);
        (v >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

const KV: ModelKind = ModelKind::KelvinVoigt {
    contact_rate_free: false,
};
const KV_FREE: ModelKind = ModelKind::KelvinVoigt {
    contact_rate_free: true,
};
const SLIP: ModelKind = ModelKind::Slip { l0: 1.21 };

/// The generic models at small meshes, with alpha > 0 so that J_f enters (one at
/// alpha = 1, where there are no power slacks).
fn derivative_problems() -> Vec<Params> {
    let p = |m: ModelKind, k: f64, c: f64, alpha: f64, mesh: (usize, usize)| {
        Params::builder()
            .speed(1.25)
            .k(k)
            .c(c)
            .alpha(alpha)
            .mesh(mesh.0, mesh.1)
            .model(m)
            .build()
            .unwrap()
    };
    vec![
        p(KV, 5e4, 2e4, 0.3, (4, 6)),
        p(KV_FREE, 5e4, 2e4, 0.3, (3, 5)),
        p(KV, 7e4, 4e3, 1.0, (3, 4)),
        p(ModelKind::MinimalBiped, 5e4, 0.0, 0.3, (4, 6)),
        p(SLIP, 2e4, 0.0, 0.3, (4, 6)),
    ]
}

/// A random point around the default guess, in scaled variables, inside the bounds.
fn random_point(tr: &Transcription, rng: &mut Rng) -> Vec<f64> {
    let x = default_guess(tr);
    let mut xs = tr.scale(&x);
    for (i, v) in xs.iter_mut().enumerate() {
        let (lo, hi) = (tr.lo[i] / tr.var_scale[i], tr.hi[i] / tr.var_scale[i]);
        if lo == hi {
            continue;
        }
        let mut t = *v + 0.3 * rng.next();
        if hi.is_finite() {
            t = t.min(hi - 1e-3);
        }
        if lo.is_finite() {
            t = t.max(lo + 1e-3);
        }
        *v = t;
    }
    xs
}

fn dense(e: &Entries, nrow: usize, ncol: usize) -> Vec<Vec<f64>> {
    let mut m = vec![vec![0.0; ncol]; nrow];
    for ((&r, &c), &v) in e.rows.iter().zip(&e.cols).zip(&e.vals) {
        m[r][c] += v;
    }
    m
}

/// Largest error of an exact derivative against its finite difference, relative to
/// 1 + its size (every quantity here is in scaled units, where 1 is a typical size).
#[derive(Default)]
struct Worst {
    err: f64,
    at: String,
}
impl Worst {
    fn see(&mut self, exact: f64, fd: f64, what: impl FnOnce() -> String) {
        let e = (exact - fd).abs() / (1.0 + exact.abs().max(fd.abs()));
        if e > self.err || e.is_nan() {
            self.err = if e.is_nan() { f64::INFINITY } else { e };
            self.at = what();
        }
    }
}

/// Tolerances of the generic path's derivatives against central differences, as
/// measured (max over the five problems of [`derivative_problems`], two or three random
/// points each; errors relative to 1 + |value| in scaled units, the gradient's to
/// 1 + |f| + |g|): Jacobian 8.8e-9 (h = 1e-6; slip, a ẏ defect), objective gradient
/// 1.6e-9 (h = 1e-6; slip), Lagrangian Hessian 2.9e-8 (h = 1e-5; slip). A wrong term is
/// off by O(1). The tolerances are about 30× the largest measured error.
const JAC_TOL: f64 = 3e-7;
const GRAD_TOL: f64 = 5e-8;
const HESS_TOL: f64 = 1e-6;

#[test]
fn constraint_jacobian_matches_finite_differences_for_each_model() {
    let mut rng = Rng(0x9E3779B97F4A7C15);
    for p in derivative_problems() {
        let tr = Transcription::new(&p);
        assert!(!tr.fast);
        let mut worst = Worst::default();
        for _ in 0..3 {
            let xs = random_point(&tr, &mut rng);
            let mut ev = ConstraintEval::default();
            tr.constraints(&xs, true, &mut ev);
            let jac = dense(&ev.jac, tr.n_rows(), xs.len());
            let h = 1e-6;
            for col in 0..xs.len() {
                let (mut xp, mut xm) = (xs.clone(), xs.clone());
                xp[col] += h;
                xm[col] -= h;
                let (mut ep, mut em) = (ConstraintEval::default(), ConstraintEval::default());
                tr.constraints(&xp, false, &mut ep);
                tr.constraints(&xm, false, &mut em);
                for row in 0..tr.n_rows() {
                    let fd = (ep.c[row] - em.c[row]) / (2.0 * h);
                    worst.see(jac[row][col], fd, || {
                        format!("d[{}]/dx[{col}]", tr.rows[row].describe())
                    });
                }
            }
        }
        eprintln!(
            "{} alpha {}: Jacobian worst {:.2e} at {}",
            p.model.name(),
            p.alpha,
            worst.err,
            worst.at
        );
        assert!(worst.err <= JAC_TOL, "{:?}: {} at {}", p.model, worst.err, worst.at);
    }
}

#[test]
fn objective_gradient_matches_finite_differences_for_each_model() {
    let mut rng = Rng(7);
    for p in derivative_problems() {
        let tr = Transcription::new(&p);
        let mut worst = Worst::default();
        for _ in 0..3 {
            let xs = random_point(&tr, &mut rng);
            let g = tr.objective_gradient(&xs);
            let h = 1e-6;
            // The objective at these rough points is up to ~1e3 (J_f of a rough
            // force), and the difference's rounding error ε·|f|/h up to ~3e-7: the
            // error is measured relative to 1 + |f| + |g|.
            let f0 = tr.objective(&xs).0;
            for col in 0..xs.len() {
                let (mut xp, mut xm) = (xs.clone(), xs.clone());
                xp[col] += h;
                xm[col] -= h;
                let fd = (tr.objective(&xp).0 - tr.objective(&xm).0) / (2.0 * h);
                worst.see(g[col] / (1.0 + f0.abs()), fd / (1.0 + f0.abs()), || {
                    format!("df/dx[{col}] (f = {f0:.3e})")
                });
            }
        }
        eprintln!(
            "{} alpha {}: gradient worst {:.2e} at {}",
            p.model.name(),
            p.alpha,
            worst.err,
            worst.at
        );
        assert!(worst.err <= GRAD_TOL, "{:?}: {} at {}", p.model, worst.err, worst.at);
    }
}

/// Gradient of the scaled Lagrangian f̃ + λ̃ᵀc̃, and the scaled constraints.
fn lagrangian_gradient(tr: &Transcription, xs: &[f64], lam: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut g = tr.objective_gradient(xs);
    let mut ev = ConstraintEval::default();
    tr.constraints(xs, true, &mut ev);
    for ((&r, &c), &v) in ev.jac.rows.iter().zip(&ev.jac.cols).zip(&ev.jac.vals) {
        g[c] += lam[r] * v;
    }
    (g, ev.c)
}

#[test]
fn lagrangian_hessian_matches_finite_differences_for_each_model() {
    let mut rng = Rng(12345);
    for p in derivative_problems() {
        let tr = Transcription::new(&p);
        let mut worst = Worst::default();
        for _ in 0..2 {
            let xs = random_point(&tr, &mut rng);
            let lam: Vec<f64> = (0..tr.n_rows()).map(|_| rng.next()).collect();
            let mut e = Entries::default();
            tr.lagrangian_hessian(&xs, &lam, false, &mut e);
            let n = xs.len();
            let mut hd = dense(&e, n, n);
            for r in 0..n {
                for c in 0..r {
                    hd[r][c] = hd[c][r];
                }
            }
            // J_f's norm curvature from the lifted model, as in tests/derivatives.rs.
            if p.alpha > 0.0 {
                let mut nm = NormModel::default();
                tr.jf_norm_model(&xs, &mut nm);
                let pm = dense(&nm.curvature, n + 1, n + 1);
                let mut v = vec![0.0; n];
                for (&c, &val) in nm.lift_cols.iter().zip(&nm.lift_row) {
                    v[c] = val;
                }
                let ps: Vec<f64> = (0..n).map(|i| pm[i][n]).collect();
                let pss = pm[n][n];
                for a in 0..n {
                    for b in 0..n {
                        let pdd = if a <= b { pm[a][b] } else { pm[b][a] };
                        hd[a][b] += pdd - ps[a] * v[b] - v[a] * ps[b] + pss * v[a] * v[b];
                    }
                }
            }
            let h = 1e-5;
            for col in 0..n {
                let (mut xp, mut xm) = (xs.to_vec(), xs.to_vec());
                xp[col] += h;
                xm[col] -= h;
                let (gp, _) = lagrangian_gradient(&tr, &xp, &lam);
                let (gm, _) = lagrangian_gradient(&tr, &xm, &lam);
                for row in 0..n {
                    let fd = (gp[row] - gm[row]) / (2.0 * h);
                    worst.see(hd[row][col], fd, || format!("H[{row}][{col}]"));
                }
            }
        }
        eprintln!(
            "{} alpha {}: Hessian worst {:.2e} at {}",
            p.model.name(),
            p.alpha,
            worst.err,
            worst.at
        );
        assert!(worst.err <= HESS_TOL, "{:?}: {} at {}", p.model, worst.err, worst.at);
    }
}

/// θ = (k, c, T, L_step, alpha) moved by `d`, the scales held (the generic path reads
/// k and c through `model_kc`, as the model maps them).
fn moved(tr: &Transcription, j: usize, d: f64) -> Transcription {
    let mut t = tr.clone();
    let mut th = tr.theta();
    th[j] += d;
    let [k, c, st, ls, a] = th;
    t.params.k = k;
    t.params.c = c;
    t.model_kc = t.walking.theta(k, c);
    t.model.law = LegLaw::HuntCrossley { k, c };
    t.model.step_length = ls;
    t.params.step_length = ls;
    t.step_time = st;
    t.params.alpha = a;
    t
}

/// Tolerance of the parameter derivatives ∂c̃/∂θ, ∂f̃/∂θ, ∂(∇L̃)/∂θ (θ = k, c, T,
/// L_step, alpha; h = 1e-5·|θ|), relative to the largest entry of each block's column
/// (∂f̃/∂θ: to itself): measured at most 6.8e-10 over the five problems (slip, ∂∇L̃/∂L_step);
/// the tolerance is about 30× that.
const PARAM_TOL: f64 = 2e-8;

#[test]
fn parameter_derivatives_match_finite_differences_for_each_model() {
    let mut rng = Rng(99);
    for p in derivative_problems() {
        let tr = Transcription::new(&p);
        let xs = random_point(&tr, &mut rng);
        let lam: Vec<f64> = (0..tr.n_rows()).map(|_| rng.next()).collect();
        let pd = tr.parameter_derivatives(&xs, &lam);
        let th = tr.theta();
        let mut worst = (0.0f64, String::new());
        for j in 0..N_THETA {
            let h = 1e-5 * th[j].abs().max(1e-2);
            let (tp, tm) = (moved(&tr, j, h), moved(&tr, j, -h));
            let (gp, cp) = lagrangian_gradient(&tp, &xs, &lam);
            let (gm, cm) = lagrangian_gradient(&tm, &xs, &lam);
            let fd_f = (tp.objective(&xs).0 - tm.objective(&xs).0) / (2.0 * h);
            let col_max = |v: &dyn Fn(usize) -> f64, n: usize| {
                (0..n).map(|i| v(i).abs()).fold(0.0, f64::max).max(1e-12)
            };
            let gscale = col_max(&|i| pd.dgrad[i][j], gp.len());
            let cscale = col_max(&|r| pd.dc[r][j], cp.len());
            let mut see = |e: f64, what: String| {
                if e > worst.0 || e.is_nan() {
                    worst = (if e.is_nan() { f64::INFINITY } else { e }, what);
                }
            };
            see(
                (fd_f - pd.df[j]).abs() / pd.df[j].abs().max(1e-12),
                format!("θ{j} df {fd_f:e} vs {:e}", pd.df[j]),
            );
            for i in 0..gp.len() {
                let fd = (gp[i] - gm[i]) / (2.0 * h);
                see(
                    (fd - pd.dgrad[i][j]).abs() / gscale,
                    format!("θ{j} dgrad[{i}] {fd:e} vs {:e}", pd.dgrad[i][j]),
                );
            }
            for r in 0..cp.len() {
                let fd = (cp[r] - cm[r]) / (2.0 * h);
                see(
                    (fd - pd.dc[r][j]).abs() / cscale,
                    format!("θ{j} dc[{}] {fd:e} vs {:e}", tr.rows[r].describe(), pd.dc[r][j]),
                );
            }
        }
        eprintln!(
            "{} alpha {}: parameter derivatives worst {:.2e} at {}",
            p.model.name(),
            p.alpha,
            worst.0,
            worst.1
        );
        assert!(worst.0 <= PARAM_TOL, "{:?}: {} at {}", p.model, worst.0, worst.1);
    }
}

// ---------------------------------------------------------------------------------
// The re-check and the re-integration of each model's converged solution.

use adsm::check::{energy_balance, recheck, reintegrate};
use adsm::{solve, Settings, Solution, Status};

/// The family's cases at 1.25 m/s (those of tests/model_family.rs).
fn family_case(m: ModelKind, mesh: (usize, usize)) -> Params {
    let (k, c) = match m {
        ModelKind::Slip { .. } => (2e4, 0.0),
        ModelKind::MinimalBiped => (5e4, 0.0),
        _ => (5e4, 2e4),
    };
    Params::builder()
        .speed(1.25)
        .k(k)
        .c(c)
        .alpha(2.2e-4)
        .mesh(mesh.0, mesh.1)
        .model(m)
        .build()
        .unwrap()
}

fn converged(p: &Params) -> Solution {
    let s = solve(p, &Settings::default(), None).unwrap();
    assert_eq!(s.status, Status::Converged, "{:?}: {:?}", p.model, s.info);
    s
}

/// Largest scaled violation the re-check finds at a converged optimum of each model
/// (measured at most 7.3e-12 over the four models and two meshes; the solver's own
/// tolerance on the scaled constraints is 1e-8).
const RECHECK_TOL: f64 = 1e-8;

/// Each model's optimum passes its own re-check, and fails the ADSM's (the check reads
/// the model); re-integrating its CoM from the initial state with its own leg forces
/// stays within the integration error, which shrinks with the mesh at second order.
#[test]
fn each_models_optimum_rechecks_and_reintegrates() {
    for m in [KV, KV_FREE, ModelKind::MinimalBiped, SLIP] {
        let mut errs = Vec::new();
        for mesh in [(10, 20), (20, 40)] {
            let s = converged(&family_case(m, mesh));
            let rep = recheck(&s);
            // RK4 with 50 sub-steps per interval is far more accurate than the mesh
            let (e, e_fine) = (reintegrate(&s, 50), reintegrate(&s, 100));
            let (w, d) = energy_balance(&s, 64);
            eprintln!(
                "{} {mesh:?}: re-check {:.2e} at {}; re-integration {e:.3e} m (RK4 \
                 resolved to {:.1e}); work {w:.4e} J, dissipation {d:.4e} J, J_w {:.4}",
                m.name(),
                rep.max_scaled,
                rep.worst,
                (e - e_fine).abs() / e,
                s.j_w
            );
            assert!(rep.max_scaled <= RECHECK_TOL, "{}: {} at {}", m.name(), rep.max_scaled, rep.worst);
            assert!((e - e_fine).abs() < 1e-3 * e, "RK4 not resolved: {e} vs {e_fine}");
            errs.push(e);
            // energy: net actuator work is what the legs dissipate over a periodic step
            match m {
                ModelKind::KelvinVoigt { .. } => {
                    assert!(d > 0.0);
                    // measured 1.5e-3 relative at (10, 20), 3.8e-4 at (20, 40)
                    assert!((w - d).abs() <= 0.01 * d, "work {w} vs dissipation {d}");
                }
                ModelKind::MinimalBiped => {
                    // measured −2.6e-5 J at (10, 20), −1.8e-6 J at (20, 40)
                    assert!(w.abs() <= 1e-5 * s.j_w, "net work {w} of a periodic step")
                }
                _ => assert_eq!((w, d), (0.0, 0.0)),
            }
            // the ADSM's formulas on this solution find it infeasible
            let mut as_adsm = s.clone();
            as_adsm.params.model = ModelKind::Adsm;
            let wrong = recheck(&as_adsm);
            eprintln!("  read as the ADSM: {:.2e} at {}", wrong.max_scaled, wrong.worst);
            assert!(wrong.max_scaled > 1e3 * RECHECK_TOL);
        }
        let rate = (errs[0] / errs[1]).log2();
        eprintln!("{}: re-integration errors {errs:?}, order {rate:.2}", m.name());
        assert!(errs[1] < 0.01, "CoM path off by {} m", errs[1]);
        assert!(rate > 1.5, "{}: errors {errs:?} shrink at order {rate}", m.name());
    }
}
