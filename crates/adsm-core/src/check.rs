//! Independent feasibility re-check of a [`Solution`]: the dynamics, defects and path
//! constraints are re-derived here from the solution's arrays with their own plain-f64
//! formulas, without the transcription's code, so a bug there cannot hide itself.

use crate::solution::Solution;

/// Largest scaled violation found and where.
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// Max scaled violation over all constraints.
    pub max_scaled: f64,
    /// Description of the worst constraint.
    pub worst: String,
}

/// Re-check every constraint of SPEC §3 at the solution's nodes (scaled with the
/// documented scales: 0.1 m, 0.1 m/s, M·g/k, 5·(M·g/k)/T, M·g).
pub fn recheck(sol: &Solution) -> CheckReport {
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
    let force = |s: f64, sd: f64| -s * k + c * s * sd;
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
    // contact and lift-off at rest
    note(z0[4].abs() / s_sc, "s1(0) = 0".into());
    note(z0[5].abs() / sd_sc, "s1dot(0) = 0".into());
    let zt = full(n_ds);
    note(zt[6].abs() / s_sc, "s2(T_DS) = 0".into());
    note(zt[7].abs() / sd_sc, "s2dot(T_DS) = 0".into());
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

/// Energy bookkeeping on a fine re-sampling of the collocation interpolant (`sub`
/// points per interval, Simpson's rule): (net actuator work, damper dissipation), J.
/// Over a periodic step both must agree up to quadrature error; the optimizer never
/// sees the dissipation integral.
pub fn energy_balance(sol: &Solution, sub: usize) -> (f64, f64) {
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
        // CoM: cubic Hermite between nodes from positions and velocities.
        let hermite = |pa: f64, va: f64, pb: f64, vb: f64, s: f64| -> (f64, f64) {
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
            let (x, vx) = hermite(za[0], za[2], zb[0], zb[2], s);
            let (y, vy) = hermite(za[1], za[3], zb[1], zb[3], s);
            for &(s0, sd0, foot, uu) in &legs {
                // constant control: exact quadratic deflection, linear rate
                let sdef = s0 + sd0 * tau + 0.5 * uu * tau * tau;
                let sdot = sd0 + uu * tau;
                let dx = x - foot;
                let len = (dx * dx + y * y).sqrt();
                let ldot = (dx * vx + y * vy) / len;
                let f = -sdef * k + c * sdef * sdot;
                work += w * f * (ldot - sdot);
                diss += w * (-c * sdef * sdot * sdot);
            }
        }
    }
    (work, diss)
}

/// Forward-integrate the CoM equations (RK4, `sub` steps per collocation interval)
/// from the solution's initial CoM state, driven by the optimized spring trajectory
/// (exact for interval-constant controls: quadratic s, linear ṡ). Returns the largest
/// distance (m) between the integrated and the optimized CoM position at the nodes:
/// the transcription's integration error, which must shrink as the mesh is refined.
pub fn reintegrate(sol: &Solution, sub: usize) -> f64 {
    let p = &sol.params;
    let (m, g, k, c) = (p.mass, p.gravity, p.k, p.c);
    let n_ds = p.mesh.n_ds;
    let n = sol.states.len() - 1;
    let sub = sub.max(1);
    // spring state of each stance leg at time τ into interval j
    let springs = |j: usize, tau: f64| -> Vec<(f64, f64, f64)> {
        let z = sol.states[j];
        let u = sol.controls[j];
        let mut v = vec![(
            z[4] + z[5] * tau + 0.5 * u[0] * tau * tau,
            z[5] + u[0] * tau,
            0.0,
        )];
        if j < n_ds {
            let [s2, sd2] = sol.leg2_states[j];
            v.push((
                s2 + sd2 * tau + 0.5 * u[1] * tau * tau,
                sd2 + u[1] * tau,
                -p.step_length,
            ));
        }
        v
    };
    let rhs = |q: [f64; 4], legs: &[(f64, f64, f64)]| -> [f64; 4] {
        let (mut fx, mut fy) = (0.0, -m * g);
        for &(s, sd, foot) in legs {
            let dx = q[0] - foot;
            let l = (dx * dx + q[1] * q[1]).sqrt();
            let f = -s * k + c * s * sd;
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
            let k1 = rhs(q, &springs(j, t0));
            let k2 = rhs(add(q, k1, 0.5 * h), &springs(j, t0 + 0.5 * h));
            let k3 = rhs(add(q, k2, 0.5 * h), &springs(j, t0 + 0.5 * h));
            let k4 = rhs(add(q, k3, h), &springs(j, t0 + h));
            q = std::array::from_fn(|i| {
                q[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        let z = sol.states[j + 1];
        worst = worst.max(((q[0] - z[0]).powi(2) + (q[1] - z[1]).powi(2)).sqrt());
    }
    worst
}
