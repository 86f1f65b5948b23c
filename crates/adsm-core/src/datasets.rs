//! Bundled measured data: the treadmill vGRF curves of the Walking Biomechanics
//! Dataset (WBDS; Fukuchi, Fukuchi & Duarte 2018, PeerJ 6:e4640,
//! doi:10.7717/peerj.4640, CC BY 4.0) at 1.0, 1.25 and 1.5 m/s.
//!
//! The CSV files live in the repository's `data/wbds/` (with their provenance and
//! licence notice in `data/wbds/README.md`) and are compiled into this crate, so the
//! `adsm` binary and the Python extension carry them wherever they are installed.
//!
//! A reference is named by a *spec*: `wbds:SPEED` for a bundled curve, anything
//! else a CSV file path ([`reference`]).

use crate::error::AdsmError;
use crate::reference::{load_reference, parse_reference, template, Reference};

/// The prefix of a bundled curve's spec, e.g. `wbds:1.25`.
pub const WBDS_PREFIX: &str = "wbds:";

/// The speeds (m/s) of the bundled WBDS curves, each with its CSV text.
const WBDS: [(f64, &str, &str); 3] = [
    (1.0, "1.0", include_str!("../../../data/wbds/vgrf_1.0.csv")),
    (
        1.25,
        "1.25",
        include_str!("../../../data/wbds/vgrf_1.25.csv"),
    ),
    (1.5, "1.5", include_str!("../../../data/wbds/vgrf_1.5.csv")),
];

/// The speeds (m/s) at which a WBDS curve is bundled.
pub const WBDS_SPEEDS: [f64; 3] = [WBDS[0].0, WBDS[1].0, WBDS[2].0];

fn wbds_entry(speed: f64) -> Option<&'static (f64, &'static str, &'static str)> {
    WBDS.iter().find(|(v, _, _)| (v - speed).abs() < 1e-9)
}

fn unknown_speed(spec: &str, what: &str) -> AdsmError {
    AdsmError::Reference {
        path: spec.to_string(),
        line: 0,
        message: format!(
            "no bundled WBDS curve at {what} m/s; the bundled speeds are 1.0, 1.25 and 1.5 \
             (write wbds:1.0, wbds:1.25 or wbds:1.5, or give a CSV file)"
        ),
    }
}

/// The CSV text of the bundled WBDS curve at `speed` (m/s: 1.0, 1.25 or 1.5),
/// exactly as in `data/wbds/vgrf_SPEED.csv`, `#` header lines included.
pub fn wbds_csv(speed: f64) -> Result<&'static str, AdsmError> {
    wbds_entry(speed)
        .map(|(_, _, text)| *text)
        .ok_or_else(|| unknown_speed(&format!("{WBDS_PREFIX}{speed}"), &speed.to_string()))
}

/// The bundled WBDS curve at `speed` (m/s: 1.0, 1.25 or 1.5). Its
/// [`Reference::source`] is the spec, e.g. `wbds:1.25`.
pub fn wbds(speed: f64) -> Result<Reference, AdsmError> {
    let (_, name, text) = wbds_entry(speed)
        .ok_or_else(|| unknown_speed(&format!("{WBDS_PREFIX}{speed}"), &speed.to_string()))?;
    parse_reference(text, &format!("{WBDS_PREFIX}{name}"))
}

/// The reference used where none is given: the bundled WBDS curve at `speed` where
/// one is bundled (1.0, 1.25, 1.5 m/s), else the [`template`] curve (labelled as a
/// template, not a measurement).
pub fn default_reference(speed: f64) -> Reference {
    wbds(speed).unwrap_or_else(|_| template(speed))
}

/// A reference by spec: `wbds:SPEED` (a bundled curve, see [`wbds`]) or the path of
/// a CSV file ([`load_reference`]).
pub fn reference(spec: &str) -> Result<Reference, AdsmError> {
    match spec.strip_prefix(WBDS_PREFIX) {
        Some(v) => match v.trim().parse::<f64>() {
            Ok(speed) if wbds_entry(speed).is_some() => wbds(speed),
            _ => Err(unknown_speed(spec, &format!("`{v}`"))),
        },
        None => load_reference(spec),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_curves_parse_and_name_their_spec() {
        for v in WBDS_SPEEDS {
            let r = wbds(v).unwrap();
            assert_eq!(r.stance_pct.len(), 101);
            assert!(r.sd_bw.is_some());
            assert!(!r.is_template());
            assert_eq!(reference(&r.source).unwrap(), r);
            assert!(wbds_csv(v)
                .unwrap()
                .starts_with("# Measured per-leg vertical GRF"));
        }
        assert_eq!(wbds(1.25).unwrap().source, "wbds:1.25");
        assert_eq!(reference("wbds:1").unwrap().source, "wbds:1.0");
        assert_eq!(default_reference(1.5).source, "wbds:1.5");
        assert!(default_reference(1.1).is_template());
    }

    #[test]
    fn unknown_speeds_are_refused_with_the_allowed_ones() {
        for spec in ["wbds:2", "wbds:", "wbds:fast", "wbds:1.3"] {
            let e = reference(spec).unwrap_err().to_string();
            assert!(e.contains(spec) && e.contains("1.0, 1.25 and 1.5"), "{e}");
        }
        let e = wbds(0.8).unwrap_err().to_string();
        assert!(e.contains("0.8") && e.contains("1.0, 1.25 and 1.5"), "{e}");
    }
}
