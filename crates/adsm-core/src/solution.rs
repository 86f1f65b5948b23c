//! Results a biomechanist compares with experiments (docs/formulation.md §6), recomputed from the
//! optimized trajectory (never read off slack variables).

use crate::error::AdsmError;
use crate::guess::NodeTrajectory;
use crate::model::hermite_mid;
use crate::params::Params;
pub use crate::signal::{count_peaks, resample};
use crate::sqp::{Settings, SolveInfo, Status};
use crate::transcription::{Phase, Transcription};
use serde::{Deserialize, Serialize};

/// Minimal prominence (BW) of a vGRF peak that counts in `n_peaks`.
pub const PEAK_PROMINENCE: f64 = 0.02;

/// Number of points of the % stance curves (0, 1, …, 100 %).
pub const STANCE_POINTS: usize = 101;

/// One solved (or failed) problem with everything derived from it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Solution {
    /// Crate version that produced it.
    pub version: String,
    /// Why the solver stopped.
    pub status: Status,
    /// Solver diagnostics (iterations, violations, timings).
    pub info: SolveInfo,
    /// The parameters solved.
    pub params: Params,
    /// The solver settings used.
    pub settings: Settings,
    /// Objective J = (1 − alpha)·J_w + alpha·J_f.
    pub j: f64,
    /// Positive/negative actuator work cost J_w (J), Simpson on nodes and midpoints.
    pub j_w: f64,
    /// Force-rate cost J_f (N/s^1.5).
    pub j_f: f64,
    /// Double-support time T_DS (s).
    pub t_ds: f64,
    /// Step time T (s).
    pub t_step: f64,
    /// Stance time T + T_DS (s).
    pub t_stance: f64,
    /// Maximal per-leg vertical GRF over the stance (BW).
    pub peak_vgrf: f64,
    /// Peaks of the 101-point vGRF with prominence ≥ 0.02 BW.
    pub n_peaks: usize,
    /// Node times of the step, 0..=N (s).
    pub t: Vec<f64>,
    /// (x, y, ẋ, ẏ, s1, ṡ1) at every node.
    pub states: Vec<[f64; 6]>,
    /// (s2, ṡ2) at the double-support nodes 0..=N_DS.
    pub leg2_states: Vec<[f64; 2]>,
    /// Controls (s̈1, s̈2) per interval (s̈2 = 0 in single support) (m/s²).
    pub controls: Vec<[f64; 2]>,
    /// Leg forces (F1, F2) at every node (F2 = 0 in single support) (N).
    pub leg_forces: Vec<[f64; 2]>,
    /// Actuator lengths a_i = L_i − s_i at every node (m; leg 2 is in swing after
    /// lift-off, which the model does not track: 0 there).
    pub actuator_length: Vec<[f64; 2]>,
    /// Spring deflections s_i at every node (m; leg 2 at rest, 0, after lift-off).
    pub spring_deflection: Vec<[f64; 2]>,
    /// Actuator powers P_i at every node (W; leg 2 zero after lift-off).
    pub leg_power: Vec<[f64; 2]>,
    /// Time through one whole stance of one leg: leg 1 on [0, T], then leg 2 on (T, T + T_DS] (s).
    pub stance_time: Vec<f64>,
    /// The same in % of stance.
    pub stance_pct: Vec<f64>,
    /// Per-leg vertical GRF over the stance (BW).
    pub vgrf: Vec<f64>,
    /// Per-leg horizontal GRF over the stance (BW).
    pub hgrf: Vec<f64>,
    /// vGRF resampled at 0, 1, …, 100 % stance (BW).
    pub vgrf_101: Vec<f64>,
    /// hGRF resampled at 0, 1, …, 100 % stance (BW).
    pub hgrf_101: Vec<f64>,
    /// Node trajectory for warm starts (any mesh).
    pub trajectory: NodeTrajectory,
    /// Scaled constraint multipliers (warm start on the same mesh).
    pub multipliers: Vec<f64>,
    /// Scaled bound multipliers (warm start on the same mesh; absent in files written
    /// before they were stored, then the warm start estimates nothing and iterates).
    #[serde(default)]
    pub bound_multipliers: Vec<f64>,
    /// The double-support controls' scale factor of the solve that produced the
    /// multipliers ([`Transcription::ds_control_factor_for`] of its start; 1 in files
    /// written before it was stored).
    #[serde(default = "unit_factor")]
    pub ds_control_factor: f64,
    /// The distinct local optima found by a multi-start solve
    /// ([`crate::multistart::solve_starts`]), lowest J first; empty for a plain
    /// [`crate::solve()`] and in files written before it was stored.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub optima: Vec<Optimum>,
    /// Parametric sensitivities of the optimum ([`crate::sensitivity::sensitivities`]),
    /// where asked for; absent otherwise and in files written before they existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivities: Option<crate::sensitivity_report::Sensitivities>,
}

pub use crate::summary::Optimum;

fn unit_factor() -> f64 {
    1.0
}

/// What a solution holds per node and along the stance, model by model.
struct NodeOutputs {
    leg_forces: Vec<[f64; 2]>,
    actuator_length: Vec<[f64; 2]>,
    spring_deflection: Vec<[f64; 2]>,
    leg_power: Vec<[f64; 2]>,
    stance_time: Vec<f64>,
    vgrf: Vec<f64>,
    hgrf: Vec<f64>,
}

/// Assemble all outputs from a physical variable vector.
pub fn build_solution(
    tr: &Transcription,
    settings: &Settings,
    x: &[f64],
    status: Status,
    info: SolveInfo,
    multipliers: Vec<f64>,
    bound_multipliers: Vec<f64>,
) -> Solution {
    let p = &tr.params;
    let l = &tr.layout;
    let n = l.n();
    let t_step = tr.step_time;
    let t_ds = x[l.tds];
    let traj = NodeTrajectory::from_vars(tr, x);
    let t: Vec<f64> = (0..=n).map(|k| node_time(tr, t_ds, k)).collect();
    let out = if tr.fast {
        adsm_outputs(tr, &traj, &t)
    } else {
        generic_outputs(tr, x, &t)
    };
    let controls = (0..n)
        .map(|j| [traj.u1[j], if j < l.n_ds { traj.u2[j] } else { 0.0 }])
        .collect();
    let NodeOutputs {
        leg_forces,
        actuator_length: act,
        spring_deflection: defl,
        leg_power: power,
        stance_time,
        vgrf,
        hgrf,
    } = out;
    let t_stance = t_step + t_ds;
    let stance_pct: Vec<f64> = stance_time.iter().map(|v| 100.0 * v / t_stance).collect();
    let grid: Vec<f64> = (0..STANCE_POINTS).map(|i| i as f64).collect();
    let vgrf_101 = resample(&stance_pct, &vgrf, &grid);
    let hgrf_101 = resample(&stance_pct, &hgrf, &grid);
    let peak_vgrf = vgrf.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let n_peaks = count_peaks(&vgrf_101, PEAK_PROMINENCE);
    let j_w = if tr.fast {
        work_from_trajectory(tr, x)
    } else {
        generic_work(tr, x)
    };
    let j_f = crate::transcription::Transcription::jf_from_residuals(
        &tr.jf_residuals(&tr.scale(x), None),
    );
    let j = (1.0 - p.alpha) * j_w + p.alpha * j_f;
    Solution {
        version: env!("CARGO_PKG_VERSION").to_string(),
        status,
        info,
        params: tr.params_at(x),
        settings: settings.clone(),
        j,
        j_w,
        j_f,
        t_ds,
        t_step,
        t_stance,
        peak_vgrf,
        n_peaks,
        t,
        states: traj.z1.clone(),
        leg2_states: traj.z2.clone(),
        controls,
        leg_forces,
        actuator_length: act,
        spring_deflection: defl,
        leg_power: power,
        stance_time,
        stance_pct,
        vgrf,
        hgrf,
        vgrf_101,
        hgrf_101,
        trajectory: traj,
        multipliers,
        bound_multipliers,
        ds_control_factor: tr.ds_control_factor(),
        optima: Vec::new(),
        sensitivities: None,
    }
}

/// The paper's model's node outputs, by its own formulas.
fn adsm_outputs(tr: &Transcription, traj: &NodeTrajectory, t: &[f64]) -> NodeOutputs {
    let p = &tr.params;
    let l = &tr.layout;
    let m = &tr.model;
    let n = l.n();
    let t_step = tr.step_time;
    let bw = p.weight();
    let mut leg_forces = Vec::with_capacity(n + 1);
    let mut act = Vec::with_capacity(n + 1);
    let mut defl = Vec::with_capacity(n + 1);
    let mut power = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let z = traj.z1[k];
        let com = [z[0], z[1], z[2], z[3]];
        let f1 = m.leg_force(z[4], z[5]);
        let l1 = m.leg_length(z[0], z[1], m.foot_x(1));
        let p1 = m.leg_power(&com, z[4], z[5], m.foot_x(1));
        let (f2, a2, s2, p2) = if k <= l.n_ds {
            let [s, sd] = traj.z2[k];
            let l2 = m.leg_length(z[0], z[1], m.foot_x(2));
            (
                m.leg_force(s, sd),
                l2 - s,
                s,
                m.leg_power(&com, s, sd, m.foot_x(2)),
            )
        } else {
            (0.0, 0.0, 0.0, 0.0)
        };
        leg_forces.push([f1, f2]);
        act.push([l1 - z[4], a2]);
        defl.push([z[4], s2]);
        power.push([p1, p2]);
    }
    // One leg's whole stance: leg 1 over the step, then leg 2's DS (its next DS).
    let mut stance_time = Vec::new();
    let mut vgrf = Vec::new();
    let mut hgrf = Vec::new();
    for k in 0..=n {
        let z = traj.z1[k];
        let (fx, fy) = m.leg_force_xy(z[0], z[1], z[4], z[5], m.foot_x(1));
        stance_time.push(t[k]);
        vgrf.push(fy / bw);
        hgrf.push(fx / bw);
    }
    for k in 1..=l.n_ds {
        let z = traj.z1[k];
        let [s, sd] = traj.z2[k];
        let (fx, fy) = m.leg_force_xy(z[0], z[1], s, sd, m.foot_x(2));
        stance_time.push(t_step + t[k]);
        vgrf.push(fy / bw);
        hgrf.push(fx / bw);
    }
    NodeOutputs {
        leg_forces,
        actuator_length: act,
        spring_deflection: defl,
        leg_power: power,
        stance_time,
        vgrf,
        hgrf,
    }
}

/// A generic model's node outputs, from its equations.
fn generic_outputs(tr: &Transcription, x: &[f64], t: &[f64]) -> NodeOutputs {
    let p = &tr.params;
    let l = &tr.layout;
    let w = tr.walking.as_ref();
    let n = l.n();
    let bw = p.weight();
    let foot = |leg: usize| if leg == 1 { 0.0 } else { -p.step_length };
    let geometry = |leg: usize, k: usize| {
        let (cx, cy) = (x[l.z1(k, 0)], x[l.z1(k, 1)]);
        let dx = cx - foot(leg);
        let len = (dx * dx + cy * cy).sqrt();
        (dx / len, cy / len, len)
    };
    let leg_at = |leg: usize, k: usize| {
        let f = tr.leg_force_at(x, leg, k);
        let (ex, ey, len) = geometry(leg, k);
        let vars: Vec<f64> = (0..l.leg_vars).map(|i| x[l.leg_var(leg, k, i)]).collect();
        let s = w.deflection(&vars, len);
        (f, ex, ey, len, s, tr.leg_power_at(x, leg, 2 * k))
    };
    let mut out = NodeOutputs {
        leg_forces: Vec::new(),
        actuator_length: Vec::new(),
        spring_deflection: Vec::new(),
        leg_power: Vec::new(),
        stance_time: Vec::new(),
        vgrf: Vec::new(),
        hgrf: Vec::new(),
    };
    for k in 0..=n {
        let (f1, ex, ey, l1, s1, p1) = leg_at(1, k);
        let (f2, l2, s2, p2) = if k <= l.n_ds {
            let (f, _, _, len, s, pw) = leg_at(2, k);
            (f, len - s, s, pw)
        } else {
            (0.0, 0.0, 0.0, 0.0)
        };
        out.leg_forces.push([f1, f2]);
        out.actuator_length.push([l1 - s1, l2]);
        out.spring_deflection.push([s1, s2]);
        out.leg_power.push([p1, p2]);
        out.stance_time.push(t[k]);
        out.vgrf.push(f1 * ey / bw);
        out.hgrf.push(f1 * ex / bw);
    }
    for k in 1..=l.n_ds {
        let (f2, ex, ey, ..) = leg_at(2, k);
        out.stance_time.push(tr.step_time + t[k]);
        out.vgrf.push(f2 * ey / bw);
        out.hgrf.push(f2 * ex / bw);
    }
    out
}

/// J_w of a generic model from its trajectory: |P|/b by Simpson's rule over nodes and
/// collocation midpoints, the powers recomputed from the equations (not the slacks).
fn generic_work(tr: &Transcription, x: &[f64]) -> f64 {
    let p = &tr.params;
    let l = &tr.layout;
    if !tr.walking.has_power() {
        return 0.0;
    }
    let cost = |pw: f64| work_cost(p, pw);
    let t_ds = x[l.tds];
    let mut total = 0.0;
    for (leg, n_int) in [(1, l.n()), (2, l.n_ds)] {
        for j in 0..n_int {
            let h = tr.h_of(l.phase(j), t_ds);
            let pw = |pt: usize| cost(tr.leg_power_at(x, leg, pt));
            total += h / 6.0 * (pw(2 * j) + 4.0 * pw(2 * j + 1) + pw(2 * j + 2));
        }
    }
    total
}

/// |P|/b of a power P (W): b+ where the actuator does positive work, b− where negative.
fn work_cost(p: &Params, pw: f64) -> f64 {
    if pw > 0.0 {
        pw / p.b_pos
    } else {
        -pw / p.b_neg
    }
}

/// Time of node `k` for a given T_DS.
pub fn node_time(tr: &Transcription, t_ds: f64, k: usize) -> f64 {
    let l = &tr.layout;
    if k <= l.n_ds {
        k as f64 * tr.h_of(Phase::Ds, t_ds)
    } else {
        t_ds + (k - l.n_ds) as f64 * tr.h_of(Phase::Ss, t_ds)
    }
}

/// J_w from the states: |P|/b by Simpson's rule over nodes and collocation midpoints.
fn work_from_trajectory(tr: &Transcription, x: &[f64]) -> f64 {
    let p = &tr.params;
    let l = &tr.layout;
    let m = &tr.model;
    let cost = |pw: f64| work_cost(p, pw);
    let t_ds = x[l.tds];
    let mut total = 0.0;
    for leg in [1usize, 2] {
        let n_int = if leg == 1 { l.n() } else { l.n_ds };
        let foot = m.foot_x(leg);
        let node_state = |k: usize| -> [f64; 8] {
            let mut z = [0.0; 8];
            for c in 0..6 {
                z[c] = x[l.z1(k, c)];
            }
            if k <= l.n_ds {
                z[6] = x[l.z2(k, 0)];
                z[7] = x[l.z2(k, 1)];
            }
            z
        };
        let leg_idx = crate::model::leg_state(leg);
        let power_at =
            |z: &[f64; 8]| m.leg_power(&[z[0], z[1], z[2], z[3]], z[leg_idx.0], z[leg_idx.1], foot);
        for j in 0..n_int {
            let phase = l.phase(j);
            let h = tr.h_of(phase, t_ds);
            let (za, zb) = (node_state(j), node_state(j + 1));
            let rhs = |z: &[f64; 8]| -> [f64; 8] {
                match phase {
                    Phase::Ds => m.rhs_ds(z, 0.0, 0.0),
                    Phase::Ss => {
                        let f = m.rhs_ss(&[z[0], z[1], z[2], z[3], z[4], z[5]], 0.0);
                        [f[0], f[1], f[2], f[3], f[4], f[5], 0.0, 0.0]
                    }
                }
            };
            let (fa, fb) = (rhs(&za), rhs(&zb));
            let mut zm = [0.0; 8];
            for c in 0..4 {
                zm[c] = hermite_mid(za[c], zb[c], fa[c], fb[c], h);
            }
            for (s, sd) in [1, 2].map(crate::model::leg_state) {
                zm[s] = hermite_mid(za[s], zb[s], za[sd], zb[sd], h);
                zm[sd] = 0.5 * (za[sd] + zb[sd]);
            }
            total +=
                h / 6.0 * (cost(power_at(&za)) + 4.0 * cost(power_at(&zm)) + cost(power_at(&zb)));
        }
    }
    total
}

impl Solution {
    /// Its summary (J, J_w, J_f, T_DS, T_stance, peak vGRF, peaks): what a row of a
    /// sweep or a grid, or an optimum, keeps of it.
    pub fn summary(&self) -> crate::summary::Summary {
        crate::summary::Summary {
            j: self.j,
            j_w: self.j_w,
            j_f: self.j_f,
            t_ds: self.t_ds,
            t_stance: self.t_stance,
            peak_vgrf: self.peak_vgrf,
            n_peaks: self.n_peaks,
        }
    }

    /// Pretty JSON of the whole solution.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("solution serializes")
    }

    /// Parse a solution (e.g. a warm start) from JSON.
    pub fn from_json(text: &str) -> Result<Solution, AdsmError> {
        serde_json::from_str(text).map_err(|e| AdsmError::InvalidGuess(e.to_string()))
    }

    /// The stance curves as CSV: `stance_pct,time_s,vgrf_bw,hgrf_bw`.
    pub fn curves_csv(&self) -> String {
        let mut s = String::from("stance_pct,time_s,vgrf_bw,hgrf_bw\n");
        for i in 0..self.vgrf.len() {
            s.push_str(&format!(
                "{},{},{},{}\n",
                self.stance_pct[i], self.stance_time[i], self.vgrf[i], self.hgrf[i]
            ));
        }
        s
    }
}
