//! A fit's outcome: the fitted parameters, the match, the uncertainty, every
//! evaluation; `fit.json` and `history.csv`.

use super::spec::{FitParam, Metric};
use crate::params::Params;
use crate::solution::Solution;
use crate::sqp::Status;
use serde::{Deserialize, Serialize};

/// Why an evaluation was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EvalKind {
    /// A point asked for by Nelder–Mead.
    Search,
    /// A cold solve of the scan around the best point after the starts.
    Scan,
    /// The cold re-solve at the best point (the better inner optimum is kept).
    ColdCheck,
    /// A point beside the optimum for the uncertainty estimate.
    Uncertainty,
}

impl EvalKind {
    /// The name written in `history.csv`'s `kind` column.
    pub fn as_str(self) -> &'static str {
        match self {
            EvalKind::Search => "search",
            EvalKind::Scan => "scan",
            EvalKind::ColdCheck => "cold_check",
            EvalKind::Uncertainty => "uncertainty",
        }
    }
}

/// One inner solve of the fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// 0-based order of evaluation.
    pub index: usize,
    /// The start (0-based) whose Nelder–Mead asked for it.
    pub start: usize,
    /// Why it was made.
    pub kind: EvalKind,
    /// Stiffness k (N/m).
    pub k: f64,
    /// Damping c (N·s/m²).
    pub c: f64,
    /// Objective weight alpha.
    pub alpha: f64,
    /// The outer loop's cost: 1 − r or the RMSE (BW); 10 where the solve failed.
    pub cost: f64,
    /// Pearson r against the reference (NaN where the solve failed).
    pub r: f64,
    /// RMSE (BW).
    pub rmse: f64,
    /// The inner solve's status.
    pub status: Status,
    /// SQP iterations.
    pub iterations: usize,
    /// The optimal J.
    pub j: f64,
    /// The model's stance time (s).
    pub t_stance: f64,
    /// Warm-started from the nearest point already solved (false: cold).
    pub warm: bool,
    /// A cold solve was needed after the warm one failed.
    pub cold_retry: bool,
    /// Wall time of the evaluation (s).
    pub wall_s: f64,
}

/// How far one fitted parameter can move, the others held, for r to drop by 0.001
/// from its value at the optimum (a quadratic model of r along the parameter's
/// transformed coordinate ln(p + floor), from central differences of re-solves).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Uncertainty {
    /// The parameter.
    pub param: FitParam,
    /// Its fitted value.
    pub value: f64,
    /// The interval's lower end (clipped to the bounds).
    pub lower: f64,
    /// The interval's upper end (clipped to the bounds).
    pub upper: f64,
    /// (upper − lower) / (2·value); infinite where r does not fall off.
    pub rel_half_width: f64,
    /// d²r/dq² at the optimum, q = ln(p + floor).
    pub curvature: f64,
    /// Whether the data determine it: r falls off on both sides (curvature < 0) and
    /// the interval's relative half-width is below 0.5.
    pub identifiable: bool,
}

/// The outer loop's outcome.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitStatus {
    /// The best start's Nelder–Mead met its tolerance.
    Converged,
    /// The best start's Nelder–Mead stopped at its iteration limit.
    MaxIterations,
    /// No inner solve converged: no fit.
    NoSolution,
}

/// A fit's result.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FitResult {
    /// The outer loop's outcome.
    pub status: FitStatus,
    /// The parameters fitted.
    pub fitted: Vec<FitParam>,
    /// The match used.
    pub metric: Metric,
    /// Where the reference comes from.
    pub reference: String,
    /// The parameters at the best point (held ones as given).
    pub params: Params,
    /// Pearson r at the best point.
    pub r: f64,
    /// RMSE (BW) at the best point.
    pub rmse: f64,
    /// The model's stance time (s).
    pub t_stance_model: f64,
    /// The reference's stance time (s), where its header gives one.
    pub t_stance_reference: Option<f64>,
    /// The inner solve's status at the best point.
    pub solve_status: Status,
    /// Its scaled constraint violation.
    pub constraint_violation: f64,
    /// Its scaled stationarity.
    pub stationarity: f64,
    /// Each fitted parameter's uncertainty.
    pub uncertainty: Vec<Uncertainty>,
    /// The uncertainty from the fitted optimum's sensitivities (r linearized in the
    /// fitted parameters; the others held and re-fitted), and the identifiability it
    /// gives; absent where the sensitivities could not be computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivity_uncertainty: Option<super::SensitivityUncertainty>,
    /// Inner solves made.
    pub evaluations: usize,
    /// Wall time of the fit (s).
    pub wall_s: f64,
    /// The optimal gait at the best point (absent where no solve converged).
    pub solution: Option<Solution>,
    /// Every evaluation, in order (written to `history.csv`, not to `fit.json`).
    #[serde(skip)]
    pub history: Vec<Evaluation>,
}

impl FitResult {
    /// `fit.json`: everything but the history.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a fit result serializes")
    }

    /// `history.csv`: one line per evaluation.
    pub fn history_csv(&self) -> String {
        let mut o = String::from(
            "index,start,kind,k,c,alpha,cost,r,rmse,status,iterations,j,t_stance_s,warm,cold_retry,wall_s\n",
        );
        for e in &self.history {
            o.push_str(&format!(
                "{},{},{},{:e},{:e},{:e},{:e},{},{},{},{},{},{},{},{},{:.4}\n",
                e.index,
                e.start,
                e.kind.as_str(),
                e.k,
                e.c,
                e.alpha,
                e.cost,
                e.r,
                e.rmse,
                e.status,
                e.iterations,
                e.j,
                e.t_stance,
                e.warm,
                e.cold_retry,
                e.wall_s
            ));
        }
        o
    }
}
