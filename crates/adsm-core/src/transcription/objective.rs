//! The objective J = (1 − alpha)·J_w + alpha·J_f: values, gradients, J_f's residuals
//! and the exact second-order model of its norm.

use super::elements::{gather, to_arr};
use super::problem::{Transcription, JF_EPS};
use crate::linalg::Entries;
use nalgebra::SVector;
use num_dual::jacobian;

/// The exact second-order model of J_f's norm, sparse. With `J = ∂r/∂x̃`,
/// `a = alpha/(J0·J_f)` and `u = r/J_f`, the norm's Hessian is `a·Jᵀ(I − u uᵀ)J`: banded
/// plus a rank-one term that would make the block dense over all force samples. The
/// subproblem instead carries one extra variable `s` (index `n_var`) with the row
/// `s − uᵀJ d = 0` and the PSD quadratic `½·a·‖J d − γ u s‖²`,
/// `γ = 1/(1 + √(1 − |u|²))`: on that row it equals `½·a·(‖J d‖² − (uᵀJ d)²)`, the exact
/// curvature, while P stays banded plus one column.
#[derive(Clone, Debug, Default)]
pub struct NormModel {
    /// P entries (upper triangle) over `(x̃, s)`: `a·JᵀJ`, the column `−a·γ·Jᵀu`, and
    /// `a·γ²·|u|²`.
    pub curvature: Entries,
    /// Columns of the lift row (sorted): the force-sample variables and T_DS.
    pub lift_cols: Vec<usize>,
    /// Its coefficients `−(Jᵀu)_c` on `x̃` (the coefficient of `s` is 1).
    pub lift_row: Vec<f64>,
}

impl Transcription {
    /// J_w (J) at physical point `x` from the power slacks by Simpson's rule, and its
    /// gradient with respect to the scaled variables (objective scaled by 1/J0, times 1 − alpha).
    pub fn work_objective(&self, xs: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let l = &self.layout;
        if !l.has_slacks {
            if let Some(g) = grad {
                g.iter_mut().for_each(|v| *v = 0.0);
            }
            return 0.0;
        }
        let x = self.unscale(xs);
        let (bp, bm) = (self.params.b_pos, self.params.b_neg);
        let tds = x[l.tds];
        let w = 1.0 - self.params.alpha;
        let mut total = 0.0;
        let mut gt = 0.0;
        let mut gp: Vec<(usize, f64)> = Vec::new();
        for leg in [1usize, 2] {
            let n_int = if leg == 1 { l.n() } else { l.n_ds };
            let pidx = |pt: usize, neg: bool| {
                if leg == 1 {
                    l.p1(pt, neg)
                } else {
                    l.p2(pt, neg)
                }
            };
            for j in 0..n_int {
                let ph = l.phase(j);
                let h = self.h_of(ph, tds);
                let mut acc = 0.0;
                for (pt, wt) in [(2 * j, 1.0), (2 * j + 1, 4.0), (2 * j + 2, 1.0)] {
                    let (ip, im) = (pidx(pt, false), pidx(pt, true));
                    acc += wt * (x[ip] / bp + x[im] / bm);
                    gp.push((ip, wt * h / 6.0 / bp));
                    gp.push((im, wt * h / 6.0 / bm));
                }
                total += h / 6.0 * acc;
                gt += self.dh_dtds(ph) / 6.0 * acc;
            }
        }
        if let Some(g) = grad {
            g.iter_mut().for_each(|v| *v = 0.0);
            for (i, d) in gp {
                g[i] += w * d * self.var_scale[i] / self.scales.obj;
            }
            g[l.tds] += w * gt * self.var_scale[l.tds] / self.scales.obj;
        }
        total
    }

    /// J_f residual vector r (N/s^1.5) with J_f = sqrt(|r|² + ε), and its scaled
    /// Jacobian (∂r/∂x̃, entries in a fixed order) when requested.
    pub fn jf_residuals(&self, xs: &[f64], jac: Option<&mut Entries>) -> Vec<f64> {
        let x = self.unscale(xs);
        let l = &self.layout;
        let k = l.n_force_samples();
        let want = jac.is_some();
        let mut entries = jac;
        if let Some(e) = entries.as_deref_mut() {
            e.start();
        }
        let mut r = Vec::with_capacity(k - 2);
        for el in &self.jf_elements {
            let (val, j) = if self.fast {
                let idx: [usize; 7] = el.vars[..].try_into().expect("J_f residual arity");
                let (g0, g1) = el.gaps;
                let (_, val, j) = element!(x, idx, want, |v| [self.jf_residual(v, g0, g1)]);
                (val[0], j.map(|m| m.as_slice().to_vec()))
            } else {
                self.generic_jf_residual(&x, el, want)
            };
            r.push(val);
            if let (Some(e), Some(j)) = (entries.as_deref_mut(), j) {
                for (a, &col) in el.vars.iter().enumerate() {
                    e.push(el.row, col, j[a] * self.var_scale[col]);
                }
            }
        }
        r
    }

    /// J_f from residuals.
    pub fn jf_from_residuals(r: &[f64]) -> f64 {
        (r.iter().map(|v| v * v).sum::<f64>() + JF_EPS).sqrt()
    }

    /// Scaled objective f̃ = ((1 − alpha)·J_w + alpha·J_f)/J0 and its parts (J_w, J_f).
    pub fn objective(&self, xs: &[f64]) -> (f64, f64, f64) {
        let jw = self.work_objective(xs, None);
        let jf = if self.params.alpha > 0.0 {
            Self::jf_from_residuals(&self.jf_residuals(xs, None))
        } else {
            0.0
        };
        let a = self.params.alpha;
        (((1.0 - a) * jw + a * jf) / self.scales.obj, jw, jf)
    }

    /// The exact curvature of the norm in J_f = sqrt(|r|² + ε), kept sparse by one
    /// lifted variable (see [`NormModel`]). Together with [`Self::lagrangian_hessian`]
    /// it models J_f by its exact quadratic in place of the second-order cone.
    pub fn jf_norm_model(&self, xs: &[f64], out: &mut NormModel) {
        let n = self.layout.n_var;
        let mut e = Entries::default();
        let r = self.jf_residuals(xs, Some(&mut e));
        let jf = Self::jf_from_residuals(&r);
        let a = if self.params.alpha == 0.0 {
            0.0
        } else {
            self.params.alpha / self.scales.obj / jf
        };
        // u = r/J_f; 1 − |u|² = ε/J_f², so γ = 1/(1 + √(1 − |u|²)) without cancellation.
        let q: f64 = r.iter().map(|v| v * v).sum::<f64>() / (jf * jf);
        let gamma = 1.0 / (1.0 + JF_EPS.sqrt() / jf);
        if out.lift_cols.is_empty() {
            let mut cols = e.cols.clone();
            cols.sort_unstable();
            cols.dedup();
            out.lift_cols = cols;
        }
        // v = Jᵀu over the lift columns
        let mut v = vec![0.0; out.lift_cols.len()];
        for ((&row, &col), &val) in e.rows.iter().zip(&e.cols).zip(&e.vals) {
            let k = out
                .lift_cols
                .binary_search(&col)
                .expect("lift columns cover the residual Jacobian");
            v[k] += r[row] / jf * val;
        }
        let c = &mut out.curvature;
        c.start();
        // a·JᵀJ, banded: the entries of each residual row are consecutive
        let width = self.jf_width();
        for (vals, cols) in e.vals.chunks(width).zip(e.cols.chunks(width)) {
            for i in 0..cols.len() {
                for j in i..cols.len() {
                    let (ra, rb) = (cols[i].min(cols[j]), cols[i].max(cols[j]));
                    c.push(ra, rb, a * vals[i] * vals[j]);
                }
            }
        }
        for (&col, &vk) in out.lift_cols.iter().zip(&v) {
            c.push(col, n, -a * gamma * vk);
        }
        c.push(n, n, a * gamma * gamma * q);
        out.lift_row.clear();
        out.lift_row.extend(v.iter().map(|vk| -vk));
    }

    /// Exact gradient of the scaled objective f̃ with respect to x̃.
    pub fn objective_gradient(&self, xs: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; xs.len()];
        self.work_objective(xs, Some(&mut g));
        let a = self.params.alpha;
        if a > 0.0 {
            let mut e = Entries::default();
            let r = self.jf_residuals(xs, Some(&mut e));
            let jf = Self::jf_from_residuals(&r);
            for ((&row, &col), &v) in e.rows.iter().zip(&e.cols).zip(&e.vals) {
                g[col] += a / self.scales.obj * r[row] / jf * v;
            }
        }
        g
    }
}
