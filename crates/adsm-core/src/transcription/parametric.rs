//! Exact derivatives of the transcription's functions with respect to the problem's
//! parameters θ = (k, c, T, L_step, alpha): of the scaled constraints, of the scaled
//! objective and of the scaled Lagrangian's gradient, at fixed scales.
//!
//! k, c, the step time T and the step length (as the foot position of leg 2 and the
//! periodicity shift) enter the element functions through [`Physics`]; each element is
//! evaluated once more with its local variables *and* θ as num-dual inputs, and the
//! mixed block ∂²/∂x∂θ of its multiplier-weighted Hessian and the θ columns of its
//! Jacobian are kept. J_w depends on T only through the single-support interval length
//! and on alpha only through its weight; those terms are written out. The scales
//! (σ_x, σ_c, J0) are held at the values of this transcription: the derivatives are those
//! of the fixed-scale problem, whose solution is the physical solution.

use super::element_list::{Element, Placed};
use super::elements::{to_arr, Physics};
use super::layout::Phase;
use super::problem::Transcription;
use crate::model::{LegLaw, Model, Scalar};
use nalgebra::SVector;
use num_dual::{hessian, jacobian};

/// Number of transcription parameters θ = (k, c, T, L_step, alpha).
pub const N_THETA: usize = 5;

/// Index of each transcription parameter in θ.
pub mod theta {
    /// Stiffness k (N/m).
    pub const K: usize = 0;
    /// Damping c (N·s/m²).
    pub const C: usize = 1;
    /// Step time T (s), held apart from the step length.
    pub const T: usize = 2;
    /// Step length (m) as geometry: leg 2's foot and the periodic shift, T held.
    pub const L: usize = 3;
    /// Objective weight alpha.
    pub const ALPHA: usize = 4;
}

/// Derivatives with respect to θ (physical units of θ) of the scaled problem's
/// functions at one point, at fixed scales.
#[derive(Clone, Debug)]
pub struct ParamDerivatives {
    /// ∂c̃_r/∂θ per row.
    pub dc: Vec<[f64; N_THETA]>,
    /// ∂(∇_x̃ L̃)/∂θ per variable, L̃ = f̃ + Σ λ̃_r·c̃_r.
    pub dgrad: Vec<[f64; N_THETA]>,
    /// ∂f̃/∂θ (explicit).
    pub df: [f64; N_THETA],
}

/// The element functions' physics with k, c, T and L_step taken from `th`.
pub(crate) fn physics_at<D: Scalar>(base: &Physics<f64>, th: [D; 4]) -> Physics<D> {
    let [k, c, t, ls] = th;
    let law = match base.model.law {
        LegLaw::HuntCrossley { .. } => LegLaw::HuntCrossley { k, c },
        #[cfg(test)]
        LegLaw::HuntCrossleyExpanded { .. } => LegLaw::HuntCrossleyExpanded { k, c },
    };
    Physics {
        model: Model {
            mass: base.model.mass,
            gravity: base.model.gravity,
            law,
            step_length: ls,
            l_max: base.model.l_max,
        },
        step_time: t,
        n_ds: base.n_ds,
        n_ss: base.n_ss,
    }
}

/// One element with θ appended to its local variables: `$ne` = local size + 4.
/// Returns (values, ∂values/∂θ[0..4] per output, ∇_v of values per output,
/// mixed Hessian ∂²(Σ w_k·value_k)/∂v∂θ per local variable) in physical units.
macro_rules! param_element {
    ($base:expr, $x:expr, $idx:expr, $th:expr, $w:expr, $ne:literal, |$ph:ident, $v:ident| $body:expr) => {{
        let idx = $idx;
        let m = idx.len();
        let mut xe = [0.0f64; $ne];
        for (a, &i) in idx.iter().enumerate() {
            xe[a] = $x[i];
        }
        xe[m..].copy_from_slice(&$th);
        let base = $base;
        let (val, jac) = jacobian(
            |sv| {
                let a = to_arr(&sv);
                let $ph = physics_at(&base, [a[m], a[m + 1], a[m + 2], a[m + 3]]);
                let vv: [_; $ne - 4] = std::array::from_fn(|i| a[i]);
                let $v = &vv;
                SVector::from($body)
            },
            &SVector::from(xe),
        );
        let w = $w;
        let (_, _, h) = hessian(
            |sv| {
                let a = to_arr(&sv);
                let $ph = physics_at(&base, [a[m], a[m + 1], a[m + 2], a[m + 3]]);
                let vv: [_; $ne - 4] = std::array::from_fn(|i| a[i]);
                let $v = &vv;
                let out = $body;
                let mut acc = out[0] * 0.0;
                for (k, o) in out.iter().enumerate() {
                    acc += *o * w[k];
                }
                acc
            },
            &SVector::from(xe),
        );
        let nout = val.len();
        let vals: Vec<f64> = val.iter().copied().collect();
        let dth: Vec<[f64; 4]> = (0..nout)
            .map(|k| std::array::from_fn(|j| jac[(k, m + j)]))
            .collect();
        let grad: Vec<Vec<f64>> = (0..nout)
            .map(|k| (0..m).map(|a| jac[(k, a)]).collect())
            .collect();
        let mixed: Vec<[f64; 4]> = (0..m)
            .map(|a| std::array::from_fn(|j| h[(a, m + j)]))
            .collect();
        (idx, vals, dth, grad, mixed)
    }};
}

impl Transcription {
    /// θ = (k, c, T, L_step, alpha) of this problem.
    pub fn theta(&self) -> [f64; N_THETA] {
        let p = &self.params;
        [p.k, p.c, self.step_time, p.step_length, p.alpha]
    }

    /// Exact derivatives with respect to θ at the scaled point `xs` with scaled
    /// multipliers `lam` (see [`ParamDerivatives`]).
    pub fn parameter_derivatives(&self, xs: &[f64], lam: &[f64]) -> ParamDerivatives {
        let x = self.unscale(xs);
        let base = self.physics();
        let th4 = self.theta_physics();
        let mut dc = vec![[0.0; N_THETA]; self.n_rows()];
        let mut dgrad = vec![[0.0; N_THETA]; self.layout.n_var];
        for p in &self.elements {
            if self.fast {
                self.element_param_derivatives(&x, &base, th4, lam, p, &mut dc, &mut dgrad);
            } else {
                let w: Vec<f64> = (0..p.n_rows())
                    .map(|k| lam[p.row + k] / self.row_scale[p.row + k])
                    .collect();
                let (dth, mixed) = self.generic_param(&x, p, &w);
                for (k, d) in dth.iter().enumerate() {
                    for j in 0..4 {
                        dc[p.row + k][j] = d[j] / self.row_scale[p.row + k];
                    }
                }
                for (a, &i) in p.vars.iter().enumerate() {
                    for j in 0..4 {
                        dgrad[i][j] += mixed[a][j] * self.var_scale[i];
                    }
                }
            }
        }
        let df = self.objective_param_derivatives(&x, &base, th4, &mut dgrad);
        ParamDerivatives { dc, dgrad, df }
    }

    /// (k, c, T, L_step): the parameters the element functions read.
    fn theta_physics(&self) -> [f64; 4] {
        let p = &self.params;
        [p.k, p.c, self.step_time, p.step_length]
    }

    /// One element's θ columns of its rows (into `dc`) and the mixed block of its
    /// multiplier-weighted Hessian (into `dgrad`).
    #[allow(clippy::too_many_arguments)]
    fn element_param_derivatives(
        &self,
        x: &[f64],
        base: &Physics<f64>,
        th4: [f64; 4],
        lam: &[f64],
        p: &Placed,
        dc: &mut [[f64; N_THETA]],
        dgrad: &mut [[f64; N_THETA]],
    ) {
        let row = p.row;
        // physical multiplier of row r
        let lp = |r: usize| lam[r] / self.row_scale[r];
        macro_rules! rows {
            ($nv:literal, $ne:literal, $nout:literal, |$ph:ident, $v:ident| $body:expr) => {{
                let idx: [usize; $nv] = p.vars[..].try_into().expect("element arity");
                let w: [f64; $nout] = std::array::from_fn(|k| lp(row + k));
                let (idx, _vals, dth, _grad, mixed) =
                    param_element!(*base, x, idx, th4, w, $ne, |$ph, $v| $body);
                for k in 0..$nout {
                    for j in 0..4 {
                        dc[row + k][j] = dth[k][j] / self.row_scale[row + k];
                    }
                }
                for (a, &i) in idx.iter().enumerate() {
                    for j in 0..4 {
                        dgrad[i][j] += mixed[a][j] * self.var_scale[i];
                    }
                }
            }};
        }
        let lmax = self.params.l_max;
        match p.element {
            Element::DefectDs { .. } => rows!(19, 23, 8, |ph, v| ph.defect_ds(v)),
            Element::DefectSs { .. } => rows!(14, 18, 6, |ph, v| ph.defect_ss(v)),
            Element::Periodic => rows!(12, 16, 6, |ph, v| ph.periodic(v)),
            Element::Power { leg, point } if point % 2 == 0 => rows!(8, 12, 1, |ph, v| {
                let core = [v[0], v[1], v[2], v[3], v[4], v[5]];
                [ph.power_node(&core, ph.model.foot_x(leg)) - v[6] + v[7]]
            }),
            Element::Power { leg, point } if point / 2 < self.layout.n_ds => {
                rows!(19, 23, 1, |ph, v| {
                    let core: [_; 17] = std::array::from_fn(|i| v[i]);
                    [ph.power_mid_ds(&core, leg) - v[17] + v[18]]
                })
            }
            Element::Power { .. } => rows!(15, 19, 1, |ph, v| {
                let core: [_; 13] = std::array::from_fn(|i| v[i]);
                [ph.power_mid_ss(&core) - v[13] + v[14]]
            }),
            Element::LegLength { leg, .. } => rows!(2, 6, 1, |ph, v| [ph.model.leg_length(
                v[0],
                v[1],
                ph.model.foot_x(leg)
            ) - lmax]),
            Element::LegForce { .. } => {
                rows!(2, 6, 1, |ph, v| [-ph.model.leg_force(v[0], v[1])])
            }
            Element::Boundary { .. } => unreachable!("the paper's model has no boundary rows"),
        }
    }

    /// ∂f̃/∂θ of the objective f̃ = ((1 − alpha)·J_w + alpha·J_f)/J0, with its mixed
    /// gradient terms added to `dgrad`.
    fn objective_param_derivatives(
        &self,
        x: &[f64],
        base: &Physics<f64>,
        th4: [f64; 4],
        dgrad: &mut [[f64; N_THETA]],
    ) -> [f64; N_THETA] {
        let a = self.params.alpha;
        let j0 = self.scales.obj;
        let mut df = [0.0; N_THETA];
        let work = self.work_parts(x);
        let jf = self.jf_parts(x, base, th4);
        for (d, v) in df.iter_mut().zip(&jf.dvalue) {
            *d = a * v / j0;
        }
        df[theta::T] += (1.0 - a) * work.dvalue_dt / j0;
        df[theta::ALPHA] = (jf.value - work.value) / j0;
        for (i, g) in dgrad.iter_mut().enumerate() {
            let s = self.var_scale[i] / j0;
            for (gj, v) in g.iter_mut().zip(&jf.dgrad[i]) {
                *gj += a * v * s;
            }
            g[theta::T] += (1.0 - a) * work.dgrad_dt[i] * s;
            g[theta::ALPHA] = (jf.grad[i] - work.grad[i]) * s;
        }
        df
    }

    /// J_w (Simpson on the slacks), its physical gradient, and their derivatives by T.
    fn work_parts(&self, x: &[f64]) -> WorkParts {
        let l = &self.layout;
        let nv = l.n_var;
        let mut w = WorkParts {
            value: 0.0,
            grad: vec![0.0; nv],
            dvalue_dt: 0.0,
            dgrad_dt: vec![0.0; nv],
        };
        if !l.has_slacks {
            return w;
        }
        let (bp, bm) = (self.params.b_pos, self.params.b_neg);
        let tds = x[l.tds];
        for leg in [1usize, 2] {
            let n_int = if leg == 1 { l.n() } else { l.n_ds };
            for j in 0..n_int {
                let ph = l.phase(j);
                let h = self.h_of(ph, tds);
                // ∂h/∂T: 1/N_SS in single support, 0 in double support
                let dh_dt = if ph == Phase::Ss {
                    1.0 / l.n_ss as f64
                } else {
                    0.0
                };
                let mut acc = 0.0;
                for (pt, wt) in [(2 * j, 1.0), (2 * j + 1, 4.0), (2 * j + 2, 1.0)] {
                    let (ip, im) = l.power_slacks(leg, pt);
                    acc += wt * (x[ip] / bp + x[im] / bm);
                    w.grad[ip] += wt * h / 6.0 / bp;
                    w.grad[im] += wt * h / 6.0 / bm;
                    w.dgrad_dt[ip] += wt * dh_dt / 6.0 / bp;
                    w.dgrad_dt[im] += wt * dh_dt / 6.0 / bm;
                }
                w.value += h / 6.0 * acc;
                w.grad[l.tds] += self.dh_dtds(ph) / 6.0 * acc;
                w.dvalue_dt += dh_dt / 6.0 * acc;
            }
        }
        w
    }

    /// J_f, its physical gradient, and their derivatives by (k, c, T, L_step).
    fn jf_parts(&self, x: &[f64], base: &Physics<f64>, th4: [f64; 4]) -> JfParts {
        let l = &self.layout;
        let nv = l.n_var;
        let k = l.n_force_samples();
        let mut r = Vec::with_capacity(k - 2);
        let mut dr = Vec::with_capacity(k - 2);
        // Σ r_i ∇r_i and Σ (∂θ r_i ∇r_i + r_i ∂θ∇r_i)
        let mut s = vec![0.0; nv];
        let mut s_th = vec![[0.0; 4]; nv];
        for el in &self.jf_elements {
            let (idx, ri, dth, grad, mixed) = if self.fast {
                let idx: [usize; 7] = el.vars[..].try_into().expect("J_f residual arity");
                let (g0, g1) = el.gaps;
                let (idx, vals, dth, grad, mixed) =
                    param_element!(*base, x, idx, th4, [1.0], 11, |ph, v| [
                        ph.jf_residual(v, g0, g1)
                    ]);
                (idx.to_vec(), vals[0], dth, grad, mixed)
            } else {
                let (idx, r, dth, grad, mixed) = self.generic_jf_param(x, el);
                (idx, r, vec![dth], vec![grad], mixed)
            };
            for (a, &col) in idx.iter().enumerate() {
                s[col] += ri * grad[0][a];
                for j in 0..4 {
                    s_th[col][j] += dth[0][j] * grad[0][a] + ri * mixed[a][j];
                }
            }
            r.push(ri);
            dr.push(dth[0]);
        }
        let jf = Self::jf_from_residuals(&r);
        let dvalue: [f64; 4] =
            std::array::from_fn(|j| r.iter().zip(&dr).map(|(ri, d)| ri * d[j]).sum::<f64>() / jf);
        let grad: Vec<f64> = s.iter().map(|v| v / jf).collect();
        let dgrad = (0..nv)
            .map(|i| std::array::from_fn(|j| -dvalue[j] / (jf * jf) * s[i] + s_th[i][j] / jf))
            .collect();
        JfParts {
            value: jf,
            grad,
            dvalue,
            dgrad,
        }
    }
}

/// J_w and its T-derivatives (physical).
struct WorkParts {
    value: f64,
    grad: Vec<f64>,
    dvalue_dt: f64,
    dgrad_dt: Vec<f64>,
}

/// J_f and its derivatives by (k, c, T, L_step) (physical).
struct JfParts {
    value: f64,
    grad: Vec<f64>,
    dvalue: [f64; 4],
    dgrad: Vec<[f64; 4]>,
}
