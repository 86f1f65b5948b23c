//! A model is one file: a second implementation of the walking-model seam, written
//! here and nowhere else, reaches the paper's model's optimum. It is the ADSM again
//! (docs/formulation.md §1), with its leg variables named and scaled differently and
//! no hand-written derivatives, so the transcription takes the generic path (num-dual
//! Jacobians and Hessians of the generic element bodies, `transcription/generic.rs`)
//! where the built-in ADSM takes its fast path.

use adsm::model::{
    Equations, GenericEquations, LegAt, LegVar, ModelScales, Role, Scalar, Theta, WalkingModel,
};
use adsm::sweep::FIG4_CASES;
use adsm::{solve, solve_model, Params, Settings, Status};
use std::sync::Arc;

/// The Hunt–Crossley leg in series with a length actuator: deflection `d` (m,
/// negative when compressed), its rate, the actuator acceleration as the control.
#[derive(Debug)]
struct SpringActuatorTwin;

impl WalkingModel for SpringActuatorTwin {
    fn name(&self) -> &'static str {
        "adsm"
    }
    fn leg_vars(&self, sc: &ModelScales) -> Vec<LegVar> {
        let var = |name, unit, scale, lo, hi| LegVar {
            name,
            unit,
            scale,
            lo,
            hi,
            role: Role::State,
            at_touchdown: Some(0.0),
            at_toe_off: Some(0.0),
        };
        vec![
            // scales 3× and 0.5× the built-in ADSM's
            var("deflection", "m", 3.0 * sc.s_static, -0.5 * sc.l_max, 0.0),
            var(
                "deflection_rate",
                "m/s",
                2.5 * sc.s_static / sc.step_time,
                f64::NEG_INFINITY,
                f64::INFINITY,
            ),
        ]
    }
    fn leg_controls(&self, sc: &ModelScales) -> Vec<LegVar> {
        vec![LegVar {
            name: "deflection_acceleration",
            unit: "m/s^2",
            scale: 10.0 * sc.s_static / sc.step_time.powi(2),
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
            role: Role::State,
            at_touchdown: None,
            at_toe_off: None,
        }]
    }
    fn equations(&self) -> &dyn Equations {
        self
    }
}

impl GenericEquations for SpringActuatorTwin {
    fn force<D: Scalar>(&self, th: &Theta<D>, leg: &LegAt<D>) -> D {
        let (d, dd) = (leg.vars[0], leg.vars[1]);
        th.c * d * dd - th.k * d
    }
    fn leg_rates<D: Scalar>(&self, _th: &Theta<D>, leg: &LegAt<D>, u: &[D]) -> Vec<D> {
        vec![leg.vars[1], u[0]]
    }
    fn actuator_rate<D: Scalar>(&self, _th: &Theta<D>, leg: &LegAt<D>) -> D {
        leg.length_rate() - leg.vars[1]
    }
}

#[test]
fn a_second_implementation_reaches_the_papers_optimum() {
    let st = Settings::builder().tol(1e-9).build().unwrap();
    for &(speed, k, c, alpha, _) in FIG4_CASES.iter().take(2) {
        let p = Params::new(speed, k, c, alpha).unwrap();
        let fast = solve(&p, &st, None).unwrap();
        let twin = solve_model(&p, Arc::new(SpringActuatorTwin), &st, None).unwrap();
        assert_eq!(fast.status, Status::Converged);
        assert_eq!(twin.status, Status::Converged, "{:?}", twin.info);
        let rel = (twin.j - fast.j).abs() / fast.j;
        eprintln!(
            "v = {}: J {:.12} (fast, {} iterations) vs {:.12} (generic, {} iterations): {rel:.2e}",
            speed, fast.j, fast.info.iterations, twin.j, twin.info.iterations
        );
        assert!(rel <= 1e-9, "J {} vs {}: {rel:.2e}", twin.j, fast.j);
        assert!(
            (twin.t_ds - fast.t_ds).abs() <= 1e-6,
            "T_DS {} vs {}",
            twin.t_ds,
            fast.t_ds
        );
        let dv = twin
            .vgrf_101
            .iter()
            .zip(&fast.vgrf_101)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(dv <= 1e-5, "vGRF differs by {dv} BW");
    }
}
