//! The exact Lagrangian Hessian, and its element-wise PSD clipping for the fallback
//! model.

use super::element_list::{Element, Placed};
use super::elements::gather;
use super::problem::Transcription;
use crate::linalg::Entries;
use nalgebra::{DMatrix, SMatrix, SymmetricEigen};

impl Transcription {
    /// Block-convexified Hessian of the scaled Lagrangian
    /// `f̃ + Σ λ̃_r c̃_r` with respect to x̃: each element's exact Hessian (in scaled
    /// variables) has its negative eigenvalues clipped to zero, so the sum is PSD.
    /// Entries are upper-triangular (row ≤ col), in a fixed order.
    ///
    /// The J_f part contributes `alpha/J0 · Σ (r_i/J_f)·∇²r_i`; the curvature of the norm
    /// itself comes from [`Self::jf_norm_model`] (exact model) or from the second-order
    /// cone of the subproblem (clipped fallback). Entries in the T_DS row
    /// stay exact in both modes: the convexified matrix is PSD except possibly through
    /// T_DS, which [`crate::convexify`] repairs by its Schur complement.
    pub fn lagrangian_hessian(&self, xs: &[f64], lam: &[f64], convexify: bool, out: &mut Entries) {
        let mut outs = if convexify {
            HessianOuts {
                exact: None,
                clipped: Some(out),
            }
        } else {
            HessianOuts {
                exact: Some(out),
                clipped: None,
            }
        };
        self.lagrangian_hessians(xs, lam, &mut outs);
    }

    /// Both Hessians of [`Transcription::lagrangian_hessian`] (exact and convexified)
    /// from one pass over the elements: the element Hessians, the costly part, are
    /// evaluated once. Each output gets the same entries as its own call would.
    pub fn lagrangian_hessian_pair(
        &self,
        xs: &[f64],
        lam: &[f64],
        exact: &mut Entries,
        clipped: &mut Entries,
    ) {
        let mut outs = HessianOuts {
            exact: Some(exact),
            clipped: Some(clipped),
        };
        self.lagrangian_hessians(xs, lam, &mut outs);
    }

    fn lagrangian_hessians(&self, xs: &[f64], lam: &[f64], outs: &mut HessianOuts) {
        let out = outs;
        let x = self.unscale(xs);
        out.start();
        for p in &self.elements {
            // physical multipliers of the element's rows: λ̃_r / σ_r
            let lp = |k: usize| lam[p.row + k] / self.row_scale[p.row + k];
            if self.fast {
                self.element_hessian(&x, p, lp, out);
            } else {
                let w: Vec<f64> = (0..p.n_rows()).map(lp).collect();
                for (idx, h) in self.generic_hessian(&x, p, &w) {
                    self.push_psd_dyn(out, &idx, h);
                }
            }
        }
        if self.layout.has_slacks {
            self.work_tds_coupling(out);
        }
        if self.params.alpha > 0.0 {
            self.jf_hessian(xs, &x, out);
        }
    }

    /// One element's multiplier-weighted Hessian `Σ_k λ_k ∇²c_k`, pushed in place: the
    /// defects by their node terms (`node_hessian.rs`), the midpoint powers by the chain
    /// rule (`mid_hessian.rs`), the node powers, leg lengths and forces by their
    /// hand-derived jets (`model/second_order.rs`); the periodicity is linear.
    fn element_hessian(
        &self,
        x: &[f64],
        p: &Placed,
        lp: impl Fn(usize) -> f64,
        out: &mut HessianOuts,
    ) {
        let l = &self.layout;
        let v = &p.vars;
        let model = &self.model;
        match p.element {
            Element::DefectDs { .. } => {
                let lam8: [f64; 8] = std::array::from_fn(&lp);
                // both nodes' states, each with (s̈1, s̈2, T_DS)
                for state in [&v[..8], &v[8..16]] {
                    let mut idx = [0usize; 11];
                    idx[..8].copy_from_slice(state);
                    idx[8..].copy_from_slice(&v[16..19]);
                    let h = self.defect_ds_node_hessian(&gather(x, &idx), &lam8);
                    self.push_psd(out, &idx, h);
                }
            }
            Element::DefectSs { .. } => {
                let lam6: [f64; 6] = std::array::from_fn(&lp);
                for state in [&v[..6], &v[6..12]] {
                    let mut idx = [0usize; 8];
                    idx[..6].copy_from_slice(state);
                    idx[6..].copy_from_slice(&v[12..14]);
                    let h = self.defect_ss_node_hessian(&gather(x, &idx), &lam6);
                    self.push_psd(out, &idx, h);
                }
            }
            Element::Periodic => {}
            Element::Power { leg, point } => {
                let mu = lp(0);
                if point % 2 == 0 {
                    let idx: [usize; 6] = v[..6].try_into().expect("node power arity");
                    let w = gather(x, &idx);
                    let jet = model.leg_power_jet(
                        &[w[0], w[1], w[2], w[3]],
                        w[4],
                        w[5],
                        model.foot_x(leg),
                    );
                    self.push_psd(out, &idx, jet.hess * mu);
                } else if point / 2 < l.n_ds {
                    let idx: [usize; 17] = v[..17].try_into().expect("DS midpoint arity");
                    let h = self.power_mid_ds_hessian(&gather(x, &idx), leg) * mu;
                    self.push_psd(out, &idx, h);
                } else {
                    let idx: [usize; 13] = v[..13].try_into().expect("SS midpoint arity");
                    let h = self.power_mid_ss_hessian(&gather(x, &idx)) * mu;
                    self.push_psd(out, &idx, h);
                }
            }
            Element::LegLength { leg, .. } => {
                // (L − L_max)·μ: the constant has no curvature
                let (mu, foot) = (lp(0), model.foot_x(leg));
                let idx: [usize; 2] = v[..].try_into().expect("leg length arity");
                let jet = model.leg_length_jet(x[idx[0]], x[idx[1]], foot);
                self.push_psd(out, &idx, jet.hess * mu);
            }
            Element::LegForce { .. } => {
                let mu = lp(0);
                let idx: [usize; 2] = v[..].try_into().expect("leg force arity");
                let jet = model.law.jet(x[idx[0]], x[idx[1]]);
                self.push_psd(out, &idx, jet.hess * -mu);
            }
            Element::Boundary { .. } => unreachable!("the paper's model has no boundary rows"),
        }
    }

    /// J_w is bilinear in T_DS and the slacks: exact entries, or zero (same pattern)
    /// in the convexified model: the slacks have no curvature of their own, so no PSD
    /// completion of this coupling exists short of a huge T_DS curvature.
    fn work_tds_coupling(&self, out: &mut HessianOuts) {
        let l = &self.layout;
        let w = (1.0 - self.params.alpha) / self.scales.obj;
        let (bp, bm) = (self.params.b_pos, self.params.b_neg);
        let mut coef = vec![0.0; l.n_var];
        for leg in [1usize, 2] {
            let n_int = if leg == 1 { l.n() } else { l.n_ds };
            for j in 0..n_int {
                let dh = self.dh_dtds(l.phase(j)) / 6.0;
                for (pt, wt) in [(2 * j, 1.0), (2 * j + 1, 4.0), (2 * j + 2, 1.0)] {
                    let (ip, im) = l.power_slacks(leg, pt);
                    coef[ip] += w * dh * wt / bp;
                    coef[im] += w * dh * wt / bm;
                }
            }
        }
        let st = self.var_scale[l.tds];
        for (i, &cf) in coef.iter().enumerate().skip(l.tds + 1) {
            out.push(l.tds, i, cf * st * self.var_scale[i], 0.0);
        }
    }

    /// J_f's curvature through its residuals' second derivatives, weighted by r/J_f.
    fn jf_hessian(&self, xs: &[f64], x: &[f64], out: &mut HessianOuts) {
        let r = self.jf_residuals(xs, None);
        let jf = Self::jf_from_residuals(&r);
        for el in &self.jf_elements {
            let wgt = self.params.alpha / self.scales.obj * r[el.row] / jf;
            if self.fast {
                let idx: [usize; 7] = el.vars[..].try_into().expect("J_f residual arity");
                let (g0, g1) = el.gaps;
                let h = self.physics().jf_residual_hessian(&gather(x, &idx), g0, g1);
                self.push_psd(out, &idx, h * wgt);
            } else {
                let h = self.generic_jf_hessian(x, el, wgt);
                self.push_psd_dyn(out, &el.vars, h);
            }
        }
    }

    /// Scale an element Hessian to x̃, push its upper triangle to the exact output
    /// and, with negative eigenvalues clipped, to the convexified one.
    fn push_psd<const M: usize>(
        &self,
        out: &mut HessianOuts,
        idx: &[usize; M],
        h: SMatrix<f64, M, M>,
    ) {
        let mut hs = h;
        for a in 0..M {
            for b in 0..M {
                hs[(a, b)] *= self.var_scale[idx[a]] * self.var_scale[idx[b]];
            }
        }
        // T_DS (when present, always the last index) is left exact: clipping it in every
        // element would pile up curvature on the one variable all elements share. The
        // model builder restores PSD through the Schur complement of T_DS instead.
        let tds_last = idx[M - 1] == self.layout.tds;
        let clipped = if out.clipped.is_none() {
            hs
        } else if tds_last {
            let mut out = hs;
            let sub = DMatrix::from_fn(M - 1, M - 1, |a, b| hs[(a, b)]);
            let c = clip_psd_dyn(sub);
            for a in 0..M - 1 {
                for b in 0..M - 1 {
                    out[(a, b)] = c[(a, b)];
                }
            }
            out
        } else {
            clip_psd(hs)
        };
        for a in 0..M {
            for b in a..M {
                let (r, c) = if idx[a] <= idx[b] {
                    (idx[a], idx[b])
                } else {
                    (idx[b], idx[a])
                };
                out.push(r, c, hs[(a, b)], clipped[(a, b)]);
            }
        }
    }
}

impl Transcription {
    /// [`Self::push_psd`] for a generic element's Hessian: scaled to x̃, its upper
    /// triangle pushed exact and, with T_DS's row and column kept exact and the rest's
    /// negative eigenvalues clipped, convexified.
    fn push_psd_dyn(&self, out: &mut HessianOuts, idx: &[usize], h: DMatrix<f64>) {
        let m = idx.len();
        let hs = DMatrix::from_fn(m, m, |a, b| {
            h[(a, b)] * self.var_scale[idx[a]] * self.var_scale[idx[b]]
        });
        let clipped = if out.clipped.is_none() {
            hs.clone()
        } else {
            let keep: Vec<usize> = (0..m).filter(|&a| idx[a] != self.layout.tds).collect();
            let sub = DMatrix::from_fn(keep.len(), keep.len(), |a, b| hs[(keep[a], keep[b])]);
            let c = clip_psd_dyn(sub);
            let mut full = hs.clone();
            for (a, &ka) in keep.iter().enumerate() {
                for (b, &kb) in keep.iter().enumerate() {
                    full[(ka, kb)] = c[(a, b)];
                }
            }
            full
        };
        for a in 0..m {
            for b in a..m {
                let (r, c) = (idx[a].min(idx[b]), idx[a].max(idx[b]));
                // a variable read twice (none of the family's elements does) would
                // double its diagonal here; the lists hold each once
                out.push(r, c, hs[(a, b)], clipped[(a, b)]);
            }
        }
    }
}

/// Where one pass of the Lagrangian Hessian goes: the exact entries, the
/// convexified ones, or both (same pattern and order).
struct HessianOuts<'a> {
    exact: Option<&'a mut Entries>,
    clipped: Option<&'a mut Entries>,
}

impl HessianOuts<'_> {
    fn start(&mut self) {
        for e in [self.exact.as_deref_mut(), self.clipped.as_deref_mut()]
            .into_iter()
            .flatten()
        {
            e.start();
        }
    }

    fn push(&mut self, r: usize, c: usize, exact: f64, clipped: f64) {
        if let Some(e) = self.exact.as_deref_mut() {
            e.push(r, c, exact);
        }
        if let Some(e) = self.clipped.as_deref_mut() {
            e.push(r, c, clipped);
        }
    }
}

/// Nearest PSD matrix of a dynamic symmetric matrix: negative eigenvalues set to zero.
pub fn clip_psd_dyn(h: DMatrix<f64>) -> DMatrix<f64> {
    let m = h.nrows();
    let sym = (&h + h.transpose()) * 0.5;
    let eig = SymmetricEigen::new(sym.clone());
    if eig.eigenvalues.iter().all(|&e| e >= 0.0) {
        return sym;
    }
    let mut out = DMatrix::zeros(m, m);
    for (k, &e) in eig.eigenvalues.iter().enumerate() {
        if e > 0.0 {
            let q = eig.eigenvectors.column(k);
            out += e * q * q.transpose();
        }
    }
    out
}

/// Nearest PSD matrix (Frobenius): negative eigenvalues set to zero.
pub fn clip_psd<const M: usize>(h: SMatrix<f64, M, M>) -> SMatrix<f64, M, M> {
    if h.amax() == 0.0 {
        return h;
    }
    let sym = (h + h.transpose()) * 0.5;
    // Cheap exit: diagonally dominant with a non-negative diagonal is PSD.
    let dominant = (0..M).all(|a| {
        let off: f64 = (0..M).filter(|&b| b != a).map(|b| sym[(a, b)].abs()).sum();
        sym[(a, a)] >= off
    });
    if dominant {
        return sym;
    }
    let eig = SymmetricEigen::new(DMatrix::from_column_slice(M, M, sym.as_slice()));
    if eig.eigenvalues.iter().all(|&e| e >= 0.0) {
        return sym;
    }
    let mut out = SMatrix::<f64, M, M>::zeros();
    for (k, &e) in eig.eigenvalues.iter().enumerate() {
        if e > 0.0 {
            let q = eig.eigenvectors.column(k);
            for a in 0..M {
                for b in 0..M {
                    out[(a, b)] += e * q[a] * q[b];
                }
            }
        }
    }
    out
}
