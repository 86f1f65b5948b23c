//! The post-processing map from a physical variable vector to the 101-point vGRF over
//! stance, generic over the scalar: with `f64` it gives [`Solution::vgrf_101`]
//! (`crate::solution::build_solution` computes the same curve), with a first-order dual
//! number seeded along (dx*/dp, dθ/dp) it gives d vgrf_101/dp exactly, the motion of
//! the stance-time grid (node times and T_stance = T + T_DS move with p) included.
//! Linear interpolation is differentiated on the interval that holds each grid point
//! (one-sided where a node falls exactly on a grid point).
//!
//! [`Solution::vgrf_101`]: crate::Solution::vgrf_101

use crate::model::{LegAt, Scalar};
use crate::solution::STANCE_POINTS;
use crate::transcription::{theta_of, Transcription};
use crate::transcription::{Layout, Phase, Physics};
use num_dual::Dual64;

/// vGRF (BW) at 0, 1, …, 100 % stance and T_stance from the physical point `x`.
pub(crate) fn vgrf_101<D: Scalar>(
    ph: &Physics<D>,
    l: &Layout,
    x: &[D],
    weight: f64,
) -> (Vec<D>, D) {
    let n = l.n();
    let tds = x[l.tds];
    let m = &ph.model;
    let node_time = |k: usize| -> D {
        if k <= l.n_ds {
            ph.h_of(Phase::Ds, tds) * k as f64
        } else {
            tds + ph.h_of(Phase::Ss, tds) * (k - l.n_ds) as f64
        }
    };
    let mut time = Vec::with_capacity(n + 1 + l.n_ds);
    let mut vgrf = Vec::with_capacity(n + 1 + l.n_ds);
    for k in 0..=n {
        let z = |c: usize| x[l.z1(k, c)];
        let (_, fy) = m.leg_force_xy(z(0), z(1), z(4), z(5), m.foot_x(1));
        time.push(node_time(k));
        vgrf.push(fy / weight);
    }
    for k in 1..=l.n_ds {
        let (s, sd) = (x[l.z2(k, 0)], x[l.z2(k, 1)]);
        let (_, fy) = m.leg_force_xy(x[l.z1(k, 0)], x[l.z1(k, 1)], s, sd, m.foot_x(2));
        time.push(node_time(k) + ph.step_time);
        vgrf.push(fy / weight);
    }
    let t_stance = tds + ph.step_time;
    let pct: Vec<D> = time.iter().map(|&t| t * 100.0 / t_stance).collect();
    let out = (0..STANCE_POINTS)
        .map(|i| resample_at(&pct, &vgrf, i as f64))
        .collect();
    (out, t_stance)
}

/// [`vgrf_101`] of a model on the generic path: the leg forces from its equations, θ
/// = (k, c, T, L_step) of the dual type.
pub(crate) fn vgrf_101_generic(
    tr: &Transcription,
    x: &[Dual64],
    th: [Dual64; 4],
) -> (Vec<Dual64>, Dual64) {
    let l = &tr.layout;
    let n = l.n();
    let tds = x[l.tds];
    let eq = tr.walking.equations().dual64();
    let th = theta_of(th, tr.walking.rest_length());
    let free: Vec<Dual64> = (0..l.n_free).map(|k| x[l.free(k)]).collect();
    let th = tr.shape.with_free(&th, &free);
    let weight = tr.params.weight();
    let h = |ph: Phase| tr.shape.h_of(ph, tds, th.step_time);
    let node_time = |k: usize| -> Dual64 {
        if k <= l.n_ds {
            h(Phase::Ds) * k as f64
        } else {
            tds + h(Phase::Ss) * (k - l.n_ds) as f64
        }
    };
    let vgrf_at = |leg: usize, k: usize| -> Dual64 {
        let com = [0, 1, 2, 3].map(|c| x[l.z1(k, c)]);
        let vars: Vec<Dual64> = (0..l.leg_vars).map(|i| x[l.leg_var(leg, k, i)]).collect();
        let foot = if leg == 1 {
            Dual64::from(0.0)
        } else {
            -th.step_length
        };
        let at = LegAt {
            com,
            foot,
            vars: &vars,
        };
        eq.force(&th, &at) * com[1] / at.length() / weight
    };
    let mut time = Vec::with_capacity(n + 1 + l.n_ds);
    let mut vgrf = Vec::with_capacity(n + 1 + l.n_ds);
    for k in 0..=n {
        time.push(node_time(k));
        vgrf.push(vgrf_at(1, k));
    }
    for k in 1..=l.n_ds {
        time.push(node_time(k) + th.step_time);
        vgrf.push(vgrf_at(2, k));
    }
    let t_stance = tds + th.step_time;
    let pct: Vec<Dual64> = time.iter().map(|&t| t * 100.0 / t_stance).collect();
    let out = (0..STANCE_POINTS)
        .map(|i| resample_at(&pct, &vgrf, i as f64))
        .collect();
    (out, t_stance)
}

/// [`crate::signal::resample`] at one point, generic (the interval is found on the
/// real parts).
fn resample_at<D: Scalar>(xs: &[D], ys: &[D], q: f64) -> D {
    let last = xs.len() - 1;
    if q <= xs[0].re() {
        return ys[0];
    }
    if q >= xs[last].re() {
        return ys[last];
    }
    let i = xs.partition_point(|v| v.re() <= q).max(1) - 1;
    let a = (-xs[i] + q) / (xs[i + 1] - xs[i]);
    ys[i] * (-a + 1.0) + ys[i + 1] * a
}
