//! `adsm.fit`: k, c and alpha identified from a vGRF curve (the core's
//! `adsm_core::fit`), and its `FitResult`. The fit runs with the GIL released.

use crate::sweep::{reference_arg, run_settings};
use crate::{error, to_python, vector, Count, Solution};
use adsm_core::fit::{fit as core_fit, Bounds, FitParam, FitSpec, Metric};
use adsm_core::Params;
use pyo3::exceptions::{PyImportError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};

/// Result of :func:`adsm.fit`: fitted parameters, match, solution, uncertainty and
/// every evaluation. Immutable; arrays are fresh ``numpy.float64`` copies.
#[pyclass(module = "adsm", name = "FitResult", frozen)]
pub struct FitResult {
    inner: adsm_core::fit::FitResult,
}

#[pymethods]
impl FitResult {
    /// ``"converged"``, ``"max_iterations"`` or ``"no_solution"`` (no inner solve
    /// converged; then :attr:`solution` is None).
    #[getter]
    fn status(&self) -> PyResult<String> {
        Ok(serde_json::to_value(self.inner.status)
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .as_str()
            .unwrap_or_default()
            .to_string())
    }

    /// The fitted (and held) parameters: ``{"k", "c", "alpha", "speed", "step_length"}``.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let p = &self.inner.params;
        d.set_item("k", p.k)?;
        d.set_item("c", p.c)?;
        d.set_item("alpha", p.alpha)?;
        d.set_item("speed", p.speed)?;
        d.set_item("step_length", p.step_length)?;
        Ok(d)
    }

    /// Names of the fitted parameters, in order.
    #[getter]
    fn fitted(&self) -> Vec<String> {
        self.inner
            .fitted
            .iter()
            .map(|f| f.name().to_string())
            .collect()
    }

    /// Pearson r of the fitted vGRF against the reference (101 points over stance).
    #[getter]
    fn r(&self) -> f64 {
        self.inner.r
    }

    /// RMSE (BW) of the fitted vGRF against the reference.
    #[getter]
    fn rmse(&self) -> f64 {
        self.inner.rmse
    }

    /// The model's stance time (s) at the fitted parameters.
    #[getter]
    fn t_stance_model(&self) -> f64 {
        self.inner.t_stance_model
    }

    /// The reference's stance time (s) from its file's ``# stance_time_s mean=…``
    /// header line (the bundled WBDS curves have one), or None.
    #[getter]
    fn t_stance_reference(&self) -> Option<f64> {
        self.inner.t_stance_reference
    }

    /// The fitted solution (with its ``sensitivities``), or None.
    #[getter]
    fn solution(&self) -> Option<Solution> {
        self.inner.solution.clone().map(|inner| Solution { inner })
    }

    /// Per fitted parameter, the finite-difference interval for a 0.001 loss of r
    /// (others held): a list of dicts (``param``, ``value``, ``lower``, ``upper``,
    /// ``rel_half_width``, ``curvature``, ``identifiable``).
    #[getter]
    fn uncertainty<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.uncertainty)
    }

    /// The uncertainty from the fitted optimum's sensitivities (r linearized in the
    /// parameters): a dict with ``status``, ``params`` (per parameter ``lower``,
    /// ``upper`` with the others re-fitted, ``lower_held``, ``upper_held``,
    /// ``identifiable``, ...) and ``correlation``; None where not computed.
    #[getter]
    fn sensitivity_uncertainty<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.sensitivity_uncertainty)
    }

    /// Number of inner solves.
    #[getter]
    fn evaluations(&self) -> usize {
        self.inner.evaluations
    }

    /// Wall time of the fit (s).
    #[getter]
    fn wall_s(&self) -> f64 {
        self.inner.wall_s
    }

    /// Every evaluation as columns: a dict of numpy arrays (``k``, ``c``, ``alpha``,
    /// ``cost``, ``r``, ``rmse``, ``j``, ``t_stance_s``, ``wall_s``, ``index``,
    /// ``start``, ``iterations``) and lists (``kind``, ``status``, ``warm``,
    /// ``cold_retry``), as ``history.csv``.
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let h = &self.inner.history;
        let d = PyDict::new(py);
        let col = |f: &dyn Fn(&adsm_core::fit::Evaluation) -> f64| -> Vec<f64> {
            h.iter().map(f).collect()
        };
        d.set_item("index", vector(py, &col(&|e| e.index as f64)))?;
        d.set_item("start", vector(py, &col(&|e| e.start as f64)))?;
        d.set_item(
            "kind",
            h.iter()
                .map(|e| e.kind.as_str().to_string())
                .collect::<Vec<_>>(),
        )?;
        d.set_item("k", vector(py, &col(&|e| e.k)))?;
        d.set_item("c", vector(py, &col(&|e| e.c)))?;
        d.set_item("alpha", vector(py, &col(&|e| e.alpha)))?;
        d.set_item("cost", vector(py, &col(&|e| e.cost)))?;
        d.set_item("r", vector(py, &col(&|e| e.r)))?;
        d.set_item("rmse", vector(py, &col(&|e| e.rmse)))?;
        d.set_item(
            "status",
            h.iter().map(|e| e.status.to_string()).collect::<Vec<_>>(),
        )?;
        d.set_item("iterations", vector(py, &col(&|e| e.iterations as f64)))?;
        d.set_item("j", vector(py, &col(&|e| e.j)))?;
        d.set_item("t_stance_s", vector(py, &col(&|e| e.t_stance)))?;
        d.set_item("warm", h.iter().map(|e| e.warm).collect::<Vec<_>>())?;
        d.set_item(
            "cold_retry",
            h.iter().map(|e| e.cold_retry).collect::<Vec<_>>(),
        )?;
        d.set_item("wall_s", vector(py, &col(&|e| e.wall_s)))?;
        Ok(d)
    }

    /// :attr:`history` as a ``pandas.DataFrame`` (one row per evaluation).
    ///
    /// Raises
    /// ------
    /// ImportError
    ///     If pandas is not installed.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|e| {
            PyImportError::new_err(format!(
                "FitResult.to_pandas() needs pandas, which is not installed \
                 (pip install pandas); use FitResult.history for numpy arrays ({e})"
            ))
        })?;
        pandas.getattr("DataFrame")?.call1((self.history(py)?,))
    }

    /// The result as the CLI's ``fit.json`` (without the history).
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    /// Load a result from :meth:`to_json`'s text (or a ``fit.json``).
    #[classmethod]
    fn from_json(_cls: &Bound<'_, PyType>, text: &str) -> PyResult<Self> {
        serde_json::from_str(text)
            .map(|inner| FitResult { inner })
            .map_err(|e| PyValueError::new_err(format!("not a fit result: {e}")))
    }

    fn __repr__(&self) -> String {
        let p = &self.inner.params;
        format!(
            "FitResult(k={:.4e}, c={:.4e}, alpha={:.4e}, r={:.4}, rmse={:.4}, evaluations={})",
            p.k, p.c, p.alpha, self.inner.r, self.inner.rmse, self.inner.evaluations
        )
    }
}

fn bad_name(py: Python<'_>, field: &str, message: String, allowed: &str) -> PyErr {
    error::invalid_parameter(py, message, field, None, allowed)
}

/// Fit k, c and alpha so that the optimal gait's vGRF matches a reference curve.
///
/// All numerics are the core's (the same as ``adsm fit``): Nelder–Mead over the
/// bounded log-transformed parameters from ``fit_starts`` fixed starts, warm-started inner
/// solves, a cold check at the best point, and the uncertainty from finite differences
/// and from the fitted optimum's sensitivities. The GIL is released while fitting.
///
/// Parameters
/// ----------
/// reference : Reference or str or os.PathLike, optional
///     The measured curve: an :class:`adsm.Reference`, a CSV path, or
///     ``"wbds:SPEED"``; default the bundled WBDS curve at ``speed``.
/// speed : float, default 1.25
/// fit : sequence of str, default ("k", "c", "alpha")
///     Parameters fitted; the others are held at ``k``, ``c``, ``alpha``.
/// bounds : dict, optional
///     ``{"k": (lo, hi), ...}`` over the defaults k 1e3..2e5, c 0..1e5, alpha 0..1e-2.
/// metric : {"r", "rmse"}
/// fit_starts : int, default 3
///     Starts of the fit's outer (Nelder–Mead) loop (1..=8; called ``starts`` before).
/// starts : None
///     Refused: the inner solves have no multi-start, and the fit's own starts,
///     once ``starts``, are ``fit_starts``.
/// iters_per_start : int, default 40
/// k, c, alpha : float
///     Values of the parameters not fitted (and the base point).
/// step_length : float, optional
/// n_ds, n_ss : int
///     Mesh of every inner solve.
/// max_iter, tol : optional
///     Inner solver settings.
/// method : {"sqp", "interior-point"}, default "interior-point"
///     The inner solves' NLP solver (as in :func:`adsm.solve`).
///
/// Returns
/// -------
/// FitResult
///
/// Raises
/// ------
/// InvalidParameterError
///     An unknown parameter name or metric, empty or inverted bounds, a reference
///     with fewer than ten points or a constant force; the message names it.
#[pyfunction]
#[pyo3(signature = (
    reference = None, *, speed = 1.25, fit = None, bounds = None, metric = "r",
    fit_starts = 3, iters_per_start = 40, k = 5e4, c = 2e4, alpha = 2.2e-4,
    step_length = None, n_ds = 20, n_ss = 40, max_iter = None, tol = None, method = "interior-point",
    starts = None, model = "adsm", contact_rate = None, l0 = None, free = None
))]
#[allow(clippy::too_many_arguments)]
pub fn fit(
    py: Python<'_>,
    reference: Option<Bound<'_, PyAny>>,
    speed: f64,
    fit: Option<Vec<String>>,
    bounds: Option<std::collections::BTreeMap<String, (f64, f64)>>,
    metric: &str,
    fit_starts: i64,
    iters_per_start: i64,
    k: f64,
    c: f64,
    alpha: f64,
    step_length: Option<f64>,
    n_ds: i64,
    n_ss: i64,
    max_iter: Option<i64>,
    tol: Option<f64>,
    method: &str,
    starts: Option<i64>,
    model: &str,
    contact_rate: Option<String>,
    l0: Option<f64>,
    free: Option<Vec<String>>,
) -> PyResult<FitResult> {
    let model = crate::model::model_kind(model, contact_rate, l0, free, false, false)?;
    if let Some(n) = starts {
        return Err(error::invalid_parameter(
            py,
            format!(
                "invalid starts = {n}: adsm.fit has no multi-start of its inner solves; \
                 the fit's outer (Nelder–Mead) starts are fit_starts= (formerly \
                 starts=), e.g. fit_starts={n}"
            ),
            "starts",
            Some(n as f64),
            "not given (use fit_starts)",
        ));
    }
    let (n_ds, n_ss) = (Count::new("n_ds", n_ds), Count::new("n_ss", n_ss));
    let base = Params::builder()
        .speed(speed)
        .k(k)
        .c(c)
        .alpha(alpha)
        .step_length_opt(step_length)
        .mesh(n_ds.get(), n_ss.get())
        .model(model)
        .build()
        .map_err(|e| error::to_py(n_ss.fix(n_ds.fix(e))))?;
    let names = fit.unwrap_or_else(|| vec!["k".into(), "c".into(), "alpha".into()]);
    let mut fitted = Vec::with_capacity(names.len());
    for n in &names {
        fitted.push(FitParam::parse(n).map_err(|m| bad_name(py, "fit", m, "k, c, alpha"))?);
    }
    let mut b = Bounds::default();
    for (name, (lo, hi)) in bounds.unwrap_or_default() {
        let p = FitParam::parse(&name).map_err(|m| bad_name(py, "bounds", m, "k, c, alpha"))?;
        b.set(p, lo, hi);
    }
    let metric = match metric {
        "r" => Metric::R,
        "rmse" => Metric::Rmse,
        other => {
            return Err(bad_name(
                py,
                "metric",
                format!("invalid metric = {other:?}: must be \"r\" or \"rmse\""),
                "\"r\" or \"rmse\"",
            ))
        }
    };
    let reference = reference_arg(py, reference.as_ref(), speed)?;
    let mut spec = FitSpec::new(reference, base);
    // the header's stance time, found as `adsm fit` finds it
    spec.reference_stance_time = adsm_core::fit::reference_stance_time_of(&spec.reference.source);
    spec.fit = fitted;
    spec.bounds = b;
    spec.metric = metric;
    let starts_c = Count::new("fit_starts", fit_starts);
    let iters = Count::new("iters_per_start", iters_per_start);
    spec.starts = starts_c.get_or_invalid();
    spec.iters_per_start = iters.get() as u64;
    if iters_per_start < 1 {
        return Err(error::invalid_parameter(
            py,
            format!("invalid iters_per_start = {iters_per_start}: must be an integer >= 1"),
            "iters_per_start",
            Some(iters_per_start as f64),
            ">= 1",
        ));
    }
    spec.settings = run_settings(max_iter, tol, None, method)?;
    spec.validate().map_err(|e| match e {
        // a reference that parses but cannot be fitted is a bad argument
        adsm_core::AdsmError::Reference { message, .. } => error::invalid_parameter(
            py,
            format!("invalid reference: {message}"),
            "reference",
            None,
            "at least 10 points and a force that is not constant",
        ),
        other => error::to_py(starts_c.fix(other)),
    })?;
    let inner = py
        .detach(|| core_fit(&spec, &mut |_| {}))
        .map_err(error::to_py)?;
    Ok(FitResult { inner })
}

/// Register the fit's class and function.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<FitResult>()?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    Ok(())
}
