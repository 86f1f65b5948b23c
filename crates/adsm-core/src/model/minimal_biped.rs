//! The rigid-leg minimal biped (Srinivasan & Ruina 2006, with the force-rate cost of
//! Rebula & Kuo 2015; docs/formulation.md §8): rigid telescoping legs (no spring,
//! s ≡ ṡ ≡ 0), the node states the CoM's (x, y, ẋ, ẏ), and each leg's force a
//! node-valued decision variable F ≥ 0, linear between nodes (a midpoint's force is
//! the mean of its nodes). F₁(0) = F₂(T_DS) = 0; F₁ is continuous at T_DS (one node)
//! and F₁(T) = F₂(0) by periodicity. The actuator's velocity is the leg's, P = F·L̇.
//! There is no k or c.

use super::walking::{GenericEquations, LegAt, LegVar, ModelScales, Role, Theta, WalkingModel};
use super::Scalar;

/// The minimal biped.
#[derive(Clone, Copy, Debug, Default)]
pub struct MinimalBiped;

impl WalkingModel for MinimalBiped {
    fn name(&self) -> &'static str {
        "minimal-biped"
    }
    fn leg_vars(&self, sc: &ModelScales) -> Vec<LegVar> {
        vec![LegVar {
            name: "F",
            unit: "N",
            scale: sc.weight,
            lo: 0.0,
            hi: f64::INFINITY,
            role: Role::Algebraic,
            at_touchdown: Some(0.0),
            at_toe_off: Some(0.0),
        }]
    }
    fn leg_controls(&self, _sc: &ModelScales) -> Vec<LegVar> {
        Vec::new()
    }
    fn force_row(&self) -> bool {
        false
    }
    fn theta(&self, _k: f64, _c: f64) -> (f64, f64) {
        (0.0, 0.0)
    }
    fn guess_leg_vars(&self, _spring: [f64; 2], force: f64) -> Vec<f64> {
        vec![force]
    }
    fn guess_controls(&self, _sddot: f64) -> Vec<f64> {
        Vec::new()
    }
    fn deflection(&self, _vars: &[f64], _length: f64) -> f64 {
        0.0
    }
    fn equations(&self) -> &dyn super::walking::Equations {
        self
    }
}

impl GenericEquations for MinimalBiped {
    fn force<D: Scalar>(&self, _th: &Theta<D>, leg: &LegAt<D>) -> D {
        leg.vars[0]
    }
    fn leg_rates<D: Scalar>(&self, _th: &Theta<D>, _leg: &LegAt<D>, _u: &[D]) -> Vec<D> {
        Vec::new()
    }
    fn actuator_rate<D: Scalar>(&self, _th: &Theta<D>, leg: &LegAt<D>) -> D {
        leg.length_rate()
    }
}
