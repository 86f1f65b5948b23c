//! Library part of the `adsm` command line: presentation code that the binary and
//! the integration tests share (the numerics live in `adsm-core`).
#![warn(missing_docs)]

pub mod plot;
