//! What the SQP carries from one iteration to the next: the iterate and its
//! multipliers, the globalization's memory, the evaluations and the reused
//! structures.

use super::solver::Sqp;
use crate::convexify::Convexifier;
use crate::linalg::Entries;
use crate::nlp::{ConstraintEval, Kkt, NormModel};
use crate::qp::{ActiveSet, Subproblem};

/// The iterate, its multipliers and the memory of the globalization.
pub(super) struct Iterate {
    /// Scaled variables.
    pub xs: Vec<f64>,
    /// Scaled row multipliers.
    pub lam: Vec<f64>,
    /// Scaled net bound multipliers.
    pub zb: Vec<f64>,
    /// Started from given multipliers (then the first point may pass the KKT test).
    pub warm: bool,
    /// Iterations begun.
    pub iter: usize,
    /// Merit penalty ν.
    pub nu: f64,
    /// Step box (scaled).
    pub radius: f64,
    /// This iterate is retried with the clipped fallback model.
    pub retry_clipped: bool,
    /// KKT measures at the last evaluated point.
    pub last_kkt: Kkt,
    /// Successive steps below 1e-14.
    pub stall: usize,
    /// The active set guessed for the next subproblem: a warm start's multipliers,
    /// then each subproblem's own.
    pub active: Option<ActiveSet>,
    /// Successive tiny steps from active-set subproblems.
    pub active_set_stalls: usize,
    /// The point, objective gradient and Jacobian values before the last accepted
    /// step (alpha = 0 only: the secant correction reads it).
    pub last_step: Option<(Vec<f64>, Vec<f64>, Vec<f64>)>,
}

/// Values and derivatives at the iterate.
#[derive(Default)]
pub(super) struct Evaluation {
    /// Constraints and Jacobian.
    pub ev: ConstraintEval,
    /// J_f's residual Jacobian, scaled by 1/jf_ref.
    pub jr: Entries,
    /// Gradient of the work term alone (the cone model carries J_f).
    pub grad_w: Vec<f64>,
    /// J_f's residuals r̂ = r/jf_ref (alpha > 0).
    pub r_hat: Vec<f64>,
    /// Gradient of the whole objective.
    pub grad_full: Vec<f64>,
}

/// Structures reused across iterations.
#[derive(Default)]
pub(super) struct Workspace {
    /// Lagrangian Hessian entries.
    pub hess: Entries,
    /// J_f's exact second-order model.
    pub norm: NormModel,
    /// The convexification (built at the first iteration).
    pub convex: Option<Convexifier>,
    /// The secant-corrected model's entries.
    pub secant_entries: Entries,
    /// Its lift row.
    pub secant_row: Vec<f64>,
    /// All columns 0..n (the secant lift row's pattern).
    pub all_cols: Vec<usize>,
}

/// Which subproblem structure a model needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum QpKind {
    /// J_f by its exact quadratic (lifted variable where alpha > 0).
    Quadratic = 0,
    /// J_f as the second-order cone of its linearization (clipped model, alpha > 0).
    Cone = 1,
    /// The clipped model with its secant correction (alpha = 0).
    Secant = 2,
}

/// The subproblem structures, plain and elastic, of each kind (built on first use).
#[derive(Default)]
pub(super) struct Subproblems {
    plain: [Option<Subproblem>; 3],
    elastic: [Option<Subproblem>; 3],
}

impl Subproblems {
    /// The structure of `kind`, plain or elastic.
    pub(super) fn slot(&mut self, kind: QpKind, elastic: bool) -> &mut Option<Subproblem> {
        if elastic {
            &mut self.elastic[kind as usize]
        } else {
            &mut self.plain[kind as usize]
        }
    }
}

impl Sqp<'_> {
    /// The first iterate: `xs` clipped to the bounds, the warm multipliers where
    /// their lengths fit.
    pub(super) fn start(&self, mut xs: Vec<f64>, warm0: Option<(Vec<f64>, Vec<f64>)>) -> Iterate {
        let nlp = &self.nlp;
        let n = xs.len();
        let m = nlp.n_rows();
        for (i, x) in xs.iter_mut().enumerate() {
            *x = x.clamp(nlp.lo[i], nlp.hi[i]);
        }
        let warm0 = warm0.filter(|(l, z)| l.len() == m && z.len() == n);
        let warm = warm0.is_some();
        let (lam, zb) = warm0.unwrap_or_else(|| (vec![0.0; m], vec![0.0; n]));
        let active: Option<ActiveSet> = warm.then(|| ActiveSet {
            rows: lam[nlp.n_eq..].iter().map(|&l| l > 0.0).collect(),
            bounds: zb
                .iter()
                .zip(&nlp.fixed)
                .map(|(&z, &fixed)| (!fixed) as i8 * ((z > 0.0) as i8 - (z < 0.0) as i8))
                .collect(),
        });
        Iterate {
            xs,
            lam,
            zb,
            warm,
            iter: 0,
            nu: 1.0,
            radius: self.trust_box,
            retry_clipped: false,
            last_kkt: Kkt::UNKNOWN,
            stall: 0,
            active,
            active_set_stalls: 0,
            last_step: None,
        }
    }

    /// A workspace for `n` variables.
    pub(super) fn workspace(&self, n: usize) -> Workspace {
        Workspace {
            secant_row: vec![0.0; n],
            all_cols: (0..n).collect(),
            ..Workspace::default()
        }
    }
}

/// Count one subproblem solve.
pub(super) fn note_qp(info: &mut crate::nlp::SolveInfo, qp: &crate::qp::QpResult) {
    info.qp_solves += 1;
    info.qp_iterations += qp.iterations as u64;
    info.active_set_solves += qp.on_active_set as usize;
    info.kkt_factorizations += qp.kkt_factorizations as u64;
    info.times.active_set += qp.active_set_time;
}
