//! What a sweep returns: the attempts at a point, its row, the finished sweep, and
//! the progress events.

use super::spec::{SweepParam, SweepSpec};
use crate::multistart::Optimum;
use crate::solution::Solution;
use crate::sqp::Status;
use crate::summary::Summary;
use serde::{Deserialize, Serialize};

/// Where a solve started.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Start {
    /// The default initial guess.
    Cold,
    /// The chain's previous converged solution.
    Neighbour,
    /// The next point's solution (the backward or smoothing pass).
    NextNeighbour,
    /// Start `i` ≥ 1 of the point's start family ([`crate::starts::StartFamily`];
    /// start 0 is [`Start::Cold`]).
    Family(usize),
    /// The same problem in another sweep of the run, whose solution was better
    /// (`shared.rs`).
    SharedPoint(SweepParam),
    /// A seeded perturbation of the point's own kept solution (the smoothing pass;
    /// [`crate::perturb`]).
    Perturbed,
    /// The kept solution of a point of the chain that is not a neighbour (the
    /// smoothing pass's far stage, `far.rs`).
    Far,
}

impl Start {
    /// Start `i` of a start family (0: the default guess, [`Start::Cold`]).
    pub fn family(i: usize) -> Start {
        if i == 0 {
            Start::Cold
        } else {
            Start::Family(i)
        }
    }
}

impl std::fmt::Display for Start {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Start::Cold => "cold",
            Start::Neighbour => "neighbour",
            Start::NextNeighbour => "next_neighbour",
            Start::Perturbed => "perturbed",
            Start::Far => "far",
            Start::Family(i) => return write!(f, "family_{i}"),
            Start::SharedPoint(p) => return write!(f, "shared_{p}"),
        })
    }
}

/// Why a warm-started point was also solved cold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Retry {
    /// No retry (or no warm start to check).
    None,
    /// The warm solve did not succeed.
    WarmFailed,
    /// The warm solve jumped against the previous point (what jumped).
    Jump(String),
    /// Every warm point is checked ([`Guard::Always`](crate::sweep::Guard::Always)).
    Always,
}

/// One solve of a point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// Where it started.
    pub start: Start,
    /// How it ended.
    pub status: Status,
    /// SQP iterations.
    pub iterations: usize,
    /// Objective J.
    pub j: f64,
    /// Wall time (s).
    pub time: f64,
}

/// One point of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// The swept parameter.
    pub param: SweepParam,
    /// Its value at this point.
    pub value: f64,
    /// Status of the kept solution.
    pub status: Status,
    /// SQP iterations of the kept solution.
    pub iterations: usize,
    /// SQP iterations of all attempts.
    pub total_iterations: usize,
    /// The kept solution's J, J_w, J_f, T_DS, T_stance, peak vGRF and peaks (its
    /// fields at the top level of the row's JSON).
    #[serde(flatten)]
    pub summary: Summary,
    /// Pearson r against the reference (None without reference or if undefined).
    pub r: Option<f64>,
    /// RMSE (BW) against the reference.
    pub rmse: Option<f64>,
    /// Wall time of all attempts (s).
    pub time: f64,
    /// Which start the kept solution came from.
    pub start: Start,
    /// Why a cold retry was made.
    pub retry: Retry,
    /// Every solve made for this point, in order.
    pub attempts: Vec<Attempt>,
    /// The kept solution.
    pub solution: Solution,
    /// Every distinct local optimum found at this point over all its attempts,
    /// lowest J first ([`crate::multistart`]; empty in files written before).
    #[serde(default)]
    pub optima: Vec<Optimum>,
}

impl SweepRow {
    /// Whether the kept solution converged (or is acceptable).
    pub fn is_success(&self) -> bool {
        self.status.is_success()
    }
}

/// A finished sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepResult {
    /// What was run.
    pub spec: SweepSpec,
    /// The reference compared with (its `source`), if any.
    pub reference: Option<String>,
    /// One row per value, in the spec's order.
    pub rows: Vec<SweepRow>,
}

impl SweepResult {
    /// Number of points that did not succeed.
    pub fn failed(&self) -> usize {
        self.rows.iter().filter(|r| !r.is_success()).count()
    }

    /// Sum of the points' wall times (s).
    pub fn total_time(&self) -> f64 {
        self.rows.iter().map(|r| r.time).sum()
    }
}

/// Reported after each finished point.
#[derive(Clone, Debug)]
pub struct PointEvent {
    /// The sweep's parameter.
    pub param: SweepParam,
    /// Index of the point in its sweep.
    pub index: usize,
    /// The value.
    pub value: f64,
    /// Whether it succeeded.
    pub success: bool,
}

impl PointEvent {
    /// The event for finished row `row`, point `index` of its sweep.
    pub fn of(row: &SweepRow, index: usize) -> PointEvent {
        PointEvent {
            param: row.param,
            index,
            value: row.value,
            success: row.is_success(),
        }
    }
}

/// A progress callback (called from worker threads).
pub type Progress<'a> = &'a (dyn Fn(&PointEvent) + Sync);

/// A progress callback that does nothing.
pub fn no_progress(_: &PointEvent) {}
