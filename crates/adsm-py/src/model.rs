//! The `model=` keywords shared by `solve`, `sweep` and `fit` (docs/formulation.md §8).

use crate::error;
use adsm_core::model::{ModelChoice, ModelKind};
use adsm_core::AdsmError;
use pyo3::PyResult;

/// The model of `model=`, `contact_rate=`, `l0=`, `free=`; an option the model does
/// not read (`k` for the minimal biped, `c` for it and the SLIP) raises a ValueError
/// naming it and the model.
pub(crate) fn model_kind(
    model: &str,
    contact_rate: Option<String>,
    l0: Option<f64>,
    free: Option<Vec<String>>,
    k_given: bool,
    c_given: bool,
) -> PyResult<ModelKind> {
    ModelChoice {
        name: Some(model.to_string()),
        contact_rate,
        l0,
        free: free.unwrap_or_default(),
        k_given,
        c_given,
    }
    .resolve(adsm_core::L_MAX_DEFAULT)
    .map_err(|e| {
        // the keywords' names, not the command line's flags
        let m = e
            .to_string()
            .replace("--contact-rate", "contact_rate=")
            .replace("--l0", "l0=")
            .replace("--free", "free=")
            .replace("--k", "k=")
            .replace("--c", "c=");
        error::to_py(AdsmError::Model(m))
    })
}
