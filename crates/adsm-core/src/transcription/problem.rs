//! The discretized problem: parameters, layout, scales and bounds, and the
//! double-support controls' scale factor.

use super::element_list::{element_list, jf_list, JfElement, ModelRows, Placed};
use super::layout::{Layout, Phase, RowKind};
use super::scaling::Scales;
use super::shape::Shape;
use crate::model::{Contact, Free, LegVar, ModelScales, Role, WalkingModel, FREE_K_RANGE};
use crate::model::{Model, Scalar};
use crate::params::Params;
use std::sync::Arc;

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

/// Regularization of J_f = sqrt(Σ w·D2² + ε) (N²/s³), docs/formulation.md §4.
pub const JF_EPS: f64 = 1.0;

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
    /// The constraint elements in row order (`element_list.rs`).
    pub elements: Vec<Placed>,
    /// J_f's residuals (`element_list.rs`).
    pub jf_elements: Vec<JfElement>,
    /// The walking model.
    pub walking: Arc<dyn WalkingModel>,
    /// Whether the elements are the paper's model's hand-written ones (else the
    /// generic path, `generic.rs`).
    pub fast: bool,
    /// What the generic path reads of the problem.
    pub shape: Shape,
    /// The model's (k, c) as its equations read them.
    pub model_kc: (f64, f64),
    /// The double-support controls' scale factor (σ = factor·σ_u), exactly as set.
    pub(super) ds_factor: f64,
}

/// A transcription's variable scales and physical bounds, built with its layout.
struct Bounds {
    var_scale: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

/// The paper's model's constants of `p` (its fast path's).
fn adsm_model(p: &Params) -> Model {
    Model::new(p.mass, p.gravity, p.k, p.c, p.step_length, p.l_max)
}

impl Transcription {
    /// Transcribe the problem `p` (assumed validated) for its model.
    pub fn new(p: &Params) -> Transcription {
        Self::with_model(p, p.model.walking())
    }

    /// Transcribe `p` for the model `walking` (which need not be one of
    /// [`ModelKind`](crate::model::ModelKind)'s: the seam's own tests plug in others).
    pub fn with_model(p: &Params, walking: Arc<dyn WalkingModel>) -> Transcription {
        if walking.fast_path() {
            Self::new_fast(p, walking)
        } else {
            Self::new_generic(p, walking)
        }
    }

    /// The paper's model on its hand-written path.
    fn new_fast(p: &Params, walking: Arc<dyn WalkingModel>) -> Transcription {
        let layout = Layout::new(p.mesh.n_ds, p.mesh.n_ss, p.alpha < 1.0);
        let scales = Scales::new(p);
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
        // Heel strike of leg 1 and toe-off of leg 2 at rest (docs/formulation.md §3).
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
        let rows = ModelRows::adsm(&scales);
        let bounds = Bounds { var_scale, lo, hi };
        Self::assemble(p, walking, layout, scales, bounds, &rows, true)
    }

    /// A model on the generic path: the layout, scales and bounds from its variables.
    fn new_generic(p: &Params, walking: Arc<dyn WalkingModel>) -> Transcription {
        let w = walking.as_ref();
        let scales = Scales::new(p);
        let msc = Shape::model_scales(p);
        let (vars, controls) = (w.leg_vars(&msc), w.leg_controls(&msc));
        let slacks = p.alpha < 1.0 && w.has_power();
        let layout = Layout::with_shape(
            p.mesh.n_ds,
            p.mesh.n_ss,
            slacks,
            vars.len(),
            controls.len(),
            w.free_params().len(),
        );
        let step_time = p.step_time();
        let nv = layout.n_var;
        let (n, n_ds) = (layout.n(), layout.n_ds);
        let mut var_scale = vec![1.0; nv];
        let mut lo = vec![f64::NEG_INFINITY; nv];
        let mut hi = vec![f64::INFINITY; nv];
        let com_scales = [scales.pos, scales.pos, scales.vel, scales.vel];
        for node in 0..=n {
            for (k, &sc) in com_scales.iter().enumerate() {
                var_scale[layout.z1(node, k)] = sc;
            }
            // Safety bounds that no gait reaches: keep iterates physical.
            lo[layout.z1(node, 1)] = 0.3 * p.l_max;
            hi[layout.z1(node, 1)] = p.l_max;
        }
        for (leg, nodes) in [(1, 0..=n), (2, 0..=n_ds)] {
            for node in nodes {
                for (k, v) in vars.iter().enumerate() {
                    let i = layout.leg_var(leg, node, k);
                    var_scale[i] = v.scale;
                    lo[i] = v.lo;
                    hi[i] = v.hi;
                    let fixed = match (leg, node) {
                        (1, 0) => v.at_touchdown,
                        (2, nd) if nd == n_ds => v.at_toe_off,
                        _ => None,
                    };
                    if let Some(f) = fixed {
                        lo[i] = f;
                        hi[i] = f;
                    }
                }
            }
        }
        for (leg, n_int) in [(1, n), (2, n_ds)] {
            for j in 0..n_int {
                for (k, u) in controls.iter().enumerate() {
                    var_scale[layout.control(leg, j, k)] = u.scale;
                }
            }
        }
        var_scale[layout.tds] = scales.tds;
        lo[layout.tds] = 0.005;
        hi[layout.tds] = 0.9 * step_time;
        for (k, which) in w.free_params().iter().enumerate() {
            let i = layout.free(k);
            (var_scale[i], lo[i], hi[i]) = match which {
                Free::K => (p.k, FREE_K_RANGE.0, FREE_K_RANGE.1),
                Free::L0 => (0.1, 0.5, p.l_max),
            };
        }
        if layout.has_slacks {
            for i in layout.p1(0, false)..nv {
                var_scale[i] = scales.power;
                lo[i] = 0.0;
            }
        }
        let rows = Self::generic_rows(w, &msc, &scales, &vars);
        let bounds = Bounds { var_scale, lo, hi };
        Self::assemble(p, walking, layout, scales, bounds, &rows, false)
    }

    /// The transcription of `p` from its layout, scales, variable bounds and rows, on
    /// the fast path or the generic one.
    fn assemble(
        p: &Params,
        walking: Arc<dyn WalkingModel>,
        layout: Layout,
        scales: Scales,
        bounds: Bounds,
        rows: &ModelRows,
        fast: bool,
    ) -> Transcription {
        let mut t = Transcription {
            params: p.clone(),
            model: adsm_model(p),
            layout,
            scales,
            step_time: p.step_time(),
            var_scale: bounds.var_scale,
            lo: bounds.lo,
            hi: bounds.hi,
            rows: Vec::new(),
            row_scale: Vec::new(),
            n_eq: 0,
            elements: Vec::new(),
            jf_elements: Vec::new(),
            model_kc: walking.theta(p.k, p.c),
            shape: Shape::of(p, walking.as_ref()),
            walking,
            fast,
            ds_factor: 1.0,
        };
        t.build_rows(rows);
        t
    }

    /// A generic model's rows: defects of the CoM and the state variables of each leg
    /// on the ground, its periodic components, its boundary rows.
    fn generic_rows(
        w: &dyn WalkingModel,
        msc: &ModelScales,
        sc: &Scales,
        vars: &[LegVar],
    ) -> ModelRows {
        let com = [sc.pos, sc.pos, sc.vel, sc.vel];
        let states: Vec<f64> = vars
            .iter()
            .filter(|v| v.role == Role::State)
            .map(|v| v.scale)
            .collect();
        let defects = |legs: usize| {
            let mut d = com.to_vec();
            for _ in 0..legs {
                d.extend(&states);
            }
            d
        };
        let periodic_com = w.periodic_com();
        let mut periodic: Vec<(usize, f64)> = (0..4)
            .filter(|&k| periodic_com[k])
            .map(|k| (k, com[k]))
            .collect();
        periodic.extend(vars.iter().enumerate().map(|(k, v)| (4 + k, v.scale)));
        ModelRows {
            fast: false,
            defect_scales: [defects(2), defects(1)],
            periodic,
            force_rows: w.force_row(),
            boundary: w
                .boundary_rows(msc)
                .iter()
                .map(|b| {
                    let leg = if b.at == Contact::Touchdown { 1 } else { 2 };
                    (b.id, leg, b.equality, b.scale, b.unit == "N")
                })
                .collect(),
        }
    }

    /// Row kinds, scales and the equality count from the element list.
    fn build_rows(&mut self, model_rows: &ModelRows) {
        let list = element_list(&self.layout, model_rows, &self.scales);
        self.rows.clear();
        self.row_scale.clear();
        for p in &list {
            self.rows.extend(&p.kinds);
            self.row_scale.extend(&p.scales);
        }
        self.n_eq = list.iter().filter(|p| p.equality).map(|p| p.n_rows()).sum();
        self.elements = list;
        self.jf_elements = jf_list(&self.layout, model_rows.fast);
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
}
