//! Variable and constraint scales.
//!
//! The scale table and the double-support control factor, with their measurements:
//! `docs/solver.md`, section Scaling.

use crate::params::Params;
use serde::{Deserialize, Serialize};

/// Variable and constraint scales (physical units per scaled unit).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Scales {
    /// CoM position x, y and leg-length rows (m): 0.1.
    pub pos: f64,
    /// CoM velocity (m/s): 0.1.
    pub vel: f64,
    /// Spring deflection s (m): the static deflection M·g/k.
    pub s: f64,
    /// Deflection rate ṡ (m/s): 5·σ_s/T.
    pub sd: f64,
    /// Control s̈ (m/s²): 25·σ_s/T²; on the double-support intervals times the factor
    /// [`Transcription::set_ds_control_factor`](super::Transcription::set_ds_control_factor) sets for the start (1 for the default
    /// guess).
    pub u: f64,
    /// T_DS (s): 0.1·T.
    pub tds: f64,
    /// Power slacks and power rows (W): M·g·0.1 m/s.
    pub power: f64,
    /// Leg-force rows (N): M·g.
    pub force: f64,
    /// Objective J0 (J): (1 − alpha)·M·g·0.01 m + alpha·M·g/T^1.5 (scales J_w and J_f alike).
    pub obj: f64,
}

impl Scales {
    /// Scales for the problem `p`.
    pub fn new(p: &Params) -> Scales {
        let t = p.step_time();
        let w = p.weight();
        let s = w / p.k;
        Scales {
            pos: 0.1,
            vel: 0.1,
            s,
            sd: 5.0 * s / t,
            u: 25.0 * s / (t * t),
            tds: 0.1 * t,
            power: w * 0.1,
            force: w,
            obj: (1.0 - p.alpha) * w * 0.01 + p.alpha * w / t.powf(1.5),
        }
    }
}
