//! Globalized SQP: the exact-Hessian quadratic model made convex (see
//! [`crate::convexify`]; J_f by its exact quadratic, or by the second-order cone of its
//! linearization in the clipped fallback, which at alpha = 0 gets a secant correction
//! along the last step) and the linearized constraints, solved by
//! Clarabel; a filter line search (the ℓ1 merit where it rejects) with a second-order
//! correction; elastic mode when the linearization is inconsistent. Stops on a scaled
//! KKT test.

use crate::convexify::{secant_downdate, Convexifier, Model as HessModel};
use crate::error::{AdsmError, Range};
use crate::filter::{Filter, Verdict};
use crate::qp::{default_chain, ActiveSet, ConeData, QpData, QpResult, SolverChain, Subproblem};
use crate::transcription::{ConstraintEval, Entries, NormModel, Transcription, JF_EPS};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Factor by which the box shrinks after a cut step (the cut step itself is taken).
const RADIUS_CUT: f64 = 0.5;

/// Relative predicted merit decrease below which a feasible full step is taken even
/// if the merit function, at rounding level, does not decrease.
const NOISE_PRED: f64 = 1e-10;

/// Smallest step box (scaled units).
const MIN_RADIUS: f64 = 1e-6;

/// Successive tiny steps (< 1e-6) from active-set subproblems after which the rest of
/// a solve uses Clarabel alone (see the SQP loop).
const ACTIVE_SET_STALLS: usize = 3;

/// A run that may stop for a rescale does so when the double-support controls' scale
/// ratio of the current T_DS ([`Transcription::ds_control_ratio`]) differs from the
/// factor in use by more than this factor.
const RESCALE_RATIO: f64 = 2.0;

/// Iterations a run makes before it may stop for a rescale (the first iterations of
/// a cold solve move T_DS widely).
const RESCALE_MIN_ITER: usize = 10;

/// Scaled distance at which a bound or inequality counts as active.
const BOUND_ACTIVE: f64 = 1e-7;

/// Why the SQP stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Status {
    /// Scaled KKT test passed at the requested tolerance.
    Converged,
    /// Passed at the looser acceptable tolerance only (no further progress possible).
    Acceptable,
    /// Iteration limit reached.
    MaxIterations,
    /// Time limit reached.
    MaxTime,
    /// The constraints could not be satisfied: the elastic subproblem stalled at a
    /// point of nonzero violation (locally infeasible).
    Infeasible,
    /// The line search could not decrease the merit function.
    LineSearchFailed,
    /// A subproblem failed, or a non-finite value appeared.
    NumericalError,
}

impl Status {
    /// Whether the result may be trusted as a (local) optimum.
    pub fn is_success(&self) -> bool {
        matches!(self, Status::Converged | Status::Acceptable)
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{self:?}")
    }
}

/// How the line search decides whether a trial point is good enough.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Globalization {
    /// Filter (IPOPT's rules); the ℓ1 merit decides where the filter rejects.
    #[default]
    Filter,
    /// ℓ1 merit function f + ν·‖c‖₁ with Armijo backtracking only.
    Merit,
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
    /// Largest box on each scaled step component; the box adapts below it to the
    /// steps the line search accepts. 10.
    pub trust_box: f64,
    /// Diagonal regularization δ added to the convexified Hessian (scaled). 1e-8:
    /// at alpha = 0 the reduced Hessian has directions of curvature ~1e-8 (the
    /// double-support controls), where a larger δ caps each step at |∇L|/δ and the
    /// iterates creep (1e-6 took 150–180 iterations where 1e-8 takes ~55).
    pub hessian_reg: f64,
    /// Clarabel tolerance for the subproblems. 1e-10.
    pub qp_tol: f64,
    /// Clarabel iteration limit per subproblem. 200.
    pub qp_max_iter: u32,
    /// Working sets the active-set solve of a subproblem tries (starting from the
    /// previous subproblem's active set) before Clarabel solves it, where alpha > 0;
    /// 0 turns it off. 8: accepted attempts mostly take 1–5, and one round (an LDLᵀ
    /// factorization) costs about half an interior-point iteration.
    #[serde(default = "default_active_set_rounds")]
    pub active_set_rounds: usize,
    /// Armijo constant of the line search. 1e-4.
    pub armijo: f64,
    /// Step acceptance: filter (default) or ℓ1 merit only.
    #[serde(default)]
    pub globalization: Globalization,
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
            verbose: false,
        }
    }
}

fn default_active_set_rounds() -> usize {
    8
}

impl Settings {
    /// Builder from the defaults.
    pub fn builder() -> SettingsBuilder {
        SettingsBuilder(Settings::default())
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
        /// Per-iteration log on stderr.
        verbose: bool;
    }
    /// Validate and build.
    pub fn build(self) -> Result<Settings, AdsmError> {
        self.0.validate()?;
        Ok(self.0)
    }
}

/// Wall time spent per phase (s).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct PhaseTimes {
    /// Constraint, objective and derivative evaluation.
    pub evaluation: f64,
    /// Hessian evaluation and convexification.
    pub hessian: f64,
    /// Subproblems: Clarabel (setup and solve) and the active-set attempts.
    pub subproblem: f64,
    /// The active-set attempts alone (accepted or not), part of `subproblem`.
    #[serde(default)]
    pub active_set: f64,
    /// Line search (trial evaluations).
    pub line_search: f64,
    /// Total.
    pub total: f64,
}

/// What the solver did and how good the result is.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct SolveInfo {
    /// SQP iterations.
    pub iterations: usize,
    /// Total Clarabel iterations.
    pub qp_iterations: u64,
    /// Subproblems solved (elastic ones included).
    pub qp_solves: usize,
    /// Elastic subproblems solved.
    pub elastic_solves: usize,
    /// Iterations whose model fell back to element-wise clipping.
    pub clipped_models: usize,
    /// Clipped models that got the secant correction along the last step.
    #[serde(default)]
    pub secant_models: usize,
    /// Subproblems solved on the previous subproblem's active set (one LDLᵀ solve
    /// each, no interior-point iterations; see [`crate::qp`]).
    #[serde(default)]
    pub active_set_solves: usize,
    /// LDLᵀ factorizations of those attempts (accepted or not).
    #[serde(default)]
    pub kkt_factorizations: u64,
    /// The active-set solves were stopped for the rest of the solve after successive
    /// tiny steps that did not converge (Clarabel solved the remaining subproblems).
    #[serde(default)]
    pub active_set_stopped: bool,
    /// Second-order corrections tried (one extra subproblem each).
    #[serde(default)]
    pub soc_tried: usize,
    /// Second-order corrections accepted by the line search.
    #[serde(default)]
    pub soc_accepted: usize,
    /// Max scaled constraint violation.
    pub constraint_violation: f64,
    /// Worst constraint's violation in physical units.
    pub worst_violation_physical: f64,
    /// Unit of `worst_violation_physical`.
    pub worst_violation_unit: String,
    /// Which constraint is worst.
    pub worst_constraint: String,
    /// Scaled stationarity ‖∇L‖∞ / s_d.
    pub stationarity: f64,
    /// Scaled complementarity.
    pub complementarity: f64,
    /// Final merit penalty.
    pub penalty: f64,
    /// Constraint evaluations.
    pub constraint_evals: usize,
    /// Jacobian evaluations.
    pub jacobian_evals: usize,
    /// Objective evaluations.
    pub objective_evals: usize,
    /// Hessian evaluations.
    pub hessian_evals: usize,
    /// LDLᵀ factorizations of the inertia tests that choose the model's ρ.
    #[serde(default)]
    pub inertia_tests: usize,
    /// Time per phase.
    pub times: PhaseTimes,
    /// Restarts with the double-support controls rescaled to the current T_DS (see
    /// [`crate::solve::solve`]).
    #[serde(default)]
    pub rescales: usize,
    /// Per-iteration record of the accepted steps (not written to files; the golden
    /// traces of `tests/golden.rs` compare it bit for bit).
    #[serde(skip)]
    pub trace: Vec<IterTrace>,
}

/// One accepted SQP iteration: the values at its start point and the step it took.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IterTrace {
    /// Scaled objective f̃ at the iteration's start point.
    pub f: f64,
    /// Max scaled constraint violation there.
    pub feasibility: f64,
    /// Scaled stationarity there.
    pub stationarity: f64,
    /// Merit penalty ν of the line search.
    pub penalty: f64,
    /// Accepted step length t.
    pub step: f64,
    /// Subproblem (interior-point) iterations of the iteration.
    pub qp_iterations: u64,
}

impl SolveInfo {
    /// Add the counters and times of a later run of the same solve; the result
    /// measures (violation, stationarity, complementarity, penalty) are the later run's.
    pub fn extend(&mut self, later: SolveInfo) {
        let mut sum = later;
        sum.iterations += self.iterations;
        sum.qp_iterations += self.qp_iterations;
        sum.qp_solves += self.qp_solves;
        sum.elastic_solves += self.elastic_solves;
        sum.clipped_models += self.clipped_models;
        sum.secant_models += self.secant_models;
        sum.active_set_solves += self.active_set_solves;
        sum.kkt_factorizations += self.kkt_factorizations;
        sum.active_set_stopped |= self.active_set_stopped;
        sum.soc_tried += self.soc_tried;
        sum.soc_accepted += self.soc_accepted;
        sum.constraint_evals += self.constraint_evals;
        sum.jacobian_evals += self.jacobian_evals;
        sum.objective_evals += self.objective_evals;
        sum.hessian_evals += self.hessian_evals;
        sum.inertia_tests += self.inertia_tests;
        let (a, b) = (&mut sum.times, &self.times);
        a.evaluation += b.evaluation;
        a.hessian += b.hessian;
        a.subproblem += b.subproblem;
        a.active_set += b.active_set;
        a.line_search += b.line_search;
        a.total += b.total;
        sum.rescales += self.rescales;
        let mut trace = std::mem::take(&mut self.trace);
        trace.append(&mut sum.trace);
        sum.trace = trace;
        *self = sum;
    }
}

/// Raw SQP output: the scaled point and multipliers.
#[derive(Clone, Debug)]
pub struct SqpOutput {
    /// Why it stopped.
    pub status: Status,
    /// Scaled variables.
    pub xs: Vec<f64>,
    /// Scaled row multipliers.
    pub lam: Vec<f64>,
    /// Scaled net bound multipliers (upper minus lower).
    pub zb: Vec<f64>,
    /// Diagnostics.
    pub info: SolveInfo,
    /// The run stopped, unconverged, for a rescale: T_DS moved far from the one the
    /// double-support controls' scale was set for (see [`Sqp::stop_for_rescale`]).
    pub rescale: bool,
}

/// KKT measures at a point.
struct Kkt {
    feas: f64,
    stat: f64,
    compl: f64,
}

/// The SQP solver bound to one transcription.
pub struct Sqp<'a> {
    tr: &'a Transcription,
    settings: &'a Settings,
    fixed: Vec<bool>,
    lo_s: Vec<f64>,
    hi_s: Vec<f64>,
    /// J_f residual scale (N/s^1.5): r̂ = r / jf_ref.
    jf_ref: f64,
    info: SolveInfo,
    stop_for_rescale: bool,
    /// Builds each subproblem structure's solvers.
    qp_chain: SolverChain,
}

impl<'a> Sqp<'a> {
    /// Prepare for `tr`.
    pub fn new(tr: &'a Transcription, settings: &'a Settings) -> Sqp<'a> {
        let lo_s: Vec<f64> = tr
            .lo
            .iter()
            .zip(&tr.var_scale)
            .map(|(l, s)| l / s)
            .collect();
        let hi_s: Vec<f64> = tr
            .hi
            .iter()
            .zip(&tr.var_scale)
            .map(|(h, s)| h / s)
            .collect();
        let fixed = lo_s.iter().zip(&hi_s).map(|(l, h)| l == h).collect();
        let p = &tr.params;
        Sqp {
            tr,
            settings,
            fixed,
            lo_s,
            hi_s,
            jf_ref: p.weight() / tr.step_time.powf(1.5),
            info: SolveInfo::default(),
            stop_for_rescale: false,
            qp_chain: default_chain,
        }
    }

    /// Let the run stop (with [`SqpOutput::rescale`]) once T_DS has moved so far that
    /// the double-support controls' scale of [`Transcription::ds_control_factor_for`]
    /// differs from the one in use by more than 2×, after at least 10 iterations.
    pub fn stop_for_rescale(mut self, yes: bool) -> Self {
        self.stop_for_rescale = yes;
        self
    }

    /// Solve the subproblems with the solvers `chain` builds (default:
    /// [`crate::qp::default_chain`]).
    #[allow(dead_code)]
    pub(crate) fn with_qp_chain(mut self, chain: SolverChain) -> Self {
        self.qp_chain = chain;
        self
    }

    fn viol1(&self, c: &[f64]) -> f64 {
        let ne = self.tr.n_eq;
        c[..ne].iter().map(|v| v.abs()).sum::<f64>()
            + c[ne..].iter().map(|v| v.max(0.0)).sum::<f64>()
    }

    fn viol_inf(&self, c: &[f64]) -> (f64, usize) {
        let ne = self.tr.n_eq;
        let mut worst = (0.0, 0);
        for (i, &v) in c.iter().enumerate() {
            let a = if i < ne { v.abs() } else { v.max(0.0) };
            if a > worst.0 || (i == 0 && a >= worst.0) {
                worst = (a, i);
            }
        }
        worst
    }

    /// Scaled objective f̃ (one evaluation).
    fn objective(&mut self, xs: &[f64]) -> f64 {
        self.info.objective_evals += 1;
        self.tr.objective(xs).0
    }

    fn constraints(&mut self, xs: &[f64], out: &mut ConstraintEval, jac: bool) {
        if jac {
            self.info.jacobian_evals += 1;
        }
        self.info.constraint_evals += 1;
        self.tr.constraints(xs, jac, out);
    }

    fn kkt(&self, xs: &[f64], grad: &[f64], ev: &ConstraintEval, lam: &[f64], zb: &[f64]) -> Kkt {
        let ne = self.tr.n_eq;
        let mut r = grad.to_vec();
        for ((&row, &col), &v) in ev.jac.rows.iter().zip(&ev.jac.cols).zip(&ev.jac.vals) {
            r[col] += lam[row] * v;
        }
        let mut compl: f64 = 0.0;
        for (i, ri) in r.iter_mut().enumerate() {
            if self.fixed[i] {
                *ri = 0.0;
                continue;
            }
            *ri += zb[i];
            // bound complementarity: z_upper·(hi − x), z_lower·(x − lo)
            if zb[i] > 0.0 && self.hi_s[i].is_finite() {
                compl = compl.max(zb[i] * (self.hi_s[i] - xs[i]));
            } else if zb[i] < 0.0 && self.lo_s[i].is_finite() {
                compl = compl.max(-zb[i] * (xs[i] - self.lo_s[i]));
            }
        }
        for i in ne..ev.c.len() {
            compl = compl.max((lam[i] * ev.c[i]).abs());
            // wrong-signed inequality multipliers count as stationarity error
        }
        let lam_norm: f64 =
            lam.iter().map(|v| v.abs()).sum::<f64>() + zb.iter().map(|v| v.abs()).sum::<f64>();
        let s_max = 100.0;
        let sd = ((lam_norm / (lam.len() + zb.len()) as f64) / s_max).max(1.0);
        let stat = r.iter().fold(0.0f64, |a, v| a.max(v.abs())) / sd;
        let dual_infeas = lam[ne..].iter().fold(0.0f64, |a, &v| a.max(-v));
        Kkt {
            feas: self.viol_inf(&ev.c).0,
            stat: stat.max(dual_infeas),
            compl: compl / sd,
        }
    }

    /// Run from scaled point `xs` with optional scaled multipliers (rows, bounds).
    pub fn run(mut self, mut xs: Vec<f64>, warm0: Option<(Vec<f64>, Vec<f64>)>) -> SqpOutput {
        let t0 = Instant::now();
        let tr = self.tr;
        let st = self.settings;
        let n = xs.len();
        let m = tr.n_rows();
        let alpha = tr.params.alpha;
        let cone_w = alpha * self.jf_ref / tr.scales.obj;
        let sqrt_eps = JF_EPS.sqrt() / self.jf_ref;
        for i in 0..n {
            xs[i] = xs[i].clamp(self.lo_s[i], self.hi_s[i]);
        }
        let warm0 = warm0.filter(|(l, z)| l.len() == m && z.len() == n);
        let warm = warm0.is_some();
        let (mut lam, mut zb) = warm0.unwrap_or_else(|| (vec![0.0; m], vec![0.0; n]));
        // The active set guessed for the next subproblem: a warm start's multipliers,
        // then each subproblem's own.
        let mut active_set_stalls = 0usize;
        let mut active: Option<ActiveSet> = warm.then(|| ActiveSet {
            rows: lam[tr.n_eq..].iter().map(|&l| l > 0.0).collect(),
            bounds: zb
                .iter()
                .zip(&self.fixed)
                .map(|(&z, &fixed)| (!fixed) as i8 * ((z > 0.0) as i8 - (z < 0.0) as i8))
                .collect(),
        });
        let mut ev = ConstraintEval::default();
        let mut hess = Entries::default();
        let mut jr = Entries::default();
        // subproblem structures: [quadratic J_f, cone J_f] × [plain, elastic], then the
        // clipped model with its secant correction, plain and elastic
        let mut subs: [Option<Subproblem>; 6] = [None, None, None, None, None, None];
        let mut convex: Option<Convexifier> = None;
        let mut norm = NormModel::default();
        let mut nu: f64 = 1.0;
        let mut radius = st.trust_box;
        let mut retry_clipped = false;
        let status;
        let mut rescale = false;
        let mut last_kkt = Kkt {
            feas: f64::INFINITY,
            stat: f64::INFINITY,
            compl: f64::INFINITY,
        };
        let mut stall = 0usize;
        let mut trial = ConstraintEval::default();
        let mut filter: Option<Filter> = None;
        let use_filter = st.globalization == Globalization::Filter;

        let mut iter = 0;
        // the last accepted step and the point, gradient and Jacobian values before it
        let mut last_step: Option<(Vec<f64>, Vec<f64>, Vec<f64>)> = None;
        let all_cols: Vec<usize> = (0..n).collect();
        let mut secant_entries = Entries::default();
        let mut secant_row = vec![0.0; n];
        loop {
            // --- evaluate at xs
            let te = Instant::now();
            self.constraints(&xs, &mut ev, true);
            let grad_w = {
                let mut g = vec![0.0; n];
                tr.work_objective(&xs, Some(&mut g));
                g
            };
            let r_hat: Vec<f64> = if alpha > 0.0 {
                let r = tr.jf_residuals(&xs, Some(&mut jr));
                jr.vals.iter_mut().for_each(|v| *v /= self.jf_ref);
                r.iter().map(|v| v / self.jf_ref).collect()
            } else {
                Vec::new()
            };
            let grad_full = tr.objective_gradient(&xs);
            self.info.objective_evals += 1;
            self.info.times.evaluation += te.elapsed().as_secs_f64();
            if ev.c.iter().any(|v| !v.is_finite()) || grad_full.iter().any(|v| !v.is_finite()) {
                status = Status::NumericalError;
                break;
            }
            // --- convergence test
            let kkt = self.kkt(&xs, &grad_full, &ev, &lam, &zb);
            if st.verbose {
                eprintln!(
                    "iter {iter:3}  f {:.8e}  feas {:.2e}  stat {:.2e}  compl {:.2e}  nu {:.1e}",
                    tr.objective(&xs).0,
                    kkt.feas,
                    kkt.stat,
                    kkt.compl,
                    nu
                );
            }
            last_kkt = Kkt { ..kkt };
            if (iter > 0 || warm) && kkt.feas <= st.tol && kkt.stat <= st.tol && kkt.compl <= st.tol
            {
                status = Status::Converged;
                break;
            }
            if iter >= st.max_iter {
                status = Status::MaxIterations;
                break;
            }
            if t0.elapsed().as_secs_f64() > st.max_time {
                status = Status::MaxTime;
                break;
            }
            if self.stop_for_rescale && iter >= RESCALE_MIN_ITER {
                let l = &tr.layout;
                let r = tr.ds_control_ratio(xs[l.tds] * tr.var_scale[l.tds]);
                let f = tr.ds_control_factor();
                if r > RESCALE_RATIO * f || r * RESCALE_RATIO < f {
                    rescale = true;
                    status = Status::MaxIterations;
                    break;
                }
            }
            iter += 1;
            let qp_iterations0 = self.info.qp_iterations;
            // --- quadratic model
            let th = Instant::now();
            // Where the fallback model is expected (a retry, or the last iteration found
            // no ρ), both Hessians come from one pass over the elements.
            let mut clipped_pre: Option<Entries> = None;
            if retry_clipped || convex.as_ref().is_some_and(|c| c.expects_fallback()) {
                let mut h = Entries::default();
                tr.lagrangian_hessian_pair(&xs, &lam, &mut hess, &mut h);
                clipped_pre = Some(h);
            } else {
                tr.lagrangian_hessian(&xs, &lam, false, &mut hess);
            }
            self.info.hessian_evals += 1;
            if alpha > 0.0 {
                tr.jf_norm_model(&xs, &mut norm);
            }
            let conv = convex.get_or_insert_with(|| {
                Convexifier::new(n, tr.layout.tds, &hess, &norm.curvature, &ev.jac)
            });
            // The augmented term spans the rows and bounds that are active: equality
            // rows, inequality rows at zero or with a positive multiplier, and bounds
            // within BOUND_ACTIVE that hold exactly or carry a multiplier. On that set
            // the reduced Hessian is positive definite at a strict local minimum, so a
            // finite ρ makes the whole model PSD. (A near bound without multiplier is
            // one the last step left: ρ on it pins the variable, and exact subproblem
            // solves then crept off it by ρ⁻¹|∇L| per iteration: k = 5e3 at alpha = 0
            // took 1000 iterations at steps of 4e-9.)
            let row_w: Vec<f64> = (0..m)
                .map(|r| {
                    let active = r < tr.n_eq || lam[r] > 1e-8 || ev.c[r] > -BOUND_ACTIVE;
                    active as u8 as f64
                })
                .collect();
            let var_w: Vec<f64> = (0..n)
                .map(|i| {
                    let (dl, du) = (xs[i] - self.lo_s[i], self.hi_s[i] - xs[i]);
                    let near = dl <= BOUND_ACTIVE || du <= BOUND_ACTIVE;
                    let held = zb[i].abs() > 1e-8 || dl == 0.0 || du == 0.0;
                    let active = self.fixed[i] || (near && held);
                    active as u8 as f64
                })
                .collect();
            let model = conv.build(
                !retry_clipped,
                &hess,
                &norm.curvature,
                &ev.jac,
                &row_w,
                &var_w,
                st.hessian_reg,
                || {
                    clipped_pre.unwrap_or_else(|| {
                        let mut h = Entries::default();
                        tr.lagrangian_hessian(&xs, &lam, true, &mut h);
                        h
                    })
                },
            );
            if model == HessModel::Clipped {
                self.info.clipped_models += 1;
            }
            // Secant correction of the clipped model (alpha = 0, where J_f has no cone):
            // along the last step the clipped model over-estimates the Lagrangian's
            // curvature, and without it the iterates drift in short full steps for
            // hundreds of iterations (see `convexify::secant_downdate`). Curvature
            // b = Δxᵀ(∇L(x) − ∇L(x − Δx)), both at the current λ.
            let use_secant = model == HessModel::Clipped
                && alpha == 0.0
                && last_step.as_ref().is_some_and(|prev| {
                    secant_model(
                        &xs,
                        prev,
                        &grad_full,
                        &ev.jac,
                        &lam,
                        &conv.entries,
                        st.hessian_reg,
                        &mut secant_entries,
                        &mut secant_row,
                    )
                });
            self.info.secant_models += use_secant as usize;
            let hess_model = if use_secant {
                &secant_entries
            } else {
                &conv.entries
            };
            self.info.times.hessian += th.elapsed().as_secs_f64();
            let dlo: Vec<f64> = (0..n)
                .map(|i| (self.lo_s[i] - xs[i]).max(-radius))
                .collect();
            let dhi: Vec<f64> = (0..n).map(|i| (self.hi_s[i] - xs[i]).min(radius)).collect();
            // Exact model: J_f enters as its quadratic (gradient in q, curvature in P).
            // Fallback: J_f as the second-order cone of its linearization.
            let use_cone = alpha > 0.0 && model == HessModel::Clipped;
            let use_lift = alpha > 0.0 && !use_cone;
            let data = QpData {
                hess: hess_model,
                reg: st.hessian_reg,
                grad: if use_cone { &grad_w } else { &grad_full },
                c: &ev.c,
                jac: &ev.jac,
                cone: use_cone.then_some(ConeData {
                    r: &r_hat,
                    jac: &jr,
                    sqrt_eps,
                    weight: cone_w,
                }),
                dlo: &dlo,
                dhi: &dhi,
                lift_row: if use_secant {
                    Some(&secant_row[..])
                } else {
                    use_lift.then_some(&norm.lift_row[..])
                },
            };
            let tq = Instant::now();
            // [quadratic J_f, cone J_f, clipped + secant] × [plain, elastic]
            let slot = if use_secant { 4 } else { use_cone as usize };
            let elastic_slot = if use_secant { 5 } else { 2 + slot };
            let build = |elastic: bool| {
                Subproblem::new(
                    n,
                    tr.n_eq,
                    m,
                    &self.fixed,
                    hess_model,
                    &ev.jac,
                    use_cone.then_some((&jr, r_hat.len())),
                    if use_secant {
                        Some(&all_cols[..])
                    } else {
                        use_lift.then_some(&norm.lift_cols[..])
                    },
                    elastic,
                    st.qp_tol,
                    st.qp_max_iter,
                    st.active_set_rounds,
                    self.qp_chain,
                )
            };
            let sub = subs[slot].get_or_insert_with(|| build(false));
            // The previous active set is tried first where alpha > 0. At alpha = 0 the
            // reduced Hessian has directions of curvature ~1e-8, along which the exact
            // subproblem solution runs to the step box each iteration; Clarabel's
            // interior solutions did not, and with the active set tried there the
            // alpha = 0 sweeps took as long or longer (k = 1e5 warm: 67 → 606
            // iterations). Also not after ACTIVE_SET_STALLS tiny steps (below).
            let try_active = alpha > 0.0 && active_set_stalls < ACTIVE_SET_STALLS;
            let guess = active.as_ref().filter(|_| try_active);
            let mut qp = sub.solve(&data, 0.0, guess);
            note_qp(&mut self.info, &qp);
            let mut lin_viol = 0.0;
            if !qp.usable() {
                // Inconsistent (or numerically hard) linearization: elastic mode.
                let sub = subs[elastic_slot].get_or_insert_with(|| build(true));
                // Sℓ1QP: the elastic variables carry the merit penalty ν itself, so the
                // step reduces the linearized violation as far as the box allows.
                let pen = nu.max(10.0);
                qp = sub.solve(&data, pen, None);
                note_qp(&mut self.info, &qp);
                self.info.elastic_solves += 1;
                nu = pen;
                lin_viol = qp.elastic_sum;
            }
            self.info.times.subproblem += tq.elapsed().as_secs_f64();
            if !qp.usable() && model != HessModel::Clipped && !retry_clipped {
                // The exact model's subproblem failed numerically: retry this iterate
                // with the convexified fallback model.
                retry_clipped = true;
                continue;
            }
            if !qp.usable() {
                status = Status::NumericalError;
                break;
            }
            // The augmented term ρ·w_r·∇c_r∇c_rᵀ shifts the subproblem's multipliers of
            // rows active at its solution by −ρ·w_r·(J_r d): undo it, so λ estimates
            // the exact-Hessian multipliers.
            if let HessModel::Augmented(rho) = model {
                if rho > 0.0 {
                    let mut jd = vec![0.0; m];
                    for ((&row, &col), &v) in ev.jac.rows.iter().zip(&ev.jac.cols).zip(&ev.jac.vals)
                    {
                        jd[row] += v * qp.d[col];
                    }
                    for r in 0..m {
                        if row_w[r] > 0.0 && (r < tr.n_eq || qp.lam[r] > 1e-9) {
                            qp.lam[r] += rho * jd[r];
                        }
                    }
                    for i in 0..n {
                        if var_w[i] > 0.0 && qp.z_bound[i].abs() > 1e-9 {
                            qp.z_bound[i] += rho * qp.d[i];
                        }
                    }
                }
            }
            // --- penalty update and line search on φ = f̃ + ν·‖c̃‖₁
            let lam_max = qp.lam.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if nu < 1.1 * lam_max + 1e-3 {
                nu = (1.5 * lam_max).max(nu * 2.0).max(1e-2);
            }
            let tl = Instant::now();
            let v0 = self.viol1(&ev.c);
            let f0 = self.objective(&xs);
            let phi0 = f0 + nu * v0;
            let jf0_model = if use_cone {
                cone_w * (r_hat.iter().map(|v| v * v).sum::<f64>() + sqrt_eps * sqrt_eps).sqrt()
            } else {
                0.0
            };
            let model_df = if use_cone {
                let gd: f64 = grad_w.iter().zip(&qp.d).map(|(a, b)| a * b).sum();
                gd + cone_w * qp.tau - jf0_model
            } else {
                grad_full.iter().zip(&qp.d).map(|(a, b)| a * b).sum()
            };
            let pred = -model_df + nu * (v0 - lin_viol);
            let filt = filter.get_or_insert_with(|| Filter::new(v0));
            let d = qp.d.clone();
            let mut t = 1.0;
            let mut accepted = false;
            let mut verdict = Verdict::Rejected;
            let mut xt = vec![0.0; n];
            let mut soc_tried = false;
            for _ in 0..40 {
                for i in 0..n {
                    xt[i] = (xs[i] + t * d[i]).clamp(self.lo_s[i], self.hi_s[i]);
                }
                self.constraints(&xt, &mut trial, false);
                let (ft, vt) = (self.objective(&xt), self.viol1(&trial.c));
                let phit = ft + nu * vt;
                if use_filter {
                    verdict = filt.judge((v0, f0), model_df, t, (vt, ft));
                    if verdict != Verdict::Rejected {
                        accepted = true;
                        break;
                    }
                }
                // (a step whose predicted decrease is at rounding level is taken as is)
                let noise = 1e-12 * phi0.abs().max(1.0);
                // Near a solution the predicted decrease sinks below what the merit
                // function resolves: a full step then counts as accepted when it keeps
                // the iterate feasible to the tolerance (the KKT test decides).
                let resolved_out = t == 1.0
                    && pred <= NOISE_PRED * phi0.abs().max(1.0)
                    && self.viol_inf(&trial.c).0 <= st.tol.max(kkt.feas);
                if phit.is_finite()
                    && (phit <= phi0 - st.armijo * t * pred.max(0.0)
                        || (pred <= noise && phit <= phi0 + noise)
                        || resolved_out)
                {
                    accepted = true;
                    break;
                }
                if t == 1.0 && !soc_tried && lin_viol == 0.0 {
                    // Second-order correction (Maratos): shift the constraints by their
                    // curvature along d and re-solve once.
                    soc_tried = true;
                    self.info.soc_tried += 1;
                    // c(x + d) − J d: the corrected step d' solves J d' = −c(x+d) + J d.
                    let mut c_soc = trial.c.clone();
                    let mut jd = vec![0.0; m];
                    for ((&row, &col), &v) in ev.jac.rows.iter().zip(&ev.jac.cols).zip(&ev.jac.vals)
                    {
                        jd[row] += v * d[col];
                    }
                    for i in 0..m {
                        c_soc[i] -= jd[i];
                    }
                    let data2 = QpData {
                        c: &c_soc,
                        ..data_clone(&data)
                    };
                    let tq2 = Instant::now();
                    let guess = qp
                        .active
                        .as_ref()
                        .or(active.as_ref())
                        .filter(|_| try_active);
                    let q2 = subs[slot]
                        .as_mut()
                        .expect("built above")
                        .solve(&data2, 0.0, guess);
                    note_qp(&mut self.info, &q2);
                    self.info.times.subproblem += tq2.elapsed().as_secs_f64();
                    if q2.usable() {
                        for i in 0..n {
                            xt[i] = (xs[i] + q2.d[i]).clamp(self.lo_s[i], self.hi_s[i]);
                        }
                        self.constraints(&xt, &mut trial, false);
                        let (ft, vt) = (self.objective(&xt), self.viol1(&trial.c));
                        let phit = ft + nu * vt;
                        if use_filter {
                            verdict = filt.judge((v0, f0), model_df, 1.0, (vt, ft));
                        }
                        if verdict != Verdict::Rejected
                            || (phit.is_finite() && phit <= phi0 - st.armijo * pred.max(0.0))
                        {
                            accepted = true;
                            self.info.soc_accepted += 1;
                            qp.lam = q2.lam.clone();
                            qp.z_bound = q2.z_bound.clone();
                            qp.active = q2.active.clone();
                            break;
                        }
                    }
                }
                t *= 0.5;
                if t < 1e-12 {
                    break;
                }
            }
            self.info.times.line_search += tl.elapsed().as_secs_f64();
            if !accepted && model != HessModel::Clipped && !retry_clipped {
                // The exact model's step failed: retry this iterate once with the
                // convexified fallback model before giving up.
                retry_clipped = true;
                continue;
            }
            if !accepted {
                if kkt.feas <= st.acceptable_tol
                    && kkt.stat <= st.acceptable_tol
                    && kkt.compl <= st.acceptable_tol
                {
                    status = Status::Acceptable;
                } else if lin_viol > 0.0 && kkt.feas > st.acceptable_tol {
                    status = Status::Infeasible;
                } else {
                    status = Status::LineSearchFailed;
                }
                break;
            }
            retry_clipped = false;
            self.info.trace.push(IterTrace {
                f: f0,
                feasibility: kkt.feas,
                stationarity: kkt.stat,
                penalty: nu,
                step: t,
                qp_iterations: self.info.qp_iterations - qp_iterations0,
            });
            if qp.active.is_some() {
                active = qp.active.take();
            }
            if use_filter {
                match verdict {
                    Verdict::HType => filt.add((v0, f0)),
                    Verdict::FType => {}
                    // taken on the merit function's word: the filter's history no
                    // longer describes the path, start it afresh
                    Verdict::Rejected => filt.clear(),
                }
            }
            // Adapt the box to the step the merit function accepted: a cut step means
            // the model was trusted too far; a full step at the box edge may go further.
            let d_inf = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if t < 1.0 {
                radius = (RADIUS_CUT * d_inf).max(t * d_inf).max(MIN_RADIUS);
            } else if d_inf >= 0.99 * radius {
                radius = (2.0 * radius).min(st.trust_box);
            }
            let tm = t.min(1.0);
            for i in 0..m {
                lam[i] += tm * (qp.lam[i] - lam[i]);
            }
            for i in 0..n {
                zb[i] += tm * (qp.z_bound[i] - zb[i]);
            }
            let dx: f64 = (0..n).fold(0.0, |a, i| a.max((xt[i] - xs[i]).abs()));
            // Exact subproblem solutions on a degenerate active set (a bound and a
            // row that coincide, both without multiplier) can leave ρ pinning a
            // variable whose ∇L is not zero: the steps shrink to ~1e-7 while the KKT
            // test stalls at 1e-4..1e-3 (seen at k = 2e4, alpha = 0, before the active
            // set was restricted to alpha > 0: 1000 iterations; 23 with this rule).
            // After ACTIVE_SET_STALLS such steps in a row Clarabel solves the rest.
            if qp.on_active_set && dx < 1e-6 {
                active_set_stalls += 1;
                if active_set_stalls == ACTIVE_SET_STALLS {
                    self.info.active_set_stopped = true;
                }
            } else if active_set_stalls < ACTIVE_SET_STALLS {
                active_set_stalls = 0;
            }
            if st.verbose {
                eprintln!(
                    "      step t {t:.3e}  |d|inf {:.3e}  qp_it {}  elastic {}  model {:?}",
                    dx,
                    qp.iterations,
                    lin_viol > 0.0,
                    model
                );
            }
            if alpha == 0.0 {
                // (only the alpha = 0 secant correction reads it)
                last_step = Some((xs.clone(), grad_full.clone(), ev.jac.vals.clone()));
            }
            xs.copy_from_slice(&xt);
            if dx < 1e-14 {
                stall += 1;
                if stall > 3 {
                    status = if last_kkt.feas <= st.acceptable_tol
                        && last_kkt.stat <= st.acceptable_tol
                    {
                        Status::Acceptable
                    } else {
                        Status::LineSearchFailed
                    };
                    break;
                }
            } else {
                stall = 0;
            }
        }
        // final diagnostics at xs
        let (_, worst) = self.viol_inf(&ev.c);
        self.info.iterations = iter;
        self.info.constraint_violation = last_kkt.feas;
        self.info.stationarity = last_kkt.stat;
        self.info.complementarity = last_kkt.compl;
        if !ev.c.is_empty() {
            self.info.worst_constraint = tr.rows[worst].describe();
            self.info.worst_violation_unit = tr.rows[worst].unit().into();
            let v = if worst < tr.n_eq {
                ev.c[worst].abs()
            } else {
                ev.c[worst].max(0.0)
            };
            self.info.worst_violation_physical = v * tr.row_scale[worst];
        }
        self.info.penalty = nu;
        self.info.inertia_tests = convex.as_ref().map_or(0, |c| c.factorizations);
        self.info.times.total = t0.elapsed().as_secs_f64();
        SqpOutput {
            status,
            xs,
            lam,
            zb,
            info: self.info,
            rescale,
        }
    }
}

/// The secant-corrected clipped model (see [`secant_downdate`]) along the step from
/// `prev` = (point, objective gradient, Jacobian values there) to `xs`, the curvature
/// measured at the current `lam`: `model` (+ `reg`·I) is written into `out` with the
/// lifted variable as column n, and the lift row's coefficients into `lift_row`.
/// False (and nothing written) where the model does not over-estimate that curvature.
#[allow(clippy::too_many_arguments)]
fn secant_model(
    xs: &[f64],
    prev: &(Vec<f64>, Vec<f64>, Vec<f64>),
    grad: &[f64],
    jac: &Entries,
    lam: &[f64],
    model: &Entries,
    reg: f64,
    out: &mut Entries,
    lift_row: &mut [f64],
) -> bool {
    let n = xs.len();
    let (x_old, g_old, jv_old) = prev;
    let dx: Vec<f64> = (0..n).map(|i| xs[i] - x_old[i]).collect();
    // b = Δxᵀ(∇L(x) − ∇L(x − Δx)), both at the current λ
    let mut y: Vec<f64> = (0..n).map(|i| grad[i] - g_old[i]).collect();
    for (k, ((&row, &col), &v)) in jac.rows.iter().zip(&jac.cols).zip(&jac.vals).enumerate() {
        y[col] += lam[row] * (v - jv_old[k]);
    }
    let b: f64 = dx.iter().zip(&y).map(|(a, b)| a * b).sum();
    // PΔx and ΔxᵀPΔx with P = model + δ·I (the subproblem adds δ)
    let mut pd: Vec<f64> = dx.iter().map(|v| reg * v).collect();
    for ((&r, &c), &v) in model.rows.iter().zip(&model.cols).zip(&model.vals) {
        if r < n && c < n {
            pd[r] += v * dx[c];
            if r != c {
                pd[c] += v * dx[r];
            }
        }
    }
    let a: f64 = dx.iter().zip(&pd).map(|(a, b)| a * b).sum();
    let Some((beta, u)) = secant_downdate(&pd, a, b) else {
        return false;
    };
    out.rows.clone_from(&model.rows);
    out.cols.clone_from(&model.cols);
    out.vals.clone_from(&model.vals);
    for (i, ui) in u.iter().enumerate() {
        out.rows.push(i);
        out.cols.push(n);
        out.vals.push(-beta * ui);
        lift_row[i] = -ui;
    }
    out.rows.push(n);
    out.cols.push(n);
    out.vals.push(beta);
    true
}

/// Count one subproblem solve.
fn note_qp(info: &mut SolveInfo, qp: &QpResult) {
    info.qp_solves += 1;
    info.qp_iterations += qp.iterations as u64;
    info.active_set_solves += qp.on_active_set as usize;
    info.kkt_factorizations += qp.kkt_factorizations as u64;
    info.times.active_set += qp.active_set_time;
}

fn data_clone<'b>(d: &QpData<'b>) -> QpData<'b> {
    QpData {
        hess: d.hess,
        reg: d.reg,
        grad: d.grad,
        c: d.c,
        jac: d.jac,
        cone: d.cone.as_ref().map(|c| ConeData {
            r: c.r,
            jac: c.jac,
            sqrt_eps: c.sqrt_eps,
            weight: c.weight,
        }),
        dlo: d.dlo,
        dhi: d.dhi,
        lift_row: d.lift_row,
    }
}
