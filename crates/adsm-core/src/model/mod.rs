//! The ADSM model (docs/formulation.md §1), written once, generic over the scalar so that the same
//! code gives values (`f64`) and exact first and second derivatives (num-dual). The
//! leg's force law is [`LegLaw`] (`leg_law.rs`).

mod adsm;
pub mod dual;
mod family;
mod kelvin_voigt;
mod leg_law;
mod minimal_biped;
mod scalar;
mod second_order;
mod slip;
mod walking;

pub use adsm::Adsm;
pub use family::{ModelChoice, ModelKind, MODEL_NAMES};
pub use kelvin_voigt::KelvinVoigt;
pub use leg_law::LegLaw;
pub use minimal_biped::MinimalBiped;
pub use scalar::{Param, Scalar, ScalarOver};
pub use second_order::{Jet, LawJet};
pub use slip::Slip;
pub use walking::{
    BoundaryRow, Contact, Equations, EquationsIn, Free, GenericEquations, LegAt, LegVar,
    ModelScales, Role, Theta, WalkingModel, FREE_K_RANGE, MAX_ELEMENT,
};

/// Physical constants of one problem, copied out of [`Params`] for the hot loops.
/// `P` is the type of the parameters a sensitivity differentiates by (the force law's
/// and the step length): `f64` for every solve, a dual number in [`crate::sensitivity`].
#[derive(Clone, Copy, Debug)]
pub struct Model<P = f64> {
    /// Body mass M (kg).
    pub mass: f64,
    /// Gravity g (m/s²).
    pub gravity: f64,
    /// The leg's force law.
    pub law: LegLaw<P>,
    /// Step length (m): leg 2's foot is at (−Lstep, 0).
    pub step_length: P,
    /// Maximal leg length (m).
    pub l_max: f64,
}

impl Model {
    /// The paper's model's constants: body mass (kg), gravity (m/s²), the
    /// Hunt–Crossley law's k and c, the step length and L_max (m).
    pub fn new(mass: f64, gravity: f64, k: f64, c: f64, step_length: f64, l_max: f64) -> Model {
        Model {
            mass,
            gravity,
            law: LegLaw::HuntCrossley { k, c },
            step_length,
            l_max,
        }
    }
}

impl<P: Param> Model<P> {
    /// Horizontal foot position of leg `leg` (1 or 2).
    pub fn foot_x(&self, leg: usize) -> P {
        if leg == 1 {
            P::from(0.0)
        } else {
            -self.step_length
        }
    }

    /// Leg force of the law, positive when pushing (N).
    pub fn leg_force<D: ScalarOver<P>>(&self, s: D, sd: D) -> D {
        self.law.force(s, sd)
    }

    /// Leg length from the foot at `foot_x` to the CoM (m).
    pub fn leg_length<D: ScalarOver<P>>(&self, x: D, y: D, foot_x: P) -> D {
        let dx = x - foot_x;
        (dx * dx + y * y).sqrt()
    }

    /// Rate of change of leg length L̇ (m/s).
    pub fn leg_rate<D: ScalarOver<P>>(&self, x: D, y: D, vx: D, vy: D, foot_x: P) -> D {
        let dx = x - foot_x;
        (dx * vx + y * vy) / self.leg_length(x, y, foot_x)
    }

    /// Actuator power P = F·(L̇ − ṡ) of one leg (W).
    pub fn leg_power<D: ScalarOver<P>>(&self, com: &[D; 4], s: D, sd: D, foot_x: P) -> D {
        let f = self.leg_force(s, sd);
        f * (self.leg_rate(com[0], com[1], com[2], com[3], foot_x) - sd)
    }

    /// Force components (F·e_x, F·e_y) of one leg on the CoM (N).
    pub fn leg_force_xy<D: ScalarOver<P>>(&self, x: D, y: D, s: D, sd: D, foot_x: P) -> (D, D) {
        let f = self.leg_force(s, sd);
        let l = self.leg_length(x, y, foot_x);
        (f * (x - foot_x) / l, f * y / l)
    }

    /// CoM acceleration (eq. 1) with the legs given as (s, ṡ, foot_x).
    pub fn com_accel<D: ScalarOver<P>>(&self, x: D, y: D, legs: &[(D, D, P)]) -> (D, D) {
        let mut fx = D::from(0.0);
        let mut fy = D::from(-self.mass * self.gravity);
        for &(s, sd, foot) in legs {
            let (ex, ey) = self.leg_force_xy(x, y, s, sd, foot);
            fx += ex;
            fy += ey;
        }
        (fx / self.mass, fy / self.mass)
    }

    /// State derivative in double support. State z = (x, y, ẋ, ẏ, s1, ṡ1, s2, ṡ2),
    /// controls (s̈1, s̈2).
    pub fn rhs_ds<D: ScalarOver<P>>(&self, z: &[D; 8], u1: D, u2: D) -> [D; 8] {
        let (ax, ay) = self.com_accel(
            z[0],
            z[1],
            &[(z[4], z[5], self.foot_x(1)), (z[6], z[7], self.foot_x(2))],
        );
        [z[2], z[3], ax, ay, z[5], u1, z[7], u2]
    }

    /// State derivative in single support. State z = (x, y, ẋ, ẏ, s1, ṡ1), control s̈1.
    pub fn rhs_ss<D: ScalarOver<P>>(&self, z: &[D; 6], u1: D) -> [D; 6] {
        let (ax, ay) = self.com_accel(z[0], z[1], &[(z[4], z[5], self.foot_x(1))]);
        [z[2], z[3], ax, ay, z[5], u1]
    }
}

/// Positions of leg `leg`'s (s, ṡ) (leg 1 or 2) in a node's state
/// z = (x, y, ẋ, ẏ, s1, ṡ1, s2, ṡ2) (in single support, its first six).
pub fn leg_state(leg: usize) -> (usize, usize) {
    if leg == 1 {
        (4, 5)
    } else {
        (6, 7)
    }
}

/// Collocation-interpolant midpoint of an interval of length h (docs/formulation.md §4): for
/// positions and velocities `(z_j + z_{j+1})/2 + h/8·(ż_j − ż_{j+1})`.
pub fn hermite_mid<D: Scalar>(a: D, b: D, da: D, db: D, h: D) -> D {
    (a + b) * 0.5 + h * (da - db) * 0.125
}
