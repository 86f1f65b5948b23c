//! The solver chain of a subproblem structure.

use super::active_set::ActiveSetQp;
use super::clarabel::ClarabelQp;
use super::interior_point::InteriorPointQp;
use super::solver::{QpSetup, QpSolver};

/// The chain in use: the active-set solve where the structure allows it and rounds
/// are set, the bound-eliminating interior point, then Clarabel (for what the
/// interior point gives up).
pub(crate) fn default_chain(setup: &QpSetup) -> Vec<Box<dyn QpSolver>> {
    let mut chain: Vec<Box<dyn QpSolver>> = Vec::new();
    if let (Some(lay), true) = (setup.layout, setup.active_set_rounds > 0) {
        chain.push(Box::new(ActiveSetQp::new(
            lay.clone(),
            setup.active_set_rounds,
        )));
    }
    if let Some(ip) = InteriorPointQp::new(setup) {
        chain.push(Box::new(ip));
    }
    chain.push(Box::new(ClarabelQp::new(setup)));
    chain
}
