//! Measurement knobs (temporary): environment overrides of the search's constants.

/// The value of environment variable `ADSM_KNOB_<name>`, else `default`.
pub(super) fn knob(name: &str, default: u64) -> u64 {
    std::env::var(format!("ADSM_KNOB_{name}"))
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}
