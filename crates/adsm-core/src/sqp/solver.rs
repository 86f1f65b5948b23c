//! The SQP solver bound to one transcription: the scaled bounds, the J_f scales, the
//! counters of the run, and the subproblem solvers it uses.

use super::info::SolveInfo;
use super::settings::Settings;
use crate::qp::{default_chain, SolverChain};
use crate::transcription::{Transcription, JF_EPS};

/// The SQP solver bound to one transcription.
pub(crate) struct Sqp<'a> {
    pub(super) tr: &'a Transcription,
    pub(super) settings: &'a Settings,
    pub(super) fixed: Vec<bool>,
    pub(super) lo_s: Vec<f64>,
    pub(super) hi_s: Vec<f64>,
    /// J_f residual scale (N/s^1.5): r̂ = r / jf_ref.
    pub(super) jf_ref: f64,
    /// Objective weight of the cone's τ (scaled).
    pub(super) cone_w: f64,
    /// √ε of J_f in the scale of r̂.
    pub(super) sqrt_eps: f64,
    pub(super) info: SolveInfo,
    pub(super) stop_for_rescale: bool,
    /// Builds each subproblem structure's solvers.
    pub(super) qp_chain: SolverChain,
}

impl<'a> Sqp<'a> {
    /// Prepare for `tr`.
    pub(crate) fn new(tr: &'a Transcription, settings: &'a Settings) -> Sqp<'a> {
        let lo_s: Vec<f64> = tr
            .lo
            .iter()
            .zip(&tr.var_scale)
            .map(|(l, s)| l / s)
            .collect();
        let hi_s: Vec<f64> = tr
            .hi
            .iter()
            .zip(&tr.var_scale)
            .map(|(h, s)| h / s)
            .collect();
        let fixed = lo_s.iter().zip(&hi_s).map(|(l, h)| l == h).collect();
        let p = &tr.params;
        let jf_ref = p.weight() / tr.step_time.powf(1.5);
        Sqp {
            tr,
            settings,
            fixed,
            lo_s,
            hi_s,
            jf_ref,
            cone_w: p.alpha * jf_ref / tr.scales.obj,
            sqrt_eps: JF_EPS.sqrt() / jf_ref,
            info: SolveInfo::default(),
            stop_for_rescale: false,
            qp_chain: default_chain,
        }
    }

    /// Let the run stop ([`super::Stop::Rescale`]) once T_DS has moved so far that the
    /// double-support controls' scale of [`Transcription::ds_control_factor_for`]
    /// differs from the one in use by more than 2×, after at least 10 iterations.
    pub(crate) fn stop_for_rescale(mut self, yes: bool) -> Self {
        self.stop_for_rescale = yes;
        self
    }

    /// Solve the subproblems with the solvers `chain` builds (default:
    /// [`crate::qp::default_chain`]).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) fn with_qp_chain(mut self, chain: SolverChain) -> Self {
        self.qp_chain = chain;
        self
    }
}
