//! The evaluations at the iterate (counted by `crate::nlp`): constraints with their
//! Jacobian, the objective's gradients, and J_f's residuals in the cone model's scale.

use super::solver::Sqp;
use super::state::Evaluation;

impl Sqp<'_> {
    /// Constraints with their Jacobian, the objective's gradients and J_f's scaled
    /// residuals at `xs`; false where a value is not finite.
    pub(super) fn evaluate(&mut self, xs: &[f64], e: &mut Evaluation) -> bool {
        let nlp = &mut self.nlp;
        let jf_ref = self.jf.jf_ref;
        nlp.constraints(xs, true, &mut e.ev);
        e.grad_w = nlp.work_gradient(xs);
        e.r_hat = if nlp.alpha() > 0.0 {
            let r = nlp.jf_residuals(xs, &mut e.jr);
            e.jr.vals.iter_mut().for_each(|v| *v /= jf_ref);
            r.iter().map(|v| v / jf_ref).collect()
        } else {
            Vec::new()
        };
        e.grad_full = nlp.gradient(xs);
        !(e.ev.c.iter().any(|v| !v.is_finite()) || e.grad_full.iter().any(|v| !v.is_finite()))
    }
}
