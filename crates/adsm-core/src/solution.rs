//! Results a biomechanist compares with experiments (SPEC §6), recomputed from the
//! optimized trajectory (never read off slack variables), and the `solve` entry point.

use crate::error::AdsmError;
use crate::guess::{default_guess, warm_start, NodeTrajectory};
use crate::model::hermite_mid;
use crate::params::Params;
use crate::sqp::{Settings, SolveInfo, Sqp, Status};
use crate::transcription::{Phase, Transcription, DS_CONTROL_FACTOR_MAX};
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
}

fn unit_factor() -> f64 {
    1.0
}

/// Solve the problem `p` from the default guess, or warm-started from `init`.
pub fn solve(
    p: &Params,
    settings: &Settings,
    init: Option<&Solution>,
) -> Result<Solution, AdsmError> {
    p.validate()?;
    settings.validate()?;
    let mut tr = Transcription::new(p);
    let x0 = match init {
        Some(s) => {
            s.trajectory.validate().map_err(AdsmError::InvalidGuess)?;
            warm_start(&tr, &s.trajectory)
        }
        None => default_guess(&tr),
    };
    // (1 from the default guess)
    tr.set_ds_control_factor(tr.ds_control_factor_for(x0[tr.layout.tds]));
    let lam0 = init.and_then(|s| {
        let same = s.trajectory.n_ds == p.mesh.n_ds
            && s.trajectory.n_ss == p.mesh.n_ss
            && s.multipliers.len() == tr.n_rows()
            && s.bound_multipliers.len() == tr.layout.n_var
            && s.multipliers
                .iter()
                .chain(&s.bound_multipliers)
                .all(|v| v.is_finite());
        same.then(|| rescale_multipliers(&tr, s)).flatten()
    });
    // Runs of the SQP: a run stops early where T_DS has moved far from the one the
    // DS controls' scale was set for, and the next run resumes from its point and
    // multipliers in the new scaling (cold k = 1e5 at alpha = 0: T_DS falls from 0.1 to
    // 0.012 s, and the solve took 269 iterations in the start's scaling).
    let mut xs = tr.scale(&x0);
    let mut warm = lam0;
    let mut info = SolveInfo::default();
    let t0 = std::time::Instant::now();
    loop {
        let mut st = settings.clone();
        st.max_iter = settings.max_iter.saturating_sub(info.iterations);
        st.max_time = (settings.max_time - t0.elapsed().as_secs_f64()).max(0.0);
        let out = Sqp::new(&tr, &st)
            .stop_for_rescale(info.rescales < MAX_RESCALES)
            .run(xs, warm);
        info.extend(out.info);
        let x = tr.unscale(&out.xs);
        if !out.rescale {
            return Ok(build_solution(
                &tr, settings, &x, out.status, info, out.lam, out.zb,
            ));
        }
        let old_scale = tr.var_scale.clone();
        let f = tr.ds_control_factor_for(x[tr.layout.tds]);
        if settings.verbose {
            eprintln!(
                "rescale: T_DS {:.4} s, double-support controls' scale ×{:.3} → ×{:.3}",
                x[tr.layout.tds],
                tr.ds_control_factor(),
                f
            );
        }
        tr.set_ds_control_factor(f);
        info.rescales += 1;
        // rows keep their scales; a bound multiplier follows σ_x
        let zb = rescaled(&out.zb, 1.0, &old_scale, &tr.var_scale);
        xs = tr.scale(&x);
        warm = Some((out.lam, zb));
    }
}

/// Rescaling restarts of one solve at most (see [`solve`]).
pub const MAX_RESCALES: usize = 3;

/// The warm start's scaled multipliers in the scaling of `tr`. Multipliers are stored
/// scaled, and the scales follow the parameters (spring rows and variables with M·g/k,
/// the objective with alpha): a start from another point of a sweep would otherwise
/// hand the SQP multipliers off by the ratio of the two scalings (2× between k = 5e3
/// and 1e4, up to 4× between two points of the weight sweep). The double-support
/// controls' scale also follows the start ([`Solution::ds_control_factor`]).
fn rescale_multipliers(tr: &Transcription, s: &Solution) -> Option<(Vec<f64>, Vec<f64>)> {
    let f_old = s.ds_control_factor;
    if !(1.0..=DS_CONTROL_FACTOR_MAX).contains(&f_old) {
        return None;
    }
    if s.params == tr.params && f_old == tr.ds_control_factor() {
        return Some((s.multipliers.clone(), s.bound_multipliers.clone()));
    }
    // (a file's parameters are checked before they set scales)
    s.params.validate().ok()?;
    let mut old = Transcription::new(&s.params);
    old.set_ds_control_factor(f_old);
    if old.n_rows() != tr.n_rows() || old.layout.n_var != tr.layout.n_var {
        return None;
    }
    let f = old.scales.obj / tr.scales.obj;
    let lam = rescaled(&s.multipliers, f, &old.row_scale, &tr.row_scale);
    let zb = rescaled(&s.bound_multipliers, f, &old.var_scale, &tr.var_scale);
    lam.iter()
        .chain(&zb)
        .all(|v| v.is_finite())
        .then_some((lam, zb))
}

/// Scaled multipliers `vals` moved from one scaling to another, keeping their
/// physical values (λ_r = obj·λ̃_r/σ_r, z_i = obj·z̃_i/σ_i): `obj_ratio` is
/// obj_old/obj_new, `old_scale` and `new_scale` the row or variable scales.
fn rescaled(vals: &[f64], obj_ratio: f64, old_scale: &[f64], new_scale: &[f64]) -> Vec<f64> {
    vals.iter()
        .zip(old_scale.iter().zip(new_scale))
        .map(|(v, (so, sn))| v * obj_ratio * sn / so)
        .collect()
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
    let m = &tr.model;
    let n = l.n();
    let t_step = tr.step_time;
    let t_ds = x[l.tds];
    let traj = NodeTrajectory::from_vars(tr, x);
    let t: Vec<f64> = (0..=n).map(|k| node_time(tr, t_ds, k)).collect();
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
    let controls = (0..n)
        .map(|j| [traj.u1[j], if j < l.n_ds { traj.u2[j] } else { 0.0 }])
        .collect();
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
    let t_stance = t_step + t_ds;
    let stance_pct: Vec<f64> = stance_time.iter().map(|v| 100.0 * v / t_stance).collect();
    let grid: Vec<f64> = (0..STANCE_POINTS).map(|i| i as f64).collect();
    let vgrf_101 = resample(&stance_pct, &vgrf, &grid);
    let hgrf_101 = resample(&stance_pct, &hgrf, &grid);
    let peak_vgrf = vgrf.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let n_peaks = count_peaks(&vgrf_101, PEAK_PROMINENCE);
    let j_w = work_from_trajectory(tr, x);
    let j_f = crate::transcription::Transcription::jf_from_residuals(
        &tr.jf_residuals(&tr.scale(x), None),
    );
    let j = (1.0 - p.alpha) * j_w + p.alpha * j_f;
    Solution {
        version: env!("CARGO_PKG_VERSION").to_string(),
        status,
        info,
        params: p.clone(),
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
    let cost = |pw: f64| {
        if pw > 0.0 {
            pw / p.b_pos
        } else {
            -pw / p.b_neg
        }
    };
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
        let leg_idx = if leg == 1 { (4, 5) } else { (6, 7) };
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
            for (s, sd) in [(4, 5), (6, 7)] {
                zm[s] = hermite_mid(za[s], zb[s], za[sd], zb[sd], h);
                zm[sd] = 0.5 * (za[sd] + zb[sd]);
            }
            total +=
                h / 6.0 * (cost(power_at(&za)) + 4.0 * cost(power_at(&zm)) + cost(power_at(&zb)));
        }
    }
    total
}

/// Linear interpolation of (xs, ys) (xs increasing) at `at`, clamped at the ends.
pub fn resample(xs: &[f64], ys: &[f64], at: &[f64]) -> Vec<f64> {
    at.iter()
        .map(|&q| {
            if q <= xs[0] {
                return ys[0];
            }
            if q >= xs[xs.len() - 1] {
                return ys[ys.len() - 1];
            }
            let i = xs.partition_point(|&v| v <= q).max(1) - 1;
            let a = (q - xs[i]) / (xs[i + 1] - xs[i]);
            ys[i] * (1.0 - a) + ys[i + 1] * a
        })
        .collect()
}

/// Number of local maxima with topographic prominence ≥ `min_prom`.
pub fn count_peaks(y: &[f64], min_prom: f64) -> usize {
    let n = y.len();
    let mut count = 0;
    let mut i = 1;
    while i + 1 < n {
        // plateau-aware local maximum
        if y[i] > y[i - 1] {
            let mut j = i;
            while j + 1 < n && y[j + 1] == y[i] {
                j += 1;
            }
            if j + 1 < n && y[j + 1] < y[i] || j + 1 == n {
                let peak = y[i];
                let mut left_min = peak;
                let mut k = i;
                while k > 0 {
                    k -= 1;
                    if y[k] > peak {
                        break;
                    }
                    left_min = left_min.min(y[k]);
                }
                let mut right_min = peak;
                let mut k = j;
                while k + 1 < n {
                    k += 1;
                    if y[k] > peak {
                        break;
                    }
                    right_min = right_min.min(y[k]);
                }
                if peak - left_min.max(right_min) >= min_prom {
                    count += 1;
                }
            }
            i = j + 1;
        } else {
            i += 1;
        }
    }
    count
}

impl Solution {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_by_prominence() {
        let two = [0.0, 1.0, 0.5, 1.1, 0.0];
        assert_eq!(count_peaks(&two, 0.02), 2);
        let shallow = [0.0, 1.0, 0.99, 1.05, 0.0];
        assert_eq!(count_peaks(&shallow, 0.02), 1);
        assert_eq!(count_peaks(&[0.0, 1.0, 0.0], 0.02), 1);
    }

    /// A warm start from another parameter set hands the SQP the same physical
    /// multipliers (λ_r = obj·λ̃_r/σ_r, z_i = obj·z̃_i/σ_i) in the new problem's scaling,
    /// the double-support controls' scale factors of both included.
    #[test]
    fn warm_multipliers_keep_their_physical_values_across_scalings() {
        let p1 = Params::builder()
            .k(2e4)
            .c(100.0)
            .alpha(0.0)
            .mesh(10, 20)
            .build()
            .unwrap();
        let mut s1 = solve(&p1, &Settings::default(), None).unwrap();
        assert!(s1.status.is_success());
        assert!(s1.multipliers.iter().any(|v| v.abs() > 1e-6));
        // nonzero bound multipliers on every variable (the controls have no bounds,
        // so a solution's are zero there), and a rescaled start
        s1.bound_multipliers = (0..s1.bound_multipliers.len())
            .map(|i| 1.0 + i as f64)
            .collect();
        s1.ds_control_factor = 3.0;
        let p2 = Params::builder()
            .k(8e4)
            .c(100.0)
            .alpha(0.3)
            .mesh(10, 20)
            .build()
            .unwrap();
        let (mut t1, mut t2) = (Transcription::new(&p1), Transcription::new(&p2));
        t1.set_ds_control_factor(3.0);
        t2.set_ds_control_factor(10.0);
        // the two scalings differ: the check below is not the identity
        assert!((t1.scales.obj / t2.scales.obj - 1.0).abs() > 0.1);
        assert!((t1.scales.s / t2.scales.s - 4.0).abs() < 1e-12);
        let (lam, zb) = rescale_multipliers(&t2, &s1).expect("same layout");
        for r in 0..t1.n_rows() {
            let phys1 = t1.scales.obj * s1.multipliers[r] / t1.row_scale[r];
            let phys2 = t2.scales.obj * lam[r] / t2.row_scale[r];
            assert!(
                (phys1 - phys2).abs() <= 1e-12 * phys1.abs().max(1e-300),
                "row {r}"
            );
        }
        for i in 0..t1.layout.n_var {
            let phys1 = t1.scales.obj * s1.bound_multipliers[i] / t1.var_scale[i];
            let phys2 = t2.scales.obj * zb[i] / t2.var_scale[i];
            assert!(
                (phys1 - phys2).abs() <= 1e-12 * phys1.abs().max(1e-300),
                "var {i}"
            );
        }
        // same parameters: unchanged; a different layout (alpha = 1 drops the slacks
        // and power rows): none
        let same = rescale_multipliers(&t1, &s1).unwrap();
        assert_eq!(same, (s1.multipliers.clone(), s1.bound_multipliers.clone()));
        let p3 = Params::builder()
            .k(2e4)
            .alpha(1.0)
            .mesh(10, 20)
            .build()
            .unwrap();
        assert!(rescale_multipliers(&Transcription::new(&p3), &s1).is_none());
        // a file's factor outside [1, DS_CONTROL_FACTOR_MAX]: no multipliers
        for bad in [0.0, -1.0, f64::NAN, 1e3] {
            let mut s = s1.clone();
            s.ds_control_factor = bad;
            assert!(rescale_multipliers(&t1, &s).is_none(), "{bad}");
        }
    }

    #[test]
    fn resample_is_linear() {
        let v = resample(&[0.0, 10.0], &[0.0, 1.0], &[0.0, 2.5, 10.0, 11.0]);
        assert_eq!(v, vec![0.0, 0.25, 1.0, 1.0]);
    }
}
