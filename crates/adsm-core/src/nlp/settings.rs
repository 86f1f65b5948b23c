//! The solvers' settings (both methods): a validated builder with a one-line doc per field.

use crate::error::{AdsmError, Range};
use serde::{Deserialize, Serialize};

/// How the line search decides whether a trial point is good enough.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Globalization {
    /// Filter (IPOPT's rules); the ℓ1 merit decides where the filter rejects.
    #[default]
    Filter,
    /// ℓ1 merit function f + ν·‖c‖₁ with Armijo backtracking only.
    Merit,
}

/// The NLP solver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// The SQP with convexified models and interior-point subproblems (`crate::sqp`).
    Sqp,
    /// A primal–dual interior point on the NLP itself, one Newton step per iteration
    /// (`crate::ipm`; no rescaling restarts, no active-set or trust-box settings). The
    /// default: where it stalls, the SQP solves the problem ([`crate::solve`](fn@crate::solve)).
    #[default]
    InteriorPoint,
}

impl Method {
    /// The method of settings written before the field existed (the SQP was the only
    /// one), so that an old checkpoint is not taken for an interior-point run, nor an
    /// old solution for the interior point's.
    pub(crate) fn before_field() -> Method {
        Method::Sqp
    }

    /// The other method: the SQP for the interior point, and the other way round.
    pub fn other(self) -> Method {
        match self {
            Method::InteriorPoint => Method::Sqp,
            Method::Sqp => Method::InteriorPoint,
        }
    }
}

/// SQP settings; build with [`Settings::builder`] (validated) or use the default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Scaled KKT tolerance (stationarity, complementarity, constraint violation). 1e-6.
    pub tol: f64,
    /// Looser tolerance accepted when progress stalls. 1e-4.
    pub acceptable_tol: f64,
    /// Maximal SQP iterations. 1000.
    pub max_iter: usize,
    /// Wall-time limit (s). 300.
    pub max_time: f64,
    /// Largest box on each scaled step component at the default mesh (20, 40); finer
    /// meshes scale it by N_SS/40. The box adapts below it to the steps the line
    /// search accepts. 10.
    pub trust_box: f64,
    /// Diagonal regularization δ added to the convexified Hessian (scaled). 1e-8:
    /// at alpha = 0 the reduced Hessian has directions of curvature ~1e-8 (the
    /// double-support controls), where a larger δ caps each step at |∇L|/δ and the
    /// iterates creep (1e-6 took 150–180 iterations where 1e-8 takes ~55).
    pub hessian_reg: f64,
    /// Tolerance of the interior-point subproblem solves (the bound-eliminating one
    /// and Clarabel behind it). 1e-10.
    pub qp_tol: f64,
    /// Clarabel's iteration limit per subproblem (the bound-eliminating interior
    /// point stops at 60 and hands over). 200.
    pub qp_max_iter: u32,
    /// Working sets the active-set solve of a subproblem tries (starting from the
    /// previous subproblem's active set) before the interior point solves it, where alpha > 0;
    /// 0 turns it off. 8: accepted attempts mostly take 1–5, and one round (an LDLᵀ
    /// factorization) costs about half an interior-point iteration.
    #[serde(default = "default_active_set_rounds")]
    pub active_set_rounds: usize,
    /// Armijo constant of the line search. 1e-4.
    pub armijo: f64,
    /// Step acceptance: filter (default) or ℓ1 merit only.
    #[serde(default)]
    pub globalization: Globalization,
    /// The NLP solver: the interior point on the NLP (default) or the SQP.
    #[serde(default = "Method::before_field")]
    pub method: Method,
    /// Warm re-solves by the tangent predictor: from a warm start at parameters
    /// close to the problem's, a step along the optimum's tangent and Newton
    /// corrections on its active set, before the warm-started solver
    /// (`crate::sensitivity::predictor`). Off by default (at the Fig. 4 cases it
    /// gives up on most small changes, see docs/fit.md); files written before the
    /// field read as off, and it is written only where on.
    #[serde(default = "default_predictor", skip_serializing_if = "is_off")]
    pub predictor: bool,
    /// Print one line per iteration to stderr.
    pub verbose: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            tol: 1e-6,
            acceptable_tol: 1e-4,
            max_iter: 1000,
            max_time: 300.0,
            trust_box: 10.0,
            hessian_reg: 1e-8,
            qp_tol: 1e-10,
            qp_max_iter: 200,
            active_set_rounds: default_active_set_rounds(),
            armijo: 1e-4,
            globalization: Globalization::Filter,
            method: Method::InteriorPoint,
            predictor: default_predictor(),
            verbose: false,
        }
    }
}

fn default_active_set_rounds() -> usize {
    8
}

fn default_predictor() -> bool {
    false
}

fn is_off(on: &bool) -> bool {
    !*on
}

impl Settings {
    /// Builder from the defaults.
    pub fn builder() -> SettingsBuilder {
        SettingsBuilder(Settings::default())
    }

    /// The same settings with the other method ([`Method::other`]).
    pub fn with_other_method(&self) -> Settings {
        Settings {
            method: self.method.other(),
            ..self.clone()
        }
    }

    /// Check every field, naming the bad one.
    pub fn validate(&self) -> Result<(), AdsmError> {
        let bad = |field: &str, value: f64, range: Range| AdsmError::InvalidParameter {
            field: field.into(),
            value,
            range,
        };
        let pos = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(field, v, Range::Positive))
            }
        };
        pos("tol", self.tol)?;
        pos("acceptable_tol", self.acceptable_tol)?;
        pos("max_time", self.max_time)?;
        pos("trust_box", self.trust_box)?;
        pos("qp_tol", self.qp_tol)?;
        if !(self.hessian_reg.is_finite() && self.hessian_reg >= 0.0) {
            return Err(bad("hessian_reg", self.hessian_reg, Range::NonNegative));
        }
        if !(self.armijo > 0.0 && self.armijo < 0.5) {
            return Err(bad("armijo", self.armijo, Range::Open(0.0, 0.5)));
        }
        if self.max_iter == 0 || self.max_iter > 100_000 {
            return Err(bad(
                "max_iter",
                self.max_iter as f64,
                Range::IntClosed(1, 100_000),
            ));
        }
        if self.active_set_rounds > 1000 {
            return Err(bad(
                "active_set_rounds",
                self.active_set_rounds as f64,
                Range::IntClosed(0, 1000),
            ));
        }
        if self.qp_max_iter == 0 || self.qp_max_iter > 10_000 {
            return Err(bad(
                "qp_max_iter",
                self.qp_max_iter as f64,
                Range::IntClosed(1, 10_000),
            ));
        }
        Ok(())
    }
}

/// Builder for [`Settings`].
#[derive(Clone, Debug)]
pub struct SettingsBuilder(Settings);

/// One builder setter per settings field: `$name(value)` sets `Settings::$name`.
macro_rules! setters {
    ($($(#[$doc:meta])* $name:ident: $ty:ty;)*) => {
        $(
            $(#[$doc])*
            pub fn $name(mut self, v: $ty) -> Self {
                self.0.$name = v;
                self
            }
        )*
    };
}

impl SettingsBuilder {
    setters! {
        /// KKT tolerance.
        tol: f64;
        /// Acceptable tolerance.
        acceptable_tol: f64;
        /// Iteration limit.
        max_iter: usize;
        /// Time limit (s).
        max_time: f64;
        /// Largest step box.
        trust_box: f64;
        /// Hessian regularization.
        hessian_reg: f64;
        /// Subproblem tolerance.
        qp_tol: f64;
        /// Subproblem iteration limit.
        qp_max_iter: u32;
        /// Active-set rounds per subproblem (0: off).
        active_set_rounds: usize;
        /// Armijo constant.
        armijo: f64;
        /// Step acceptance rule.
        globalization: Globalization;
        /// NLP solver.
        method: Method;
        /// Tangent predictor on warm re-solves.
        predictor: bool;
        /// Per-iteration log on stderr.
        verbose: bool;
    }
    /// Validate and build.
    pub fn build(self) -> Result<Settings, AdsmError> {
        self.0.validate()?;
        Ok(self.0)
    }
}
