//! Exact derivatives against central finite differences, every block, several random points.

use adsm::guess::default_guess;
use adsm::transcription::{ConstraintEval, Entries, NormModel, Transcription};
use adsm::Params;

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

fn problems() -> Vec<Params> {
    vec![
        Params::builder().mesh(4, 6).build().unwrap(),
        Params::builder()
            .speed(1.5)
            .k(7e4)
            .c(4.2e4)
            .alpha(0.3)
            .mesh(3, 5)
            .build()
            .unwrap(),
        Params::builder()
            .k(2e4)
            .c(0.0)
            .alpha(0.0)
            .mesh(3, 4)
            .build()
            .unwrap(),
        Params::builder().alpha(1.0).mesh(3, 4).build().unwrap(),
    ]
}

/// The problems' transcriptions, and two of them again with the double-support
/// controls rescaled (as a solve does for a start with a short double support).
fn transcriptions() -> Vec<Transcription> {
    let mut all: Vec<Transcription> = problems().iter().map(Transcription::new).collect();
    for (i, f) in [(1, 4.0), (2, 10.0)] {
        let mut tr = all[i].clone();
        tr.set_ds_control_factor(f);
        all.push(tr);
    }
    all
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

fn assert_close(what: &str, exact: f64, fd: f64, scale: f64) {
    let tol = 1e-6 * (1.0 + scale) + 1e-5 * exact.abs().max(fd.abs());
    assert!(
        (exact - fd).abs() <= tol,
        "{what}: exact {exact:e} vs finite difference {fd:e}"
    );
}

/// The double-support controls' scale follows the start's T_DS (1 at the default
/// guess's and down to half of it, larger for a shorter one, clamped), and only those
/// controls change scale.
#[test]
fn double_support_controls_scale_with_the_start() {
    let p = Params::builder()
        .k(1e5)
        .c(100.0)
        .alpha(0.0)
        .build()
        .unwrap();
    let base = Transcription::new(&p);
    let l = &base.layout;
    let guess_tds = default_guess(&base)[l.tds];
    assert_eq!(base.ds_control_factor_for(guess_tds), 1.0);
    assert_eq!(base.ds_control_factor_for(2.0 * guess_tds), 1.0);
    assert!((base.ds_control_factor_for(guess_tds / 8.0) - 8.0).abs() < 1e-12);
    assert_eq!(
        base.ds_control_factor_for(guess_tds / 1.5),
        1.0,
        "below DS_CONTROL_FACTOR_MIN the plain scaling"
    );
    assert_eq!(
        base.ds_control_factor_for(guess_tds / adsm::transcription::DS_CONTROL_FACTOR_MIN),
        adsm::transcription::DS_CONTROL_FACTOR_MIN
    );
    assert_eq!(
        base.ds_control_factor_for(0.0),
        1.0,
        "a non-finite ratio leaves the scale alone"
    );
    assert_eq!(
        base.ds_control_factor_for(guess_tds / 1e3),
        adsm::transcription::DS_CONTROL_FACTOR_MAX
    );
    // the ratio the rescaling test reads has no dead zone
    assert!((base.ds_control_ratio(guess_tds / 1.5) - 1.5).abs() < 1e-12);
    assert_eq!(base.ds_control_ratio(2.0 * guess_tds), 1.0);
    let mut tr = base.clone();
    tr.set_ds_control_factor(8.0);
    assert_eq!(tr.ds_control_factor(), 8.0);
    for i in 0..l.n_var {
        let ds_control = (0..l.n_ds).any(|j| i == l.u1(j) || i == l.u2(j));
        let ratio = tr.var_scale[i] / base.var_scale[i];
        assert_eq!(ratio, if ds_control { 8.0 } else { 1.0 }, "variable {i}");
    }
    // the scaled problem is the same problem: equal physical constraint values
    let x = default_guess(&base);
    let (mut a, mut b) = (ConstraintEval::default(), ConstraintEval::default());
    base.constraints(&base.scale(&x), false, &mut a);
    tr.constraints(&tr.scale(&x), false, &mut b);
    for (u, v) in a.c.iter().zip(&b.c) {
        assert!((u - v).abs() <= 1e-12 * (1.0 + u.abs()));
    }
}

#[test]
fn constraint_jacobian_matches_finite_differences() {
    let mut rng = Rng(0x9E3779B97F4A7C15);
    for tr in transcriptions() {
        for _ in 0..3 {
            let xs = random_point(&tr, &mut rng);
            let mut ev = ConstraintEval::default();
            tr.constraints(&xs, true, &mut ev);
            let jac = dense(&ev.jac, tr.n_rows(), xs.len());
            let h = 1e-6;
            for col in 0..xs.len() {
                let mut xp = xs.clone();
                let mut xm = xs.clone();
                xp[col] += h;
                xm[col] -= h;
                let (mut ep, mut em) = (ConstraintEval::default(), ConstraintEval::default());
                tr.constraints(&xp, false, &mut ep);
                tr.constraints(&xm, false, &mut em);
                for row in 0..tr.n_rows() {
                    let fd = (ep.c[row] - em.c[row]) / (2.0 * h);
                    assert_close(
                        &format!("d[{}]/dx[{col}]", tr.rows[row].describe()),
                        jac[row][col],
                        fd,
                        ev.c[row].abs(),
                    );
                }
            }
        }
    }
}

#[test]
fn objective_gradient_matches_finite_differences() {
    let mut rng = Rng(7);
    for tr in transcriptions() {
        let p = tr.params.clone();
        for _ in 0..3 {
            let xs = random_point(&tr, &mut rng);
            let g = tr.objective_gradient(&xs);
            let (f0, _, _) = tr.objective(&xs);
            let h = 1e-6;
            for col in 0..xs.len() {
                let mut xp = xs.clone();
                let mut xm = xs.clone();
                xp[col] += h;
                xm[col] -= h;
                let fd = (tr.objective(&xp).0 - tr.objective(&xm).0) / (2.0 * h);
                assert_close(
                    &format!("df/dx[{col}] alpha={}", p.alpha),
                    g[col],
                    fd,
                    f0.abs(),
                );
            }
        }
    }
}

/// Gradient of the scaled Lagrangian f̃ + λ̃ᵀc̃.
fn lagrangian_gradient(tr: &Transcription, xs: &[f64], lam: &[f64]) -> Vec<f64> {
    let mut g = tr.objective_gradient(xs);
    let mut ev = ConstraintEval::default();
    tr.constraints(xs, true, &mut ev);
    for ((&r, &c), &v) in ev.jac.rows.iter().zip(&ev.jac.cols).zip(&ev.jac.vals) {
        g[c] += lam[r] * v;
    }
    g
}

#[test]
fn exact_lagrangian_hessian_matches_finite_differences() {
    let mut rng = Rng(12345);
    for tr in transcriptions() {
        let p = tr.params.clone();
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
            // The norm's curvature comes from the lifted model: on its row s = −vᵀd the
            // quadratic (d, s)ᵀP(d, s) is dᵀ(P_dd − 2·p_s vᵀ + p_ss·v vᵀ)d; add that.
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
                let mut xp = xs.to_vec();
                let mut xm = xs.to_vec();
                xp[col] += h;
                xm[col] -= h;
                let gp = lagrangian_gradient(&tr, &xp, &lam);
                let gm = lagrangian_gradient(&tr, &xm, &lam);
                for row in 0..n {
                    let fd = (gp[row] - gm[row]) / (2.0 * h);
                    assert_close(
                        &format!("H[{row}][{col}] alpha={}", p.alpha),
                        hd[row][col],
                        fd,
                        1.0,
                    );
                }
            }
        }
    }
}

#[test]
fn fallback_model_is_positive_semidefinite() {
    use adsm::convexify::Convexifier;
    let mut rng = Rng(99);
    for tr in transcriptions() {
        let p = tr.params.clone();
        let xs = random_point(&tr, &mut rng);
        let lam: Vec<f64> = (0..tr.n_rows()).map(|_| 10.0 * rng.next()).collect();
        let mut h = Entries::default();
        tr.lagrangian_hessian(&xs, &lam, true, &mut h);
        let mut ev = ConstraintEval::default();
        tr.constraints(&xs, true, &mut ev);
        let n = xs.len();
        let mut norm = NormModel::default();
        if p.alpha > 0.0 {
            tr.jf_norm_model(&xs, &mut norm);
        }
        let mut conv = Convexifier::new(n, tr.layout.tds, &h, &norm.curvature, &ev.jac);
        conv.use_clipped(&h, &ev.jac, &vec![0.0; tr.n_rows()], &vec![0.0; n], 1e-6);
        let e = &conv.entries;
        let mut m = nalgebra::DMatrix::<f64>::zeros(n + 1, n + 1);
        for ((&r, &c), &v) in e.rows.iter().zip(&e.cols).zip(&e.vals) {
            m[(r, c)] += v;
            if r != c {
                m[(c, r)] += v;
            }
        }
        let eig = nalgebra::SymmetricEigen::new(m.clone());
        let min = eig.eigenvalues.min();
        assert!(
            min >= -1e-9 * m.amax(),
            "alpha {}: min eigenvalue {min}",
            p.alpha
        );
    }
}

/// The one-pass pair gives exactly the entries of the two separate calls.
#[test]
fn hessian_pair_equals_separate_calls() {
    let mut rng = Rng(7);
    for tr in transcriptions() {
        let p = tr.params.clone();
        let xs = random_point(&tr, &mut rng);
        let lam: Vec<f64> = (0..tr.n_rows()).map(|_| rng.next() - 0.5).collect();
        let (mut e, mut c) = (Entries::default(), Entries::default());
        tr.lagrangian_hessian(&xs, &lam, false, &mut e);
        tr.lagrangian_hessian(&xs, &lam, true, &mut c);
        let (mut pe, mut pc) = (Entries::default(), Entries::default());
        tr.lagrangian_hessian_pair(&xs, &lam, &mut pe, &mut pc);
        for (a, b) in [(&e, &pe), (&c, &pc)] {
            assert_eq!(a.rows, b.rows);
            assert_eq!(a.cols, b.cols);
            assert_eq!(a.vals, b.vals, "alpha {}", p.alpha);
        }
    }
}
