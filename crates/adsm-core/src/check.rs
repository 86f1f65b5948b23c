//! Independent feasibility re-check of a [`Solution`]: the dynamics, defects and path
//! constraints are re-derived here from the solution's arrays with their own plain-f64
//! formulas, without the transcription's code, so a bug there cannot hide itself.
//!
//! Each model of the family (docs/formulation.md §8) has its own formulas here, chosen
//! by `sol.params.model`:
//! - `adsm` (§1–§3): Hunt–Crossley legs F = −s·(k − c·ṡ), states (x, y, ẋ, ẏ, s, ṡ),
//!   interval-constant s̈ controls, the springs at rest at touchdown and toe-off;
//! - `kelvin-voigt` (§8.1): F = −(k·s + c·ṡ), the same states and controls, touchdown
//!   at rest (ṡ₁(0) free in the contact-rate-free variant, with F₁(0) ≥ 0) and toe-off
//!   where F₂(T_DS) = 0;
//! - `minimal-biped` (§8.2): the CoM (x, y, ẋ, ẏ) driven by the node forces
//!   `sol.leg_forces`, linear in time between nodes, F₁(0) = F₂(T_DS) = 0,
//!   F₁(T) = F₂(0);
//! - `slip` (§8.3): the CoM driven by F = k·(L₀ − L), no controls, touchdown and toe-off
//!   at L = L₀, periodicity of x, y and ẏ only.
//!
//! A solution stores per node `states = (x, y, ẋ, ẏ, v₀, v₁)` with v the model's leg
//! variables padded with 0 (kelvin-voigt: s, ṡ; minimal-biped: F, 0; slip: 0, 0).

use crate::model::ModelKind;
use crate::solution::Solution;

/// Largest scaled violation found and where.
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// Max scaled violation over all constraints.
    pub max_scaled: f64,
    /// Description of the worst constraint.
    pub worst: String,
}

/// The force law of a model whose legs are an actuator in series with a spring-damper
/// (states s, ṡ; control s̈).
#[derive(Clone, Copy, Debug, PartialEq)]
enum SpringLaw {
    /// The ADSM's Hunt–Crossley law, at rest at both contacts.
    HuntCrossley,
    /// The Kelvin–Voigt law, with its toe-off at zero force.
    KelvinVoigt { contact_rate_free: bool },
}

impl SpringLaw {
    fn of(model: &ModelKind) -> Option<SpringLaw> {
        match *model {
            ModelKind::Adsm => Some(SpringLaw::HuntCrossley),
            ModelKind::KelvinVoigt { contact_rate_free } => {
                Some(SpringLaw::KelvinVoigt { contact_rate_free })
            }
            _ => None,
        }
    }

    /// Force along the leg (N), positive when pushing.
    fn force(self, k: f64, c: f64, s: f64, sd: f64) -> f64 {
        match self {
            SpringLaw::HuntCrossley => -s * k + c * s * sd,
            SpringLaw::KelvinVoigt { .. } => -(k * s + c * sd),
        }
    }

    /// Power the damper dissipates (W, ≥ 0).
    fn dissipation(self, c: f64, s: f64, sd: f64) -> f64 {
        match self {
            SpringLaw::HuntCrossley => -c * s * sd * sd,
            SpringLaw::KelvinVoigt { .. } => c * sd * sd,
        }
    }
}

/// Re-check every constraint of the solution's model at its nodes (docs/formulation.md
/// §3, §8), scaled with the documented scales: 0.1 m, 0.1 m/s, M·g/k, 5·(M·g/k)/T, M·g.
pub fn recheck(sol: &Solution) -> CheckReport {
    match SpringLaw::of(&sol.params.model) {
        Some(law) => recheck_spring(sol, law),
        None => recheck_rigid(sol),
    }
}

/// The contact conditions of a spring-damper model at touchdown (`z0`, node 0) and
/// toe-off (`zt`, node N_DS), each noted with its scaled violation; `sc` = (σ_s, σ_ṡ,
/// M·g).
fn spring_contacts(
    law: SpringLaw,
    z0: &[f64; 8],
    zt: &[f64; 8],
    force: &dyn Fn(f64, f64) -> f64,
    sc: (f64, f64, f64),
    note: &mut dyn FnMut(f64, String),
) {
    let (s_sc, sd_sc, mg) = sc;
    match law {
        // contact and lift-off at rest
        SpringLaw::HuntCrossley => {
            note(z0[4].abs() / s_sc, "s1(0) = 0".into());
            note(z0[5].abs() / sd_sc, "s1dot(0) = 0".into());
            note(zt[6].abs() / s_sc, "s2(T_DS) = 0".into());
            note(zt[7].abs() / sd_sc, "s2dot(T_DS) = 0".into());
        }
        // touchdown at rest (the rate free in the variant, pushing), lift-off where
        // the trailing leg's force has vanished
        SpringLaw::KelvinVoigt { contact_rate_free } => {
            note(z0[4].abs() / s_sc, "s1(0) = 0".into());
            if contact_rate_free {
                note(-force(z0[4], z0[5]) / mg, "F1(0) >= 0".into());
            } else {
                note(z0[5].abs() / sd_sc, "s1dot(0) = 0".into());
            }
            note(force(zt[6], zt[7]).abs() / mg, "F2(T_DS) = 0".into());
        }
    }
}

/// [`recheck`] of a model with spring-damper legs (adsm, kelvin-voigt).
fn recheck_spring(sol: &Solution, law: SpringLaw) -> CheckReport {
    let p = &sol.params;
    let (m, g, k, c) = (p.mass, p.gravity, p.k, p.c);
    let t_step = p.step_length / p.speed;
    let s_sc = m * g / k;
    let sd_sc = 5.0 * s_sc / t_step;
    let sc = [0.1, 0.1, 0.1, 0.1, s_sc, sd_sc, s_sc, sd_sc];
    let mut worst = (0.0f64, String::from("none"));
    let mut note = |v: f64, what: String| {
        let v = if v.is_nan() { f64::INFINITY } else { v };
        if v > worst.0 {
            worst = (v, what);
        }
    };
    let force = |s: f64, sd: f64| law.force(k, c, s, sd);
    let n_ds = p.mesh.n_ds;
    let n = sol.states.len() - 1;
    // state of both legs at node j (leg 2 only in DS)
    let full = |j: usize| -> [f64; 8] {
        let z = sol.states[j];
        let (s2, sd2) = if j <= n_ds {
            (sol.leg2_states[j][0], sol.leg2_states[j][1])
        } else {
            (0.0, 0.0)
        };
        [z[0], z[1], z[2], z[3], z[4], z[5], s2, sd2]
    };
    let deriv = |z: &[f64; 8], u: [f64; 2], ds: bool| -> [f64; 8] {
        let (x, y) = (z[0], z[1]);
        let l1 = (x * x + y * y).sqrt();
        let f1 = force(z[4], z[5]);
        let mut fx = f1 * x / l1;
        let mut fy = f1 * y / l1;
        if ds {
            let dx = x + p.step_length;
            let l2 = (dx * dx + y * y).sqrt();
            let f2 = force(z[6], z[7]);
            fx += f2 * dx / l2;
            fy += f2 * y / l2;
        }
        [
            z[2],
            z[3],
            fx / m,
            fy / m - g,
            z[5],
            u[0],
            z[7],
            if ds { u[1] } else { 0.0 },
        ]
    };
    for j in 0..n {
        let ds = j < n_ds;
        let h = sol.t[j + 1] - sol.t[j];
        let (za, zb) = (full(j), full(j + 1));
        let u = sol.controls[j];
        let (fa, fb) = (deriv(&za, u, ds), deriv(&zb, u, ds));
        let comps = if ds { 8 } else { 6 };
        for q in 0..comps {
            let d = zb[q] - za[q] - 0.5 * h * (fa[q] + fb[q]);
            note(d.abs() / sc[q], format!("defect {q} on interval {j}"));
        }
    }
    // periodicity and symmetry
    let (z0, zn) = (full(0), full(n));
    let per = [
        zn[0] - z0[0] - p.step_length,
        zn[1] - z0[1],
        zn[2] - z0[2],
        zn[3] - z0[3],
        zn[4] - z0[6],
        zn[5] - z0[7],
    ];
    for (q, v) in per.iter().enumerate() {
        note(v.abs() / sc[q], format!("periodicity {q}"));
    }
    let zt = full(n_ds);
    spring_contacts(law, &z0, &zt, &force, (s_sc, sd_sc, m * g), &mut note);
    // path constraints
    for j in 0..=n {
        let z = full(j);
        let l1 = (z[0] * z[0] + z[1] * z[1]).sqrt();
        note((l1 - p.l_max) / 0.1, format!("leg 1 length at node {j}"));
        note(z[4] / s_sc, format!("s1 <= 0 at node {j}"));
        note(-force(z[4], z[5]) / (m * g), format!("F1 >= 0 at node {j}"));
        if j <= n_ds {
            let dx = z[0] + p.step_length;
            let l2 = (dx * dx + z[1] * z[1]).sqrt();
            note((l2 - p.l_max) / 0.1, format!("leg 2 length at node {j}"));
            note(z[6] / s_sc, format!("s2 <= 0 at node {j}"));
            note(-force(z[6], z[7]) / (m * g), format!("F2 >= 0 at node {j}"));
        }
    }
    let tds = sol.t_ds;
    note((0.005 - tds) / (0.1 * t_step), "T_DS >= 0.005 s".into());
    note(
        (tds - 0.9 * t_step) / (0.1 * t_step),
        "T_DS <= 0.9 T".into(),
    );
    note(((sol.t[n] - t_step) / t_step).abs(), "step time".into());
    CheckReport {
        max_scaled: worst.0,
        worst: worst.1,
    }
}

/// The leg forces (N) at node `j` of a model whose node state is the CoM only
/// (minimal-biped: the node values; slip: k·(L₀ − L) of the leg lengths there), leg 2's
/// 0 after lift-off.
fn rigid_forces(sol: &Solution, j: usize) -> [f64; 2] {
    let p = &sol.params;
    match p.model {
        ModelKind::Slip { l0, .. } => {
            let z = sol.states[j];
            let l1 = (z[0] * z[0] + z[1] * z[1]).sqrt();
            let dx = z[0] + p.step_length;
            let l2 = (dx * dx + z[1] * z[1]).sqrt();
            let f2 = if j <= p.mesh.n_ds {
                p.k * (l0 - l2)
            } else {
                0.0
            };
            [p.k * (l0 - l1), f2]
        }
        _ => sol.leg_forces[j],
    }
}

/// [`recheck`] of a model whose node state is the CoM only (minimal-biped, slip).
fn recheck_rigid(sol: &Solution) -> CheckReport {
    let p = &sol.params;
    let (m, g) = (p.mass, p.gravity);
    let bw = m * g;
    let t_step = p.step_length / p.speed;
    let slip = match p.model {
        ModelKind::Slip { l0, .. } => Some(l0),
        _ => None,
    };
    let mut worst = (0.0f64, String::from("none"));
    let mut note = |v: f64, what: String| {
        let v = if v.is_nan() { f64::INFINITY } else { v };
        if v > worst.0 {
            worst = (v, what);
        }
    };
    let n_ds = p.mesh.n_ds;
    let n = sol.states.len() - 1;
    let com = |j: usize| -> [f64; 4] {
        let z = sol.states[j];
        [z[0], z[1], z[2], z[3]]
    };
    let len = |z: &[f64; 4], foot: f64| ((z[0] - foot).powi(2) + z[1] * z[1]).sqrt();
    let deriv = |z: &[f64; 4], f: [f64; 2], ds: bool| -> [f64; 4] {
        let l1 = len(z, 0.0);
        let mut fx = f[0] * z[0] / l1;
        let mut fy = f[0] * z[1] / l1;
        if ds {
            let l2 = len(z, -p.step_length);
            fx += f[1] * (z[0] + p.step_length) / l2;
            fy += f[1] * z[1] / l2;
        }
        [z[2], z[3], fx / m, fy / m - g]
    };
    for j in 0..n {
        let ds = j < n_ds;
        let h = sol.t[j + 1] - sol.t[j];
        let (za, zb) = (com(j), com(j + 1));
        let fa = deriv(&za, rigid_forces(sol, j), ds);
        let fb = deriv(&zb, rigid_forces(sol, j + 1), ds);
        for q in 0..4 {
            let d = zb[q] - za[q] - 0.5 * h * (fa[q] + fb[q]);
            note(d.abs() / 0.1, format!("defect {q} on interval {j}"));
        }
    }
    // periodicity (slip: not of ẋ, which its energy fixes) and the legs' exchange
    let (z0, zn) = (com(0), com(n));
    let per = [
        zn[0] - z0[0] - p.step_length,
        zn[1] - z0[1],
        zn[2] - z0[2],
        zn[3] - z0[3],
    ];
    for (q, v) in per.iter().enumerate() {
        if !(slip.is_some() && q == 2) {
            note(v.abs() / 0.1, format!("periodicity {q}"));
        }
    }
    let (f0, fn_, ft) = (
        rigid_forces(sol, 0),
        rigid_forces(sol, n),
        rigid_forces(sol, n_ds),
    );
    match slip {
        Some(l0) => {
            note((len(&z0, 0.0) - l0).abs() / 0.1, "L1(0) = L0".into());
            note(
                (len(&com(n_ds), -p.step_length) - l0).abs() / 0.1,
                "L2(T_DS) = L0".into(),
            );
        }
        None => {
            note(
                (fn_[0] - f0[1]).abs() / bw,
                "periodicity F1(T) = F2(0)".into(),
            );
            note(f0[0].abs() / bw, "F1(0) = 0".into());
            note(ft[1].abs() / bw, "F2(T_DS) = 0".into());
        }
    }
    // path constraints
    for j in 0..=n {
        let z = com(j);
        let f = rigid_forces(sol, j);
        note(
            (len(&z, 0.0) - p.l_max) / 0.1,
            format!("leg 1 length at node {j}"),
        );
        note(-f[0] / bw, format!("F1 >= 0 at node {j}"));
        if j <= n_ds {
            note(
                (len(&z, -p.step_length) - p.l_max) / 0.1,
                format!("leg 2 length at node {j}"),
            );
            note(-f[1] / bw, format!("F2 >= 0 at node {j}"));
        }
    }
    let tds = sol.t_ds;
    note((0.005 - tds) / (0.1 * t_step), "T_DS >= 0.005 s".into());
    note(
        (tds - 0.9 * t_step) / (0.1 * t_step),
        "T_DS <= 0.9 T".into(),
    );
    note(((sol.t[n] - t_step) / t_step).abs(), "step time".into());
    CheckReport {
        max_scaled: worst.0,
        worst: worst.1,
    }
}

/// Cubic Hermite interpolant between two nodes `h` apart, at the fraction `s` of the
/// interval: (position, velocity).
fn hermite(pa: f64, va: f64, pb: f64, vb: f64, h: f64, s: f64) -> (f64, f64) {
    let (h00, h10, h01, h11) = (
        2.0 * s.powi(3) - 3.0 * s * s + 1.0,
        s.powi(3) - 2.0 * s * s + s,
        -2.0 * s.powi(3) + 3.0 * s * s,
        s.powi(3) - s * s,
    );
    let pos = h00 * pa + h10 * h * va + h01 * pb + h11 * h * vb;
    let dh00 = (6.0 * s * s - 6.0 * s) / h;
    let dh10 = 3.0 * s * s - 4.0 * s + 1.0;
    let dh01 = (-6.0 * s * s + 6.0 * s) / h;
    let dh11 = 3.0 * s * s - 2.0 * s;
    (pos, dh00 * pa + dh10 * va + dh01 * pb + dh11 * vb)
}

/// Energy bookkeeping on a fine re-sampling of the collocation interpolant (`sub`
/// points per interval, Simpson's rule): (net actuator work, dissipation), J.
/// Over a periodic step both must agree up to quadrature error; the optimizer never
/// sees the dissipation integral.
///
/// - adsm: the dissipation is the Hunt–Crossley damper's, −c·s·ṡ².
/// - kelvin-voigt: the damper's c·ṡ², plus the energy ½·k·s₂(T_DS)² the trailing
///   spring still holds at toe-off (the foot leaves under zero force, not at rest; the
///   massless leg's damper dissipates it in the air).
/// - minimal-biped: no spring or damper: the net work ∫ Σ F·L̇ dt (forces linear between
///   nodes) is the change of the CoM's energy over the step, 0 for a periodic gait, and
///   the dissipation is 0.
/// - slip: the actuators are held and nothing dissipates: (0, 0). See
///   [`mechanical_energy`] for its conserved energy.
pub fn energy_balance(sol: &Solution, sub: usize) -> (f64, f64) {
    match SpringLaw::of(&sol.params.model) {
        Some(law) => energy_balance_spring(sol, sub, law),
        None if matches!(sol.params.model, ModelKind::MinimalBiped) => biped_work(sol, sub),
        None => (0.0, 0.0),
    }
}

fn energy_balance_spring(sol: &Solution, sub: usize, law: SpringLaw) -> (f64, f64) {
    let p = &sol.params;
    let (k, c) = (p.k, p.c);
    let n_ds = p.mesh.n_ds;
    let n = sol.states.len() - 1;
    let sub = sub.max(2) & !1; // even for Simpson
    let mut work = 0.0;
    let mut diss = 0.0;
    for j in 0..n {
        let ds = j < n_ds;
        let h = sol.t[j + 1] - sol.t[j];
        let (za, zb) = (sol.states[j], sol.states[j + 1]);
        let u = sol.controls[j];
        let legs: Vec<(f64, f64, f64, f64)> = if ds {
            vec![
                (za[4], za[5], 0.0, u[0]),
                (
                    sol.leg2_states[j][0],
                    sol.leg2_states[j][1],
                    -p.step_length,
                    u[1],
                ),
            ]
        } else {
            vec![(za[4], za[5], 0.0, u[0])]
        };
        for q in 0..=sub {
            let w = if q == 0 || q == sub {
                1.0
            } else if q % 2 == 1 {
                4.0
            } else {
                2.0
            } * h
                / (3.0 * sub as f64);
            let s = q as f64 / sub as f64;
            let tau = s * h;
            // CoM: cubic Hermite between nodes from positions and velocities.
            let (x, vx) = hermite(za[0], za[2], zb[0], zb[2], h, s);
            let (y, vy) = hermite(za[1], za[3], zb[1], zb[3], h, s);
            for &(s0, sd0, foot, uu) in &legs {
                // constant control: exact quadratic deflection, linear rate
                let sdef = s0 + sd0 * tau + 0.5 * uu * tau * tau;
                let sdot = sd0 + uu * tau;
                let dx = x - foot;
                let len = (dx * dx + y * y).sqrt();
                let ldot = (dx * vx + y * vy) / len;
                let f = law.force(k, c, sdef, sdot);
                work += w * f * (ldot - sdot);
                diss += w * law.dissipation(c, sdef, sdot);
            }
        }
    }
    if let SpringLaw::KelvinVoigt { .. } = law {
        let s2 = sol.leg2_states[n_ds][0];
        diss += 0.5 * k * s2 * s2;
    }
    (work, diss)
}

/// The minimal biped's net actuator work ∫ Σ F·L̇ dt (the CoM on its Hermite
/// interpolant, the forces linear between nodes; Simpson, `sub` points per interval),
/// and 0 dissipation.
fn biped_work(sol: &Solution, sub: usize) -> (f64, f64) {
    let p = &sol.params;
    let n_ds = p.mesh.n_ds;
    let n = sol.states.len() - 1;
    let sub = sub.max(2) & !1;
    let mut work = 0.0;
    for j in 0..n {
        let h = sol.t[j + 1] - sol.t[j];
        let (za, zb) = (sol.states[j], sol.states[j + 1]);
        let (fa, fb) = (sol.leg_forces[j], sol.leg_forces[j + 1]);
        let legs: &[(usize, f64)] = if j < n_ds {
            &[(0, 0.0), (1, -p.step_length)]
        } else {
            &[(0, 0.0)]
        };
        for q in 0..=sub {
            let w = if q == 0 || q == sub {
                1.0
            } else if q % 2 == 1 {
                4.0
            } else {
                2.0
            } * h
                / (3.0 * sub as f64);
            let s = q as f64 / sub as f64;
            let (x, vx) = hermite(za[0], za[2], zb[0], zb[2], h, s);
            let (y, vy) = hermite(za[1], za[3], zb[1], zb[3], h, s);
            for &(leg, foot) in legs {
                let f = fa[leg] + (fb[leg] - fa[leg]) * s;
                let dx = x - foot;
                let ldot = (dx * vx + y * vy) / (dx * dx + y * y).sqrt();
                work += w * f * ldot;
            }
        }
    }
    (work, 0.0)
}

/// The mechanical energy (J) at every node: the CoM's kinetic and potential energy
/// (M·g·y) plus the elastic energy of the legs on the ground (adsm and kelvin-voigt:
/// ½·k·s² of each spring; slip: ½·k·(L₀ − L)²; minimal-biped: none). The slip conserves
/// it over the step; on the mesh it is constant to the integration error.
pub fn mechanical_energy(sol: &Solution) -> Vec<f64> {
    let p = &sol.params;
    let (m, g, k) = (p.mass, p.gravity, p.k);
    let n_ds = p.mesh.n_ds;
    let spring = SpringLaw::of(&p.model).is_some();
    (0..sol.states.len())
        .map(|j| {
            let z = sol.states[j];
            let mut e = 0.5 * m * (z[2] * z[2] + z[3] * z[3]) + m * g * z[1];
            let ds = j <= n_ds;
            if spring {
                e += 0.5 * k * z[4] * z[4];
                if ds {
                    let s2 = sol.leg2_states[j][0];
                    e += 0.5 * k * s2 * s2;
                }
            } else if let ModelKind::Slip { l0, .. } = p.model {
                let l1 = (z[0] * z[0] + z[1] * z[1]).sqrt();
                e += 0.5 * k * (l0 - l1).powi(2);
                if ds {
                    let dx = z[0] + p.step_length;
                    let l2 = (dx * dx + z[1] * z[1]).sqrt();
                    e += 0.5 * k * (l0 - l2).powi(2);
                }
            }
            e
        })
        .collect()
}

/// Forward-integrate the CoM equations (RK4, `sub` steps per collocation interval)
/// from the solution's initial CoM state, driven by the optimized legs: adsm and
/// kelvin-voigt by the spring trajectory (exact for interval-constant controls:
/// quadratic s, linear ṡ), minimal-biped by its node forces linear in time between
/// nodes, slip by its springs k·(L₀ − L) at the integrated CoM (leg 2 on the ground
/// until the solution's T_DS). Returns the largest distance (m) between the integrated
/// and the optimized CoM position at the nodes: the transcription's integration error,
/// which must shrink as the mesh is refined.
pub fn reintegrate(sol: &Solution, sub: usize) -> f64 {
    let p = &sol.params;
    let (m, g, k, c) = (p.mass, p.gravity, p.k, p.c);
    let n_ds = p.mesh.n_ds;
    let n = sol.states.len() - 1;
    let sub = sub.max(1);
    let law = SpringLaw::of(&p.model);
    // force and foot of each stance leg at time τ into interval j, CoM at q
    let legs = |j: usize, tau: f64, q: &[f64; 4]| -> Vec<(f64, f64)> {
        let ds = j < n_ds;
        match (law, p.model) {
            (Some(law), _) => {
                let z = sol.states[j];
                let u = sol.controls[j];
                let mut v = vec![(
                    law.force(
                        k,
                        c,
                        z[4] + z[5] * tau + 0.5 * u[0] * tau * tau,
                        z[5] + u[0] * tau,
                    ),
                    0.0,
                )];
                if ds {
                    let [s2, sd2] = sol.leg2_states[j];
                    v.push((
                        law.force(
                            k,
                            c,
                            s2 + sd2 * tau + 0.5 * u[1] * tau * tau,
                            sd2 + u[1] * tau,
                        ),
                        -p.step_length,
                    ));
                }
                v
            }
            (None, ModelKind::Slip { l0, .. }) => {
                let spring = |foot: f64| {
                    let dx = q[0] - foot;
                    (k * (l0 - (dx * dx + q[1] * q[1]).sqrt()), foot)
                };
                let mut v = vec![spring(0.0)];
                if ds {
                    v.push(spring(-p.step_length));
                }
                v
            }
            (None, _) => {
                let a = tau / (sol.t[j + 1] - sol.t[j]);
                let (fa, fb) = (sol.leg_forces[j], sol.leg_forces[j + 1]);
                let mut v = vec![(fa[0] + (fb[0] - fa[0]) * a, 0.0)];
                if ds {
                    v.push((fa[1] + (fb[1] - fa[1]) * a, -p.step_length));
                }
                v
            }
        }
    };
    let rhs = |q: [f64; 4], j: usize, tau: f64| -> [f64; 4] {
        let (mut fx, mut fy) = (0.0, -m * g);
        for (f, foot) in legs(j, tau, &q) {
            let dx = q[0] - foot;
            let l = (dx * dx + q[1] * q[1]).sqrt();
            fx += f * dx / l;
            fy += f * q[1] / l;
        }
        [q[2], q[3], fx / m, fy / m]
    };
    let z0 = sol.states[0];
    let mut q = [z0[0], z0[1], z0[2], z0[3]];
    let mut worst = 0.0f64;
    for j in 0..n {
        let h = (sol.t[j + 1] - sol.t[j]) / sub as f64;
        for s in 0..sub {
            let t0 = s as f64 * h;
            let add = |a: [f64; 4], b: [f64; 4], w: f64| -> [f64; 4] {
                std::array::from_fn(|i| a[i] + w * b[i])
            };
            let k1 = rhs(q, j, t0);
            let k2 = rhs(add(q, k1, 0.5 * h), j, t0 + 0.5 * h);
            let k3 = rhs(add(q, k2, 0.5 * h), j, t0 + 0.5 * h);
            let k4 = rhs(add(q, k3, h), j, t0 + h);
            q = std::array::from_fn(|i| {
                q[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        let z = sol.states[j + 1];
        worst = worst.max(((q[0] - z[0]).powi(2) + (q[1] - z[1]).powi(2)).sqrt());
    }
    worst
}
