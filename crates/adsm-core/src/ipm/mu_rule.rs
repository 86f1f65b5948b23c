//! The barrier parameter's rule at an iterate (IPOPT's adaptive μ with the monotone
//! fallback): the mode from [`BarrierUpdate`](super::barrier_update::BarrierUpdate),
//! then in the fixed mode μ lowered while the barrier problem is solved.

use super::barrier_update::{
    Mode, Quality, Rule, KAPPA_EPS, KAPPA_MU, MU_STALL_FEAS, MU_STALL_ITER, THETA_MU,
};
use super::state::{Measures, State};
use super::Ipm;
use crate::nlp::Filter;

impl Ipm<'_> {
    /// The barrier parameter's rule at the measured iterate: the mode (free or
    /// fixed), and in the fixed mode μ lowered while the barrier problem is solved;
    /// each new μ starts a new filter.
    pub(super) fn update_mu(&self, s: &mut State, at: &Measures) -> Rule {
        let (p, ev, grad_l) = (&s.p, &s.ev, &at.grad_l);
        let f = s.f.unwrap_or_else(|| self.nlp.objective_uncounted(&p.x));
        let error = self.barrier_error(p, grad_l, ev, 0.0);
        let avg = self.avg_compl(p);
        let quality = Quality::new(self, p, grad_l, ev);
        let pd = quality.pd_error(self, p);
        if let Some(m) = s.bu.update_mode(f, self.theta(&ev.c, &p.s), error, avg, pd) {
            (s.mu, s.mu_since) = (m, s.iter);
            s.filter = Filter::new(self.theta(&ev.c, &p.s));
        }
        let fixed = s.bu.mode == Mode::Fixed;
        let mu_min = s.bu.mu_min;
        while fixed
            && s.mu > mu_min
            && (self.barrier_error(p, grad_l, ev, s.mu) <= KAPPA_EPS * s.mu
                || (s.iter - s.mu_since >= MU_STALL_ITER && s.kkt.feas < MU_STALL_FEAS))
        {
            s.mu = mu_min.max((KAPPA_MU * s.mu).min(s.mu.powf(THETA_MU)));
            s.filter = Filter::new(self.theta(&ev.c, &p.s));
            s.mu_since = s.iter;
        }
        Rule {
            f,
            error,
            avg,
            quality,
            fixed,
        }
    }
}
