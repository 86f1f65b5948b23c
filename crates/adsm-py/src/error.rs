//! The one place where the core's [`AdsmError`] becomes a Python exception.
//!
//! The exception classes live in `adsm/_errors.py` (typed attributes, picklable);
//! this module only picks the class and fills in its fields.

use adsm_core::AdsmError;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyPermissionError, PyValueError};
use pyo3::prelude::*;

/// Python module holding the exception classes.
const ERRORS_MODULE: &str = "adsm._errors";

/// Instantiate `adsm._errors.<class>(*args)` as a `PyErr`.
fn raise<'py, A>(py: Python<'py>, class: &str, args: A) -> PyResult<PyErr>
where
    A: pyo3::call::PyCallArgs<'py>,
{
    let cls = py.import(ERRORS_MODULE)?.getattr(class)?;
    Ok(PyErr::from_value(cls.call1(args)?))
}

/// Convert a core error to the matching `adsm` exception.
pub fn to_py(e: AdsmError) -> PyErr {
    Python::attach(|py| {
        let message = e.to_string();
        let made = match &e {
            AdsmError::InvalidParameter {
                field,
                value,
                range,
            } => raise(
                py,
                "InvalidParameterError",
                (message.clone(), field.clone(), *value, range.to_string()),
            ),
            AdsmError::MissingStepLength { .. } => raise(
                py,
                "InvalidParameterError",
                (
                    message.clone(),
                    "step_length",
                    None::<f64>,
                    "(0, 2·l_max); required at speeds other than 1.00, 1.25, 1.50 m/s",
                ),
            ),
            AdsmError::InvalidGuess(_) => raise(py, "InvalidGuessError", (message.clone(),)),
            AdsmError::Reference { path, line, .. } => raise(
                py,
                "ReferenceFileError",
                (message.clone(), path.clone(), *line),
            ),
            AdsmError::Model(_) => return PyValueError::new_err(message),
            AdsmError::Io { source, .. } => {
                return match source.kind() {
                    std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
                    std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
                    _ => PyOSError::new_err(message),
                }
            }
        };
        made.unwrap_or_else(|import_failure| {
            // The package layout is broken; still report the original error.
            PyValueError::new_err(format!("{message} (and {import_failure})"))
        })
    })
}

/// Raise `adsm.SolveError(message, solution)`.
pub fn solve_error(py: Python<'_>, message: String, solution: Py<PyAny>) -> PyErr {
    raise(py, "SolveError", (message, solution)).unwrap_or_else(|e| e)
}

/// Raise `adsm.InvalidParameterError(message, field, value, range)` for a check made
/// in the bindings (an argument the core has no field for, e.g. `sweep`'s `param`).
pub fn invalid_parameter(
    py: Python<'_>,
    message: String,
    field: &str,
    value: Option<f64>,
    range: &str,
) -> PyErr {
    raise(py, "InvalidParameterError", (message, field, value, range)).unwrap_or_else(|e| e)
}
