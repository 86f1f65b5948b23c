//! The paper's model (docs/formulation.md §1): each leg a Hunt–Crossley spring-damper,
//! F = −s·(k − c·ṡ), in series with a length actuator whose acceleration s̈ is the
//! control; the actuator's velocity is L̇ − ṡ. The transcription evaluates it by its
//! hand-written derivatives (the fast path, `transcription/`); the generic equations
//! below are the same formulas, for the generic path and the re-checks.

use super::walking::{GenericEquations, LegAt, LegVar, ModelScales, Role, Theta, WalkingModel};
use super::Scalar;

/// The actuated dissipative spring-mass model.
#[derive(Clone, Copy, Debug, Default)]
pub struct Adsm;

/// The spring-damper's variables (s, ṡ), scaled by the static deflection M·g/k, with
/// the spring at rest at touchdown and at toe-off when `at_rest` says so (touchdown,
/// toe-off), shared by the models with a spring in series with the actuator.
pub fn spring_vars(sc: &ModelScales, at_rest: [bool; 2], rate_at_rest: [bool; 2]) -> Vec<LegVar> {
    let fix = |b: bool| if b { Some(0.0) } else { None };
    vec![
        LegVar {
            name: "s",
            unit: "m",
            scale: sc.s_static,
            lo: -0.5 * sc.l_max,
            hi: 0.0,
            role: Role::State,
            at_touchdown: fix(at_rest[0]),
            at_toe_off: fix(at_rest[1]),
        },
        LegVar {
            name: "sdot",
            unit: "m/s",
            scale: 5.0 * sc.s_static / sc.step_time,
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
            role: Role::State,
            at_touchdown: fix(rate_at_rest[0]),
            at_toe_off: fix(rate_at_rest[1]),
        },
    ]
}

/// The actuator's control s̈ (m/s²), scaled by 25·(M·g/k)/T².
pub fn spring_control(sc: &ModelScales) -> Vec<LegVar> {
    vec![LegVar {
        name: "sddot",
        unit: "m/s^2",
        scale: 25.0 * sc.s_static / (sc.step_time * sc.step_time),
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
        role: Role::State,
        at_touchdown: None,
        at_toe_off: None,
    }]
}

impl WalkingModel for Adsm {
    fn name(&self) -> &'static str {
        "adsm"
    }
    fn leg_vars(&self, sc: &ModelScales) -> Vec<LegVar> {
        spring_vars(sc, [true, true], [true, true])
    }
    fn leg_controls(&self, sc: &ModelScales) -> Vec<LegVar> {
        spring_control(sc)
    }
    fn fast_path(&self) -> bool {
        true
    }
    fn equations(&self) -> &dyn super::walking::Equations {
        self
    }
}

impl GenericEquations for Adsm {
    fn force<D: Scalar>(&self, th: &Theta<D>, leg: &LegAt<D>) -> D {
        let (s, sd) = (leg.vars[0], leg.vars[1]);
        -s * (th.k - th.c * sd)
    }
    fn leg_rates<D: Scalar>(&self, _th: &Theta<D>, leg: &LegAt<D>, u: &[D]) -> Vec<D> {
        vec![leg.vars[1], u[0]]
    }
    fn actuator_rate<D: Scalar>(&self, _th: &Theta<D>, leg: &LegAt<D>) -> D {
        leg.length_rate() - leg.vars[1]
    }
}
