//! Clarabel's interior-point method as a [`QpSolver`].

use super::solver::{QpProblem, QpSetup, QpSolution, QpSolver, QpStatus};
use super::working_set::ActiveSet;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Clarabel on one subproblem structure, its solver (symbolic factorization and
/// equilibration) reused across iterations where only values change.
pub(crate) struct ClarabelQp {
    cones: Vec<SupportedConeT<f64>>,
    settings: DefaultSettings<f64>,
    solver: Option<DefaultSolver<f64>>,
}

impl ClarabelQp {
    /// Clarabel for the cones and tolerances of `setup`.
    pub(crate) fn new(setup: &QpSetup) -> ClarabelQp {
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(setup.max_iter)
            .tol_gap_abs(setup.tol)
            .tol_gap_rel(setup.tol)
            .tol_feas(setup.tol)
            .build()
            .expect("valid Clarabel settings");
        ClarabelQp {
            cones: setup.cones.to_vec(),
            settings,
            solver: None,
        }
    }
}

fn status(s: SolverStatus) -> QpStatus {
    match s {
        SolverStatus::Solved => QpStatus::Solved,
        SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
        SolverStatus::PrimalInfeasible
        | SolverStatus::DualInfeasible
        | SolverStatus::AlmostPrimalInfeasible
        | SolverStatus::AlmostDualInfeasible => QpStatus::Infeasible,
        SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::Limit,
        SolverStatus::NumericalError => QpStatus::NumericalError,
        _ => QpStatus::Failed,
    }
}

impl QpSolver for ClarabelQp {
    fn solve(&mut self, qp: &QpProblem, _guess: Option<&ActiveSet>) -> QpSolution {
        // Reuse the solver: only values change. A fresh solver is built on first use
        // and whenever the reused one does not solve.
        let mut reused = false;
        if let Some(solver) = self.solver.as_mut() {
            let ok = solver.update_P(&qp.p.nzval).is_ok()
                && solver.update_q(qp.q).is_ok()
                && solver.update_A(&qp.a.nzval).is_ok()
                && solver.update_b(qp.b).is_ok();
            if ok {
                solver.solve();
                reused = matches!(
                    solver.solution.status,
                    SolverStatus::Solved | SolverStatus::AlmostSolved
                );
            }
        }
        if !reused {
            match DefaultSolver::new(qp.p, qp.q, qp.a, qp.b, &self.cones, self.settings.clone()) {
                Ok(mut s) => {
                    s.solve();
                    self.solver = Some(s);
                }
                Err(_) => {
                    return QpSolution {
                        status: QpStatus::NumericalError,
                        x: vec![f64::NAN; qp.a.n],
                        z: vec![0.0; qp.a.m],
                        s: Vec::new(),
                        iterations: 0,
                        active: None,
                        kkt_factorizations: 0,
                    }
                }
            }
        }
        let sol = &self.solver.as_ref().expect("solver built above").solution;
        QpSolution {
            status: status(sol.status),
            x: sol.x.clone(),
            z: sol.z.clone(),
            s: sol.s.clone(),
            iterations: sol.iterations,
            active: None,
            kkt_factorizations: 0,
        }
    }
}
