//! The post-processing map from a physical variable vector to the 101-point vGRF over
//! stance, generic over the scalar: with `f64` it gives [`Solution::vgrf_101`]
//! (`crate::solution::build_solution` computes the same curve), with a first-order dual
//! number seeded along (dx*/dp, dθ/dp) it gives d vgrf_101/dp exactly, the motion of
//! the stance-time grid (node times and T_stance = T + T_DS move with p) included.
//! Linear interpolation is differentiated on the interval that holds each grid point
//! (one-sided where a node falls exactly on a grid point).
//!
//! [`Solution::vgrf_101`]: crate::Solution::vgrf_101

use crate::model::Scalar;
use crate::solution::STANCE_POINTS;
use crate::transcription::{Layout, Phase, Physics};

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
