//! Initial guesses: the documented default, and warm starts from an earlier solution
//! on any mesh (interpolated in phase-normalized time).

use crate::model::hermite_mid;
pub use crate::transcription::DEFAULT_TDS_FRACTION;
use crate::transcription::{Phase, Transcription};
use serde::{Deserialize, Serialize};

/// The node trajectory of a transcribed solution, enough to warm-start any mesh.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct NodeTrajectory {
    /// Double-support intervals of this trajectory.
    pub n_ds: usize,
    /// Single-support intervals.
    pub n_ss: usize,
    /// T_DS (s).
    pub t_ds: f64,
    /// (x, y, ẋ, ẏ, s1, ṡ1) at nodes 0..=N.
    pub z1: Vec<[f64; 6]>,
    /// (s2, ṡ2) at DS nodes 0..=N_DS.
    pub z2: Vec<[f64; 2]>,
    /// s̈1 per interval (N values).
    pub u1: Vec<f64>,
    /// s̈2 per DS interval.
    pub u2: Vec<f64>,
}

impl NodeTrajectory {
    /// Read the node trajectory out of a physical variable vector. A model with fewer
    /// than two variables per leg or no control leaves the rest 0 (a node's
    /// `z1 = (x, y, ẋ, ẏ, v₀, v₁)` with v its leg variables, `z2 = (v₀, v₁)` of leg 2,
    /// `u` the first control).
    pub fn from_vars(tr: &Transcription, x: &[f64]) -> NodeTrajectory {
        let l = &tr.layout;
        if !tr.fast {
            return Self::from_generic_vars(tr, x);
        }
        NodeTrajectory {
            n_ds: l.n_ds,
            n_ss: l.n_ss,
            t_ds: x[l.tds],
            z1: (0..=l.n())
                .map(|n| std::array::from_fn(|k| x[l.z1(n, k)]))
                .collect(),
            z2: (0..=l.n_ds)
                .map(|n| [x[l.z2(n, 0)], x[l.z2(n, 1)]])
                .collect(),
            u1: (0..l.n()).map(|j| x[l.u1(j)]).collect(),
            u2: (0..l.n_ds).map(|j| x[l.u2(j)]).collect(),
        }
    }

    fn from_generic_vars(tr: &Transcription, x: &[f64]) -> NodeTrajectory {
        let l = &tr.layout;
        let var = |leg: usize, n: usize, k: usize| {
            if k < l.leg_vars {
                x[l.leg_var(leg, n, k)]
            } else {
                0.0
            }
        };
        let u = |leg: usize, j: usize| {
            if l.leg_controls > 0 {
                x[l.control(leg, j, 0)]
            } else {
                0.0
            }
        };
        NodeTrajectory {
            n_ds: l.n_ds,
            n_ss: l.n_ss,
            t_ds: x[l.tds],
            z1: (0..=l.n())
                .map(|n| {
                    let c = |k| x[l.z1(n, k)];
                    [c(0), c(1), c(2), c(3), var(1, n, 0), var(1, n, 1)]
                })
                .collect(),
            z2: (0..=l.n_ds).map(|n| [var(2, n, 0), var(2, n, 1)]).collect(),
            u1: (0..l.n()).map(|j| u(1, j)).collect(),
            u2: (0..l.n_ds).map(|j| u(2, j)).collect(),
        }
    }

    /// Check sizes and finiteness (a warm start read from a file may be anything).
    pub fn validate(&self) -> Result<(), String> {
        let n = self.n_ds + self.n_ss;
        if self.n_ds < 2 || self.n_ss < 2 {
            return Err(format!(
                "mesh ({}, {}) has fewer than 2 intervals in a phase",
                self.n_ds, self.n_ss
            ));
        }
        if self.z1.len() != n + 1
            || self.z2.len() != self.n_ds + 1
            || self.u1.len() != n
            || self.u2.len() != self.n_ds
        {
            return Err(format!(
                "array lengths do not match mesh ({}, {}): z1 {}, z2 {}, u1 {}, u2 {}",
                self.n_ds,
                self.n_ss,
                self.z1.len(),
                self.z2.len(),
                self.u1.len(),
                self.u2.len()
            ));
        }
        let finite = self.t_ds.is_finite()
            && self.z1.iter().flatten().all(|v| v.is_finite())
            && self.z2.iter().flatten().all(|v| v.is_finite())
            && self.u1.iter().chain(&self.u2).all(|v| v.is_finite());
        if !finite {
            return Err("non-finite value in trajectory".into());
        }
        if self.t_ds <= 0.0 {
            return Err(format!("t_ds = {} must be > 0", self.t_ds));
        }
        Ok(())
    }
}

/// Default guess (physical variables): CoM at constant speed, symmetric about the
/// middle of double support, at a height that keeps both legs 1 % inside Lmax at
/// heel strike and toe-off; spring deflections ramp smoothly (half-cosine, at rest at
/// contact and lift-off) between 0 and the static −M·g/k over double support;
/// T_DS = 0.2·T; power slacks consistent with the guess.
pub fn default_guess(tr: &Transcription) -> Vec<f64> {
    shaped_guess(tr, DEFAULT_TDS_FRACTION, 0.0)
}

/// The default guess with T_DS = `tds_fraction`·T and the CoM height raised by
/// `bounce`·(1 − cos(2π·t/T))/2 (m; negative lowers it, most at mid-step; 0 is the
/// default guess's constant height). The starts of
/// [`StartFamily`](crate::starts::StartFamily) vary these two.
pub fn shaped_guess(tr: &Transcription, tds_fraction: f64, bounce: f64) -> Vec<f64> {
    let p = &tr.params;
    let t = tr.step_time;
    let tds = tds_fraction * t;
    let v = p.speed;
    let s_static = -p.weight() / p.k;
    let x_at = |time: f64| -0.5 * p.step_length + v * (time - 0.5 * tds);
    let x0 = x_at(0.0);
    let y0 = (0.99f64 * p.l_max).powi(2) - x0 * x0;
    let y0 = if y0 > 0.0 { y0.sqrt() } else { 0.5 * p.l_max };
    let w = std::f64::consts::PI / tds;
    // s1 = s_static·(1 − cos(w t))/2 in DS, s_static in SS; s2 = s_static − s1 in DS.
    let s1 = |time: f64| {
        if time < tds {
            0.5 * s_static * (1.0 - (w * time).cos())
        } else {
            s_static
        }
    };
    let sd1 = |time: f64| {
        if time < tds {
            0.5 * s_static * w * (w * time).sin()
        } else {
            0.0
        }
    };
    let u1 = |time: f64| {
        if time < tds {
            0.5 * s_static * w * w * (w * time).cos()
        } else {
            0.0
        }
    };
    let traj = sample(
        tr,
        tds,
        |time| {
            let (y, yd) = if bounce == 0.0 {
                (y0, 0.0)
            } else {
                let wb = 2.0 * std::f64::consts::PI / t;
                (
                    y0 + 0.5 * bounce * (1.0 - (wb * time).cos()),
                    0.5 * bounce * wb * (wb * time).sin(),
                )
            };
            [x_at(time), y, v, yd, s1(time), sd1(time)]
        },
        |time| [s_static - s1(time), -sd1(time)],
        u1,
        |time| -u1(time),
    );
    let traj = if tr.fast {
        traj
    } else {
        to_model_guess(tr, traj)
    };
    let mut x = vars_from_samples(tr, &traj);
    if !tr.fast {
        // fixed values exact (e.g. the minimal biped's forces at contact)
        for ((xi, &lo), &hi) in x.iter_mut().zip(&tr.lo).zip(&tr.hi) {
            *xi = xi.clamp(lo, hi);
        }
    }
    fill_slacks(tr, &mut x);
    x
}

/// Warm start from an earlier node trajectory on any mesh: states are interpolated
/// linearly in phase-normalized time (DS by t/T_DS, SS by (t − T_DS)/(T − T_DS)),
/// controls are taken piecewise constant, power slacks are recomputed for the new
/// parameters. Same mesh: the trajectory is copied exactly.
pub fn warm_start(tr: &Transcription, old: &NodeTrajectory) -> Vec<f64> {
    let tds = old.t_ds.clamp(tr.lo[tr.layout.tds], tr.hi[tr.layout.tds]);
    let l = &tr.layout;
    let traj = if old.n_ds == l.n_ds && old.n_ss == l.n_ss {
        NodeTrajectory {
            t_ds: tds,
            ..old.clone()
        }
    } else {
        let n_old = old.n_ds + old.n_ss;
        // map a phase fraction to a fractional old node index
        let node_pos = |phase: Phase, frac: f64| match phase {
            Phase::Ds => frac * old.n_ds as f64,
            Phase::Ss => old.n_ds as f64 + frac * old.n_ss as f64,
        };
        let lerp_z1 = |pos: f64| -> [f64; 6] {
            let i = (pos.floor() as usize).min(n_old - 1);
            let a = pos - i as f64;
            std::array::from_fn(|k| old.z1[i][k] * (1.0 - a) + old.z1[i + 1][k] * a)
        };
        let lerp_z2 = |pos: f64| -> [f64; 2] {
            let i = (pos.floor() as usize).min(old.n_ds - 1);
            let a = pos - i as f64;
            std::array::from_fn(|k| old.z2[i][k] * (1.0 - a) + old.z2[i + 1][k] * a)
        };
        let n = l.n();
        let z1 = (0..=n)
            .map(|node| {
                if node <= l.n_ds {
                    lerp_z1(node_pos(Phase::Ds, node as f64 / l.n_ds as f64))
                } else {
                    lerp_z1(node_pos(Phase::Ss, (node - l.n_ds) as f64 / l.n_ss as f64))
                }
            })
            .collect();
        let z2 = (0..=l.n_ds)
            .map(|node| lerp_z2(node as f64 * old.n_ds as f64 / l.n_ds as f64))
            .collect();
        let u1 = (0..n)
            .map(|j| {
                let pos = if j < l.n_ds {
                    node_pos(Phase::Ds, (j as f64 + 0.5) / l.n_ds as f64)
                } else {
                    node_pos(
                        Phase::Ss,
                        (j - l.n_ds) as f64 / l.n_ss as f64 + 0.5 / l.n_ss as f64,
                    )
                };
                old.u1[(pos.floor() as usize).min(n_old - 1)]
            })
            .collect();
        let u2 = (0..l.n_ds)
            .map(|j| {
                let pos = (j as f64 + 0.5) * old.n_ds as f64 / l.n_ds as f64;
                old.u2[(pos.floor() as usize).min(old.n_ds - 1)]
            })
            .collect();
        NodeTrajectory {
            n_ds: l.n_ds,
            n_ss: l.n_ss,
            t_ds: tds,
            z1,
            z2,
            u1,
            u2,
        }
    };
    let mut x = vars_from_samples(tr, &traj);
    // Keep the fixed values exact and every variable inside its bounds.
    for ((xi, &lo), &hi) in x.iter_mut().zip(&tr.lo).zip(&tr.hi) {
        *xi = xi.clamp(lo, hi);
    }
    fill_slacks(tr, &mut x);
    x
}

/// Sample continuous functions of time on the nodes of `tr`'s mesh for a given T_DS.
fn sample(
    tr: &Transcription,
    tds: f64,
    z1: impl Fn(f64) -> [f64; 6],
    z2: impl Fn(f64) -> [f64; 2],
    u1: impl Fn(f64) -> f64,
    u2: impl Fn(f64) -> f64,
) -> NodeTrajectory {
    let l = &tr.layout;
    let h_ds = tds / l.n_ds as f64;
    let h_ss = (tr.step_time - tds) / l.n_ss as f64;
    let t_node = |n: usize| {
        if n <= l.n_ds {
            n as f64 * h_ds
        } else {
            tds + (n - l.n_ds) as f64 * h_ss
        }
    };
    let t_mid = |j: usize| 0.5 * (t_node(j) + t_node(j + 1));
    NodeTrajectory {
        n_ds: l.n_ds,
        n_ss: l.n_ss,
        t_ds: tds,
        z1: (0..=l.n()).map(|n| z1(t_node(n))).collect(),
        z2: (0..=l.n_ds).map(|n| z2(t_node(n))).collect(),
        u1: (0..l.n()).map(|j| u1(t_mid(j))).collect(),
        u2: (0..l.n_ds).map(|j| u2(t_mid(j))).collect(),
    }
}

fn vars_from_samples(tr: &Transcription, traj: &NodeTrajectory) -> Vec<f64> {
    let l = &tr.layout;
    if !tr.fast {
        return generic_vars_from_samples(tr, traj);
    }
    let mut x = vec![0.0; l.n_var];
    for (n, z) in traj.z1.iter().enumerate() {
        for k in 0..6 {
            x[l.z1(n, k)] = z[k];
        }
    }
    for (n, z) in traj.z2.iter().enumerate() {
        x[l.z2(n, 0)] = z[0];
        x[l.z2(n, 1)] = z[1];
    }
    for (j, &u) in traj.u1.iter().enumerate() {
        x[l.u1(j)] = u;
    }
    for (j, &u) in traj.u2.iter().enumerate() {
        x[l.u2(j)] = u;
    }
    x[l.tds] = traj.t_ds;
    x
}

/// The variables of a generic model from a trajectory of its own (see
/// [`NodeTrajectory::from_vars`]).
fn generic_vars_from_samples(tr: &Transcription, traj: &NodeTrajectory) -> Vec<f64> {
    let l = &tr.layout;
    let mut x = vec![0.0; l.n_var];
    for (n, z) in traj.z1.iter().enumerate() {
        for k in 0..4 {
            x[l.z1(n, k)] = z[k];
        }
        for k in 0..l.leg_vars.min(2) {
            x[l.leg_var(1, n, k)] = z[4 + k];
        }
    }
    for (n, z) in traj.z2.iter().enumerate() {
        for k in 0..l.leg_vars.min(2) {
            x[l.leg_var(2, n, k)] = z[k];
        }
    }
    if l.leg_controls > 0 {
        for (j, &u) in traj.u1.iter().enumerate() {
            x[l.control(1, j, 0)] = u;
        }
        for (j, &u) in traj.u2.iter().enumerate() {
            x[l.control(2, j, 0)] = u;
        }
    }
    x[l.tds] = traj.t_ds;
    // the free parameters start at the problem's values
    for (k, which) in tr.walking.free_params().iter().enumerate() {
        x[l.free(k)] = match which {
            crate::model::Free::K => tr.params.k,
            crate::model::Free::L0 => tr.walking.rest_length(),
        };
    }
    x
}

/// The ADSM guess's spring states and controls turned into a generic model's own
/// variables ([`WalkingModel::guess_leg_vars`](crate::model::WalkingModel::guess_leg_vars)):
/// the load of a leg is M·g·s/s_static.
fn to_model_guess(tr: &Transcription, traj: NodeTrajectory) -> NodeTrajectory {
    let w = tr.walking.as_ref();
    let p = &tr.params;
    let s_static = -p.weight() / p.k;
    let pack = |s: f64, sd: f64| -> [f64; 2] {
        let v = w.guess_leg_vars([s, sd], p.weight() * s / s_static);
        [
            v.first().copied().unwrap_or(0.0),
            v.get(1).copied().unwrap_or(0.0),
        ]
    };
    let control = |u: f64| w.guess_controls(u).first().copied().unwrap_or(0.0);
    NodeTrajectory {
        z1: traj
            .z1
            .iter()
            .map(|z| {
                let [a, b] = pack(z[4], z[5]);
                [z[0], z[1], z[2], z[3], a, b]
            })
            .collect(),
        z2: traj.z2.iter().map(|z| pack(z[0], z[1])).collect(),
        u1: traj.u1.iter().map(|&u| control(u)).collect(),
        u2: traj.u2.iter().map(|&u| control(u)).collect(),
        ..traj
    }
}

/// Set the power slacks to P⁺ = max(P, 0), P⁻ = max(−P, 0) of the current trajectory
/// (nodes and collocation midpoints), so the power definitions hold exactly.
pub fn fill_slacks(tr: &Transcription, x: &mut [f64]) {
    let l = &tr.layout;
    if !l.has_slacks {
        return;
    }
    let m = &tr.model;
    let tds = x[l.tds];
    for leg in [1usize, 2] {
        let n_int = if leg == 1 { l.n() } else { l.n_ds };
        let foot = m.foot_x(leg);
        for pt in 0..=2 * n_int {
            let p = if !tr.fast {
                tr.leg_power_at(x, leg, pt)
            } else if pt % 2 == 0 {
                let node = pt / 2;
                let com = [
                    x[l.z1(node, 0)],
                    x[l.z1(node, 1)],
                    x[l.z1(node, 2)],
                    x[l.z1(node, 3)],
                ];
                let (s, sd) = if leg == 1 {
                    (x[l.z1(node, 4)], x[l.z1(node, 5)])
                } else {
                    (x[l.z2(node, 0)], x[l.z2(node, 1)])
                };
                m.leg_power(&com, s, sd, foot)
            } else {
                midpoint_power(tr, x, leg, pt / 2, tds)
            };
            let (ip, im) = if leg == 1 {
                (l.p1(pt, false), l.p1(pt, true))
            } else {
                (l.p2(pt, false), l.p2(pt, true))
            };
            x[ip] = p.max(0.0);
            x[im] = (-p).max(0.0);
        }
    }
}

/// Leg power at the collocation midpoint of interval `j` (plain f64).
fn midpoint_power(tr: &Transcription, x: &[f64], leg: usize, j: usize, tds: f64) -> f64 {
    let l = &tr.layout;
    let m = &tr.model;
    let phase = l.phase(j);
    let h = tr.h_of(phase, tds);
    let (fa, fb, za, zb): ([f64; 8], [f64; 8], [f64; 8], [f64; 8]) = match phase {
        Phase::Ds => {
            let za: [f64; 8] = std::array::from_fn(|k| x[l.ds_state(j)[k]]);
            let zb: [f64; 8] = std::array::from_fn(|k| x[l.ds_state(j + 1)[k]]);
            (m.rhs_ds(&za, 0.0, 0.0), m.rhs_ds(&zb, 0.0, 0.0), za, zb)
        }
        Phase::Ss => {
            let za: [f64; 6] = std::array::from_fn(|k| x[l.ss_state(j)[k]]);
            let zb: [f64; 6] = std::array::from_fn(|k| x[l.ss_state(j + 1)[k]]);
            let ext = |a: [f64; 6]| [a[0], a[1], a[2], a[3], a[4], a[5], 0.0, 0.0];
            (
                ext(m.rhs_ss(&za, 0.0)),
                ext(m.rhs_ss(&zb, 0.0)),
                ext(za),
                ext(zb),
            )
        }
    };
    let com: [f64; 4] = std::array::from_fn(|k| hermite_mid(za[k], zb[k], fa[k], fb[k], h));
    let (is, isd) = crate::model::leg_state(leg);
    let s = hermite_mid(za[is], zb[is], za[isd], zb[isd], h);
    let sd = 0.5 * (za[isd] + zb[isd]);
    m.leg_power(&com, s, sd, m.foot_x(leg))
}
