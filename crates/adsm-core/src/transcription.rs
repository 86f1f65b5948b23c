//! Two-phase trapezoidal collocation of the ADSM optimal-control problem (SPEC §2–5).
//!
//! # Variables (one vector, this order)
//! - node states of the CoM and leg 1, `(x, y, ẋ, ẏ, s1, ṡ1)` at nodes `0..=N`,
//!   `N = N_DS + N_SS`; nodes `0..=N_DS` are double support, node `N_DS` is shared by
//!   both phases (continuity at `T_DS` holds by construction);
//! - leg 2 states `(s2, ṡ2)` at the double-support nodes `0..=N_DS`;
//! - interval controls `s̈1` on intervals `0..N`, `s̈2` on intervals `0..N_DS`;
//! - `T_DS`;
//! - power slacks `(P⁺, P⁻)` of leg 1 at points `0..=2N` and of leg 2 at `0..=2N_DS`
//!   (even point `2n`: node `n`; odd point `2j+1`: midpoint of interval `j`). Left out
//!   at alpha = 1, where they carry no cost.
//!
//! # Constraints
//! Equalities: collocation defects per interval, periodicity, power-slack definitions.
//! Inequalities (`≤ 0`): leg lengths `L_i − Lmax` and leg forces `−F_i`, once per
//! physical node. Bounds: `s ≤ 0`, heel-strike / toe-off values fixed at 0, `T_DS`
//! bounds, slacks `≥ 0`, and generous safety bounds on `y`.
//!
//! # Scaling
//! The solver sees `x̃ = x / σ_x` and `c̃ = c / σ_c` (see [`Scales`]); objective
//! `f̃ = f / J0`. Element functions are written in physical units, generic over the
//! scalar, and differentiated exactly with num-dual.

pub use crate::linalg::Entries;
use crate::model::{hermite_mid, Model, Scalar};
use crate::params::Params;
use nalgebra::{DMatrix, SMatrix, SVector, SymmetricEigen};
use num_dual::{hessian, jacobian};
use serde::{Deserialize, Serialize};

/// Smallest factor other than 1 that [`Transcription::ds_control_factor_for`] gives
/// the double-support controls' scale. A factor of 1.3 (Fig. 4 at 1.5 m/s, T_DS
/// 0.076 s) changes nothing about the conditioning, only the iterates (its warm
/// re-solve took 10 iterations instead of 6).
pub const DS_CONTROL_FACTOR_MIN: f64 = 2.0;

/// Fraction of the step time T spent in double support by the default guess.
pub const DEFAULT_TDS_FRACTION: f64 = 0.2;

/// Largest factor [`Transcription::ds_control_factor_for`] gives the double-support
/// controls' scale. T_DS at its 0.005 s bound is 1/20 of the default guess's ~0.1 s.
pub const DS_CONTROL_FACTOR_MAX: f64 = 30.0;

/// Regularization of J_f = sqrt(Σ w·D2² + ε) (N²/s³), SPEC §4.
pub const JF_EPS: f64 = 1.0;

/// Variable and constraint scales (physical units per scaled unit).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Scales {
    /// CoM position x, y and leg-length rows (m): 0.1.
    pub pos: f64,
    /// CoM velocity (m/s): 0.1.
    pub vel: f64,
    /// Spring deflection s (m): the static deflection M·g/k.
    pub s: f64,
    /// Deflection rate ṡ (m/s): 5·σ_s/T.
    pub sd: f64,
    /// Control s̈ (m/s²): 25·σ_s/T²; on the double-support intervals times the factor
    /// [`Transcription::set_ds_control_factor`] sets for the start (1 for the default
    /// guess).
    pub u: f64,
    /// T_DS (s): 0.1·T.
    pub tds: f64,
    /// Power slacks and power rows (W): M·g·0.1 m/s.
    pub power: f64,
    /// Leg-force rows (N): M·g.
    pub force: f64,
    /// Objective J0 (J): (1 − alpha)·M·g·0.01 m + alpha·M·g/T^1.5 (scales J_w and J_f alike).
    pub obj: f64,
}

impl Scales {
    /// Scales for the problem `p`.
    pub fn new(p: &Params) -> Scales {
        let t = p.step_time();
        let w = p.weight();
        let s = w / p.k;
        Scales {
            pos: 0.1,
            vel: 0.1,
            s,
            sd: 5.0 * s / t,
            u: 25.0 * s / (t * t),
            tds: 0.1 * t,
            power: w * 0.1,
            force: w,
            obj: (1.0 - p.alpha) * w * 0.01 + p.alpha * w / t.powf(1.5),
        }
    }
}

/// Phase of a collocation interval (or of a gap between two J_f samples).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Double support: length T_DS / N_DS.
    Ds,
    /// Single support: length (T − T_DS) / N_SS.
    Ss,
}

/// Index map of the variable vector (see the module docs).
#[derive(Clone, Debug)]
pub struct Layout {
    /// Intervals in double support.
    pub n_ds: usize,
    /// Intervals in single support.
    pub n_ss: usize,
    /// Whether the power slacks (and their definitions) exist (alpha < 1).
    pub has_slacks: bool,
    off_z2: usize,
    off_u1: usize,
    off_u2: usize,
    /// Index of T_DS.
    pub tds: usize,
    off_p1: usize,
    off_p2: usize,
    /// Number of variables.
    pub n_var: usize,
}

impl Layout {
    /// Layout for a mesh.
    pub fn new(n_ds: usize, n_ss: usize, has_slacks: bool) -> Layout {
        let n = n_ds + n_ss;
        let off_z2 = 6 * (n + 1);
        let off_u1 = off_z2 + 2 * (n_ds + 1);
        let off_u2 = off_u1 + n;
        let tds = off_u2 + n_ds;
        let off_p1 = tds + 1;
        let (off_p2, n_var) = if has_slacks {
            let p2 = off_p1 + 2 * (2 * n + 1);
            (p2, p2 + 2 * (2 * n_ds + 1))
        } else {
            (off_p1, off_p1)
        };
        Layout {
            n_ds,
            n_ss,
            has_slacks,
            off_z2,
            off_u1,
            off_u2,
            tds,
            off_p1,
            off_p2,
            n_var,
        }
    }

    /// Total number of intervals N.
    pub fn n(&self) -> usize {
        self.n_ds + self.n_ss
    }
    /// Index of component `k` of (x, y, ẋ, ẏ, s1, ṡ1) at node `n`.
    pub fn z1(&self, n: usize, k: usize) -> usize {
        6 * n + k
    }
    /// Index of component `k` of (s2, ṡ2) at double-support node `n`.
    pub fn z2(&self, n: usize, k: usize) -> usize {
        self.off_z2 + 2 * n + k
    }
    /// Index of s̈1 on interval `j`.
    pub fn u1(&self, j: usize) -> usize {
        self.off_u1 + j
    }
    /// Index of s̈2 on interval `j < N_DS`.
    pub fn u2(&self, j: usize) -> usize {
        self.off_u2 + j
    }
    /// Index of leg 1's slack at point `pt` (`neg`: P⁻, else P⁺).
    pub fn p1(&self, pt: usize, neg: bool) -> usize {
        self.off_p1 + 2 * pt + neg as usize
    }
    /// Index of leg 2's slack at point `pt`.
    pub fn p2(&self, pt: usize, neg: bool) -> usize {
        self.off_p2 + 2 * pt + neg as usize
    }
    /// Phase of interval `j`.
    pub fn phase(&self, j: usize) -> Phase {
        if j < self.n_ds {
            Phase::Ds
        } else {
            Phase::Ss
        }
    }
    /// Double-support state indices (x, y, ẋ, ẏ, s1, ṡ1, s2, ṡ2) at node `n ≤ N_DS`.
    pub fn ds_state(&self, n: usize) -> [usize; 8] {
        let mut i = [0; 8];
        for (k, v) in i.iter_mut().take(6).enumerate() {
            *v = self.z1(n, k);
        }
        i[6] = self.z2(n, 0);
        i[7] = self.z2(n, 1);
        i
    }
    /// Single-support state indices (x, y, ẋ, ẏ, s1, ṡ1) at node `n`.
    pub fn ss_state(&self, n: usize) -> [usize; 6] {
        std::array::from_fn(|k| self.z1(n, k))
    }
    /// Number of J_f force samples: leg 1 on nodes 0..=N, then leg 2 on DS nodes 1..=N_DS.
    pub fn n_force_samples(&self) -> usize {
        self.n() + 1 + self.n_ds
    }
    /// (s, ṡ) indices of J_f force sample `q`.
    pub fn force_sample(&self, q: usize) -> (usize, usize) {
        let n = self.n();
        if q <= n {
            (self.z1(q, 4), self.z1(q, 5))
        } else {
            (self.z2(q - n, 0), self.z2(q - n, 1))
        }
    }
    /// Phase of the gap between J_f samples `g` and `g + 1`.
    pub fn gap_phase(&self, g: usize) -> Phase {
        if g < self.n() {
            self.phase(g)
        } else {
            Phase::Ds
        }
    }
}

/// Kind of a constraint row, for diagnostics ("which constraint, where").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RowKind {
    /// Collocation defect of state component `comp` on interval `interval`.
    Defect {
        /// Interval.
        interval: usize,
        /// 0..8: x, y, ẋ, ẏ, s1, ṡ1, s2, ṡ2.
        comp: usize,
    },
    /// Periodicity of component `comp` (x, y, ẋ, ẏ, s, ṡ).
    Periodic {
        /// Component.
        comp: usize,
    },
    /// Power-slack definition of leg `leg` at point `point`.
    Power {
        /// Leg (1, 2).
        leg: usize,
        /// Point (even: node, odd: midpoint).
        point: usize,
    },
    /// Leg length ≤ Lmax.
    LegLength {
        /// Leg.
        leg: usize,
        /// Node.
        node: usize,
    },
    /// Leg force ≥ 0.
    LegForce {
        /// Leg.
        leg: usize,
        /// Node.
        node: usize,
    },
}

impl RowKind {
    /// Human-readable description with units of the physical residual.
    pub fn describe(&self) -> String {
        const NAMES: [&str; 8] = ["x", "y", "xdot", "ydot", "s1", "s1dot", "s2", "s2dot"];
        match *self {
            RowKind::Defect { interval, comp } => {
                format!(
                    "collocation defect of {} on interval {interval}",
                    NAMES[comp]
                )
            }
            RowKind::Periodic { comp } => format!(
                "periodicity of {}",
                ["x", "y", "xdot", "ydot", "s", "sdot"][comp]
            ),
            RowKind::Power { leg, point } => format!(
                "power definition of leg {leg} at {} {}",
                if point % 2 == 0 {
                    "node"
                } else {
                    "midpoint of interval"
                },
                point / 2
            ),
            RowKind::LegLength { leg, node } => format!("leg {leg} length <= Lmax at node {node}"),
            RowKind::LegForce { leg, node } => format!("leg {leg} force >= 0 at node {node}"),
        }
    }
    /// Unit of the physical residual.
    pub fn unit(&self) -> &'static str {
        match *self {
            RowKind::Defect { comp, .. } | RowKind::Periodic { comp } => {
                ["m", "m", "m/s", "m/s", "m", "m/s", "m", "m/s"][comp]
            }
            RowKind::Power { .. } => "W",
            RowKind::LegLength { .. } => "m",
            RowKind::LegForce { .. } => "N",
        }
    }
}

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

/// Output of a constraint evaluation in scaled units.
#[derive(Clone, Debug, Default)]
pub struct ConstraintEval {
    /// Scaled values c̃ (equalities first, then inequalities `≤ 0`).
    pub c: Vec<f64>,
    /// Scaled Jacobian entries (when requested).
    pub jac: Entries,
}

/// The discretized problem: layout, scales, bounds and exact derivatives.
#[derive(Clone, Debug)]
pub struct Transcription {
    /// Problem parameters.
    pub params: Params,
    /// Model constants.
    pub model: Model,
    /// Variable layout.
    pub layout: Layout,
    /// Scales.
    pub scales: Scales,
    /// Step time T (s).
    pub step_time: f64,
    /// Scale of each variable.
    pub var_scale: Vec<f64>,
    /// Lower bounds (physical).
    pub lo: Vec<f64>,
    /// Upper bounds (physical).
    pub hi: Vec<f64>,
    /// Row descriptions, equalities first.
    pub rows: Vec<RowKind>,
    /// Scale of each row (physical units per scaled unit).
    pub row_scale: Vec<f64>,
    /// Number of equality rows.
    pub n_eq: usize,
    /// The double-support controls' scale factor (σ = factor·σ_u), exactly as set.
    ds_factor: f64,
}

fn gather<const M: usize>(x: &[f64], idx: &[usize; M]) -> [f64; M] {
    std::array::from_fn(|i| x[idx[i]])
}

fn to_arr<D: Copy, const M: usize>(sv: &SVector<D, M>) -> [D; M] {
    std::array::from_fn(|i| sv[i])
}

/// Evaluate an element's values and, in Jacobian mode, its dense local Jacobian,
/// from one generic body. `$v` is bound to `&[D; M]`.
macro_rules! element {
    ($x:expr, $idx:expr, $want_jac:expr, |$v:ident| $body:expr) => {{
        let idx = $idx;
        let xl = gather(&$x, &idx);
        if $want_jac {
            let (val, jac) = jacobian(
                |sv| {
                    let a = to_arr(&sv);
                    let $v = &a;
                    SVector::from($body)
                },
                &SVector::from(xl),
            );
            (idx, val.as_slice().to_vec(), Some(jac))
        } else {
            let $v = &xl;
            let val = $body;
            (idx, val.to_vec(), None)
        }
    }};
}

/// Exact Hessian of a scalar element from one generic body; `$v: &[D; M]`.
macro_rules! element_hessian {
    ($x:expr, $idx:expr, |$v:ident| $body:expr) => {{
        let idx = $idx;
        let xl = gather(&$x, &idx);
        let (_, _, h) = hessian(
            |sv| {
                let a = to_arr(&sv);
                let $v = &a;
                $body
            },
            &SVector::from(xl),
        );
        (idx, h)
    }};
}

impl Transcription {
    /// Transcribe the problem `p` (assumed validated).
    pub fn new(p: &Params) -> Transcription {
        let layout = Layout::new(p.mesh.n_ds, p.mesh.n_ss, p.alpha < 1.0);
        let scales = Scales::new(p);
        let model = Model::new(p);
        let step_time = p.step_time();
        let nv = layout.n_var;
        let (n, n_ds) = (layout.n(), layout.n_ds);
        let mut var_scale = vec![1.0; nv];
        let mut lo = vec![f64::NEG_INFINITY; nv];
        let mut hi = vec![f64::INFINITY; nv];
        let state_scales = [
            scales.pos, scales.pos, scales.vel, scales.vel, scales.s, scales.sd,
        ];
        for node in 0..=n {
            for (k, &sc) in state_scales.iter().enumerate() {
                var_scale[layout.z1(node, k)] = sc;
            }
            // Safety bounds that no gait reaches: keep iterates physical.
            lo[layout.z1(node, 1)] = 0.3 * p.l_max;
            hi[layout.z1(node, 1)] = p.l_max;
            lo[layout.z1(node, 4)] = -0.5 * p.l_max;
            hi[layout.z1(node, 4)] = 0.0;
        }
        for node in 0..=n_ds {
            var_scale[layout.z2(node, 0)] = scales.s;
            var_scale[layout.z2(node, 1)] = scales.sd;
            lo[layout.z2(node, 0)] = -0.5 * p.l_max;
            hi[layout.z2(node, 0)] = 0.0;
        }
        // Heel strike of leg 1 and toe-off of leg 2 at rest (SPEC §3).
        for i in [
            layout.z1(0, 4),
            layout.z1(0, 5),
            layout.z2(n_ds, 0),
            layout.z2(n_ds, 1),
        ] {
            lo[i] = 0.0;
            hi[i] = 0.0;
        }
        for j in 0..n {
            var_scale[layout.u1(j)] = scales.u;
        }
        for j in 0..n_ds {
            var_scale[layout.u2(j)] = scales.u;
        }
        var_scale[layout.tds] = scales.tds;
        lo[layout.tds] = 0.005;
        hi[layout.tds] = 0.9 * step_time;
        if layout.has_slacks {
            for i in layout.p1(0, false)..nv {
                var_scale[i] = scales.power;
                lo[i] = 0.0;
            }
        }
        let mut t = Transcription {
            params: p.clone(),
            model,
            layout,
            scales,
            step_time,
            var_scale,
            lo,
            hi,
            rows: Vec::new(),
            row_scale: Vec::new(),
            n_eq: 0,
            ds_factor: 1.0,
        };
        t.build_rows();
        t
    }

    fn build_rows(&mut self) {
        let l = &self.layout;
        let sc = &self.scales;
        let comp_scale = [sc.pos, sc.pos, sc.vel, sc.vel, sc.s, sc.sd, sc.s, sc.sd];
        let mut rows = Vec::new();
        let mut scale = Vec::new();
        for j in 0..l.n() {
            let nc = if j < l.n_ds { 8 } else { 6 };
            for (comp, &cs) in comp_scale.iter().enumerate().take(nc) {
                rows.push(RowKind::Defect { interval: j, comp });
                scale.push(cs);
            }
        }
        for (comp, &cs) in comp_scale.iter().enumerate().take(6) {
            rows.push(RowKind::Periodic { comp });
            scale.push(cs);
        }
        if l.has_slacks {
            for point in 0..=2 * l.n() {
                rows.push(RowKind::Power { leg: 1, point });
                scale.push(sc.power);
            }
            for point in 0..=2 * l.n_ds {
                rows.push(RowKind::Power { leg: 2, point });
                scale.push(sc.power);
            }
        }
        let n_eq = rows.len();
        for node in 0..=l.n() {
            rows.push(RowKind::LegLength { leg: 1, node });
            scale.push(sc.pos);
        }
        for node in 1..=l.n_ds {
            rows.push(RowKind::LegLength { leg: 2, node });
            scale.push(sc.pos);
        }
        for node in 1..=l.n() {
            rows.push(RowKind::LegForce { leg: 1, node });
            scale.push(sc.force);
        }
        for node in 1..l.n_ds {
            rows.push(RowKind::LegForce { leg: 2, node });
            scale.push(sc.force);
        }
        self.rows = rows;
        self.row_scale = scale;
        self.n_eq = n_eq;
    }

    /// Number of constraint rows.
    pub fn n_rows(&self) -> usize {
        self.rows.len()
    }

    /// The double-support controls' scale factor suited to a start whose double
    /// support lasts `t_ds`: T_DS,ref / t_ds, with T_DS,ref the default guess's, where
    /// that is at least [`DS_CONTROL_FACTOR_MIN`] (1 below, so a double support near
    /// the default guess's keeps the plain scaling), at most [`DS_CONTROL_FACTOR_MAX`].
    /// A control moves ṡ by h·s̈ over an interval of length h = T_DS/N_DS, so with a
    /// short double support (stiff springs: T_DS ≈ 0.012 s at k = 1e5) one scaled unit
    /// of a DS control does little, the reduced Hessian is flat along the DS controls,
    /// and the SQP drifts along them at the step box (warm k = 9.5e4 at alpha = 0 from
    /// 9e4's solution: 205 iterations with factor 1, 82 with the 5.9 this gives).
    pub fn ds_control_factor_for(&self, t_ds: f64) -> f64 {
        let f = self.ds_control_ratio(t_ds);
        if f >= DS_CONTROL_FACTOR_MIN {
            f
        } else {
            1.0
        }
    }

    /// T_DS,ref / t_ds clamped to [1, [`DS_CONTROL_FACTOR_MAX`]] (1 where not finite):
    /// [`Transcription::ds_control_factor_for`] without its dead zone below
    /// [`DS_CONTROL_FACTOR_MIN`]. The SQP's rescaling test compares this with the
    /// factor in use, so a T_DS near the dead zone's edge does not toggle the scaling.
    pub fn ds_control_ratio(&self, t_ds: f64) -> f64 {
        let reference = DEFAULT_TDS_FRACTION * self.step_time;
        let f = reference / t_ds;
        if f.is_finite() {
            f.clamp(1.0, DS_CONTROL_FACTOR_MAX)
        } else {
            1.0
        }
    }

    /// Scale the double-support controls by `factor` × σ_u (see
    /// [`Transcription::ds_control_factor_for`]); `factor` is clamped to
    /// [1, [`DS_CONTROL_FACTOR_MAX`]].
    pub fn set_ds_control_factor(&mut self, factor: f64) {
        let f = if factor.is_finite() {
            factor.clamp(1.0, DS_CONTROL_FACTOR_MAX)
        } else {
            1.0
        };
        self.ds_factor = f;
        for j in 0..self.layout.n_ds {
            let (a, b) = (self.layout.u1(j), self.layout.u2(j));
            self.var_scale[a] = f * self.scales.u;
            self.var_scale[b] = f * self.scales.u;
        }
    }

    /// The double-support controls' scale factor in use.
    pub fn ds_control_factor(&self) -> f64 {
        self.ds_factor
    }

    /// Physical variables from scaled ones.
    pub fn unscale(&self, xs: &[f64]) -> Vec<f64> {
        xs.iter().zip(&self.var_scale).map(|(a, s)| a * s).collect()
    }

    /// Scaled variables from physical ones.
    pub fn scale(&self, x: &[f64]) -> Vec<f64> {
        x.iter().zip(&self.var_scale).map(|(a, s)| a / s).collect()
    }

    /// Interval length of a phase for a given T_DS.
    pub fn h_of<D: Scalar>(&self, phase: Phase, tds: D) -> D {
        match phase {
            Phase::Ds => tds / self.layout.n_ds as f64,
            Phase::Ss => (-tds + self.step_time) / self.layout.n_ss as f64,
        }
    }

    /// d h / d T_DS of a phase.
    pub fn dh_dtds(&self, phase: Phase) -> f64 {
        match phase {
            Phase::Ds => 1.0 / self.layout.n_ds as f64,
            Phase::Ss => -1.0 / self.layout.n_ss as f64,
        }
    }

    // ----- element functions (physical units, generic scalar) -----

    fn defect_ds<D: Scalar>(&self, v: &[D; 19]) -> [D; 8] {
        let za: [D; 8] = std::array::from_fn(|i| v[i]);
        let zb: [D; 8] = std::array::from_fn(|i| v[8 + i]);
        let h = self.h_of(Phase::Ds, v[18]);
        let fa = self.model.rhs_ds(&za, v[16], v[17]);
        let fb = self.model.rhs_ds(&zb, v[16], v[17]);
        std::array::from_fn(|k| zb[k] - za[k] - h * 0.5 * (fa[k] + fb[k]))
    }

    fn defect_ss<D: Scalar>(&self, v: &[D; 14]) -> [D; 6] {
        let za: [D; 6] = std::array::from_fn(|i| v[i]);
        let zb: [D; 6] = std::array::from_fn(|i| v[6 + i]);
        let h = self.h_of(Phase::Ss, v[13]);
        let fa = self.model.rhs_ss(&za, v[12]);
        let fb = self.model.rhs_ss(&zb, v[12]);
        std::array::from_fn(|k| zb[k] - za[k] - h * 0.5 * (fa[k] + fb[k]))
    }

    /// −(h/2)·λᵀ f(z, u) for one node of a DS interval: v = (z(8), u1, u2, T_DS).
    fn defect_ds_node_phi<D: Scalar>(&self, v: &[D; 11], lam: &[f64; 8]) -> D {
        let z: [D; 8] = std::array::from_fn(|i| v[i]);
        let f = self.model.rhs_ds(&z, v[8], v[9]);
        let h = self.h_of(Phase::Ds, v[10]);
        let mut acc = D::from(0.0);
        for k in 0..8 {
            acc += f[k] * lam[k];
        }
        -h * 0.5 * acc
    }

    /// −(h/2)·λᵀ f(z, u) for one node of an SS interval: v = (z(6), u1, T_DS).
    fn defect_ss_node_phi<D: Scalar>(&self, v: &[D; 8], lam: &[f64; 6]) -> D {
        let z: [D; 6] = std::array::from_fn(|i| v[i]);
        let f = self.model.rhs_ss(&z, v[6]);
        let h = self.h_of(Phase::Ss, v[7]);
        let mut acc = D::from(0.0);
        for k in 0..6 {
            acc += f[k] * lam[k];
        }
        -h * 0.5 * acc
    }

    fn periodic<D: Scalar>(&self, v: &[D; 12]) -> [D; 6] {
        let mut c: [D; 6] = std::array::from_fn(|k| v[6 + k] - v[k]);
        c[0] -= self.params.step_length;
        c
    }

    /// Power of a leg at a node: v = (x, y, ẋ, ẏ, s, ṡ).
    fn power_node<D: Scalar>(&self, v: &[D; 6], foot: f64) -> D {
        self.model
            .leg_power(&[v[0], v[1], v[2], v[3]], v[4], v[5], foot)
    }

    /// Power of leg `leg` at the midpoint of a DS interval: v = (z_j(8), z_{j+1}(8), T_DS).
    fn power_mid_ds<D: Scalar>(&self, v: &[D; 17], leg: usize) -> D {
        let za: [D; 8] = std::array::from_fn(|i| v[i]);
        let zb: [D; 8] = std::array::from_fn(|i| v[8 + i]);
        let h = self.h_of(Phase::Ds, v[16]);
        let zero = D::from(0.0);
        let fa = self.model.rhs_ds(&za, zero, zero);
        let fb = self.model.rhs_ds(&zb, zero, zero);
        let com: [D; 4] = std::array::from_fn(|k| hermite_mid(za[k], zb[k], fa[k], fb[k], h));
        let (is, isd) = if leg == 1 { (4, 5) } else { (6, 7) };
        let s = hermite_mid(za[is], zb[is], za[isd], zb[isd], h);
        let sd = (za[isd] + zb[isd]) * 0.5;
        self.model.leg_power(&com, s, sd, self.model.foot_x(leg))
    }

    /// Power of leg 1 at the midpoint of an SS interval: v = (z_j(6), z_{j+1}(6), T_DS).
    fn power_mid_ss<D: Scalar>(&self, v: &[D; 13]) -> D {
        let za: [D; 6] = std::array::from_fn(|i| v[i]);
        let zb: [D; 6] = std::array::from_fn(|i| v[6 + i]);
        let h = self.h_of(Phase::Ss, v[12]);
        let zero = D::from(0.0);
        let fa = self.model.rhs_ss(&za, zero);
        let fb = self.model.rhs_ss(&zb, zero);
        let com: [D; 4] = std::array::from_fn(|k| hermite_mid(za[k], zb[k], fa[k], fb[k], h));
        let s = hermite_mid(za[4], zb[4], za[5], zb[5], h);
        let sd = (za[5] + zb[5]) * 0.5;
        self.model.leg_power(&com, s, sd, self.model.foot_x(1))
    }

    /// J_f residual r_i = sqrt(w_i)·D2_i: v = (s, ṡ) of samples i−1, i, i+1, then T_DS.
    fn jf_residual<D: Scalar>(&self, v: &[D; 7], g0: Phase, g1: Phase) -> D {
        let f0 = self.model.leg_force(v[0], v[1]);
        let f1 = self.model.leg_force(v[2], v[3]);
        let f2 = self.model.leg_force(v[4], v[5]);
        let h0 = self.h_of(g0, v[6]);
        let h1 = self.h_of(g1, v[6]);
        let d2 = ((f2 - f1) / h1 - (f1 - f0) / h0) * 2.0 / (h0 + h1);
        ((h0 + h1) * 0.5).sqrt() * d2
    }

    // ----- assembled evaluations -----

    fn push_element(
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
            ($res:expr, $nout:expr) => {{
                let (idx, val, jac) = $res;
                let jac_slice = jac.as_ref().map(|m| m.as_slice());
                self.push_element(out, row, &idx, &val, jac_slice, $nout);
                row += $nout;
            }};
        }
        for j in 0..l.n() {
            if j < l.n_ds {
                let mut idx = [0usize; 19];
                idx[..8].copy_from_slice(&l.ds_state(j));
                idx[8..16].copy_from_slice(&l.ds_state(j + 1));
                idx[16] = l.u1(j);
                idx[17] = l.u2(j);
                idx[18] = l.tds;
                put!(element!(x, idx, want_jac, |v| self.defect_ds(v)), 8);
            } else {
                let mut idx = [0usize; 14];
                idx[..6].copy_from_slice(&l.ss_state(j));
                idx[6..12].copy_from_slice(&l.ss_state(j + 1));
                idx[12] = l.u1(j);
                idx[13] = l.tds;
                put!(element!(x, idx, want_jac, |v| self.defect_ss(v)), 6);
            }
        }
        {
            let n = l.n();
            let idx = [
                l.z1(0, 0),
                l.z1(0, 1),
                l.z1(0, 2),
                l.z1(0, 3),
                l.z2(0, 0),
                l.z2(0, 1),
                l.z1(n, 0),
                l.z1(n, 1),
                l.z1(n, 2),
                l.z1(n, 3),
                l.z1(n, 4),
                l.z1(n, 5),
            ];
            put!(element!(x, idx, want_jac, |v| self.periodic(v)), 6);
        }
        if l.has_slacks {
            for leg in [1usize, 2] {
                let n_int = if leg == 1 { l.n() } else { l.n_ds };
                let foot = self.model.foot_x(leg);
                for pt in 0..=2 * n_int {
                    let (pp, pm) = if leg == 1 {
                        (l.p1(pt, false), l.p1(pt, true))
                    } else {
                        (l.p2(pt, false), l.p2(pt, true))
                    };
                    if pt % 2 == 0 {
                        let node = pt / 2;
                        let (is, isd) = if leg == 1 {
                            (l.z1(node, 4), l.z1(node, 5))
                        } else {
                            (l.z2(node, 0), l.z2(node, 1))
                        };
                        let idx = [
                            l.z1(node, 0),
                            l.z1(node, 1),
                            l.z1(node, 2),
                            l.z1(node, 3),
                            is,
                            isd,
                            pp,
                            pm,
                        ];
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
                            idx[..8].copy_from_slice(&l.ds_state(j));
                            idx[8..16].copy_from_slice(&l.ds_state(j + 1));
                            idx[16] = l.tds;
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
                            idx[..6].copy_from_slice(&l.ss_state(j));
                            idx[6..12].copy_from_slice(&l.ss_state(j + 1));
                            idx[12] = l.tds;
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
        for i in 1..k - 1 {
            let (a0, a1) = l.force_sample(i - 1);
            let (b0, b1) = l.force_sample(i);
            let (c0, c1) = l.force_sample(i + 1);
            let idx = [a0, a1, b0, b1, c0, c1, l.tds];
            let (g0, g1) = (l.gap_phase(i - 1), l.gap_phase(i));
            let (idx, val, j) = element!(x, idx, want, |v| [self.jf_residual(v, g0, g1)]);
            r.push(val[0]);
            if let (Some(e), Some(j)) = (entries.as_deref_mut(), j) {
                for (a, &col) in idx.iter().enumerate() {
                    e.push(i - 1, col, j[a] * self.var_scale[col]);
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
        // a·JᵀJ, banded: the entries of each residual row are consecutive (7 per row)
        for (vals, cols) in e.vals.chunks(7).zip(e.cols.chunks(7)) {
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
        let l = &self.layout;
        out.start();
        // physical multiplier of row r: λ̃_r / σ_r
        let lp = |r: usize| lam[r] / self.row_scale[r];
        let mut row = 0;
        for j in 0..l.n() {
            if j < l.n_ds {
                let lam8: [f64; 8] = std::array::from_fn(|k| lp(row + k));
                for node in [j, j + 1] {
                    let mut idx = [0usize; 11];
                    idx[..8].copy_from_slice(&l.ds_state(node));
                    idx[8] = l.u1(j);
                    idx[9] = l.u2(j);
                    idx[10] = l.tds;
                    let (idx, h) = element_hessian!(x, idx, |v| self.defect_ds_node_phi(v, &lam8));
                    self.push_psd(out, &idx, h);
                }
                row += 8;
            } else {
                let lam6: [f64; 6] = std::array::from_fn(|k| lp(row + k));
                for node in [j, j + 1] {
                    let mut idx = [0usize; 8];
                    idx[..6].copy_from_slice(&l.ss_state(node));
                    idx[6] = l.u1(j);
                    idx[7] = l.tds;
                    let (idx, h) = element_hessian!(x, idx, |v| self.defect_ss_node_phi(v, &lam6));
                    self.push_psd(out, &idx, h);
                }
                row += 6;
            }
        }
        row += 6; // periodicity is linear
        if l.has_slacks {
            for leg in [1usize, 2] {
                let n_int = if leg == 1 { l.n() } else { l.n_ds };
                let foot = self.model.foot_x(leg);
                for pt in 0..=2 * n_int {
                    let mu = lp(row);
                    row += 1;
                    if pt % 2 == 0 {
                        let node = pt / 2;
                        let (is, isd) = if leg == 1 {
                            (l.z1(node, 4), l.z1(node, 5))
                        } else {
                            (l.z2(node, 0), l.z2(node, 1))
                        };
                        let idx = [
                            l.z1(node, 0),
                            l.z1(node, 1),
                            l.z1(node, 2),
                            l.z1(node, 3),
                            is,
                            isd,
                        ];
                        let (idx, h) = element_hessian!(x, idx, |v| self.power_node(v, foot) * mu);
                        self.push_psd(out, &idx, h);
                    } else {
                        let j = pt / 2;
                        if j < l.n_ds {
                            let mut idx = [0usize; 17];
                            idx[..8].copy_from_slice(&l.ds_state(j));
                            idx[8..16].copy_from_slice(&l.ds_state(j + 1));
                            idx[16] = l.tds;
                            let (idx, h) =
                                element_hessian!(x, idx, |v| self.power_mid_ds(v, leg) * mu);
                            self.push_psd(out, &idx, h);
                        } else {
                            let mut idx = [0usize; 13];
                            idx[..6].copy_from_slice(&l.ss_state(j));
                            idx[6..12].copy_from_slice(&l.ss_state(j + 1));
                            idx[12] = l.tds;
                            let (idx, h) = element_hessian!(x, idx, |v| self.power_mid_ss(v) * mu);
                            self.push_psd(out, &idx, h);
                        }
                    }
                }
            }
        }
        let lmax = self.params.l_max;
        for (leg, nodes) in [(1usize, 0..=l.n()), (2, 1..=l.n_ds)] {
            let foot = self.model.foot_x(leg);
            for node in nodes {
                let mu = lp(row);
                row += 1;
                let idx = [l.z1(node, 0), l.z1(node, 1)];
                let (idx, h) =
                    element_hessian!(x, idx, |v| (self.model.leg_length(v[0], v[1], foot) - lmax)
                        * mu);
                self.push_psd(out, &idx, h);
            }
        }
        for (leg, nodes) in [(1usize, 1..=l.n()), (2, 1..=l.n_ds.saturating_sub(1))] {
            for node in nodes {
                if leg == 2 && node >= l.n_ds {
                    continue;
                }
                let mu = lp(row);
                row += 1;
                let idx = if leg == 1 {
                    [l.z1(node, 4), l.z1(node, 5)]
                } else {
                    [l.z2(node, 0), l.z2(node, 1)]
                };
                let (idx, h) = element_hessian!(x, idx, |v| -self.model.leg_force(v[0], v[1]) * mu);
                self.push_psd(out, &idx, h);
            }
        }
        debug_assert_eq!(row, self.n_rows());
        if l.has_slacks {
            // J_w is bilinear in T_DS and the slacks: exact entries, or zero (same pattern)
            // in the convexified model: the slacks have no curvature of their own, so no
            // PSD completion of this coupling exists short of a huge T_DS curvature.
            let w = (1.0 - self.params.alpha) / self.scales.obj;
            let (bp, bm) = (self.params.b_pos, self.params.b_neg);
            let mut coef = vec![0.0; l.n_var];
            for leg in [1usize, 2] {
                let n_int = if leg == 1 { l.n() } else { l.n_ds };
                for j in 0..n_int {
                    let dh = self.dh_dtds(l.phase(j)) / 6.0;
                    for (pt, wt) in [(2 * j, 1.0), (2 * j + 1, 4.0), (2 * j + 2, 1.0)] {
                        let (ip, im) = if leg == 1 {
                            (l.p1(pt, false), l.p1(pt, true))
                        } else {
                            (l.p2(pt, false), l.p2(pt, true))
                        };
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
        let a = self.params.alpha;
        if a > 0.0 {
            let r = self.jf_residuals(xs, None);
            let jf = Self::jf_from_residuals(&r);
            let k = l.n_force_samples();
            for i in 1..k - 1 {
                let (a0, a1) = l.force_sample(i - 1);
                let (b0, b1) = l.force_sample(i);
                let (c0, c1) = l.force_sample(i + 1);
                let idx = [a0, a1, b0, b1, c0, c1, l.tds];
                let (g0, g1) = (l.gap_phase(i - 1), l.gap_phase(i));
                let wgt = a / self.scales.obj * r[i - 1] / jf;
                let (idx, h) = element_hessian!(x, idx, |v| self.jf_residual(v, g0, g1) * wgt);
                self.push_psd(out, &idx, h);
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
