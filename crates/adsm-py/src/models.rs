//! `adsm.models`: the model family side by side at one speed (`adsm_core::models`,
//! docs/formulation.md §8), and its result.

use crate::sweep::{reference_arg, run_settings, set_summary};
use crate::{error, vector, Count, Solution};
use adsm_core::model::ModelKind;
use adsm_core::models::{default_cases, models_csv, run_models, ModelRow, ModelsSpec};
use adsm_core::{Mesh, L_MAX_DEFAULT};
use numpy::{ndarray::Array2, IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyImportError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The model family solved (or fitted) at one speed: one row and one solution per
/// model, in the order adsm, kelvin-voigt, minimal-biped, slip.
///
/// Made by :func:`adsm.models`.
#[pyclass(module = "adsm", name = "ModelsResult", frozen)]
pub struct ModelsResult {
    rows: Vec<ModelRow>,
    solutions: Vec<adsm_core::Solution>,
    reference: adsm_core::reference::Reference,
}

fn row_dict<'py>(
    py: Python<'py>,
    r: &ModelRow,
    sol: &adsm_core::Solution,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let (uses_k, uses_c) = r.params.model.uses();
    let p = &r.params;
    d.set_item("model", &r.model)?;
    d.set_item("k", uses_k.then_some(p.k))?;
    d.set_item("c", uses_c.then_some(p.c))?;
    d.set_item("alpha", p.alpha)?;
    let l0 = match p.model {
        ModelKind::Slip { l0, .. } => Some(l0),
        _ => None,
    };
    d.set_item("l0", l0)?;
    d.set_item("status", r.status.to_string())?;
    // the row's J … n_peaks are its solution's summary, keyed as a sweep's rows are
    set_summary(&d, &sol.summary())?;
    d.set_item("heel_strike_vgrf", r.heel_strike_vgrf)?;
    let finite = |v: f64| v.is_finite().then_some(v);
    d.set_item("r", finite(r.r))?;
    d.set_item("rmse", finite(r.rmse))?;
    d.set_item("time", r.wall_s)?;
    Ok(d)
}

#[pymethods]
impl ModelsResult {
    /// One dict per model: ``model``, ``k``, ``c`` (None where the model does not read
    /// it), ``alpha``, ``l0`` (the SLIP's rest length, else None), ``status``, ``J``,
    /// ``J_w``, ``J_f``, ``T_DS``, ``T_stance``, ``peak_vgrf``, ``n_peaks``,
    /// ``heel_strike_vgrf`` (BW at 0 % stance), ``r`` and ``rmse`` against the
    /// reference (None when undefined), ``time`` (s, the model's solve or fit).
    #[getter]
    fn rows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for (r, sol) in self.rows.iter().zip(&self.solutions) {
            list.append(row_dict(py, r, sol)?)?;
        }
        Ok(list)
    }

    /// Each model's :class:`Solution`, in row order.
    #[getter]
    fn solutions(&self, py: Python<'_>) -> PyResult<Vec<Py<Solution>>> {
        self.solutions
            .iter()
            .map(|s| Py::new(py, Solution { inner: s.clone() }))
            .collect()
    }

    /// The models' vGRF at 0, 1, …, 100 % stance, float64 shape ``(n_models, 101)``.
    #[getter]
    fn curves<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let flat: Vec<f64> = self
            .solutions
            .iter()
            .flat_map(|s| s.vgrf_101.iter().copied())
            .collect();
        Array2::from_shape_vec((self.solutions.len(), 101), flat)
            .expect("101 points per curve")
            .into_pyarray(py)
    }

    /// The measured curve the models were compared with (and fitted to), as
    /// ``(stance_pct, mean_bw)`` arrays.
    #[getter]
    fn reference_curve<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        (
            vector(py, &self.reference.stance_pct),
            vector(py, &self.reference.mean_bw),
        )
    }

    /// ``source`` of the reference.
    #[getter]
    fn reference(&self) -> String {
        self.reference.source.clone()
    }

    /// The table as ``adsm models`` writes it (``models.csv``'s text).
    fn to_csv(&self) -> String {
        models_csv(&self.rows)
    }

    /// :attr:`rows` as a ``pandas.DataFrame`` (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|e| {
            PyImportError::new_err(format!(
                "ModelsResult.to_pandas() needs pandas, which is not installed \
                 (pip install pandas); use ModelsResult.rows for plain dicts ({e})"
            ))
        })?;
        pandas.getattr("DataFrame")?.call1((self.rows(py)?,))
    }

    fn __len__(&self) -> usize {
        self.rows.len()
    }

    fn __repr__(&self) -> String {
        let parts: Vec<String> = self
            .rows
            .iter()
            .map(|r| format!("{} {} r={:.4}", r.model, r.status, r.r))
            .collect();
        format!("ModelsResult({})", parts.join("; "))
    }
}

/// Solve every model of the family at one speed, side by side against a measured
/// curve (the CLI's ``adsm models``).
///
/// Parameters
/// ----------
/// speed : float
///     Walking speed (m/s).
/// reference : Reference or path, optional
///     The measured curve (default: the bundled WBDS curve nearest ``speed``).
/// fit : bool
///     Fit each model's own parameters to the reference (adsm, kelvin-voigt: k, c,
///     alpha; minimal-biped: alpha; slip: k); else solve each at its default case
///     (the paper's Fig. 4 best fit for adsm and kelvin-voigt, its alpha for the
///     minimal biped, k = 2e4 at rest length 1.21 m for the SLIP).
/// step_length : float, optional
///     Step length (m); the paper's at 1.0, 1.25 and 1.5 m/s.
/// n_ds, n_ss, max_iter, tol, active_set_rounds, method
///     Mesh and solver settings, as in :func:`adsm.solve`.
///
/// Returns
/// -------
/// ModelsResult
///     A model that fails is a row with its status (e.g. ``"Infeasible"``).
///
/// Examples
/// --------
/// >>> import adsm
/// >>> res = adsm.models(speed=1.25, n_ds=3, n_ss=4, max_iter=5)
/// >>> [r["model"] for r in res.rows]
/// ['adsm', 'kelvin-voigt', 'minimal-biped', 'slip']
#[pyfunction]
#[pyo3(signature = (
    speed = 1.25, reference = None, fit = false, step_length = None, n_ds = 20,
    n_ss = 40, max_iter = None, *, tol = None, active_set_rounds = None,
    method = "interior-point"
))]
#[allow(clippy::too_many_arguments)]
pub fn models(
    py: Python<'_>,
    speed: f64,
    reference: Option<Bound<'_, PyAny>>,
    fit: bool,
    step_length: Option<f64>,
    n_ds: i64,
    n_ss: i64,
    max_iter: Option<i64>,
    tol: Option<f64>,
    active_set_rounds: Option<i64>,
    method: &str,
) -> PyResult<ModelsResult> {
    let (n_ds, n_ss) = (Count::new("n_ds", n_ds), Count::new("n_ss", n_ss));
    let spec = ModelsSpec {
        speed,
        step_length,
        mesh: Mesh {
            n_ds: n_ds.get(),
            n_ss: n_ss.get(),
        },
        reference: reference_arg(py, reference.as_ref(), speed)?,
        fit,
        settings: run_settings(max_iter, tol, active_set_rounds, method)?,
    };
    let results = py
        .detach(|| run_models(&spec, &default_cases(speed, L_MAX_DEFAULT)))
        .map_err(|e| error::to_py(n_ss.fix(n_ds.fix(e))))?;
    let (rows, solutions) = results.into_iter().unzip();
    Ok(ModelsResult {
        rows,
        solutions,
        reference: spec.reference,
    })
}

/// Register this module's class and function.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<ModelsResult>()?;
    m.add_function(wrap_pyfunction!(models, m)?)?;
    Ok(())
}
