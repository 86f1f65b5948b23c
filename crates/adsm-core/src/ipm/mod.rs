//! A primal–dual interior point on the NLP itself: IPOPT's algorithm (Wächter &
//! Biegler 2006) in its basic form. Each iteration takes one Newton step on the
//! barrier problem's KKT conditions, so it costs one factorization of a system of
//! ~1550 unknowns (plus the inertia corrections, `newton.rs`), where an SQP iteration
//! solves a whole subproblem of ~10 such factorizations; a filter line search on the
//! constraint violation and the barrier objective (the NLP layer's [`Filter`](crate::nlp::Filter)); μ
//! chosen each iteration by IPOPT's adaptive rule (`barrier_update.rs`: a quality
//! function of the step, with Fiacco–McCormick's monotone rule where that makes no
//! progress). A cold start's row multipliers are IPOPT's least-squares estimate.
//!
//! The inequality rows c_I(x) ≤ 0 get slacks s ≥ 0 (c_I + s = 0), eliminated from the
//! Newton system; bounds on x are barrier terms. It reaches the transcription through
//! the NLP layer (`crate::nlp`: scaled bounds, counted evaluations) and stops on its
//! scaled KKT test ([`ScaledProblem::kkt`]), as the SQP does, so both report the same
//! measures. No restoration phase: where the line search fails the run stops with
//! `LineSearchFailed`.
//!
//! [`Ipm::run`] is the iteration as its steps over one `State`: `state.rs` (the
//! state, the start and its least-squares multipliers), `iteration.rs` (the measures
//! at the iterate, the stop tests, the record of a step, the step taken, the output),
//! `barrier_update.rs` (μ), `direction.rs` (the Newton step), `line_search.rs`;
//! `iterate.rs` holds the iterate's own measures, `newton.rs` the Newton system.

mod barrier_update;
mod direction;
mod iterate;
mod iteration;
mod line_search;
mod mu_rule;
mod newton;
mod scatter;
mod state;

pub(crate) use iterate::{warm_push, WARM_BOUND_PUSH};
pub(crate) use newton::{Diagonals, Newton};

use crate::nlp::{ConstraintEval, Method, NlpOutput, ScaledProblem, Settings, Status, Stop};
use crate::transcription::Transcription;

/// The interior point bound to one transcription.
pub(crate) struct Ipm<'a> {
    /// The scaled problem, with the run's counters.
    nlp: ScaledProblem<'a>,
    settings: &'a Settings,
    /// A warm start's bound push and multiplier floor ([`iterate::warm_push`]).
    warm_push: f64,
}

impl<'a> Ipm<'a> {
    pub(crate) fn new(tr: &'a Transcription, settings: &'a Settings) -> Ipm<'a> {
        Ipm {
            nlp: ScaledProblem::new(tr, settings, Method::InteriorPoint),
            settings,
            warm_push: iterate::WARM_BOUND_PUSH,
        }
    }

    /// The same run with a warm start's push `push` ([`iterate::warm_push`]).
    pub(crate) fn with_warm_push(mut self, push: f64) -> Ipm<'a> {
        self.warm_push = push;
        self
    }

    /// Run from the scaled point `xs` (multipliers from `warm`: rows, net bounds).
    pub(crate) fn run(mut self, xs: Vec<f64>, warm: Option<(Vec<f64>, Vec<f64>)>) -> NlpOutput {
        self.nlp.start_clock();
        let mut ev = ConstraintEval::default();
        if let Some(kkt) = self.warm_converged(&xs, warm.as_ref(), &mut ev) {
            let (lam, zb) = warm.expect("a warm start");
            let done = Stop::Done(Status::Converged);
            return self.nlp.finish(done, (xs, lam, zb), &kkt, &ev.c, 0);
        }
        let mut s = self.begin(xs, warm.as_ref(), ev);
        let status = loop {
            let at = self.measure(&mut s);
            if let Some(status) = self.check_stop(&mut s) {
                break status;
            }
            let rule = self.update_mu(&mut s, &at);
            let Some((d, tau)) = self.direction(&mut s, &at, &rule) else {
                break Status::NumericalError;
            };
            let Some(accepted) = self.search(&mut s, &at, &d, tau) else {
                break self.nlp.failure(&s.kkt, 0.0);
            };
            self.record(&s, &rule, &accepted);
            self.advance(&mut s, &d, accepted);
        };
        self.finish(status, s)
    }
}
