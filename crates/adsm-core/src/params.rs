//! Model and mesh parameters (docs/formulation.md §1, §5), validated when built.

use crate::error::{AdsmError, Range};
use crate::model::ModelKind;
use serde::{Deserialize, Serialize};

/// The paper's mean step lengths (m) at its three treadmill speeds (m/s), Table 1.
pub const PAPER_STEP_LENGTHS: [(f64, f64); 3] = [(1.00, 0.53), (1.25, 0.62), (1.50, 0.69)];

/// Step length (m) the paper measured at `speed` (m/s), if it is one of its speeds.
pub fn paper_step_length(speed: f64) -> Option<f64> {
    PAPER_STEP_LENGTHS
        .iter()
        .find(|(v, _)| (v - speed).abs() < 1e-9)
        .map(|&(_, l)| l)
}

/// Collocation mesh: number of trapezoidal intervals in each phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Mesh {
    /// Intervals in double support (default 20).
    pub n_ds: usize,
    /// Intervals in single support (default 40).
    pub n_ss: usize,
}

impl Default for Mesh {
    fn default() -> Self {
        Mesh { n_ds: 20, n_ss: 40 }
    }
}

/// Largest mesh accepted per phase: far beyond any mesh study, small enough that a
/// typo (1e9) is refused instead of exhausting memory.
pub const MAX_INTERVALS: usize = 2000;

/// All parameters of one optimal-control problem. Build with [`Params::builder`] or
/// [`Params::new`]; both validate. A `Params` obtained from JSON should be checked
/// with [`Params::validate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Body mass M (kg).
    pub mass: f64,
    /// Gravity g (m/s²).
    pub gravity: f64,
    /// Maximal leg length Lmax (m).
    pub l_max: f64,
    /// Walking speed v (m/s).
    pub speed: f64,
    /// Step length Lstep (m).
    pub step_length: f64,
    /// Leg stiffness k (N/m).
    pub k: f64,
    /// Leg damping c (N·s/m², Hunt–Crossley).
    pub c: f64,
    /// Objective weight alpha in [0, 1]: J = (1 − alpha)·J_w + alpha·J_f.
    pub alpha: f64,
    /// Efficiency of positive actuator work b+ (default 0.25).
    pub b_pos: f64,
    /// Efficiency of negative actuator work b− (default 1.20).
    pub b_neg: f64,
    /// Collocation mesh.
    pub mesh: Mesh,
    /// The walking model (files written before the model family read as the ADSM).
    #[serde(default)]
    pub model: ModelKind,
}

impl Params {
    /// Builder starting from the paper's defaults at 1.25 m/s (k = 5e4, c = 2e4,
    /// alpha = 2.2e-4, the 1.25 m/s best fit).
    pub fn builder() -> ParamsBuilder {
        ParamsBuilder::default()
    }

    /// Parameters at a speed with the paper's subject and the given k, c, alpha.
    /// The step length is the paper's for that speed (error otherwise: use the builder).
    pub fn new(speed: f64, k: f64, c: f64, alpha: f64) -> Result<Params, AdsmError> {
        Params::builder()
            .speed(speed)
            .k(k)
            .c(c)
            .alpha(alpha)
            .build()
    }

    /// Step time T = Lstep / v (s).
    pub fn step_time(&self) -> f64 {
        self.step_length / self.speed
    }

    /// Body weight M·g (N).
    pub fn weight(&self) -> f64 {
        self.mass * self.gravity
    }

    /// The relative change from `self` to `other` of each parameter a sweep, a fit or
    /// a grid varies: k, c, alpha, speed and step length, each |b − a|/|a| (a
    /// parameter at 0 has changed by 0 where it stays there, else by infinity).
    pub fn relative_changes(&self, other: &Params) -> [(&'static str, f64); 5] {
        let change = |a: f64, b: f64| {
            if a == 0.0 {
                if b == 0.0 {
                    0.0
                } else {
                    f64::INFINITY
                }
            } else {
                (b - a).abs() / a.abs()
            }
        };
        [
            ("k", change(self.k, other.k)),
            ("c", change(self.c, other.c)),
            ("alpha", change(self.alpha, other.alpha)),
            ("speed", change(self.speed, other.speed)),
            ("step_length", change(self.step_length, other.step_length)),
        ]
    }

    /// Whether `other` is the same problem as `self` but for the parameters of
    /// [`Params::relative_changes`]: the same model, mesh and physical constants.
    pub fn same_but_varied(&self, other: &Params) -> bool {
        self.model == other.model
            && self.mesh == other.mesh
            && self.mass == other.mass
            && self.gravity == other.gravity
            && self.l_max == other.l_max
            && self.b_pos == other.b_pos
            && self.b_neg == other.b_neg
    }

    /// Check every field; the error names the field, its value and the allowed range.
    pub fn validate(&self) -> Result<(), AdsmError> {
        let pos = Range::Positive;
        check("mass", self.mass, pos)?;
        check("gravity", self.gravity, pos)?;
        check("l_max", self.l_max, pos)?;
        check("speed", self.speed, pos)?;
        check("k", self.k, pos)?;
        check("c", self.c, Range::NonNegative)?;
        check("alpha", self.alpha, Range::Closed(0.0, 1.0))?;
        check("b_pos", self.b_pos, pos)?;
        check("b_neg", self.b_neg, pos)?;
        check(
            "step_length",
            self.step_length,
            Range::Open(0.0, 2.0 * self.l_max),
        )?;
        for (name, n) in [("n_ds", self.mesh.n_ds), ("n_ss", self.mesh.n_ss)] {
            if !(2..=MAX_INTERVALS).contains(&n) {
                return Err(AdsmError::InvalidParameter {
                    field: name.into(),
                    value: n as f64,
                    range: Range::IntClosed(2, MAX_INTERVALS),
                });
            }
        }
        if let ModelKind::Slip { l0, .. } = self.model {
            check("l0", l0, Range::Closed(0.5, self.l_max))?;
        }
        Ok(())
    }
}

fn check(field: &str, value: f64, range: Range) -> Result<(), AdsmError> {
    if value.is_finite() && range.contains(value) {
        Ok(())
    } else {
        Err(AdsmError::InvalidParameter {
            field: field.into(),
            value,
            range,
        })
    }
}

/// Builder for [`Params`]; every setter takes physical units, `build` validates.
#[derive(Clone, Debug)]
pub struct ParamsBuilder {
    mass: f64,
    gravity: f64,
    l_max: f64,
    speed: f64,
    step_length: Option<f64>,
    k: f64,
    c: f64,
    alpha: f64,
    b_pos: f64,
    b_neg: f64,
    mesh: Mesh,
    model: ModelKind,
}

/// The default maximal leg length L_max (m), also the SLIP's default rest length.
pub const L_MAX_DEFAULT: f64 = 1.21;

impl Default for ParamsBuilder {
    fn default() -> Self {
        ParamsBuilder {
            mass: 69.7,
            gravity: 9.81,
            l_max: L_MAX_DEFAULT,
            speed: 1.25,
            step_length: None,
            k: 5e4,
            c: 2e4,
            alpha: 2.2e-4,
            b_pos: 0.25,
            b_neg: 1.20,
            mesh: Mesh::default(),
            model: ModelKind::Adsm,
        }
    }
}

macro_rules! setter {
    ($name:ident, $doc:literal) => {
        #[doc = $doc]
        pub fn $name(mut self, v: f64) -> Self {
            self.$name = v;
            self
        }
    };
}

impl ParamsBuilder {
    setter!(mass, "Body mass M (kg), default 69.7.");
    setter!(gravity, "Gravity g (m/s²), default 9.81.");
    setter!(l_max, "Maximal leg length Lmax (m), default 1.21.");
    setter!(speed, "Walking speed v (m/s), default 1.25.");
    setter!(k, "Leg stiffness k (N/m).");
    setter!(c, "Leg damping c (N·s/m²).");
    setter!(alpha, "Objective weight alpha in [0, 1].");
    setter!(b_pos, "Efficiency of positive work b+, default 0.25.");
    setter!(b_neg, "Efficiency of negative work b−, default 1.20.");

    /// Step length Lstep (m); default: the paper's for speeds 1.00 / 1.25 / 1.50.
    pub fn step_length(mut self, v: f64) -> Self {
        self.step_length = Some(v);
        self
    }

    /// Optional step length (None: the paper's for the speed).
    pub fn step_length_opt(mut self, v: Option<f64>) -> Self {
        self.step_length = v;
        self
    }

    /// The walking model (default: the paper's ADSM).
    pub fn model(mut self, m: ModelKind) -> Self {
        self.model = m;
        self
    }

    /// Mesh (N_DS, N_SS) intervals.
    pub fn mesh(mut self, n_ds: usize, n_ss: usize) -> Self {
        self.mesh = Mesh { n_ds, n_ss };
        self
    }

    /// Validate and build.
    pub fn build(self) -> Result<Params, AdsmError> {
        let step_length = match self.step_length {
            Some(l) => l,
            None => match paper_step_length(self.speed) {
                Some(l) => l,
                None => {
                    // Validate the speed first so a NaN speed reports as such.
                    check("speed", self.speed, Range::Positive)?;
                    return Err(AdsmError::MissingStepLength { speed: self.speed });
                }
            },
        };
        let p = Params {
            mass: self.mass,
            gravity: self.gravity,
            l_max: self.l_max,
            speed: self.speed,
            step_length,
            k: self.k,
            c: self.c,
            alpha: self.alpha,
            b_pos: self.b_pos,
            b_neg: self.b_neg,
            mesh: self.mesh,
            model: self.model,
        };
        p.validate()?;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_step_lengths_fill_in() {
        for (v, l) in PAPER_STEP_LENGTHS {
            let p = Params::new(v, 5e4, 100.0, 0.0).unwrap();
            assert_eq!(p.step_length, l);
        }
        assert!(matches!(
            Params::new(1.1, 5e4, 100.0, 0.0),
            Err(AdsmError::MissingStepLength { .. })
        ));
    }

    #[test]
    fn rejects_each_bad_field_by_name() {
        let b = || Params::builder();
        let cases: Vec<(ParamsBuilder, &str)> = vec![
            (b().mass(0.0), "mass"),
            (b().gravity(-1.0), "gravity"),
            (b().l_max(f64::NAN), "l_max"),
            (b().speed(f64::INFINITY), "speed"),
            (b().k(0.0), "k"),
            (b().c(-1.0), "c"),
            (b().alpha(1.5), "alpha"),
            (b().alpha(-0.1), "alpha"),
            (b().b_pos(0.0), "b_pos"),
            (b().b_neg(f64::NAN), "b_neg"),
            (b().step_length(2.5), "step_length"),
            (b().step_length(0.0), "step_length"),
            (b().mesh(1, 40), "n_ds"),
            (b().mesh(20, 1), "n_ss"),
        ];
        for (builder, field) in cases {
            match builder.build() {
                Err(AdsmError::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: expected rejection, got {other:?}"),
            }
        }
    }

    #[test]
    fn message_names_value_and_range() {
        let e = Params::builder().alpha(1.5).build().unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("alpha") && m.contains("1.5") && m.contains("[0, 1]"),
            "{m}"
        );
    }

    #[test]
    fn relative_changes_are_per_parameter_and_a_zero_must_stay_zero() {
        let p = Params::builder()
            .k(5e4)
            .c(0.0)
            .alpha(2.2e-4)
            .build()
            .unwrap();
        let mut q = p.clone();
        q.k *= 1.01;
        q.speed = 1.3;
        let ch = p.relative_changes(&q);
        assert_eq!(ch[0].0, "k");
        assert!((ch[0].1 - 0.01).abs() < 1e-12);
        assert_eq!(ch[1], ("c", 0.0));
        assert_eq!(ch[2], ("alpha", 0.0));
        assert!((ch[3].1 - 0.05 / 1.25).abs() < 1e-12);
        q.c = 1.0;
        assert_eq!(p.relative_changes(&q)[1], ("c", f64::INFINITY));
        assert!(p.same_but_varied(&q));
        q.mesh = Mesh { n_ds: 10, n_ss: 40 };
        assert!(!p.same_but_varied(&q));
        let mut r = p.clone();
        r.model = ModelKind::MinimalBiped;
        assert!(!p.same_but_varied(&r));
    }
}
