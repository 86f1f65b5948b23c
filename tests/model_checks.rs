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
const SLIP: ModelKind = ModelKind::Slip {
    l0: 1.21,
    free_k: false,
    free_l0: false,
};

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
        assert!(
            worst.err <= JAC_TOL,
            "{:?}: {} at {}",
            p.model,
            worst.err,
            worst.at
        );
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
        assert!(
            worst.err <= GRAD_TOL,
            "{:?}: {} at {}",
            p.model,
            worst.err,
            worst.at
        );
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
        assert!(
            worst.err <= HESS_TOL,
            "{:?}: {} at {}",
            p.model,
            worst.err,
            worst.at
        );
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
                    format!(
                        "θ{j} dc[{}] {fd:e} vs {:e}",
                        tr.rows[r].describe(),
                        pd.dc[r][j]
                    ),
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
        assert!(
            worst.0 <= PARAM_TOL,
            "{:?}: {} at {}",
            p.model,
            worst.0,
            worst.1
        );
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
            assert!(
                rep.max_scaled <= RECHECK_TOL,
                "{}: {} at {}",
                m.name(),
                rep.max_scaled,
                rep.worst
            );
            assert!(
                (e - e_fine).abs() < 1e-3 * e,
                "RK4 not resolved: {e} vs {e_fine}"
            );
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
            eprintln!(
                "  read as the ADSM: {:.2e} at {}",
                wrong.max_scaled, wrong.worst
            );
            assert!(wrong.max_scaled > 1e3 * RECHECK_TOL);
        }
        let rate = (errs[0] / errs[1]).log2();
        eprintln!(
            "{}: re-integration errors {errs:?}, order {rate:.2}",
            m.name()
        );
        assert!(errs[1] < 0.01, "CoM path off by {} m", errs[1]);
        assert!(
            rate > 1.5,
            "{}: errors {errs:?} shrink at order {rate}",
            m.name()
        );
    }
}

// ---------------------------------------------------------------------------------
// The SLIP: its mechanical energy, and its exact periodic orbit.

use adsm::check::mechanical_energy;

fn slip_gait(mesh: (usize, usize)) -> Solution {
    converged(&family_case(SLIP, mesh))
}

/// Max − min of the mechanical energy over the nodes (J).
fn energy_spread(s: &Solution) -> f64 {
    let e = mechanical_energy(s);
    let (lo, hi) = e
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    hi - lo
}

/// The SLIP conserves its mechanical energy (kinetic + M·g·y + ½·k·(L₀ − L)² of the
/// legs on the ground): at the nodes of the converged gait (k = 2e4, alpha = 2.2e-4,
/// 1.25 m/s) it is constant to the trapezoidal rule's integration error, which falls
/// at second order with the mesh.
#[test]
fn slip_energy_is_constant_to_the_integration_error() {
    let meshes = [(10, 20), (20, 40), (40, 80), (80, 160)];
    let spreads: Vec<f64> = meshes
        .iter()
        .map(|&m| energy_spread(&slip_gait(m)))
        .collect();
    let total = mechanical_energy(&slip_gait((20, 40)))[0];
    for (m, e) in meshes.iter().zip(&spreads) {
        eprintln!(
            "slip {m:?}: energy spread {e:.3e} J ({:.2e} of {total:.1} J)",
            e / total
        );
    }
    let orders: Vec<f64> = spreads.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("orders {orders:.3?}");
    // measured: 5.79e-2, 1.43e-2, 3.56e-3, 8.89e-4 J (6.7e-5 … 1.0e-6 of the 864 J);
    // orders 2.02, 2.01, 2.00
    assert!(spreads[1] <= 2e-2, "spread {} J at (20, 40)", spreads[1]);
    for o in orders {
        assert!((1.8..2.3).contains(&o), "order {o}");
    }
}

use ode_solvers::{Dop853, System, Vector4};

/// The continuous SLIP: the CoM (x, y, ẋ, ẏ) on one leg (foot at 0) or two (the
/// trailing foot at −L_step), each a linear spring k·(L₀ − L); optionally stopping the
/// integration at the first accepted step where the trailing leg is at its rest length.
#[derive(Clone, Copy)]
struct SlipOde {
    mass: f64,
    gravity: f64,
    k: f64,
    l0: f64,
    step_length: f64,
    double: bool,
    stop_at_toe_off: bool,
}

impl SlipOde {
    fn leg2(&self, y: &Vector4<f64>) -> f64 {
        ((y[0] + self.step_length).powi(2) + y[1] * y[1]).sqrt()
    }
    fn leg2_rate(&self, y: &Vector4<f64>) -> f64 {
        ((y[0] + self.step_length) * y[2] + y[1] * y[3]) / self.leg2(y)
    }
    /// Per-leg vertical GRF (N) of leg 1 (foot 0) and leg 2 (foot −L_step).
    fn vgrf(&self, y: &Vector4<f64>, foot: f64) -> f64 {
        let l = ((y[0] - foot).powi(2) + y[1] * y[1]).sqrt();
        self.k * (self.l0 - l) * y[1] / l
    }
}

impl System<f64, Vector4<f64>> for SlipOde {
    fn system(&self, _t: f64, y: &Vector4<f64>, dy: &mut Vector4<f64>) {
        let (mut fx, mut fy) = (0.0, -self.mass * self.gravity);
        let feet: &[f64] = if self.double {
            &[0.0, -self.step_length]
        } else {
            &[0.0]
        };
        for &foot in feet {
            let dx = y[0] - foot;
            let l = (dx * dx + y[1] * y[1]).sqrt();
            let f = self.k * (self.l0 - l);
            fx += f * dx / l;
            fy += f * y[1] / l;
        }
        dy[0] = y[2];
        dy[1] = y[3];
        dy[2] = fx / self.mass;
        dy[3] = fy / self.mass;
    }
    fn solout(&mut self, _t: f64, y: &Vector4<f64>, _dy: &Vector4<f64>) -> bool {
        self.stop_at_toe_off && self.leg2(y) >= self.l0
    }
}

/// Integrator tolerances (relative and absolute) of the shooting.
const ODE_TOL: f64 = 1e-12;

impl SlipOde {
    /// The state at `t1` from `y` at `t0`, on one or two legs.
    fn flow(&self, y: Vector4<f64>, t0: f64, t1: f64, double: bool) -> Vector4<f64> {
        if t1 <= t0 {
            return y;
        }
        let sys = SlipOde {
            double,
            stop_at_toe_off: false,
            ..*self
        };
        let mut st = Dop853::new(sys, t0, t1, t1 - t0, y, ODE_TOL, ODE_TOL);
        st.set_output(ode_solvers::OutputType::Sparse);
        st.integrate().expect("integrates");
        *st.y_out().last().unwrap()
    }

    /// Double support from `y0` at t = 0 until the trailing leg reaches L₀: (T_DS, state).
    /// The integrator stops at the first step past the event; Newton's method on the
    /// time from the step before, with L̇₂ as the derivative, locates it.
    fn toe_off(&self, y0: Vector4<f64>, t_max: f64) -> (f64, Vector4<f64>) {
        assert!(
            self.leg2(&y0) < self.l0,
            "trailing leg not loaded at touchdown"
        );
        let sys = SlipOde {
            double: true,
            stop_at_toe_off: true,
            ..*self
        };
        let mut st = Dop853::new(sys, 0.0, t_max, t_max, y0, ODE_TOL, ODE_TOL);
        st.set_output(ode_solvers::OutputType::Sparse);
        st.integrate().expect("integrates");
        let (ts, ys) = (st.x_out(), st.y_out());
        let n = ts.len();
        assert!(
            n >= 2 && self.leg2(&ys[n - 1]) >= self.l0,
            "no toe-off before {t_max} s"
        );
        let (ta, ya) = (ts[n - 2], ys[n - 2]);
        let mut tau = 0.0;
        let mut y = ya;
        for _ in 0..20 {
            let g = self.leg2(&y) - self.l0;
            if g.abs() < 1e-15 {
                break;
            }
            tau -= g / self.leg2_rate(&y);
            y = self.flow(ya, ta, ta + tau, true);
        }
        (ta + tau, y)
    }

    /// One step from the touchdown state `y0`: (T_DS, state at T).
    fn step(&self, y0: Vector4<f64>, t_step: f64) -> (f64, Vector4<f64>) {
        let (tds, y) = self.toe_off(y0, 0.9 * t_step);
        (tds, self.flow(y, tds, t_step, false))
    }
}

/// The exact periodic orbit: touchdown at L₁(0) = L₀ (so y₀ = sqrt(L₀² − x₀²)) and
/// periodicity of x (shifted by the step), y and ẏ after the step time T. Newton's
/// method on (x₀, ẋ₀, ẏ₀) with a finite-difference Jacobian, from `guess`. Returns the
/// initial state, T_DS and the residual's norm.
fn periodic_orbit(ode: &SlipOde, guess: [f64; 3], t_step: f64) -> (Vector4<f64>, f64, f64) {
    let init =
        |u: &[f64; 3]| Vector4::new(u[0], (ode.l0 * ode.l0 - u[0] * u[0]).sqrt(), u[1], u[2]);
    let residual = |u: &[f64; 3]| -> [f64; 3] {
        let y0 = init(u);
        let (_, y) = ode.step(y0, t_step);
        [y[0] - y0[0] - ode.step_length, y[1] - y0[1], y[3] - y0[3]]
    };
    let mut u = guess;
    let mut r = residual(&u);
    let norm = |r: &[f64; 3]| r.iter().map(|v| v * v).sum::<f64>().sqrt();
    for _ in 0..12 {
        if norm(&r) < 1e-12 {
            break;
        }
        let mut jac = nalgebra::Matrix3::zeros();
        for c in 0..3 {
            let h = 1e-7 * u[c].abs().max(1e-2);
            let (mut up, mut um) = (u, u);
            up[c] += h;
            um[c] -= h;
            let (rp, rm) = (residual(&up), residual(&um));
            for r in 0..3 {
                jac[(r, c)] = (rp[r] - rm[r]) / (2.0 * h);
            }
        }
        let d = jac
            .lu()
            .solve(&nalgebra::Vector3::from(r))
            .expect("regular Jacobian");
        for c in 0..3 {
            u[c] -= d[c];
        }
        r = residual(&u);
    }
    let y0 = init(&u);
    let (tds, _) = ode.step(y0, t_step);
    (y0, tds, norm(&r))
}

/// The exact orbit's state at the (ascending) times `ts`, and its per-leg vGRF (BW) at
/// 0, 1, …, 100 % of its stance T + T_DS (leg 1 over [0, T], then leg 2 over its double
/// support, which by symmetry is the next one).
fn orbit_samples(
    ode: &SlipOde,
    y0: Vector4<f64>,
    tds: f64,
    t_step: f64,
    ts: &[f64],
) -> (Vec<Vector4<f64>>, Vec<f64>) {
    let at = |t: f64| -> Vector4<f64> {
        if t <= tds {
            ode.flow(y0, 0.0, t, true)
        } else {
            let y = ode.flow(y0, 0.0, tds, true);
            ode.flow(y, tds, t, false)
        }
    };
    let states = ts.iter().map(|&t| at(t)).collect();
    let bw = ode.mass * ode.gravity;
    let stance = t_step + tds;
    let vgrf = (0..101)
        .map(|i| {
            let t = i as f64 / 100.0 * stance;
            if t <= t_step {
                ode.vgrf(&at(t), 0.0) / bw
            } else {
                ode.vgrf(&at(t - t_step), -ode.step_length) / bw
            }
        })
        .collect();
    (states, vgrf)
}

/// The SLIP gait of the collocation against the exact periodic orbit of the continuous
/// SLIP equations (found by shooting with Dormand–Prince 8(5,3) and an event at toe-off,
/// from the finest gait's touchdown state): T_DS, the vGRF curve and the node states
/// agree to the collocation's error, which falls at second order with the mesh.
#[test]
fn slip_gait_converges_to_the_exact_periodic_orbit() {
    let meshes = [(10, 20), (20, 40), (40, 80), (80, 160)];
    let gaits: Vec<Solution> = meshes.iter().map(|&m| slip_gait(m)).collect();
    let p = &gaits[0].params;
    let ModelKind::Slip { l0, .. } = p.model else {
        unreachable!()
    };
    let ode = SlipOde {
        mass: p.mass,
        gravity: p.gravity,
        k: p.k,
        l0,
        step_length: p.step_length,
        double: true,
        stop_at_toe_off: false,
    };
    let t_step = p.step_time();
    let fine = gaits.last().unwrap();
    let z = fine.states[0];
    let (y0, tds, res) = periodic_orbit(&ode, [z[0], z[2], z[3]], t_step);
    // the orbit's horizontal speed is periodic too, by its energy (docs/formulation.md §8.3)
    let (_, y_end) = ode.step(y0, t_step);
    eprintln!(
        "exact orbit: x0 {:.9} y0 {:.9} xdot0 {:.9} ydot0 {:.9}, T_DS {tds:.9} s, residual \
         {res:.1e}, xdot(T) - xdot(0) = {:.1e}",
        y0[0],
        y0[1],
        y0[2],
        y0[3],
        y_end[2] - y0[2]
    );
    assert!(res < 1e-10, "shooting residual {res}");
    assert!((y_end[2] - y0[2]).abs() < 1e-9);
    let mut errs = Vec::new();
    for (m, s) in meshes.iter().zip(&gaits) {
        let (states, vgrf) = orbit_samples(&ode, y0, tds, t_step, &s.t);
        let d_tds = (s.t_ds - tds).abs();
        let d_pos = states
            .iter()
            .zip(&s.states)
            .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        let d_vel = states
            .iter()
            .zip(&s.states)
            .map(|(a, b)| ((a[2] - b[2]).powi(2) + (a[3] - b[3]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        let d_vgrf = vgrf
            .iter()
            .zip(&s.vgrf_101)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "slip {m:?}: |T_DS - exact| {d_tds:.3e} s, CoM position {d_pos:.3e} m, velocity \
             {d_vel:.3e} m/s, vGRF {d_vgrf:.3e} BW"
        );
        errs.push([d_tds, d_pos, d_vel, d_vgrf]);
    }
    // measured at (80, 160): T_DS 8.05e-6 s, position 7.18e-6 m, velocity 8.07e-5 m/s,
    // vGRF 7.89e-5 BW; each error 4.0× smaller per halving of the intervals (orders
    // 1.98 to 2.00)
    let last = errs.last().unwrap();
    for (q, bound) in [2e-5, 2e-5, 2e-4, 2e-4].into_iter().enumerate() {
        let what = ["T_DS", "position", "velocity", "vGRF"][q];
        let orders: Vec<f64> = errs
            .windows(2)
            .map(|w| (w[0][q] / w[1][q]).log2())
            .collect();
        eprintln!("{what}: orders {orders:.2?}");
        assert!(last[q] <= bound, "{what}: {} at (80, 160)", last[q]);
        for o in orders {
            assert!((1.8..2.3).contains(&o), "{what}: order {o}");
        }
    }
    if let Some(dir) = figure_dir() {
        let mut csv = String::from("stance_pct,exact");
        for m in &meshes {
            csv.push_str(&format!(",mesh_{}_{}", m.0, m.1));
        }
        csv.push('\n');
        let (_, exact) = orbit_samples(&ode, y0, tds, t_step, &[]);
        for i in 0..101 {
            csv.push_str(&format!("{i},{:.9}", exact[i]));
            for s in &gaits {
                csv.push_str(&format!(",{:.9}", s.vgrf_101[i]));
            }
            csv.push('\n');
        }
        std::fs::write(dir.join("slip_orbit_vgrf.csv"), csv).unwrap();
        let mut csv =
            String::from("n_ds,n_ss,t_ds_err_s,position_err_m,velocity_err_mps,vgrf_err_bw\n");
        for (m, e) in meshes.iter().zip(&errs) {
            csv.push_str(&format!(
                "{},{},{:.6e},{:.6e},{:.6e},{:.6e}\n",
                m.0, m.1, e[0], e[1], e[2], e[3]
            ));
        }
        std::fs::write(dir.join("slip_orbit_errors.csv"), csv).unwrap();
    }
}

/// Where to write the figures' data (docs/figures/), when `ADSM_FIGURES` names it.
fn figure_dir() -> Option<std::path::PathBuf> {
    std::env::var_os("ADSM_FIGURES").map(std::path::PathBuf::from)
}
