//! The passive spring-loaded inverted pendulum, SLIP (Geyer et al. 2006;
//! docs/formulation.md §8): c = 0 and the actuator held at its rest length L₀, so the
//! leg is a linear spring, F = k·(L₀ − L) ≥ 0. There are no leg variables and no
//! controls: the node states are the CoM's (x, y, ẋ, ẏ). Touchdown at L₁(0) = L₀,
//! toe-off at L₂(T_DS) = L₀. The actuators do no work (J_w ≡ 0, J = alpha·J_f).
//! Optionally k and/or L₀ are decision variables ([`Free`]): the smoothest SLIP gait.
//! Periodicity of x (shifted), y and ẏ only: the model is conservative, so ẋ's follows
//! from the energy, and imposing it as well makes the constraints rank-deficient.

use super::walking::{
    BoundaryRow, Contact, Free, GenericEquations, LegAt, LegVar, ModelScales, Theta, WalkingModel,
};
use super::Scalar;

/// Boundary row: leg 1's length at touchdown, L₁(0) − L₀ = 0.
const TOUCHDOWN_LENGTH: usize = 0;
/// Boundary row: leg 2's length at toe-off, L₂(T_DS) − L₀ = 0.
const TOE_OFF_LENGTH: usize = 1;

/// The SLIP with rest length `l0` (its start where free).
#[derive(Clone, Copy, Debug)]
pub struct Slip {
    /// Rest length L₀ (m).
    pub l0: f64,
    /// Whether k is a decision variable.
    pub free_k: bool,
    /// Whether L₀ is a decision variable.
    pub free_l0: bool,
}

impl WalkingModel for Slip {
    fn name(&self) -> &'static str {
        "slip"
    }
    fn leg_vars(&self, _sc: &ModelScales) -> Vec<LegVar> {
        Vec::new()
    }
    fn leg_controls(&self, _sc: &ModelScales) -> Vec<LegVar> {
        Vec::new()
    }
    fn has_power(&self) -> bool {
        false
    }
    fn periodic_com(&self) -> [bool; 4] {
        [true, true, false, true]
    }
    fn boundary_rows(&self, _sc: &ModelScales) -> Vec<BoundaryRow> {
        let row = |id, at, what| BoundaryRow {
            id,
            at,
            equality: true,
            what,
            unit: "m",
            scale: 0.1,
        };
        vec![
            row(
                TOUCHDOWN_LENGTH,
                Contact::Touchdown,
                "leg 1 length = L0 at touchdown",
            ),
            row(
                TOE_OFF_LENGTH,
                Contact::ToeOff,
                "leg 2 length = L0 at toe-off",
            ),
        ]
    }
    fn theta(&self, k: f64, _c: f64) -> (f64, f64) {
        (k, 0.0)
    }
    fn rest_length(&self) -> f64 {
        self.l0
    }
    fn free_params(&self) -> Vec<Free> {
        let mut f = Vec::new();
        if self.free_k {
            f.push(Free::K);
        }
        if self.free_l0 {
            f.push(Free::L0);
        }
        f
    }
    fn guess_leg_vars(&self, _spring: [f64; 2], _force: f64) -> Vec<f64> {
        Vec::new()
    }
    fn guess_controls(&self, _sddot: f64) -> Vec<f64> {
        Vec::new()
    }
    fn deflection(&self, _vars: &[f64], length: f64) -> f64 {
        length - self.l0
    }
    fn equations(&self) -> &dyn super::walking::Equations {
        self
    }
}

impl GenericEquations for Slip {
    fn force<D: Scalar>(&self, th: &Theta<D>, leg: &LegAt<D>) -> D {
        (-leg.length() + th.l0) * th.k
    }
    fn leg_rates<D: Scalar>(&self, _th: &Theta<D>, _leg: &LegAt<D>, _u: &[D]) -> Vec<D> {
        Vec::new()
    }
    fn actuator_rate<D: Scalar>(&self, _th: &Theta<D>, _leg: &LegAt<D>) -> D {
        D::from(0.0)
    }
    fn boundary<D: Scalar>(&self, _id: usize, th: &Theta<D>, leg: &LegAt<D>) -> D {
        leg.length() - th.l0
    }
}
