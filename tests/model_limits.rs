//! Limits that tie the models of the family together (docs/formulation.md §8,
//! docs/models.md), with the numbers measured and asserted:
//! - kelvin-voigt at c = 0 is the ADSM's force law; it reaches the ADSM's optimum
//!   exactly where its free toe-off rate is not used;
//! - the ADSM with very stiff legs and the minimal biped;
//! - the ADSM with c = 0 and its actuator idle is the SLIP.
//!
//! With `ADSM_FIGURES=<dir>` the tests write their figures' data there as CSV
//! (docs/figures/limits.py draws them).

use adsm::guess::{fill_slacks, warm_start, NodeTrajectory};
use adsm::model::{BoundaryRow, Equations, KelvinVoigt, LegVar, ModelScales, WalkingModel};
use adsm::transcription::{ConstraintEval, RowKind, Transcription};
use adsm::{solve, solve_model, ModelKind, Params, Settings, Solution, Status};
use std::fmt::Write as _;
use std::sync::Arc;

const KV: ModelKind = ModelKind::KelvinVoigt {
    contact_rate_free: false,
};
const KV_FREE: ModelKind = ModelKind::KelvinVoigt {
    contact_rate_free: true,
};

fn params(m: ModelKind, k: f64, c: f64, alpha: f64, mesh: (usize, usize)) -> Params {
    Params::builder()
        .speed(1.25)
        .k(k)
        .c(c)
        .alpha(alpha)
        .mesh(mesh.0, mesh.1)
        .model(m)
        .build()
        .unwrap()
}

fn tight() -> Settings {
    Settings::builder().tol(1e-10).build().unwrap()
}

fn converged(s: Solution) -> Solution {
    assert_eq!(
        s.status,
        Status::Converged,
        "{:?}: {:?}",
        s.params.model,
        s.info
    );
    s
}

fn solved(p: &Params, st: &Settings, init: Option<&Solution>) -> Solution {
    converged(solve(p, st, init).unwrap())
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn figure(name: &str, csv: &str) {
    if let Some(dir) = std::env::var_os("ADSM_FIGURES") {
        std::fs::write(std::path::Path::new(&dir).join(name), csv).unwrap();
    }
}

/// Leg 2's deflection rate at toe-off (m/s).
fn toe_off_rate(s: &Solution) -> f64 {
    s.leg2_states[s.params.mesh.n_ds][1]
}

// ---------------------------------------------------------------------------------
// kelvin-voigt at c = 0

/// kelvin-voigt with the ADSM's toe-off at rest as well, ṡ₂(T_DS) = 0: at c = 0 its
/// contact conditions are the ADSM's (F₂(T_DS) = −k·s₂ = 0 is s₂(T_DS) = 0).
#[derive(Debug)]
struct KvToeOffAtRest(KelvinVoigt);

impl WalkingModel for KvToeOffAtRest {
    fn name(&self) -> &'static str {
        self.0.name()
    }
    fn leg_vars(&self, sc: &ModelScales) -> Vec<LegVar> {
        let mut v = self.0.leg_vars(sc);
        v[1].at_toe_off = Some(0.0);
        v
    }
    fn leg_controls(&self, sc: &ModelScales) -> Vec<LegVar> {
        self.0.leg_controls(sc)
    }
    fn boundary_rows(&self, sc: &ModelScales) -> Vec<BoundaryRow> {
        self.0.boundary_rows(sc)
    }
    fn equations(&self) -> &dyn Equations {
        self.0.equations()
    }
}

/// At c = 0 the Kelvin–Voigt and the Hunt–Crossley laws are one law, F = −k·s, and
/// kelvin-voigt's contact conditions differ from the ADSM's in one place: its toe-off
/// F₂(T_DS) = −k·s₂ = 0 fixes s₂(T_DS) = 0 but leaves ṡ₂(T_DS) free, which the ADSM
/// fixes at 0 (docs/formulation.md §3). Measured (k = 2e4, 1.25 m/s, mesh (20, 40),
/// tol 1e-10):
/// - alpha = 0: the free rate is not used (ṡ₂(T_DS) = −9.8e-13 m/s) and J agrees with
///   the ADSM's to rounding, −7.6e-13 relative (vGRF to 1e-13 BW);
/// - alpha = 2.2e-4: kelvin-voigt uses it (ṡ₂(T_DS) = 0.528 m/s): its J is 12.2 %
///   lower (17.3708 vs 19.7799) and its vGRF 0.10 BW off; with ṡ₂(T_DS) = 0 imposed as
///   well (a one-file variant of the seam) it reaches the ADSM's optimum to 7e-16 in J
///   and 1e-14 BW in vGRF (1.2e-12 at alpha = 0).
#[test]
fn kelvin_voigt_at_c0_is_the_adsm_up_to_the_toe_off_rate() {
    let st = tight();
    let mut csv = String::from("stance_pct,adsm,kelvin_voigt,kelvin_voigt_toe_off_at_rest\n");
    for alpha in [0.0, 2.2e-4] {
        let adsm = solved(
            &params(ModelKind::Adsm, 2e4, 0.0, alpha, (20, 40)),
            &st,
            None,
        );
        let kvp = params(KV, 2e4, 0.0, alpha, (20, 40));
        let kv = solved(&kvp, &st, None);
        let twin = converged(
            solve_model(
                &kvp,
                Arc::new(KvToeOffAtRest(KelvinVoigt::default())),
                &st,
                None,
            )
            .unwrap(),
        );
        let rel = |s: &Solution| (s.j - adsm.j) / adsm.j;
        eprintln!(
            "alpha {alpha}: J adsm {:.12} kelvin-voigt {:.12} ({:+.2e}; toe-off rate {:.3e} m/s), \
             with the toe-off at rest {:.12} ({:+.2e}); vGRF {:.1e} and {:.1e} BW off",
            adsm.j,
            kv.j,
            rel(&kv),
            toe_off_rate(&kv),
            twin.j,
            rel(&twin),
            max_diff(&kv.vgrf_101, &adsm.vgrf_101),
            max_diff(&twin.vgrf_101, &adsm.vgrf_101),
        );
        // the twin is the ADSM at every alpha
        assert!(rel(&twin).abs() <= 1e-10, "J {} vs {}", twin.j, adsm.j);
        assert!(max_diff(&twin.vgrf_101, &adsm.vgrf_101) <= 1e-9);
        if alpha == 0.0 {
            assert!(
                toe_off_rate(&kv).abs() <= 1e-9,
                "toe-off rate {}",
                toe_off_rate(&kv)
            );
            assert!(rel(&kv).abs() <= 1e-10, "J {} vs {}", kv.j, adsm.j);
            assert!(max_diff(&kv.vgrf_101, &adsm.vgrf_101) <= 1e-9);
        } else {
            assert!(
                toe_off_rate(&kv) > 0.1,
                "toe-off rate {}",
                toe_off_rate(&kv)
            );
            assert!(rel(&kv) < -0.05, "J {} vs {}", kv.j, adsm.j);
            for i in 0..101 {
                writeln!(
                    csv,
                    "{i},{:.6},{:.6},{:.6}",
                    adsm.vgrf_101[i], kv.vgrf_101[i], twin.vgrf_101[i]
                )
                .unwrap();
            }
        }
    }
    figure("limits_kv_c0_vgrf.csv", &csv);
}

// ---------------------------------------------------------------------------------
// Stiff legs and the minimal biped

/// Slope of log(err) against log(k) between consecutive stiffnesses.
fn slopes(ks: &[f64], errs: &[f64]) -> Vec<f64> {
    (1..ks.len())
        .map(|i| (errs[i] / errs[i - 1]).ln() / (ks[i] / ks[i - 1]).ln())
        .collect()
}

/// The ADSM with c = 0 and stiffer and stiffer legs (k = 1e5 … 1e7, alpha = 2.2e-4,
/// 1.25 m/s, mesh (20, 40), each warm-started from the one before) against the
/// minimal biped at the same alpha. Measured:
/// - The ADSM converges, at ~1/k (the change of J from one k to the next, 7.63, 1.87,
///   0.457, 0.187, falls with slope −1.2, −1.3, −0.7 in log k), but not to the biped: its J ends 1.40 % above the
///   biped's (90.222 vs 88.974 at k = 1e7), its vGRF 0.026 BW off and T_DS 3.1 ms
///   longer; the gap does not close with the mesh (1.22 %, 1.40 %, 1.47 % at (10, 20),
///   (20, 40), (40, 80)), so it is not a discretization error.
/// - The cause is the ADSM's contact rule ṡ = 0 at touchdown and toe-off (§3): with a
///   stiff spring F = −k·s it is Ḟ = 0 there, a force that must start and end flat,
///   which the force-rate cost makes dear however stiff the leg. The same law without
///   it (kelvin-voigt with the contact rate free at c = 0: F = −k·s, ṡ free at both
///   contacts) converges to the biped: relative J error 1.25e-1, 1.03e-2, 6.5e-4 and
///   vGRF error 0.135, 6.7e-3, 8.0e-4 BW at k = 1e5, 1e6, 1e7 (slopes −1.1 and −1.2
///   in J, −1.3 and −0.9 in vGRF; −1.14 and −1.11 from 1e5 to 1e7). Its limit lands
///   and leaves with Ḟ = −k·ṡ ≈ 1.3e4 N/s at every k (ṡ₁(0) = −0.134, −0.0128,
///   −0.00131 m/s), the slope the ADSM's rule forbids.
/// (At alpha = 0 the biped's optimum is impulsive, peak vGRF 186 BW at T_DS = 5 ms, the
/// stiff limit of nothing the ADSM solves; the comparison is made at alpha > 0.)
#[test]
fn stiff_adsm_and_the_minimal_biped() {
    let st = Settings::default();
    let alpha = 2.2e-4;
    let mesh = (20, 40);
    let biped = solved(
        &params(ModelKind::MinimalBiped, 5e4, 0.0, alpha, mesh),
        &st,
        None,
    );
    let ks = [1e5, 3e5, 1e6, 3e6, 1e7];
    let chain = |m: ModelKind, mesh| -> Vec<Solution> {
        let mut out: Vec<Solution> = Vec::new();
        for &k in &ks {
            let s = solved(&params(m, k, 0.0, alpha, mesh), &st, out.last());
            out.push(s);
        }
        out
    };
    let (adsm, free) = (chain(ModelKind::Adsm, mesh), chain(KV_FREE, mesh));
    let rel_j = |s: &Solution| (s.j - biped.j) / biped.j;
    let dv = |s: &Solution| max_diff(&s.vgrf_101, &biped.vgrf_101);
    let mut csv = String::from(
        "k,adsm_j,adsm_j_rel,adsm_vgrf_err_bw,adsm_tds_err_s,free_j,free_j_rel,free_vgrf_err_bw,free_tds_err_s,biped_j\n",
    );
    for (i, &k) in ks.iter().enumerate() {
        let (a, f) = (&adsm[i], &free[i]);
        eprintln!(
            "k {k:.0e}: adsm J {:.6} ({:+.3e}), vGRF {:.3e} BW, T_DS {:+.2e} s | free contact rate \
             J {:.6} ({:+.3e}), vGRF {:.3e} BW, T_DS {:+.2e} s, rates {:.2e} {:.2e} m/s",
            a.j,
            rel_j(a),
            dv(a),
            a.t_ds - biped.t_ds,
            f.j,
            rel_j(f),
            dv(f),
            f.t_ds - biped.t_ds,
            f.states[0][5],
            toe_off_rate(f),
        );
        writeln!(
            csv,
            "{k:e},{:.9},{:.6e},{:.6e},{:.6e},{:.9},{:.6e},{:.6e},{:.6e},{:.9}",
            a.j,
            rel_j(a),
            dv(a),
            a.t_ds - biped.t_ds,
            f.j,
            rel_j(f),
            dv(f),
            f.t_ds - biped.t_ds,
            biped.j
        )
        .unwrap();
    }
    // the free-rate law converges to the biped at ~1/k
    let (ej, ev): (Vec<f64>, Vec<f64>) = free.iter().map(|s| (rel_j(s).abs(), dv(s))).unzip();
    let (sj, sv) = (slopes(&ks, &ej), slopes(&ks, &ev));
    eprintln!("free contact rate → biped: slopes J {sj:.2?}, vGRF {sv:.2?}");
    assert!(
        ej[4] <= 1.5e-3 && ev[4] <= 2e-3,
        "at k = 1e7: J {:e}, vGRF {:e}",
        ej[4],
        ev[4]
    );
    let overall = |e: &[f64]| (e[4] / e[0]).ln() / (ks[4] / ks[0]).ln();
    eprintln!(
        "overall slopes J {:.2}, vGRF {:.2}",
        overall(&ej),
        overall(&ev)
    );
    assert!(overall(&ej) < -0.9 && overall(&ev) < -0.9);
    // the ADSM converges, to a limit above the biped's
    let steps: Vec<f64> = adsm.windows(2).map(|w| (w[1].j - w[0].j).abs()).collect();
    let step_slopes = slopes(&ks[1..], &steps);
    eprintln!("adsm: changes of J {steps:?}, slopes {step_slopes:.2?}");
    for w in steps.windows(2) {
        assert!(w[1] < 0.5 * w[0], "changes {steps:?}");
    }
    let gap = rel_j(&adsm[4]);
    assert!((0.012..0.016).contains(&gap), "gap {gap:e}");
    assert!(dv(&adsm[4]) > 0.02, "vGRF {}", dv(&adsm[4]));
    // the gap is not the mesh's
    let mut gaps = Vec::new();
    for mesh in [(10, 20), (40, 80)] {
        let b = solved(
            &params(ModelKind::MinimalBiped, 5e4, 0.0, alpha, mesh),
            &st,
            None,
        );
        let init = adsm[4].clone();
        let a = solved(
            &params(ModelKind::Adsm, 1e7, 0.0, alpha, mesh),
            &st,
            Some(&init),
        );
        gaps.push((mesh, (a.j - b.j) / b.j));
    }
    eprintln!("adsm k = 1e7 above the biped by {gaps:?} (and {gap:.3e} at (20, 40))");
    for (_, g) in gaps {
        assert!((0.011..0.016).contains(&g), "gap {g:e}");
    }
    figure("limits_stiff.csv", &csv);
}

// ---------------------------------------------------------------------------------
// The ADSM with its actuator idle is the SLIP

/// The SLIP gait mapped to the ADSM's variables: the actuator held at the SLIP's rest
/// length, so the spring's deflection is s = L − L₀ and its rate ṡ = L̇; s̈ on each
/// interval the change of ṡ over it. Returns the physical variables (power slacks
/// filled) and the contact rates ṡ₁(0), ṡ₂(T_DS) the mapping gives (the variables
/// hold them, outside the ADSM's bounds that fix them at 0).
fn slip_as_adsm(slip: &Solution, tr: &Transcription, l0: f64) -> (Vec<f64>, [f64; 2]) {
    let l = &tr.layout;
    let ls = slip.params.step_length;
    let leg = |z: &[f64; 6], foot: f64| {
        let dx = z[0] - foot;
        let len = (dx * dx + z[1] * z[1]).sqrt();
        [len - l0, (dx * z[2] + z[1] * z[3]) / len]
    };
    let z1: Vec<[f64; 6]> = slip
        .states
        .iter()
        .map(|z| {
            let [s, sd] = leg(z, 0.0);
            [z[0], z[1], z[2], z[3], s, sd]
        })
        .collect();
    let z2: Vec<[f64; 2]> = (0..=l.n_ds).map(|j| leg(&slip.states[j], -ls)).collect();
    let dt = |j: usize| slip.t[j + 1] - slip.t[j];
    let traj = NodeTrajectory {
        n_ds: l.n_ds,
        n_ss: l.n_ss,
        t_ds: slip.t_ds,
        u1: (0..l.n())
            .map(|j| (z1[j + 1][5] - z1[j][5]) / dt(j))
            .collect(),
        u2: (0..l.n_ds)
            .map(|j| (z2[j + 1][1] - z2[j][1]) / dt(j))
            .collect(),
        z1,
        z2,
    };
    let rates = [traj.z1[0][5], traj.z2[l.n_ds][1]];
    let mut x = warm_start(tr, &traj);
    x[l.z1(0, 5)] = rates[0];
    x[l.z2(l.n_ds, 1)] = rates[1];
    fill_slacks(tr, &mut x);
    (x, rates)
}

/// A warm start for the ADSM from physical variables.
fn as_solution(template: &Solution, p: &Params, tr: &Transcription, x: &[f64]) -> Solution {
    let mut s = template.clone();
    s.params = p.clone();
    s.trajectory = NodeTrajectory::from_vars(tr, x);
    s.multipliers.clear();
    s.bound_multipliers.clear();
    s
}

/// The ADSM with c = 0 whose actuators stay at the SLIP's rest length is the SLIP: F =
/// −k·s = k·(L₀ − L), no actuator power. k = 2e4 (a SLIP-feasible stiffness), 1.25 m/s,
/// L₀ = Lmax = 1.21 m. Two checks, on meshes (10, 20) … (80, 160):
/// 1. The converged SLIP gait mapped to the ADSM's variables (s = L − L₀, ṡ = L̇) is a
///    point of the ADSM's problem with zero actuator power at every node (exactly 0 W),
///    satisfying the CoM's collocation, the ṡ defects, periodicity, the power rows and
///    the path constraints to rounding (≤ 1.1e-11 scaled). What it misses: the
///    trapezoidal rule's own error on the s defect (the SLIP's L is not the quadratic
///    the ADSM's interval-constant s̈ makes: 1.1e-4, 1.5e-5, 1.9e-6, 2.3e-7 scaled on
///    (10, 20) … (80, 160), order 3.0), the power at the Simpson midpoints (1.6, 0.41,
///    0.10, 0.026 W, order 2.0; its J_w 0.76, 0.19, 0.047, 0.012 J), and, not
///    shrinking, the ADSM's contact rule: the SLIP lands with ṡ₁(0) = L̇₁(0) = −0.64 m/s
///    where the ADSM requires ṡ₁(0) = 0 (and leaves with ṡ₂(T_DS) = +0.64 m/s).
/// 2. The ADSM's optimum at alpha = 0 (pure work cost) warm-started from that point:
///    its actuator work J_w falls to 0 at second order with the mesh (0.623, 0.148,
///    0.0363 J on (10, 20), (20, 40), (40, 80); orders 2.07, 2.03), its actuator stays
///    within 4.1, 1.9, 0.9 mm of L₀, and its gait approaches the SLIP's at first order
///    (vGRF 0.100, 0.049, 0.024 BW; T_DS 11.4, 5.5, 2.7 ms longer): the idle actuator's
///    gait is the SLIP's, up to a contact layer about one interval wide where the
///    actuator takes up the landing rate the spring may not have.
#[test]
fn adsm_with_an_idle_actuator_is_the_slip() {
    let st = Settings::default();
    let l0 = 1.21;
    let meshes = [(10, 20), (20, 40), (40, 80), (80, 160)];
    let mut map_rows = Vec::new();
    let mut opt_rows = Vec::new();
    let mut curves = String::new();
    for (i, &mesh) in meshes.iter().enumerate() {
        let slip = solved(
            &params(
                ModelKind::Slip {
                    l0,
                    free_k: false,
                    free_l0: false,
                },
                2e4,
                0.0,
                2.2e-4,
                mesh,
            ),
            &st,
            None,
        );
        let ap = params(ModelKind::Adsm, 2e4, 0.0, 0.0, mesh);
        let tr = Transcription::new(&ap);
        let l = &tr.layout;
        let (x, rates) = slip_as_adsm(&slip, &tr, l0);
        let mut ev = ConstraintEval::default();
        tr.constraints(&tr.scale(&x), false, &mut ev);
        // worst scaled violation of the s defects, and of everything else
        let (mut s_def, mut rest) = (0.0f64, (0.0f64, String::new()));
        for (r, &v) in ev.c.iter().enumerate() {
            let viol = if r < tr.n_eq { v.abs() } else { v.max(0.0) };
            match tr.rows[r] {
                RowKind::Defect { comp: 4 | 6, .. } => s_def = s_def.max(viol),
                kind => {
                    if viol > rest.0 {
                        rest = (viol, kind.describe());
                    }
                }
            }
        }
        let node_power = (0..=l.n())
            .map(|j| tr.leg_power_at(&x, 1, 2 * j).abs())
            .chain((0..=l.n_ds).map(|j| tr.leg_power_at(&x, 2, 2 * j).abs()))
            .fold(0.0, f64::max);
        // the actuator power at the Simpson midpoints (W)
        let p_mid = (0..l.n())
            .map(|j| tr.leg_power_at(&x, 1, 2 * j + 1).abs())
            .chain((0..l.n_ds).map(|j| tr.leg_power_at(&x, 2, 2 * j + 1).abs()))
            .fold(0.0, f64::max);
        let (_, j_w, _) = tr.objective(&tr.scale(&x));
        eprintln!(
            "{mesh:?}: SLIP as ADSM: s defects {s_def:.2e} (scaled), midpoint power {p_mid:.2e} W, \
             the rest {:.1e} ({}); node power {node_power:.1e} W; J_w {j_w:.3e} J; contact rates \
             {:.4} {:.4} m/s",
            rest.0, rest.1, rates[0], rates[1]
        );
        assert!(rest.0 <= 1e-9, "{} at {}", rest.0, rest.1);
        assert!(node_power <= 1e-9, "node power {node_power} W");
        assert!(rates[0] < -0.5 && rates[1] > 0.5, "contact rates {rates:?}");
        map_rows.push([s_def, p_mid, j_w, rates[0]]);
        // the ADSM's optimum from there, pure work cost
        if i < 3 {
            let a = solved(&ap, &st, Some(&as_solution(&slip, &ap, &tr, &x)));
            let dv = max_diff(&a.vgrf_101, &slip.vgrf_101);
            let act = a.actuator_length.iter().map(|v| v[0]);
            let (amin, amax) = act.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
            eprintln!(
                "   ADSM alpha = 0 from it: J_w {:.4e} J, vGRF {dv:.3e} BW, T_DS {:+.3e} s, actuator \
                 length {amin:.5} … {amax:.5} m",
                a.j_w,
                a.t_ds - slip.t_ds
            );
            opt_rows.push([a.j_w, dv, (a.t_ds - slip.t_ds).abs(), amin, amax]);
            if i == 2 {
                curves.push_str("stance_pct,slip,adsm_alpha0\n");
                for q in 0..101 {
                    writeln!(curves, "{q},{:.6},{:.6}", slip.vgrf_101[q], a.vgrf_101[q]).unwrap();
                }
            }
        }
    }
    let order = |a: f64, b: f64| (a / b).log2();
    let map_orders: Vec<[f64; 3]> = map_rows
        .windows(2)
        .map(|w| std::array::from_fn(|q| order(w[0][q], w[1][q])))
        .collect();
    let opt_orders: Vec<[f64; 3]> = opt_rows
        .windows(2)
        .map(|w| std::array::from_fn(|q| order(w[0][q], w[1][q])))
        .collect();
    eprintln!("orders: mapping (s defect, midpoint power, J_w) {map_orders:.2?}; ADSM optimum (J_w, vGRF, T_DS) {opt_orders:.2?}");
    for o in &map_orders {
        assert!(
            o[0] > 2.5 && o[1] > 1.7 && o[2] > 1.7,
            "mapping orders {o:?}"
        );
    }
    for o in &opt_orders {
        assert!(
            o[0] > 1.7 && o[1] > 0.8 && o[2] > 0.8,
            "optimum orders {o:?}"
        );
    }
    // the idle actuator: within 3 mm of L₀ over the whole stance at (40, 80)
    assert!(opt_rows[2][3] > l0 - 3e-3 && opt_rows[2][4] <= l0 + 1e-9);
    let mut csv = String::from("n_ds,n_ss,map_s_defect,map_midpoint_power,map_j_w,adsm_j_w,adsm_vgrf_err_bw,adsm_tds_err_s\n");
    for (i, m) in meshes.iter().enumerate() {
        let r = map_rows[i];
        let (a, b, c) = opt_rows
            .get(i)
            .map_or((f64::NAN, f64::NAN, f64::NAN), |o| (o[0], o[1], o[2]));
        writeln!(
            csv,
            "{},{},{:.6e},{:.6e},{:.6e},{a:.6e},{b:.6e},{c:.6e}",
            m.0, m.1, r[0], r[1], r[2]
        )
        .unwrap();
    }
    figure("limits_slip.csv", &csv);
    figure("limits_slip_vgrf.csv", &curves);
}
