//! `Reference`, `load_reference`, `template`, the bundled curves (`wbds`, `wbds_csv`,
//! `default_reference`), `correlation` and `rmse`: thin wrappers of
//! `adsm_core::reference` and `adsm_core::datasets` (every number comes from the core).

use crate::{error, vector, Solution};
use adsm_core::{datasets, AdsmError};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyTuple, PyType};
use std::path::{Path, PathBuf};

/// A per-leg vertical GRF curve over stance (body weights): measured or template.
///
/// Returned by :func:`adsm.load_reference` and :func:`adsm.template`; never
/// constructed directly. Immutable; every array property returns a fresh
/// ``numpy.float64`` copy. Supports ``==``, :func:`pickle` and :func:`copy.deepcopy`.
#[pyclass(module = "adsm", name = "Reference", frozen, eq)]
#[derive(PartialEq)]
pub struct Reference {
    pub(crate) inner: adsm_core::reference::Reference,
}

#[pymethods]
impl Reference {
    /// % stance of each point, strictly increasing within [0, 100], shape ``(n,)``.
    #[getter]
    fn stance_pct<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.stance_pct)
    }

    /// Mean vertical GRF (BW) at each ``stance_pct``, shape ``(n,)``.
    #[getter]
    fn mean_bw<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.mean_bw)
    }

    /// Standard deviation (BW) at each ``stance_pct``, shape ``(n,)``; ``None`` when
    /// the file has no ``sd_bw`` column (and for templates).
    #[getter]
    fn sd_bw<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.sd_bw.as_deref().map(|v| vector(py, v))
    }

    /// Where the curve comes from: the file path, or the template's description
    /// (starting with ``"TEMPLATE, not measured"``).
    #[getter]
    fn source(&self) -> String {
        self.inner.source.clone()
    }

    /// Whether this is a generated template rather than a measurement.
    #[getter]
    fn is_template(&self) -> bool {
        self.inner.is_template()
    }

    /// The mean curve resampled linearly at 0, 1, ..., 100 % stance.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray
    ///     float64, shape ``(101,)`` (BW); clamped to the first / last value outside
    ///     the file's range. The curve :func:`adsm.correlation` compares with.
    fn resampled_101<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.resampled_101())
    }

    /// The reference as JSON text (``stance_pct``, ``mean_bw``, ``sd_bw``, ``source``).
    ///
    /// Returns
    /// -------
    /// str
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
    }

    /// Load a reference from :meth:`to_json`'s text.
    ///
    /// Parameters
    /// ----------
    /// text : str
    ///     The JSON text.
    ///
    /// Returns
    /// -------
    /// Reference
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     If the text is not a reference.
    #[classmethod]
    fn from_json(_cls: &Bound<'_, PyType>, text: &str) -> PyResult<Self> {
        serde_json::from_str(text)
            .map(|inner| Reference { inner })
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("not a reference: {e}")))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        crate::reduce_via_json(slf, slf.get().to_json()?)
    }

    fn __len__(&self) -> usize {
        self.inner.stance_pct.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Reference(points={}, sd_bw={}, source={:?})",
            self.inner.stance_pct.len(),
            if self.inner.sd_bw.is_some() {
                "yes"
            } else {
                "no"
            },
            self.inner.source
        )
    }
}

/// Read a measured vGRF reference CSV file, or name a bundled curve.
///
/// Lines starting with ``#`` are comments, blank lines are skipped; the header must
/// name ``stance_pct`` and ``mean_bw`` and may name ``sd_bw`` (other columns are
/// ignored). ``stance_pct`` must be strictly increasing within [0, 100]; at least two
/// data rows. The shape of the bundled curves (:mod:`adsm.datasets`).
///
/// Parameters
/// ----------
/// path : str or os.PathLike
///     The CSV file, or ``"wbds:1.0"``, ``"wbds:1.25"``, ``"wbds:1.5"`` for a
///     bundled WBDS curve (:func:`adsm.datasets.wbds`).
///
/// Returns
/// -------
/// Reference
///
/// Raises
/// ------
/// ReferenceFileError
///     The file cannot be parsed (``path`` and ``line``, 1-based, 0: the file as a
///     whole, locate the fault), or no curve is bundled at that speed.
/// OSError
///     The file cannot be read (``FileNotFoundError`` if it does not exist).
#[pyfunction]
fn load_reference(py: Python<'_>, path: PathBuf) -> PyResult<Reference> {
    py.detach(|| load_path_or_spec(&path))
        .map(|inner| Reference { inner })
        .map_err(error::to_py)
}

/// A reference file path, or a `wbds:SPEED` spec given where a path is accepted.
pub fn load_path_or_spec(path: &Path) -> Result<adsm_core::reference::Reference, AdsmError> {
    match path.to_str() {
        Some(spec) if spec.starts_with(datasets::WBDS_PREFIX) => datasets::reference(spec),
        _ => adsm_core::reference::load_reference(path),
    }
}

/// The bundled WBDS treadmill vGRF curve at ``speed`` (1.0, 1.25 or 1.5 m/s).
///
/// Mean and SD across 4 subjects (8 legs) of the Walking Biomechanics Dataset
/// (Fukuchi, Fukuchi & Duarte 2018, PeerJ 6:e4640, doi:10.7717/peerj.4640,
/// CC BY 4.0: credit the authors). ``source`` is ``"wbds:SPEED"``.
///
/// Raises
/// ------
/// ReferenceFileError
///     No curve is bundled at that speed.
#[pyfunction]
fn wbds(speed: f64) -> PyResult<Reference> {
    datasets::wbds(speed)
        .map(|inner| Reference { inner })
        .map_err(error::to_py)
}

/// The bundled WBDS CSV text at ``speed`` (1.0, 1.25 or 1.5 m/s), ``#`` header lines
/// (provenance, subjects, stance time) included.
#[pyfunction]
fn wbds_csv(speed: f64) -> PyResult<&'static str> {
    datasets::wbds_csv(speed).map_err(error::to_py)
}

/// The reference used where none is given: the bundled WBDS curve at ``speed``,
/// else the template (labelled as one).
#[pyfunction]
#[pyo3(signature = (speed = 1.25))]
fn default_reference(speed: f64) -> Reference {
    Reference {
        inner: datasets::default_reference(speed),
    }
}

/// The template vGRF curve at a speed (not a measurement).
///
/// A generic normal-walking curve on 0, 1, ..., 100 % stance: monotone cubic
/// (PCHIP) through 0 BW at 0 %, two peaks, a mid-stance trough and 0 BW at 100 %,
/// landmarks interpolated between 1.0, 1.25 and 1.5 m/s (clamped outside). Its
/// ``source`` starts with ``"TEMPLATE, not measured"``.
///
/// Parameters
/// ----------
/// speed : float, default 1.25
///     Walking speed (m/s).
///
/// Returns
/// -------
/// Reference
#[pyfunction]
#[pyo3(signature = (speed = 1.25))]
fn template(speed: f64) -> Reference {
    Reference {
        inner: adsm_core::reference::template(speed),
    }
}

/// Pearson correlation of a solution's vGRF with a reference (docs/formulation.md §6).
///
/// Compares ``solution.vgrf_101`` with ``reference.resampled_101()``: 101 points at
/// 0, 1, ..., 100 % stance.
///
/// Parameters
/// ----------
/// solution : Solution
/// reference : Reference
///
/// Returns
/// -------
/// float
///     Pearson r in [-1, 1]; ``nan`` if a curve is constant.
#[pyfunction]
fn correlation(solution: PyRef<'_, Solution>, reference: PyRef<'_, Reference>) -> f64 {
    adsm_core::reference::pearson_r(&solution.inner.vgrf_101, &reference.inner)
}

/// Root-mean-square difference of a solution's vGRF from a reference (BW).
///
/// Over the 101 points of ``solution.vgrf_101`` and ``reference.resampled_101()``.
///
/// Parameters
/// ----------
/// solution : Solution
/// reference : Reference
///
/// Returns
/// -------
/// float
///     RMSE in body weights.
#[pyfunction]
fn rmse(solution: PyRef<'_, Solution>, reference: PyRef<'_, Reference>) -> f64 {
    adsm_core::reference::rmse(&solution.inner.vgrf_101, &reference.inner)
}

/// Register this module's classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Reference>()?;
    m.add_function(wrap_pyfunction!(load_reference, m)?)?;
    m.add_function(wrap_pyfunction!(template, m)?)?;
    m.add_function(wrap_pyfunction!(wbds, m)?)?;
    m.add_function(wrap_pyfunction!(wbds_csv, m)?)?;
    m.add_function(wrap_pyfunction!(default_reference, m)?)?;
    m.add_function(wrap_pyfunction!(correlation, m)?)?;
    m.add_function(wrap_pyfunction!(rmse, m)?)?;
    Ok(())
}
