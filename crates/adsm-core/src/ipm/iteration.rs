//! The steps of an iteration around the μ rule, the Newton step and the line search:
//! the measures at the iterate, the stop tests, the record of the step, the step
//! taken; and the run's output.

use super::barrier_update::Rule;
use super::iterate::Step;
use super::line_search::Accepted;
use super::state::{Measures, State};
use super::Ipm;
use crate::nlp::{IterTrace, NlpOutput, Status, Stop};

/// The run stops (and the SQP takes over, `crate::solve`) when its KKT error has not
/// fallen below [`PROGRESS`] times its lowest for this many iterations: at alpha = 1
/// from the default guess the Hessian needs δ_w ≈ 0.01–1 for its inertia, and the
/// stationarity stays at ~330 for 980 iterations.
const STALL_ITER: usize = 100;
const PROGRESS: f64 = 0.99;

impl Ipm<'_> {
    /// The gradients and the KKT measures (into `s.kkt`) at the iterate; the
    /// iteration's line (verbose).
    pub(super) fn measure(&mut self, s: &mut State) -> Measures {
        let grad = self.nlp.gradient(&s.p.x);
        let grad_l = self.lagrangian_gradient(&s.p, &grad, &s.ev);
        let zb = self.net_bounds(&s.p, &grad_l);
        s.kkt = self.nlp.kkt(&s.p.x, &grad, &s.ev, &s.p.lam, &zb);
        if self.settings.verbose {
            let (p, kkt, mu) = (&s.p, &s.kkt, s.mu);
            eprintln!(
                "ipm {:3}  f {:.8e}  feas {:.2e}  stat {:.2e}  compl {:.2e}  mu {:.1e}  barrier error {:.2e} min lam_I {:.2e}",
                s.iter,
                self.nlp.objective_uncounted(&p.x),
                kkt.feas,
                kkt.stat,
                kkt.compl,
                mu,
                self.barrier_error(p, &grad_l, &s.ev, mu),
                p.lam[self.nlp.n_eq..].iter().fold(0.0f64, |a, &v| a.min(v)),
            );
        }
        Measures { grad, grad_l }
    }

    /// The stop at the measured iterate, if any: converged (at the last μ), stalled
    /// (no progress in [`STALL_ITER`] iterations), or a limit.
    pub(super) fn check_stop(&self, s: &mut State) -> Option<Status> {
        let kkt = &s.kkt;
        if self.nlp.converged(kkt) && s.mu <= s.bu.mu_min {
            return Some(Status::Converged);
        }
        let error = kkt.error();
        if error < PROGRESS * s.best_error {
            (s.best_error, s.best_at) = (error, s.iter);
        } else if s.iter - s.best_at >= STALL_ITER {
            return Some(self.nlp.failure(kkt, 0.0));
        }
        self.nlp.limit(s.iter)
    }

    /// Record the accepted step: its trace entry, and its line (verbose).
    pub(super) fn record(&mut self, s: &State, rule: &Rule, accepted: &Accepted) {
        if self.settings.verbose {
            eprintln!(
                "    step {:.2e} of {:.2e}, dual {:.2e}, {:?}, delta_w {:.1e}, mu {:.1e} {}",
                accepted.a,
                accepted.a_max,
                accepted.a_z,
                accepted.verdict,
                s.newton.as_ref().map_or(0.0, |n| n.delta_w_last),
                s.mu,
                if rule.fixed { "fixed" } else { "free" }
            );
        }
        self.nlp.info.trace.push(IterTrace {
            f: rule.f,
            feasibility: s.kkt.feas,
            stationarity: s.kkt.stat,
            penalty: s.mu,
            step: accepted.a,
            qp_iterations: 1,
        });
    }

    /// Take the accepted step `d` and evaluate the constraints at the new iterate.
    pub(super) fn advance(&mut self, s: &mut State, d: &Step, accepted: Accepted) {
        s.f = Some(accepted.f);
        self.take_step(&mut s.p, d, accepted, s.mu);
        self.nlp.constraints(&s.p.x, true, &mut s.ev);
        s.iter += 1;
    }

    /// The run's output at the iterate, with its net bound multipliers.
    pub(super) fn finish(mut self, status: Status, s: State) -> NlpOutput {
        let grad = self.nlp.gradient_uncounted(&s.p.x);
        let zb = self.net_bounds(&s.p, &self.lagrangian_gradient(&s.p, &grad, &s.ev));
        self.nlp.info.inertia_tests = s.newton.as_ref().map_or(0, |nw| nw.factorizations);
        let State {
            p, ev, kkt, iter, ..
        } = s;
        self.nlp
            .finish(Stop::Done(status), (p.x, p.lam, zb), &kkt, &ev.c, iter)
    }
}
