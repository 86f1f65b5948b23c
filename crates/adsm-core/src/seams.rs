//! Tests of the seams: a second subproblem solver and a second form of the leg law,
//! each used in a whole SQP run, reach the optimum the ones in use reach.

use crate::guess::default_guess;
use crate::model::LegLaw;
use crate::params::Params;
use crate::qp::{
    default_chain, ActiveSet, ClarabelQp, QpProblem, QpSetup, QpSolution, QpSolver, SolverChain,
};
use crate::sqp::{Settings, Sqp};
use crate::transcription::Transcription;

/// A second solver behind the seam: every subproblem to Clarabel, never the
/// active set.
struct ClarabelOnly(ClarabelQp);

impl QpSolver for ClarabelOnly {
    fn solve(&mut self, qp: &QpProblem, _guess: Option<&ActiveSet>) -> QpSolution {
        self.0.solve(qp, None)
    }
}

fn clarabel_only(setup: &QpSetup) -> Vec<Box<dyn QpSolver>> {
    vec![Box::new(ClarabelOnly(ClarabelQp::new(setup)))]
}

/// The SQP reaches the same optimum with the active-set solve and without it.
#[test]
fn a_second_qp_solver_reaches_the_same_optimum() {
    let p = Params::builder().mesh(10, 20).build().unwrap();
    let st = Settings::default();
    let tr = Transcription::new(&p);
    let run = |chain: SolverChain| {
        let xs = tr.scale(&default_guess(&tr));
        Sqp::new(&tr, &st).with_qp_chain(chain).run(xs, None)
    };
    let (a, b) = (run(default_chain), run(clarabel_only));
    assert!(a.stop.status().is_success() && b.stop.status().is_success());
    assert!(a.info.active_set_solves > 0);
    assert_eq!(b.info.active_set_solves, 0);
    let (fa, fb) = (tr.objective(&a.xs).0, tr.objective(&b.xs).0);
    assert!((fa - fb).abs() <= 1e-6 * fa.abs(), "{fa} vs {fb}");
    let dx =
        a.xs.iter()
            .zip(&b.xs)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(dx < 1e-3, "points differ by {dx}");
}

/// The SQP reaches Clarabel's optimum when every subproblem goes to the
/// bound-eliminating interior point first (no active-set solve), at alpha > 0 (with
/// J_f's cone in the clipped iterations) and at alpha = 0.
#[test]
fn the_bound_eliminating_interior_point_reaches_clarabels_optimum() {
    fn ip_first(setup: &QpSetup) -> Vec<Box<dyn QpSolver>> {
        let no_active_set = QpSetup {
            active_set_rounds: 0,
            ..*setup
        };
        default_chain(&no_active_set)
    }
    for alpha in [2.2e-4, 0.0] {
        let p = Params::builder()
            .mesh(10, 20)
            .alpha(alpha)
            .c(if alpha == 0.0 { 100.0 } else { 2e4 })
            .build()
            .unwrap();
        let st = Settings::default();
        let tr = Transcription::new(&p);
        let run = |chain: SolverChain| {
            let xs = tr.scale(&default_guess(&tr));
            Sqp::new(&tr, &st).with_qp_chain(chain).run(xs, None)
        };
        let (a, b) = (run(ip_first), run(clarabel_only));
        assert!(a.stop.status().is_success() && b.stop.status().is_success());
        assert_eq!(a.info.active_set_solves, 0);
        let (fa, fb) = (tr.objective(&a.xs).0, tr.objective(&b.xs).0);
        assert!(
            (fa - fb).abs() <= 1e-6 * fa.abs(),
            "alpha {alpha}: {fa} vs {fb}"
        );
    }
}

/// A transcription whose leg law is the other form reaches the same optimum: the
/// law is the model's only source of the leg force and its derivatives.
#[test]
fn the_other_form_reaches_the_same_optimum() {
    let p = Params::builder().mesh(10, 20).build().unwrap();
    let st = Settings::default();
    let run = |law: Option<LegLaw>| {
        let mut tr = Transcription::new(&p);
        if let Some(law) = law {
            tr.model.law = law;
        }
        let xs = tr.scale(&default_guess(&tr));
        let out = Sqp::new(&tr, &st).run(xs, None);
        (out.stop.status(), tr.objective(&out.xs).0)
    };
    let (sa, fa) = run(None);
    let (sb, fb) = run(Some(LegLaw::HuntCrossleyExpanded { k: p.k, c: p.c }));
    assert!(sa.is_success() && sb.is_success(), "{sa} {sb}");
    assert!((fa - fb).abs() <= 1e-6 * fa.abs(), "{fa} vs {fb}");
}
