//! What a fit is asked: the reference, the held parameters, the fitted ones with
//! their bounds, the metric, the starts; validated before any solve.

use crate::error::{AdsmError, Range};
use crate::params::Params;
use crate::reference::Reference;
use crate::sqp::Settings;
use serde::{Deserialize, Serialize};

/// A parameter the fit can identify.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FitParam {
    /// Leg stiffness k (N/m).
    K,
    /// Leg damping c (N·s/m²).
    C,
    /// Objective weight alpha (dimensionless).
    Alpha,
}

impl FitParam {
    /// All three, in the order k, c, alpha.
    pub const ALL: [FitParam; 3] = [FitParam::K, FitParam::C, FitParam::Alpha];

    /// The name as the user spells it (`k`, `c`, `alpha`).
    pub fn name(self) -> &'static str {
        match self {
            FitParam::K => "k",
            FitParam::C => "c",
            FitParam::Alpha => "alpha",
        }
    }

    /// The parameter by name; the error message lists the known names.
    pub fn parse(name: &str) -> Result<FitParam, String> {
        match name.trim() {
            "k" => Ok(FitParam::K),
            "c" => Ok(FitParam::C),
            "alpha" => Ok(FitParam::Alpha),
            other => Err(format!(
                "unknown fit parameter `{other}`: the parameters that can be fitted are k, c and alpha"
            )),
        }
    }

    /// Index in [`FitParam::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The value in `p`.
    pub fn get(self, p: &Params) -> f64 {
        match self {
            FitParam::K => p.k,
            FitParam::C => p.c,
            FitParam::Alpha => p.alpha,
        }
    }

    /// Set the value in `p`.
    pub fn set(self, p: &mut Params, v: f64) {
        match self {
            FitParam::K => p.k = v,
            FitParam::C => p.c = v,
            FitParam::Alpha => p.alpha = v,
        }
    }

    /// The floor f of the transform q = ln(p + f) (in the parameter's unit): 0 for k
    /// (whose lower bound must be > 0), 10 N·s/m² for c, 1e-6 for alpha, so that a
    /// lower bound of 0 is reached and values well above the floor are searched on a
    /// log scale.
    pub fn floor(self) -> f64 {
        match self {
            FitParam::K => 0.0,
            FitParam::C => 10.0,
            FitParam::Alpha => 1e-6,
        }
    }

    /// The values the parameter may take at all.
    fn allowed(self) -> Range {
        match self {
            FitParam::K => Range::Positive,
            FitParam::C => Range::NonNegative,
            FitParam::Alpha => Range::Closed(0.0, 1.0),
        }
    }
}

/// Lower and upper bound of each parameter, indexed by [`FitParam::index`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bounds(pub [(f64, f64); 3]);

/// The default bounds: k in [1e3, 2e5] N/m, c in [0, 1e5] N·s/m², alpha in [0, 1e-2].
pub const DEFAULT_BOUNDS: Bounds = Bounds([(1e3, 2e5), (0.0, 1e5), (0.0, 1e-2)]);

impl Default for Bounds {
    fn default() -> Self {
        DEFAULT_BOUNDS
    }
}

impl Bounds {
    /// The bounds of `p`.
    pub fn of(&self, p: FitParam) -> (f64, f64) {
        self.0[p.index()]
    }

    /// Set the bounds of `p`.
    pub fn set(&mut self, p: FitParam, lo: f64, hi: f64) {
        self.0[p.index()] = (lo, hi);
    }

    /// Parse `k=1e3:2e5,c=0:1e5,alpha=0:1e-2` (any subset) over the defaults.
    pub fn parse(text: &str) -> Result<Bounds, String> {
        let mut b = Bounds::default();
        for item in text.split(',').filter(|s| !s.trim().is_empty()) {
            let (name, range) = item
                .split_once('=')
                .ok_or_else(|| format!("bound `{item}`: expected NAME=LO:HI, e.g. k=1e3:2e5"))?;
            let p = FitParam::parse(name)?;
            let (lo, hi) = range
                .split_once(':')
                .ok_or_else(|| format!("bound `{item}`: expected NAME=LO:HI, e.g. k=1e3:2e5"))?;
            let num = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("bound `{item}`: `{s}` is not a number"))
            };
            b.set(p, num(lo)?, num(hi)?);
        }
        Ok(b)
    }
}

/// What the fit matches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Metric {
    /// Maximize Pearson r (the outer loop minimizes 1 − r): the curve's shape.
    R,
    /// Minimize the RMSE (BW): shape and magnitude.
    Rmse,
}

/// A fit's inputs.
#[derive(Clone, Debug)]
pub struct FitSpec {
    /// The measured curve.
    pub reference: Reference,
    /// The reference's stance time (s), where its header gives one.
    pub reference_stance_time: Option<f64>,
    /// Speed, step length, mesh, and the values of the parameters not fitted (the
    /// fitted ones' values here are ignored).
    pub base: Params,
    /// The parameters fitted (at least one, each once).
    pub fit: Vec<FitParam>,
    /// Their bounds.
    pub bounds: Bounds,
    /// The match.
    pub metric: Metric,
    /// Starts of the outer loop, from a fixed deterministic list (1..=8): `adsm fit
    /// --fit-starts`, Python `fit_starts=`; its error names the field `fit_starts`.
    pub starts: usize,
    /// Nelder–Mead iterations per start at most.
    pub iters_per_start: u64,
    /// The inner solves' settings.
    pub settings: Settings,
}

/// Points of a reference the fit needs at least.
pub const MIN_REFERENCE_POINTS: usize = 10;

impl FitSpec {
    /// A fit of k, c and alpha within the default bounds, by r, 3 starts.
    pub fn new(reference: Reference, base: Params) -> FitSpec {
        FitSpec {
            reference,
            reference_stance_time: None,
            base,
            fit: FitParam::ALL.to_vec(),
            bounds: Bounds::default(),
            metric: Metric::R,
            starts: 3,
            iters_per_start: 40,
            settings: Settings::default(),
        }
    }

    /// Check every input; the error names what is wrong.
    pub fn validate(&self) -> Result<(), AdsmError> {
        self.base.validate()?;
        self.settings.validate()?;
        let inv = |field: String, value: f64, range: Range| AdsmError::InvalidParameter {
            field,
            value,
            range,
        };
        if self.fit.is_empty() {
            return Err(inv(
                "number of fitted parameters".into(),
                0.0,
                Range::IntClosed(1, 3),
            ));
        }
        let (uses_k, uses_c) = self.base.model.uses();
        for p in &self.fit {
            if (*p == FitParam::K && !uses_k) || (*p == FitParam::C && !uses_c) {
                return Err(AdsmError::Model(format!(
                    "fit {}: the {} model has no {}",
                    p.name(),
                    self.base.model.name(),
                    p.name()
                )));
            }
        }
        for (i, p) in self.fit.iter().enumerate() {
            if self.fit[..i].contains(p) {
                return Err(inv(
                    format!("fit (`{}` named twice)", p.name()),
                    self.fit.len() as f64,
                    Range::IntClosed(1, 3),
                ));
            }
            let (lo, hi) = self.bounds.of(*p);
            let allowed = p.allowed();
            for (side, v) in [("lower", lo), ("upper", hi)] {
                if !v.is_finite() || !allowed.contains(v) {
                    return Err(inv(format!("{} bound of {}", side, p.name()), v, allowed));
                }
            }
            if hi <= lo {
                // empty (lo = hi) or inverted
                return Err(inv(
                    format!("upper bound of {} (empty or inverted bounds)", p.name()),
                    hi,
                    Range::Open(lo, f64::INFINITY),
                ));
            }
        }
        if !(1..=START_FRACTIONS.len()).contains(&self.starts) {
            return Err(inv(
                "fit_starts".into(),
                self.starts as f64,
                Range::IntClosed(1, START_FRACTIONS.len()),
            ));
        }
        if self.iters_per_start == 0 {
            return Err(inv("iterations per start".into(), 0.0, Range::Positive));
        }
        let r = &self.reference;
        if r.mean_bw.len() < MIN_REFERENCE_POINTS {
            return Err(AdsmError::Reference {
                path: r.source.clone(),
                line: 0,
                message: format!(
                    "{} data points; a fit needs at least {MIN_REFERENCE_POINTS}",
                    r.mean_bw.len()
                ),
            });
        }
        let (mn, mx) = r
            .mean_bw
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if mx - mn <= 1e-9 * mx.abs().max(1.0) {
            return Err(AdsmError::Reference {
                path: r.source.clone(),
                line: 0,
                message: "the force is constant: no curve shape to fit".into(),
            });
        }
        Ok(())
    }

    /// The transformed interval [ql, qh] of `p`: q = ln(value + floor).
    pub(crate) fn q_bounds(&self, p: FitParam) -> (f64, f64) {
        let (lo, hi) = self.bounds.of(p);
        ((lo + p.floor()).ln(), (hi + p.floor()).ln())
    }

    /// The value of `p` at the fraction `phi` in [0, 1] of its transformed interval.
    pub(crate) fn value_at(&self, p: FitParam, phi: f64) -> f64 {
        let (ql, qh) = self.q_bounds(p);
        let (lo, hi) = self.bounds.of(p);
        ((ql + (qh - ql) * phi.clamp(0.0, 1.0)).exp() - p.floor()).clamp(lo, hi)
    }

    /// The fraction of the transformed interval at `value`.
    pub(crate) fn fraction_of(&self, p: FitParam, value: f64) -> f64 {
        let (ql, qh) = self.q_bounds(p);
        (((value + p.floor()).ln() - ql) / (qh - ql)).clamp(0.0, 1.0)
    }
}

/// The starts, as fractions of each transformed interval (k, c, alpha): the centre
/// first, then points spread over the box; the first `starts` are used.
pub(crate) const START_FRACTIONS: [[f64; 3]; 8] = [
    [0.6, 0.5, 0.65],
    [0.8, 0.3, 0.45],
    [0.4, 0.7, 0.8],
    [0.75, 0.75, 0.7],
    [0.5, 0.25, 0.3],
    [0.9, 0.5, 0.9],
    [0.3, 0.4, 0.55],
    [0.65, 0.1, 0.75],
];

/// The stance time (s) in the header of the reference named by `spec` (`wbds:SPEED`
/// or a CSV file's path, as [`Reference::source`](crate::reference::Reference::source)
/// names it), if it has one: what `adsm fit` and Python's `adsm.fit` report beside the
/// model's. None where the file cannot be read or has no such line (a template,
/// a curve built in memory).
pub fn reference_stance_time_of(spec: &str) -> Option<f64> {
    use crate::datasets::{wbds_csv, WBDS_PREFIX};
    match spec.strip_prefix(WBDS_PREFIX) {
        Some(v) => reference_stance_time(wbds_csv(v.trim().parse().ok()?).ok()?),
        None => reference_stance_time(&std::fs::read_to_string(spec).ok()?),
    }
}

/// The stance time (s) a reference CSV's header gives in a `# stance_time_s mean=…`
/// line (the bundled WBDS files have one), if any.
pub fn reference_stance_time(csv_text: &str) -> Option<f64> {
    csv_text
        .lines()
        .take_while(|l| l.trim_start().starts_with('#') || l.trim().is_empty())
        .find_map(|l| {
            let rest = l
                .trim_start_matches('#')
                .trim()
                .strip_prefix("stance_time_s")?;
            let v = rest.trim().strip_prefix("mean=")?;
            let num: String = v
                .chars()
                .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+'))
                .collect();
            num.parse::<f64>()
                .ok()
                .filter(|t| t.is_finite() && *t > 0.0)
        })
}
