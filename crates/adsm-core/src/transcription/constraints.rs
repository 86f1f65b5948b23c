//! Constraint values and their exact Jacobian.

use super::element_list::{Element, Placed};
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
        out.c.clear();
        out.c.resize(self.n_rows(), 0.0);
        if want_jac {
            out.jac.start();
        }
        for p in &self.elements {
            if self.fast && want_jac {
                self.put_element_jacobian(&x, p, out);
            } else if self.fast {
                self.put_element_values(&x, p, out);
            } else {
                let (val, jac) = self.generic_values(&x, p, want_jac);
                let jac_slice = jac.as_ref().map(|m| m.as_slice());
                self.push_element(out, p.row, &p.vars, &val, jac_slice, p.n_rows());
            }
        }
    }

    /// One element's rows, values only (the fast path's Jacobian mode is
    /// [`Transcription::put_element_jacobian`]), pushed in place.
    fn put_element_values(&self, x: &[f64], p: &Placed, out: &mut ConstraintEval) {
        let mut row = p.row;
        macro_rules! put {
            ($n:literal, |$v:ident| $body:expr) => {{
                let idx: [usize; $n] = p.vars[..].try_into().expect("element arity");
                let nout = p.n_rows();
                put_rows!(self, out, row, element!(x, idx, false, |$v| $body), nout)
            }};
        }
        let model = &self.model;
        match p.element {
            Element::DefectDs { .. } => put!(19, |v| self.defect_ds(v)),
            Element::DefectSs { .. } => put!(14, |v| self.defect_ss(v)),
            Element::Periodic => put!(12, |v| self.periodic(v)),
            Element::Power { leg, point } if point % 2 == 0 => {
                let foot = model.foot_x(leg);
                put!(8, |v| {
                    let core = [v[0], v[1], v[2], v[3], v[4], v[5]];
                    [self.power_node(&core, foot) - v[6] + v[7]]
                })
            }
            Element::Power { leg, point } if point / 2 < self.layout.n_ds => put!(19, |v| {
                let core: [_; 17] = std::array::from_fn(|i| v[i]);
                [self.power_mid_ds(&core, leg) - v[17] + v[18]]
            }),
            Element::Power { .. } => put!(15, |v| {
                let core: [_; 13] = std::array::from_fn(|i| v[i]);
                [self.power_mid_ss(&core) - v[13] + v[14]]
            }),
            Element::LegLength { leg, .. } => {
                let (foot, lmax) = (model.foot_x(leg), self.params.l_max);
                put!(2, |v| [model.leg_length(v[0], v[1], foot) - lmax])
            }
            Element::LegForce { .. } => put!(2, |v| [-model.leg_force(v[0], v[1])]),
            Element::Boundary { .. } => unreachable!("the paper's model has no boundary rows"),
        }
        let _ = row;
    }
}
