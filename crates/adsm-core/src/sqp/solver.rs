//! The SQP solver bound to one transcription: the scaled problem (bounds, counted
//! evaluations, the run's counters; `crate::nlp`), the J_f scales, and the subproblem
//! solvers it uses.

use crate::nlp::{JfScales, Method, ScaledProblem, Settings};
use crate::qp::{default_chain, SolverChain};
use crate::transcription::Transcription;

/// The SQP solver bound to one transcription.
pub(crate) struct Sqp<'a> {
    /// The scaled problem, with the run's counters.
    pub(super) nlp: ScaledProblem<'a>,
    pub(super) settings: &'a Settings,
    /// J_f's scales of the cone model.
    pub(super) jf: JfScales,
    pub(super) stop_for_rescale: bool,
    /// The warm multipliers also start the first subproblem of each structure.
    pub(super) seed_subproblems: bool,
    /// Builds each subproblem structure's solvers.
    pub(super) qp_chain: SolverChain,
    /// The largest step box on this mesh (see [`mesh_box`]).
    pub(super) trust_box: f64,
}

/// Single-support intervals of the default mesh (20, 40), where the step box is
/// `Settings::trust_box` itself.
const BOX_MESH_REF: f64 = 40.0;

/// The largest step box on a mesh with `n_ss` single-support intervals:
/// `trust_box`·max(1, n_ss/40). With a fixed box, 17 of the 29 steps at (40, 80) ended
/// on it with the exact model in use; the likely reason is that J_w's Simpson weights
/// and the defects' interval lengths shrink like 1/N, so the curvature per scaled
/// variable falls and the model's steps grow on a finer mesh. Measured (1.25 m/s Fig. 4 case, cold, box 10 at (20, 40): 15 SQP
/// iterations): (40, 80) 29 → 19 iterations, (80, 160) 60 → 31, same J; coarser meshes
/// keep the box (10 at (10, 20): 9 iterations, 20 would take 11).
pub(super) fn mesh_box(trust_box: f64, n_ss: usize) -> f64 {
    trust_box * (n_ss as f64 / BOX_MESH_REF).max(1.0)
}

impl<'a> Sqp<'a> {
    /// Prepare for `tr`.
    pub(crate) fn new(tr: &'a Transcription, settings: &'a Settings) -> Sqp<'a> {
        let nlp = ScaledProblem::new(tr, settings, Method::Sqp);
        Sqp {
            jf: nlp.jf_scales(),
            trust_box: mesh_box(settings.trust_box, nlp.n_single_support()),
            nlp,
            settings,
            stop_for_rescale: false,
            seed_subproblems: false,
            qp_chain: default_chain,
        }
    }

    /// Let the run stop ([`crate::nlp::Stop::Rescale`]) once T_DS has moved so far that the
    /// double-support controls' scale of [`Transcription::ds_control_factor_for`]
    /// differs from the one in use by more than 2×, after at least 10 iterations.
    pub(crate) fn stop_for_rescale(mut self, yes: bool) -> Self {
        self.stop_for_rescale = yes;
        self
    }

    /// Start the first subproblem of each structure from the warm multipliers, for a
    /// warm start from another solution (not for the restarts after a rescale, whose
    /// multipliers come from an unfinished run). Over the warm points of
    /// `benches/compare_ipopt.py`, every J the same: interior-point iterations
    /// 1512 → 1483 (damping), 1946 → 1893 (weight), 72 → 56 (Fig. 4), 1669 → 1703 at
    /// k ≥ 4e4 (stiffness), the long alpha = 0 paths below it other paths.
    pub(crate) fn seed_subproblems(mut self, yes: bool) -> Self {
        self.seed_subproblems = yes;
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

#[cfg(test)]
mod tests {
    use super::mesh_box;

    #[test]
    fn the_step_box_grows_with_the_mesh_above_the_default() {
        assert_eq!(mesh_box(10.0, 40), 10.0);
        assert_eq!(mesh_box(10.0, 20), 10.0);
        assert_eq!(mesh_box(10.0, 80), 20.0);
        assert_eq!(mesh_box(10.0, 160), 40.0);
    }
}
