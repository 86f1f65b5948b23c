//! The sweeps to run: the swept parameter, the paper's Table 1 and Fig. 4 cases, and
//! the spec of one sweep with its continuation guard.

use crate::error::{AdsmError, Range};
use crate::params::{Mesh, Params};
use serde::{Deserialize, Serialize};

/// Speed of the paper's Table 1 sweeps (m/s).
pub const TABLE1_SPEED: f64 = 1.25;
/// Step length of the paper's Table 1 sweeps (m).
pub const TABLE1_STEP_LENGTH: f64 = 0.62;

/// The swept parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SweepParam {
    /// Leg stiffness k (N/m): the stiffness sweep.
    K,
    /// Leg damping c (N·s/m²): the damping sweep.
    C,
    /// Objective weight alpha: the weight sweep.
    Alpha,
}

impl SweepParam {
    /// The three sweeps of Table 1, in the paper's order.
    pub const ALL: [SweepParam; 3] = [SweepParam::K, SweepParam::C, SweepParam::Alpha];

    /// Name as on the command line: `k`, `c`, `alpha`.
    pub fn name(self) -> &'static str {
        match self {
            SweepParam::K => "k",
            SweepParam::C => "c",
            SweepParam::Alpha => "alpha",
        }
    }

    /// The paper's name of the sweep.
    pub fn sweep_name(self) -> &'static str {
        match self {
            SweepParam::K => "stiffness",
            SweepParam::C => "damping",
            SweepParam::Alpha => "weight",
        }
    }

    /// Unit of the parameter.
    pub fn unit(self) -> &'static str {
        match self {
            SweepParam::K => "N/m",
            SweepParam::C => "N·s/m²",
            SweepParam::Alpha => "-",
        }
    }

    /// The parameter's value in `p`.
    pub fn get(self, p: &Params) -> f64 {
        match self {
            SweepParam::K => p.k,
            SweepParam::C => p.c,
            SweepParam::Alpha => p.alpha,
        }
    }

    /// Set the parameter in `p`.
    pub fn set(self, p: &mut Params, v: f64) {
        match self {
            SweepParam::K => p.k = v,
            SweepParam::C => p.c = v,
            SweepParam::Alpha => p.alpha = v,
        }
    }
}

impl std::fmt::Display for SweepParam {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for SweepParam {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "k" => Ok(SweepParam::K),
            "c" => Ok(SweepParam::C),
            "alpha" => Ok(SweepParam::Alpha),
            _ => Err(format!("unknown sweep parameter `{s}`: use k, c or alpha")),
        }
    }
}

/// The 20 values of a Table 1 sweep (docs/formulation.md §7).
pub fn table1_values(param: SweepParam) -> Vec<f64> {
    match param {
        SweepParam::K => (1..=20).map(|i| 5e3 * i as f64).collect(),
        SweepParam::C => {
            let mut v = vec![0.0, 1e3];
            v.extend((1..=16).map(|i| 2.5e3 * i as f64));
            v.extend([5e4, 6e4]);
            v
        }
        SweepParam::Alpha => vec![
            0.0, 1e-6, 5e-6, 1e-5, 2.5e-5, 5e-5, 7.5e-5, 1e-4, 2.5e-4, 5e-4, 7.5e-4, 1e-3, 2.5e-3,
            5e-3, 7.5e-3, 1e-2, 5e-2, 1e-1, 5e-1, 1.0,
        ],
    }
}

/// The held (k, c, alpha) of a Table 1 sweep; the swept one is its first value.
/// Stiffness: c = 100, alpha = 0; damping: k = 2e4, alpha = 0; weight: k = 5e4, c = 100.
pub fn table1_held(param: SweepParam) -> (f64, f64, f64) {
    match param {
        SweepParam::K => (5e3, 100.0, 0.0),
        SweepParam::C => (2e4, 0.0, 0.0),
        SweepParam::Alpha => (5e4, 100.0, 0.0),
    }
}

/// Base parameters of a Table 1 sweep: the paper's subject, 1.25 m/s, step 0.62 m,
/// the held values of [`table1_held`], on `mesh` (error: an invalid mesh).
pub fn table1_base(param: SweepParam, mesh: Mesh) -> Result<Params, AdsmError> {
    let (k, c, alpha) = table1_held(param);
    Params::builder()
        .speed(TABLE1_SPEED)
        .step_length(TABLE1_STEP_LENGTH)
        .k(k)
        .c(c)
        .alpha(alpha)
        .mesh(mesh.n_ds, mesh.n_ss)
        .build()
}

/// The paper's best fits (Fig. 4, docs/formulation.md §7): (speed m/s, k, c, alpha, the paper's r).
pub const FIG4_CASES: [(f64, f64, f64, f64, f64); 3] = [
    (1.00, 4e4, 1e4, 2.2e-4, 0.983),
    (1.25, 5e4, 2e4, 2.2e-4, 0.982),
    (1.50, 7e4, 4.2e4, 1.9e-4, 0.966),
];

/// One sweep to run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// The swept parameter.
    pub param: SweepParam,
    /// Its values, in sweep order.
    pub values: Vec<f64>,
    /// Everything else (the swept field is overwritten per point).
    pub base: Params,
    /// Continuation from the neighbour (true) or every point cold (false).
    pub warm: bool,
    /// Number of independent contiguous chains the values are split into (≥ 1).
    pub segments: usize,
    /// When a warm point is also solved cold (default: at every point).
    #[serde(default = "Guard::before_field")]
    pub guard: Guard,
    /// Starts per cold solve ([`crate::starts`]; 1: the default guess only). Above 1
    /// the single-start chains by both methods run beside the forward pass, and the
    /// backward pass becomes the smoothing pass (`smooth.rs`: neighbour rounds and a
    /// perturbation stage, [`crate::perturb`]).
    #[serde(default = "one_start")]
    pub starts: usize,
}

fn one_start() -> usize {
    1
}

/// When the continuation also solves a warm-started point from the default guess.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Guard {
    /// Only when the warm solve failed or jumped (J, T_DS or T_stance): fast, but a
    /// chain can follow a worse branch of local optima without any jump.
    Jumps,
    /// At every warm point (the default): the row keeps the lower of the warm and the
    /// cold J (then the backward pass), so no point ends above its own cold solve, at
    /// the cost of a cold and a second warm solve per point.
    #[default]
    Always,
}

impl Guard {
    /// The policy of files written before the field existed (it was the only one).
    pub(super) fn before_field() -> Guard {
        Guard::Jumps
    }
}

impl std::fmt::Display for Guard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Guard::Jumps => "jumps",
            Guard::Always => "always",
        })
    }
}

impl SweepSpec {
    /// A warm, one-chain sweep of `param` over `values` around `base`.
    pub fn new(param: SweepParam, values: Vec<f64>, base: Params) -> SweepSpec {
        SweepSpec {
            param,
            values,
            base,
            warm: true,
            segments: 1,
            guard: Guard::Always,
            starts: 1,
        }
    }

    /// The paper's Table 1 sweep of `param` on `mesh` (error: an invalid mesh).
    pub fn table1(param: SweepParam, mesh: Mesh) -> Result<SweepSpec, AdsmError> {
        Ok(SweepSpec::new(
            param,
            table1_values(param),
            table1_base(param, mesh)?,
        ))
    }

    /// The paper's Fig. 4 best fits, each a one-point alpha sweep, on `mesh`
    /// (error: an invalid mesh).
    pub fn bestfit(mesh: Mesh) -> Result<Vec<SweepSpec>, AdsmError> {
        FIG4_CASES
            .iter()
            .map(|&(v, k, c, a, _)| {
                let base = Params::builder()
                    .speed(v)
                    .k(k)
                    .c(c)
                    .alpha(a)
                    .mesh(mesh.n_ds, mesh.n_ss)
                    .build()?;
                Ok(SweepSpec::new(SweepParam::Alpha, vec![a], base))
            })
            .collect()
    }

    /// Parameters of point `i` (validated).
    pub fn point_params(&self, i: usize) -> Result<Params, AdsmError> {
        let mut p = self.base.clone();
        self.param.set(&mut p, self.values[i]);
        p.validate()?;
        Ok(p)
    }

    /// Check the spec: at least one value, every point valid, 1 ≤ segments ≤ points.
    pub fn validate(&self) -> Result<(), AdsmError> {
        if self.values.is_empty() {
            return Err(AdsmError::InvalidParameter {
                field: "values".into(),
                value: 0.0,
                range: Range::IntClosed(1, usize::MAX),
            });
        }
        for i in 0..self.values.len() {
            self.point_params(i)?;
        }
        crate::starts::validate_starts(self.starts)?;
        if self.segments == 0 || self.segments > self.values.len() {
            return Err(AdsmError::InvalidParameter {
                field: "segments".into(),
                value: self.segments as f64,
                range: Range::IntClosed(1, self.values.len()),
            });
        }
        Ok(())
    }

    /// Index ranges of the chains. Without continuation every point is its own
    /// chain: the points are independent and run in parallel (the same results as one
    /// sequential chain, whatever `segments` and the thread count).
    pub fn chains(&self) -> Vec<std::ops::Range<usize>> {
        let n = self.values.len();
        if !self.warm {
            return (0..n).map(|i| i..i + 1).collect();
        }
        let s = self.segments.clamp(1, n.max(1));
        (0..s).map(|j| j * n / s..(j + 1) * n / s).collect()
    }
}
