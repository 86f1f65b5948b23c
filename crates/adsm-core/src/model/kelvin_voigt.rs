//! The Kelvin–Voigt leg (docs/formulation.md §8): the ADSM with a linear spring-damper,
//! F = −(k·s + c·ṡ), in series with the actuator. The spring is at rest at touchdown
//! (s₁(0) = 0, and ṡ₁(0) = 0 unless the contact rate is free); toe-off is where the
//! trailing leg's force vanishes, F₂(T_DS) = 0, with s₂(T_DS) ≤ 0 free: with the
//! ADSM's spring at rest at toe-off instead, F ≥ 0 would need ṡ ≤ (k/c)·|s| and the
//! spring could never return to rest (infeasible for every c > 0).

use super::adsm::{spring_control, spring_vars};
use super::walking::{
    BoundaryRow, Contact, GenericEquations, LegAt, LegVar, ModelScales, Theta, WalkingModel,
};
use super::Scalar;

/// Boundary row: leg 2's force at toe-off, F₂(T_DS) = 0.
const TOE_OFF_FORCE: usize = 0;
/// Boundary row (free contact rate): −F₁(0) = c·ṡ₁(0) ≤ 0.
const TOUCHDOWN_FORCE: usize = 1;

/// The Kelvin–Voigt leg model.
#[derive(Clone, Copy, Debug, Default)]
pub struct KelvinVoigt {
    /// Whether ṡ₁(0) is free (a force jump at heel strike may be chosen).
    pub contact_rate_free: bool,
}

impl WalkingModel for KelvinVoigt {
    fn name(&self) -> &'static str {
        "kelvin-voigt"
    }
    fn leg_vars(&self, sc: &ModelScales) -> Vec<LegVar> {
        spring_vars(sc, [true, false], [!self.contact_rate_free, false])
    }
    fn leg_controls(&self, sc: &ModelScales) -> Vec<LegVar> {
        spring_control(sc)
    }
    fn boundary_rows(&self, sc: &ModelScales) -> Vec<BoundaryRow> {
        let mut rows = vec![BoundaryRow {
            id: TOE_OFF_FORCE,
            at: Contact::ToeOff,
            equality: true,
            what: "leg 2 force = 0 at toe-off",
            unit: "N",
            scale: sc.weight,
        }];
        if self.contact_rate_free {
            rows.push(BoundaryRow {
                id: TOUCHDOWN_FORCE,
                at: Contact::Touchdown,
                equality: false,
                what: "leg 1 force >= 0 at touchdown",
                unit: "N",
                scale: sc.weight,
            });
        }
        rows
    }
    fn equations(&self) -> &dyn super::walking::Equations {
        self
    }
}

impl GenericEquations for KelvinVoigt {
    fn force<D: Scalar>(&self, th: &Theta<D>, leg: &LegAt<D>) -> D {
        -(leg.vars[0] * th.k + leg.vars[1] * th.c)
    }
    fn leg_rates<D: Scalar>(&self, _th: &Theta<D>, leg: &LegAt<D>, u: &[D]) -> Vec<D> {
        vec![leg.vars[1], u[0]]
    }
    fn actuator_rate<D: Scalar>(&self, _th: &Theta<D>, leg: &LegAt<D>) -> D {
        leg.length_rate() - leg.vars[1]
    }
    fn boundary<D: Scalar>(&self, id: usize, th: &Theta<D>, leg: &LegAt<D>) -> D {
        let f = GenericEquations::force(self, th, leg);
        match id {
            TOE_OFF_FORCE => f,
            _ => -f,
        }
    }
}
