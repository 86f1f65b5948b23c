//! The problem flags, declared once: the point (speed, step length, k, c, alpha) in
//! [`ProblemArgs`], flattened into `solve`, `sweep` and `fit`; the mesh, the solver
//! settings and the starts of each solve in [`SolverArgs`], flattened into
//! `ProblemArgs` and into `bestfit` and `grid` (whose points are the paper's cases and
//! lists of values).
//!
//! What differs between subcommands is set where the subcommand is declared, with
//! clap's `mut_arg` on these declarations: a default (`solve` and `fit` hold k, c and
//! alpha at [`DEFAULT_K`], [`DEFAULT_C`], [`DEFAULT_ALPHA`]; `sweep` at the Table 1
//! values of each sweep), a help text, whether the flag is required.

use crate::sweep_cmd::MethodArg;
use adsm_core::model::{ModelChoice, ModelKind, MODEL_NAMES};
use adsm_core::{AdsmError, Globalization, Mesh, Params, ParamsBuilder, Settings};

/// `--speed` of `solve` and `sweep` (m/s).
pub(crate) const DEFAULT_SPEED: &str = "1.25";
/// `--k` of `solve` and `fit` (N/m).
pub(crate) const DEFAULT_K: &str = "50000";
/// `--c` of `solve` and `fit` (N·s/m²).
pub(crate) const DEFAULT_C: &str = "20000";
/// `--alpha` of `solve` and `fit`.
pub(crate) const DEFAULT_ALPHA: &str = "0.00022";

/// The problem at one point, and how it is solved.
#[derive(clap::Args, Debug)]
pub struct ProblemArgs {
    /// Walking speed v (m/s). 1.0, 1.25 and 1.5 fill in the paper's step length.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) speed: Option<f64>,
    /// Step length (m); required at speeds other than 1.0, 1.25, 1.5.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) step_length: Option<f64>,
    /// Leg stiffness k (N/m).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) k: Option<f64>,
    /// Leg damping c (N·s/m²).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) c: Option<f64>,
    /// Objective weight alpha in [0, 1]: J = (1 − alpha)·J_w + alpha·J_f.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) alpha: Option<f64>,
    #[command(flatten)]
    pub(crate) solver: SolverArgs,
}

/// The mesh, the solver settings and the starts of every solve.
#[derive(clap::Args, Debug)]
pub struct SolverArgs {
    /// Collocation intervals in double support.
    #[arg(long, default_value_t = 20)]
    pub(crate) n_ds: usize,
    /// Collocation intervals in single support.
    #[arg(long, default_value_t = 40)]
    pub(crate) n_ss: usize,
    /// The NLP solver: the primal–dual interior point on the NLP itself (one Newton
    /// step per iteration; where it stalls the SQP takes over), or the SQP
    /// (docs/solver.md).
    #[arg(long, value_enum, default_value_t = MethodArg::InteriorPoint)]
    pub(crate) method: MethodArg,
    /// Maximal iterations per solve.
    #[arg(long)]
    pub(crate) max_iter: Option<usize>,
    /// Scaled KKT tolerance.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) tol: Option<f64>,
    /// Working sets each subproblem tries on the previous one's active set (one LDLᵀ
    /// solve each) before the interior-point solver takes it, where alpha > 0; 0 turns
    /// this off.
    #[arg(long)]
    pub(crate) active_set_rounds: Option<usize>,
    /// Warm re-solves (`--init`, the steps of sweeps, grids, fits and the smoothing
    /// pass) first by the tangent predictor and Newton corrections on the start's
    /// active set, falling back to the plain warm start (docs/fit.md, Sensitivities).
    #[arg(long)]
    pub(crate) predictor: bool,
    /// Step acceptance of the SQP line search.
    #[arg(long, value_enum, default_value_t = GlobalizationArg::Filter)]
    pub(crate) globalization: GlobalizationArg,
    /// Starting points of each solve (the default guess, alpha and damping homotopies,
    /// the other method's solve, shaped guesses; see docs/multistart.md), solved in
    /// parallel, the best kept and every distinct optimum listed; 1: the default guess
    /// only.
    #[arg(long, default_value = "1")]
    starts: Option<usize>,
    #[command(flatten)]
    pub(crate) model: ModelArgs,
}

/// The walking model and its own options (docs/formulation.md §8).
#[derive(clap::Args, Debug, Default)]
pub struct ModelArgs {
    /// The walking model: the paper's ADSM (Hunt–Crossley leg in series with an
    /// actuator), a Kelvin–Voigt leg, the rigid-leg minimal biped (no k, no c) or the
    /// passive SLIP (no c).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(MODEL_NAMES))]
    pub(crate) model: Option<String>,
    /// kelvin-voigt: the spring's rate at heel strike, fixed at rest (default) or free
    /// (a force jump at heel strike may be chosen).
    #[arg(long, value_parser = ["fixed", "free"])]
    pub(crate) contact_rate: Option<String>,
    /// slip: the leg's rest length L0 (m; default l_max = 1.21).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) l0: Option<f64>,
    /// slip: parameters the optimizer chooses within bounds, `k`, `l0` or `k,l0`.
    #[arg(long, value_delimiter = ',')]
    pub(crate) free: Vec<String>,
}

/// Whether `--flag` appears on the command line (a flag with a clap default cannot
/// tell otherwise).
fn given(flag: &str) -> bool {
    let eq = format!("{flag}=");
    std::env::args().any(|a| a == flag || a.starts_with(&eq))
}

impl ModelArgs {
    /// The model, or an error naming a flag the model does not read (`--k` for the
    /// minimal biped, `--c` for it and the SLIP, a model option of another model).
    pub(crate) fn kind(&self) -> Result<ModelKind, AdsmError> {
        ModelChoice {
            name: self.model.clone(),
            contact_rate: self.contact_rate.clone(),
            l0: self.l0,
            free: self.free.clone(),
            k_given: given("--k"),
            c_given: given("--c"),
        }
        .resolve(adsm_core::L_MAX_DEFAULT)
    }
}

/// `--globalization` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum GlobalizationArg {
    /// Filter (IPOPT's rules), the l1 merit where the filter rejects.
    Filter,
    /// l1 merit function with Armijo backtracking only.
    Merit,
}

impl SolverArgs {
    /// The starts of each solve.
    pub(crate) fn starts(&self) -> usize {
        self.starts.unwrap_or(1)
    }

    /// `--starts` where given on a subcommand without a default for it (`fit`).
    pub(crate) fn starts_given(&self) -> Option<usize> {
        self.starts
    }

    /// The mesh.
    pub(crate) fn mesh(&self) -> Mesh {
        Mesh {
            n_ds: self.n_ds,
            n_ss: self.n_ss,
        }
    }

    /// The solver settings (the defaults where a flag is not given), validated.
    pub(crate) fn settings(&self, verbose: bool) -> Result<Settings, AdsmError> {
        let d = Settings::default();
        Settings::builder()
            .max_iter(self.max_iter.unwrap_or(d.max_iter))
            .tol(self.tol.unwrap_or(d.tol))
            .active_set_rounds(self.active_set_rounds.unwrap_or(d.active_set_rounds))
            .globalization(match self.globalization {
                GlobalizationArg::Filter => Globalization::Filter,
                GlobalizationArg::Merit => Globalization::Merit,
            })
            .method(self.method.method())
            .predictor(self.predictor)
            .verbose(verbose)
            .build()
    }
}

impl ProblemArgs {
    /// The parameters, with `held` = (k, c, alpha) where a flag has no value (the
    /// subcommands with clap defaults always have one) and `step_length` where
    /// `--step-length` is not given (None: the builder fills in the paper's or refuses).
    pub(crate) fn builder(
        &self,
        held: (f64, f64, f64),
        step_length: Option<f64>,
    ) -> Result<ParamsBuilder, AdsmError> {
        let speed = self.speed.expect("--speed has a default or is required");
        Ok(Params::builder()
            .model(self.solver.model.kind()?)
            .speed(speed)
            .step_length_opt(self.step_length.or(step_length))
            .k(self.k.unwrap_or(held.0))
            .c(self.c.unwrap_or(held.1))
            .alpha(self.alpha.unwrap_or(held.2))
            .mesh(self.solver.n_ds, self.solver.n_ss))
    }

    /// The parameters of a subcommand whose k, c, alpha and speed have clap defaults
    /// or are required (`solve`, `fit`).
    pub(crate) fn params(&self) -> Result<Params, AdsmError> {
        let given = |v: Option<f64>| v.expect("the flag has a default");
        self.builder((given(self.k), given(self.c), given(self.alpha)), None)?
            .build()
    }
}
