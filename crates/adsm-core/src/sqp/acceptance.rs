//! Step acceptance of the line search behind one trait: the filter, or the ℓ1 merit
//! function alone. Both fall back on the merit function's Armijo test (in
//! [`super::line_search`]) where the rule itself does not accept.

use crate::nlp::{Filter, Globalization, Verdict};

/// A rule that accepts trial points of a line search.
pub(super) trait Acceptance {
    /// A line search starts at a point of ℓ1 violation `theta0`.
    fn begin(&mut self, theta0: f64);
    /// Whether the rule accepts the trial (θ, f̃) at step `t` from `cur` = (θ, f̃),
    /// `gd` the model's directional derivative of f̃.
    fn judge(&mut self, cur: (f64, f64), gd: f64, t: f64, trial: (f64, f64)) -> bool;
    /// The last trial judged was taken (accepted by the rule or by the merit test).
    fn taken(&mut self, cur: (f64, f64));
}

/// The rule of `g`.
pub(super) fn for_globalization(g: Globalization) -> Box<dyn Acceptance> {
    match g {
        Globalization::Filter => Box::new(FilterAcceptance::default()),
        Globalization::Merit => Box::new(MeritAcceptance),
    }
}

/// ℓ1 merit function with Armijo backtracking only: the rule accepts nothing itself.
pub(super) struct MeritAcceptance;

impl Acceptance for MeritAcceptance {
    fn begin(&mut self, _theta0: f64) {}
    fn judge(&mut self, _cur: (f64, f64), _gd: f64, _t: f64, _trial: (f64, f64)) -> bool {
        false
    }
    fn taken(&mut self, _cur: (f64, f64)) {}
}

/// The filter (IPOPT's rules), built at the first line search from its θ.
pub(super) struct FilterAcceptance {
    filter: Option<Filter>,
    verdict: Verdict,
}

impl Default for FilterAcceptance {
    fn default() -> Self {
        FilterAcceptance {
            filter: None,
            verdict: Verdict::Rejected,
        }
    }
}

impl Acceptance for FilterAcceptance {
    fn begin(&mut self, theta0: f64) {
        self.filter.get_or_insert_with(|| Filter::new(theta0));
        self.verdict = Verdict::Rejected;
    }

    fn judge(&mut self, cur: (f64, f64), gd: f64, t: f64, trial: (f64, f64)) -> bool {
        let filt = self.filter.as_ref().expect("begin() builds the filter");
        self.verdict = filt.judge(cur, gd, t, trial);
        self.verdict != Verdict::Rejected
    }

    fn taken(&mut self, cur: (f64, f64)) {
        let filt = self.filter.as_mut().expect("begin() builds the filter");
        match self.verdict {
            Verdict::HType => filt.add(cur),
            Verdict::FType => {}
            // taken on the merit function's word: the filter's history no longer
            // describes the path, start it afresh
            Verdict::Rejected => filt.clear(),
        }
    }
}
