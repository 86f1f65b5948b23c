//! Errors for bad input. The outcome of a solve is never an error: it is a
//! [`crate::sqp::Status`] on the solution.

use std::fmt;
use thiserror::Error;

/// Allowed range of a numeric input, printed in error messages.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// (0, ∞)
    Positive,
    /// [0, ∞)
    NonNegative,
    /// [lo, hi]
    Closed(f64, f64),
    /// (lo, hi)
    Open(f64, f64),
    /// integers lo..=hi
    IntClosed(usize, usize),
}

impl Range {
    /// Whether `v` lies in the range (finite values only are ever accepted).
    pub fn contains(&self, v: f64) -> bool {
        match *self {
            Range::Positive => v > 0.0,
            Range::NonNegative => v >= 0.0,
            Range::Closed(lo, hi) => v >= lo && v <= hi,
            Range::Open(lo, hi) => v > lo && v < hi,
            Range::IntClosed(lo, hi) => v >= lo as f64 && v <= hi as f64 && v.fract() == 0.0,
        }
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Range::Positive => write!(f, "finite and > 0"),
            Range::NonNegative => write!(f, "finite and >= 0"),
            Range::Closed(lo, hi) => write!(f, "[{lo}, {hi}]"),
            Range::Open(lo, hi) => write!(f, "({lo}, {hi})"),
            Range::IntClosed(lo, hi) => write!(f, "an integer in [{lo}, {hi}]"),
        }
    }
}

/// Everything that can be wrong with what a user gave us.
#[derive(Debug, Error)]
pub enum AdsmError {
    /// A parameter or setting outside its allowed range (or not finite).
    #[error("invalid {field} = {value}: must be {range}")]
    InvalidParameter {
        /// Field name as the user spells it.
        field: String,
        /// The rejected value.
        value: f64,
        /// Allowed range.
        range: Range,
    },
    /// No step length given at a speed the paper did not measure.
    #[error(
        "no step length given for speed {speed} m/s: the paper's step lengths exist only \
         for speeds 1.00, 1.25 and 1.50 m/s; give step_length in (0, 2·l_max)"
    )]
    MissingStepLength {
        /// The speed (m/s).
        speed: f64,
    },
    /// A warm-start (initial guess) file or value that cannot be used.
    #[error("invalid initial guess: {0}")]
    InvalidGuess(String),
    /// A reference GRF file that cannot be read.
    #[error("reference file {path}: line {line}: {message}")]
    Reference {
        /// File path.
        path: String,
        /// 1-based line number (0: the file as a whole).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// I/O failure reading or writing a file.
    #[error("{path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A model name that is not one of the family's, or an option that the chosen model
    /// does not read.
    #[error("{0}")]
    Model(String),
}
