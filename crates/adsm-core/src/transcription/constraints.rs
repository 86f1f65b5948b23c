//! Constraint values and their exact Jacobian.

use super::elements::{gather, to_arr};
use super::problem::Transcription;
use crate::linalg::Entries;
use nalgebra::SVector;
use num_dual::jacobian;

/// Output of a constraint evaluation in scaled units.
#[derive(Clone, Debug, Default)]
pub struct ConstraintEval {
    /// Scaled values c̃ (equalities first, then inequalities `≤ 0`).
    pub c: Vec<f64>,
    /// Scaled Jacobian entries (when requested).
    pub jac: Entries,
}

/// Push one element's rows (values, and Jacobian entries in Jacobian mode) at row
/// `$row`, then advance `$row` by `$nout`.
macro_rules! put_rows {
    ($t:expr, $out:expr, $row:expr, $res:expr, $nout:expr) => {{
        let (idx, val, jac) = $res;
        let jac_slice = jac.as_ref().map(|m| m.as_slice());
        $t.push_element($out, $row, &idx, &val, jac_slice, $nout);
        $row += $nout;
    }};
}

impl Transcription {
    pub(super) fn push_element(
        &self,
        out: &mut ConstraintEval,
        row0: usize,
        idx: &[usize],
        val: &[f64],
        jac: Option<&[f64]>,
        n_out: usize,
    ) {
        let m = idx.len();
        for k in 0..n_out {
            let r = row0 + k;
            out.c[r] = val[k] / self.row_scale[r];
            if let Some(j) = jac {
                for (a, &col) in idx.iter().enumerate() {
                    // nalgebra is column-major: entry (k, a) at a*n_out + k.
                    let d = j[a * n_out + k] * self.var_scale[col] / self.row_scale[r];
                    out.jac.push(r, col, d);
                }
            }
        }
        let _ = m;
    }

    /// Scaled constraint values at scaled point `xs`, with the scaled Jacobian when
    /// `want_jac` (entries in a fixed order; the pattern is recorded on first use of `out`).
    pub fn constraints(&self, xs: &[f64], want_jac: bool, out: &mut ConstraintEval) {
        let x = self.unscale(xs);
        let l = &self.layout;
        out.c.clear();
        out.c.resize(self.n_rows(), 0.0);
        if want_jac {
            out.jac.start();
        }
        let mut row = 0;
        macro_rules! put {
            ($res:expr, $nout:expr) => {
                put_rows!(self, out, row, $res, $nout)
            };
        }
        for j in 0..l.n() {
            if j < l.n_ds {
                let idx = l.ds_defect_vars(j);
                put!(element!(x, idx, want_jac, |v| self.defect_ds(v)), 8);
            } else {
                let idx = l.ss_defect_vars(j);
                put!(element!(x, idx, want_jac, |v| self.defect_ss(v)), 6);
            }
        }
        {
            let idx = l.periodic_vars();
            put!(element!(x, idx, want_jac, |v| self.periodic(v)), 6);
        }
        if l.has_slacks {
            self.power_rows(&x, want_jac, out, &mut row);
        }
        debug_assert_eq!(row, self.n_eq);
        let lmax = self.params.l_max;
        for (leg, nodes) in [(1usize, 0..=l.n()), (2, 1..=l.n_ds)] {
            let foot = self.model.foot_x(leg);
            for node in nodes {
                let idx = [l.z1(node, 0), l.z1(node, 1)];
                let model = &self.model;
                put!(
                    element!(x, idx, want_jac, |v| [
                        model.leg_length(v[0], v[1], foot) - lmax
                    ]),
                    1
                );
            }
        }
        for (leg, nodes) in [(1usize, 1..=l.n()), (2, 1..=l.n_ds.saturating_sub(1))] {
            for node in nodes {
                if leg == 2 && node >= l.n_ds {
                    continue;
                }
                let idx = if leg == 1 {
                    [l.z1(node, 4), l.z1(node, 5)]
                } else {
                    [l.z2(node, 0), l.z2(node, 1)]
                };
                put!(
                    element!(x, idx, want_jac, |v| [-self.model.leg_force(v[0], v[1])]),
                    1
                );
            }
        }
        debug_assert_eq!(row, self.n_rows());
    }

    /// The power-slack definitions P(point) − P⁺ + P⁻ = 0 of both legs, from `row`.
    fn power_rows(&self, x: &[f64], want_jac: bool, out: &mut ConstraintEval, row: &mut usize) {
        let l = &self.layout;
        macro_rules! put {
            ($res:expr, $nout:expr) => {
                put_rows!(self, out, *row, $res, $nout)
            };
        }
        for leg in [1usize, 2] {
            let n_int = if leg == 1 { l.n() } else { l.n_ds };
            let foot = self.model.foot_x(leg);
            for pt in 0..=2 * n_int {
                let (pp, pm) = l.power_slacks(leg, pt);
                if pt % 2 == 0 {
                    let mut idx = [0usize; 8];
                    idx[..6].copy_from_slice(&l.leg_node_state(leg, pt / 2));
                    idx[6] = pp;
                    idx[7] = pm;
                    put!(
                        element!(x, idx, want_jac, |v| {
                            let core = [v[0], v[1], v[2], v[3], v[4], v[5]];
                            [self.power_node(&core, foot) - v[6] + v[7]]
                        }),
                        1
                    );
                } else {
                    let j = pt / 2;
                    if j < l.n_ds {
                        let mut idx = [0usize; 19];
                        idx[..17].copy_from_slice(&l.ds_mid_vars(j));
                        idx[17] = pp;
                        idx[18] = pm;
                        put!(
                            element!(x, idx, want_jac, |v| {
                                let core: [_; 17] = std::array::from_fn(|i| v[i]);
                                [self.power_mid_ds(&core, leg) - v[17] + v[18]]
                            }),
                            1
                        );
                    } else {
                        let mut idx = [0usize; 15];
                        idx[..13].copy_from_slice(&l.ss_mid_vars(j));
                        idx[13] = pp;
                        idx[14] = pm;
                        put!(
                            element!(x, idx, want_jac, |v| {
                                let core: [_; 13] = std::array::from_fn(|i| v[i]);
                                [self.power_mid_ss(&core) - v[13] + v[14]]
                            }),
                            1
                        );
                    }
                }
            }
        }
    }
}
