//! The walking-model seam (docs/formulation.md §8): what a model of the family gives
//! the transcription.
//!
//! Every model is a point mass on two massless legs through one periodic symmetric step
//! with a double- and a single-support phase (§2); the transcription (collocation,
//! Simpson's J_w, J_f's divided differences, the mesh, the scaling) is the same for
//! all. A model says what is particular to it, in one file implementing
//! [`WalkingModel`]:
//! - its **leg variables** at every node where the leg is on the ground ([`LegVar`]:
//!   name, unit, scale, bounds, and whether it is a state with a collocation defect or
//!   a node-valued algebraic variable), its **controls** per interval, and the values
//!   fixed at touchdown and toe-off;
//! - the **leg force** along the leg, the **rates** of its state variables, and the
//!   **actuator velocity** whose product with the force is the actuator power;
//! - its **boundary rows** (equalities or inequalities at touchdown / toe-off beyond
//!   fixed values) and which CoM components are periodic;
//! - its parameters θ = (k, c) (meaningless ones stay 0 and are refused on input), the
//!   default guess of its leg variables, and the scale of its force.
//!
//! The equations are written once, generic over the scalar ([`Scalar`]); the
//! transcription differentiates them exactly with num-dual (the generic path). The
//! paper's model also has hand-written Hessians (its fast path, `transcription/`).

use super::scalar::Scalar;

/// How a leg variable evolves between nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A state: a collocation defect per interval, its rate from [`WalkingModel::leg_rates`],
    /// the Hermite midpoint.
    State,
    /// A node-valued algebraic variable (a decision variable at each node, linear
    /// between nodes: the midpoint is the mean of its two nodes).
    Algebraic,
}

/// One variable of a leg (at each node) or one control (per interval).
#[derive(Clone, Debug, PartialEq)]
pub struct LegVar {
    /// Name (e.g. `s`, `sdot`, `F`).
    pub name: &'static str,
    /// Unit of its value.
    pub unit: &'static str,
    /// Physical size of one scaled unit.
    pub scale: f64,
    /// Lower bound (physical).
    pub lo: f64,
    /// Upper bound (physical).
    pub hi: f64,
    /// State or algebraic (controls: ignored).
    pub role: Role,
    /// Fixed value at leg 1's touchdown (node 0), if any.
    pub at_touchdown: Option<f64>,
    /// Fixed value at leg 2's toe-off (node N_DS), if any.
    pub at_toe_off: Option<f64>,
}

/// Which node a boundary row constrains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    /// Leg 1 at node 0.
    Touchdown,
    /// Leg 2 at node N_DS.
    ToeOff,
}

/// A boundary row: `WalkingModel::boundary(id, ..) = 0` (equality) or `≤ 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundaryRow {
    /// The model's number for it (passed back to [`WalkingModel::boundary`]).
    pub id: usize,
    /// Where.
    pub at: Contact,
    /// Equality (`= 0`) or inequality (`≤ 0`).
    pub equality: bool,
    /// What it says, for diagnostics (e.g. "leg 2 force = 0 at toe-off").
    pub what: &'static str,
    /// Unit of its residual.
    pub unit: &'static str,
    /// Physical size of one scaled unit of the row.
    pub scale: f64,
}

/// The parameters the equations read, of the scalar type so that the transcription
/// differentiates by them: the model's (k, c) and the step's geometry.
#[derive(Clone, Copy, Debug)]
pub struct Theta<D> {
    /// Stiffness k (N/m; 0 where the model has none).
    pub k: D,
    /// Damping c (0 where the model has none).
    pub c: D,
    /// Step time T (s).
    pub step_time: D,
    /// Step length (m): leg 2's foot is at (−L_step, 0).
    pub step_length: D,
    /// The leg's rest length L₀ (m; the SLIP's, 0 where a model has none).
    pub l0: D,
}

/// A model parameter that the optimizer chooses (a decision variable within bounds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Free {
    /// The stiffness k, in [`FREE_K_RANGE`].
    K,
    /// The rest length L₀, in [0.5 m, L_max].
    L0,
}

/// Bounds of a free stiffness k (N/m).
pub const FREE_K_RANGE: (f64, f64) = (1e3, 2e5);

/// What a leg's equations see at one point: the CoM state, the foot, the leg's variables.
#[derive(Clone, Copy, Debug)]
pub struct LegAt<'a, D> {
    /// CoM (x, y, ẋ, ẏ).
    pub com: [D; 4],
    /// Horizontal foot position (m).
    pub foot: D,
    /// The leg's variables, in [`WalkingModel::leg_vars`] order.
    pub vars: &'a [D],
}

impl<D: Scalar> LegAt<'_, D> {
    /// Leg length L (m).
    pub fn length(&self) -> D {
        let dx = self.com[0] - self.foot;
        (dx * dx + self.com[1] * self.com[1]).sqrt()
    }
    /// Leg length rate L̇ (m/s).
    pub fn length_rate(&self) -> D {
        let dx = self.com[0] - self.foot;
        (dx * self.com[2] + self.com[1] * self.com[3]) / self.length()
    }
}

/// A walking model of the family: one implementation per file (see the module docs).
pub trait WalkingModel: Send + Sync + std::fmt::Debug {
    /// Its name on the command line (`adsm`, `kelvin-voigt`, …).
    fn name(&self) -> &'static str;
    /// The variables of one leg at a node, given the problem's force scale
    /// (`weight`: M·g, N) and static deflection (`s_static`: M·g/k, m) and step time.
    fn leg_vars(&self, sc: &ModelScales) -> Vec<LegVar>;
    /// The controls of one leg per interval.
    fn leg_controls(&self, sc: &ModelScales) -> Vec<LegVar>;
    /// Whether the actuators do work (J_w and its power slacks exist).
    fn has_power(&self) -> bool {
        true
    }
    /// Which of the CoM's (x, y, ẋ, ẏ) periodicity rows are imposed (x shifted by the
    /// step length). Leg 2's variables at node 0 always equal leg 1's at node N.
    fn periodic_com(&self) -> [bool; 4] {
        [true; 4]
    }
    /// Whether the leg-force row −F ≤ 0 is imposed at leg `leg`'s node `node` (the
    /// transcription asks only for nodes where the leg is on the ground and not
    /// already at a touchdown or toe-off node).
    fn force_row(&self) -> bool {
        true
    }
    /// Extra rows at touchdown and toe-off.
    fn boundary_rows(&self, _sc: &ModelScales) -> Vec<BoundaryRow> {
        Vec::new()
    }
    /// This model's θ from the problem's parameters (k, c as the model reads them).
    fn theta(&self, k: f64, c: f64) -> (f64, f64) {
        (k, c)
    }
    /// The leg's rest length L₀ (m), where the model has one.
    fn rest_length(&self) -> f64 {
        0.0
    }
    /// The parameters the optimizer chooses.
    fn free_params(&self) -> Vec<Free> {
        Vec::new()
    }
    /// Whether the transcription uses the paper's hand-written derivatives (the ADSM
    /// only).
    fn fast_path(&self) -> bool {
        false
    }
    /// The default guess of a leg's variables from the ADSM guess's spring state
    /// `(s, ṡ)` (m, m/s; ramping between rest and the static deflection) and the
    /// matching load `force` (N).
    fn guess_leg_vars(&self, spring: [f64; 2], _force: f64) -> Vec<f64> {
        spring.to_vec()
    }
    /// The default guess of a leg's controls from the ADSM guess's s̈ (m/s²).
    fn guess_controls(&self, sddot: f64) -> Vec<f64> {
        vec![sddot]
    }
    /// The spring's deflection (m, negative when compressed) of a leg with these
    /// variables and length L (for the results' Fig. 5 quantities; the actuator's
    /// length is L minus it).
    fn deflection(&self, vars: &[f64], _length: f64) -> f64 {
        vars.first().copied().unwrap_or(0.0)
    }
    /// The generic equations, evaluated with `f64` or num-dual scalars.
    fn equations(&self) -> &dyn Equations;
}

/// Scales a model builds its variables from.
#[derive(Clone, Copy, Debug)]
pub struct ModelScales {
    /// Body weight M·g (N).
    pub weight: f64,
    /// M·g/k (m), the static deflection (k of the problem; 0 where it has none).
    pub s_static: f64,
    /// Step time T (s).
    pub step_time: f64,
    /// Maximal leg length (m).
    pub l_max: f64,
}

/// The equations of a model for each scalar type the transcription uses. Implement
/// [`GenericEquations`] (one generic body) and this comes for free.
pub trait Equations: Send + Sync {
    /// Equations in `f64`.
    fn f64(&self) -> &dyn EquationsIn<f64>;
    /// Equations in the Jacobian's dual numbers (up to [`MAX_ELEMENT`] variables).
    fn dual(&self) -> &dyn EquationsIn<crate::model::dual::D1>;
    /// Equations in the Hessian's dual numbers.
    fn dual2(&self) -> &dyn EquationsIn<crate::model::dual::D2>;
    /// Equations in a directional derivative's dual number (the sensitivities' map to
    /// the vGRF curve).
    fn dual64(&self) -> &dyn EquationsIn<num_dual::Dual64>;
    /// Equations in the small Hessian dual numbers (a defect's node term).
    fn dual2_small(&self) -> &dyn EquationsIn<crate::model::dual::D2Small>;
}

/// Largest number of variables one element of a generic model reads (θ included).
pub const MAX_ELEMENT: usize = crate::model::dual::N;

/// The equations at one scalar type (see [`GenericEquations`]).
pub trait EquationsIn<D>: Send + Sync {
    /// Leg force along the leg, positive when pushing (N).
    fn force(&self, th: &Theta<D>, leg: &LegAt<D>) -> D;
    /// Rates of the leg's [`Role::State`] variables, in order, with the leg's controls
    /// `u` (all zeros where the transcription wants the rate without controls).
    fn leg_rates(&self, th: &Theta<D>, leg: &LegAt<D>, u: &[D]) -> Vec<D>;
    /// Actuator velocity (m/s): the power is force × this.
    fn actuator_rate(&self, th: &Theta<D>, leg: &LegAt<D>) -> D;
    /// Boundary row `id`'s residual at its contact.
    fn boundary(&self, id: usize, th: &Theta<D>, leg: &LegAt<D>) -> D;
}

/// The equations of a model written once, generic over the scalar.
pub trait GenericEquations: Send + Sync {
    /// See [`EquationsIn::force`].
    fn force<D: Scalar>(&self, th: &Theta<D>, leg: &LegAt<D>) -> D;
    /// See [`EquationsIn::leg_rates`].
    fn leg_rates<D: Scalar>(&self, th: &Theta<D>, leg: &LegAt<D>, u: &[D]) -> Vec<D>;
    /// See [`EquationsIn::actuator_rate`].
    fn actuator_rate<D: Scalar>(&self, th: &Theta<D>, leg: &LegAt<D>) -> D;
    /// See [`EquationsIn::boundary`].
    fn boundary<D: Scalar>(&self, _id: usize, _th: &Theta<D>, _leg: &LegAt<D>) -> D {
        D::from(0.0)
    }
}

impl<T: GenericEquations, D: Scalar> EquationsIn<D> for T {
    fn force(&self, th: &Theta<D>, leg: &LegAt<D>) -> D {
        GenericEquations::force(self, th, leg)
    }
    fn leg_rates(&self, th: &Theta<D>, leg: &LegAt<D>, u: &[D]) -> Vec<D> {
        GenericEquations::leg_rates(self, th, leg, u)
    }
    fn actuator_rate(&self, th: &Theta<D>, leg: &LegAt<D>) -> D {
        GenericEquations::actuator_rate(self, th, leg)
    }
    fn boundary(&self, id: usize, th: &Theta<D>, leg: &LegAt<D>) -> D {
        GenericEquations::boundary(self, id, th, leg)
    }
}

impl<T: GenericEquations> Equations for T {
    fn f64(&self) -> &dyn EquationsIn<f64> {
        self
    }
    fn dual(&self) -> &dyn EquationsIn<crate::model::dual::D1> {
        self
    }
    fn dual2(&self) -> &dyn EquationsIn<crate::model::dual::D2> {
        self
    }
    fn dual64(&self) -> &dyn EquationsIn<num_dual::Dual64> {
        self
    }
    fn dual2_small(&self) -> &dyn EquationsIn<crate::model::dual::D2Small> {
        self
    }
}
