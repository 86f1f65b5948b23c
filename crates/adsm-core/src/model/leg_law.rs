//! The leg's force law: the force along the leg from the spring deflection s and its
//! rate ṡ. Hunt–Crossley (docs/formulation.md §1) is the model's; another law is one more variant
//! here, written once, generic over the scalar like the rest of the model.

use super::scalar::{Param, ScalarOver};

/// Force law of the leg's spring-damper, positive when pushing.
/// `P` is the parameters' type: `f64`, or a dual number for parameter derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LegLaw<P = f64> {
    /// Hunt–Crossley contact: F = −s·(k − c·ṡ), stiffness k (N/m), damping c (N·s/m²).
    HuntCrossley {
        /// Stiffness k (N/m).
        k: P,
        /// Damping c (N·s/m²).
        c: P,
    },
    /// The Hunt–Crossley force in another algebraic form, F = c·s·ṡ − k·s (test seam).
    #[cfg(test)]
    HuntCrossleyExpanded {
        /// Stiffness k (N/m).
        k: P,
        /// Damping c (N·s/m²).
        c: P,
    },
}

impl<P: Param> LegLaw<P> {
    /// Leg force F(s, ṡ) (N).
    pub fn force<D: ScalarOver<P>>(&self, s: D, sd: D) -> D {
        match *self {
            LegLaw::HuntCrossley { k, c } => -s * (-sd * c + k),
            #[cfg(test)]
            LegLaw::HuntCrossleyExpanded { k, c } => s * sd * c - s * k,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    /// Both forms agree in value and derivative to rounding.
    #[test]
    fn both_forms_of_the_law_evaluate_alike() {
        let (k, c) = (5e4, 2e4);
        let a = LegLaw::HuntCrossley { k, c };
        let b = LegLaw::HuntCrossleyExpanded { k, c };
        for &(s, sd) in &[(0.0f64, 0.0f64), (0.01, -0.3), (0.05, 0.2), (-0.02, 1.0)] {
            let (fa, fb) = (a.force(s, sd), b.force(s, sd));
            assert!((fa - fb).abs() <= 1e-9 * fa.abs().max(1.0), "{fa} vs {fb}");
            let (da, db) = (
                a.force(Dual64::from(s).derivative(), Dual64::from(sd)),
                b.force(Dual64::from(s).derivative(), Dual64::from(sd)),
            );
            assert!((da.eps - db.eps).abs() <= 1e-9 * da.eps.abs().max(1.0));
        }
    }
}
