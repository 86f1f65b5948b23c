//! Facade crate: re-exports [`adsm_core`] so that the workspace root's `tests/` and
//! `benches/` are real cargo targets. All numerics live in `adsm-core`.
pub use adsm_core::*;
