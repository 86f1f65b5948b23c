//! `GridPlan`: a parameter grid of `adsm_core::grid` ready to run, whole or one chain
//! at a time (a Dask task); `adsm.grid` (python/adsm/grid.py) drives it. The chains,
//! their continuation and the rows all come from the core.

use crate::sweep::{reference_arg, run_settings};
use crate::{error, Count};
use adsm_core::grid::{
    model_axis, run_chain, run_chains, ChainResult, GridManifest, GridRow, GridSpec, COLUMNS,
};
use adsm_core::summary::{Summary, Value};
use adsm_core::sweep::{with_threads, Guard, PointEvent, SweepParam};
use adsm_core::Mesh;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple, PyType};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A validated grid with its settings and reference, ready to run.
///
/// Made by :func:`adsm.grid` (through ``adsm._adsm.grid_plan``). Picklable (through
/// its manifest, JSON with exact floats), so it can be sent to Dask workers.
#[pyclass(module = "adsm._adsm", name = "GridPlan", frozen)]
pub struct GridPlan {
    manifest: GridManifest,
}

/// A chain's rows as a dict of columns (plain Python lists; ``vgrf_101`` a list of
/// lists), keys in [`COLUMNS`] order, plus ``"chain"``.
fn columns<'py>(py: Python<'py>, c: &ChainResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let rows = &c.rows;
    for &name in COLUMNS.iter() {
        let list = match name {
            "point" => PyList::new(py, rows.iter().map(|r| r.point))?,
            "chain" => PyList::new(py, rows.iter().map(|r| r.chain))?,
            "speed" => PyList::new(py, rows.iter().map(|r| r.speed))?,
            "step_length" => PyList::new(py, rows.iter().map(|r| r.step_length))?,
            "k" => PyList::new(py, rows.iter().map(|r| r.k))?,
            "c" => PyList::new(py, rows.iter().map(|r| r.c))?,
            "alpha" => PyList::new(py, rows.iter().map(|r| r.alpha))?,
            "model" => PyList::new(py, rows.iter().map(|r| r.model.clone()))?,
            "status" => PyList::new(py, rows.iter().map(|r| r.status.to_string()))?,
            "iterations" => PyList::new(py, rows.iter().map(|r| r.iterations))?,
            "total_iterations" => PyList::new(py, rows.iter().map(|r| r.total_iterations))?,
            n if Summary::COLUMNS.contains(&n) => summary_column(py, rows, n)?,
            "r" => PyList::new(py, rows.iter().map(|r| r.r))?,
            "rmse" => PyList::new(py, rows.iter().map(|r| r.rmse))?,
            "time" => PyList::new(py, rows.iter().map(|r| r.time))?,
            "start" => PyList::new(py, rows.iter().map(|r| r.start.to_string()))?,
            "vgrf_101" => PyList::new(py, rows.iter().map(|r| r.vgrf_101.clone()))?,
            other => {
                return Err(PyValueError::new_err(format!(
                    "column {other} has no converter"
                )))
            }
        };
        d.set_item(name, list)?;
    }
    Ok(d)
}

/// Summary column `name` of `rows`: floats, counts as ints.
fn summary_column<'py>(
    py: Python<'py>,
    rows: &[GridRow],
    name: &str,
) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for r in rows {
        match r.summary.get(name) {
            Some(Value::Real(x)) => list.append(x)?,
            Some(Value::Count(n)) => list.append(n)?,
            None => {
                return Err(PyValueError::new_err(format!(
                    "{name} is no summary column"
                )))
            }
        }
    }
    Ok(list)
}

fn run_error(e: adsm_core::AdsmError, threads: &Option<Count>) -> PyErr {
    error::to_py(match threads {
        Some(t) => t.fix(e),
        None => e,
    })
}

#[pymethods]
impl GridPlan {
    /// Number of points.
    #[getter]
    fn n_points(&self) -> usize {
        self.manifest.n_points
    }

    /// Number of chains (one per (speed, k, c); each runs along alpha).
    #[getter]
    fn n_chains(&self) -> usize {
        self.manifest.chains.len()
    }

    /// The table's column names, in order.
    #[classattr]
    fn columns() -> Vec<&'static str> {
        COLUMNS.to_vec()
    }

    /// The manifest (what ``adsm grid`` writes as ``grid.json``), as JSON text.
    fn manifest_json(&self) -> String {
        self.manifest.to_json()
    }

    /// Solve chain ``j`` (0-based) on ``threads`` threads (default 1: one task, one
    /// core); the GIL is released. Returns its rows as a dict of columns.
    #[pyo3(signature = (j, threads = Some(1)), text_signature = "(self, j, threads=1)")]
    fn run_chain<'py>(
        &self,
        py: Python<'py>,
        j: i64,
        threads: Option<i64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let j = usize::try_from(j).unwrap_or(usize::MAX);
        let threads = threads.map(|t| Count::new("threads", t));
        let n = threads.as_ref().map(|t| t.get());
        let m = &self.manifest;
        let c = py
            .detach(|| {
                with_threads(n, || {
                    run_chain(
                        &m.spec,
                        j,
                        &m.settings,
                        m.reference.as_ref(),
                        &|_: &PointEvent| {},
                    )
                })
            })
            .and_then(|r| r)
            .map_err(|e| run_error(e, &threads))?;
        columns(py, &c)
    }

    /// Solve every chain, in parallel on ``threads`` threads (default: all cores); the
    /// GIL is released. Returns a list of dicts of columns, in chain order.
    #[pyo3(signature = (threads = None, progress = false))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        threads: Option<i64>,
        progress: bool,
    ) -> PyResult<Bound<'py, PyList>> {
        let threads = threads.map(|t| Count::new("threads", t));
        let n = threads.as_ref().map(|t| t.get());
        let m = &self.manifest;
        let total = m.n_points;
        let done = AtomicUsize::new(0);
        let on_point = |e: &PointEvent| {
            let i = done.fetch_add(1, Ordering::Relaxed) + 1;
            if progress {
                eprintln!(
                    "adsm.grid: {i}/{total} points (alpha = {}: {})",
                    e.value,
                    if e.success { "converged" } else { "failed" }
                );
            }
        };
        let all: Vec<usize> = (0..m.chains.len()).collect();
        let chains = py
            .detach(|| {
                with_threads(n, || {
                    run_chains(
                        &m.spec,
                        &all,
                        &m.settings,
                        m.reference.as_ref(),
                        &on_point,
                        &|_| Ok(()),
                    )
                })
            })
            .and_then(|r| r)
            .map_err(|e| run_error(e, &threads))?;
        let out = PyList::empty(py);
        for c in &chains {
            out.append(columns(py, c)?)?;
        }
        Ok(out)
    }

    /// Rebuild a plan from :meth:`manifest_json`'s text.
    #[classmethod]
    fn from_json(_cls: &Bound<'_, PyType>, text: &str) -> PyResult<Self> {
        let manifest = GridManifest::from_json(text)
            .ok_or_else(|| PyValueError::new_err("not an adsm grid manifest"))?;
        manifest.spec.validate().map_err(error::to_py)?;
        Ok(GridPlan { manifest })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        crate::reduce_via_json(slf, slf.get().manifest.to_json())
    }

    fn __repr__(&self) -> String {
        format!(
            "GridPlan({} points in {} chains along alpha)",
            self.manifest.n_points,
            self.manifest.chains.len()
        )
    }
}

/// Validate a grid and make its :class:`GridPlan` (see :func:`adsm.grid`).
#[pyfunction]
#[pyo3(signature = (
    k, c, alpha, speed, step_length = None, reference = None, n_ds = 20, n_ss = 40,
    max_iter = None, tol = None, active_set_rounds = None, warm = true, guard = "always",
    method = "interior-point", model = "adsm", contact_rate = None, l0 = None, free = None
))]
#[allow(clippy::too_many_arguments)]
pub fn grid_plan(
    py: Python<'_>,
    k: Option<Vec<f64>>,
    c: Option<Vec<f64>>,
    alpha: Vec<f64>,
    speed: Vec<f64>,
    step_length: Option<Vec<f64>>,
    reference: Option<Bound<'_, PyAny>>,
    n_ds: i64,
    n_ss: i64,
    max_iter: Option<i64>,
    tol: Option<f64>,
    active_set_rounds: Option<i64>,
    warm: bool,
    guard: &str,
    method: &str,
    model: &str,
    contact_rate: Option<String>,
    l0: Option<f64>,
    free: Option<Vec<String>>,
) -> PyResult<GridPlan> {
    let model = crate::model::model_kind(model, contact_rate, l0, free, k.is_some(), c.is_some())?;
    let k = model_axis(&model, SweepParam::K, k).map_err(error::to_py)?;
    let c = model_axis(&model, SweepParam::C, c).map_err(error::to_py)?;
    let guard = match guard {
        "jumps" => Guard::Jumps,
        "always" => Guard::Always,
        other => {
            return Err(PyValueError::new_err(format!(
                "invalid guard = {other:?}: must be \"jumps\" or \"always\""
            )))
        }
    };
    let (n_ds, n_ss) = (Count::new("n_ds", n_ds), Count::new("n_ss", n_ss));
    let mesh = Mesh {
        n_ds: n_ds.get(),
        n_ss: n_ss.get(),
    };
    let mut spec = GridSpec::new(k, c, alpha, speed, step_length, mesh)
        .map_err(|e| error::to_py(n_ss.fix(n_ds.fix(e))))?;
    spec.warm = warm;
    spec.guard = guard;
    spec.model = model;
    let settings = run_settings(max_iter, tol, active_set_rounds, method)?;
    let reference = match &reference {
        Some(r) if !r.is_none() => Some(reference_arg(py, Some(r), spec.speed[0])?),
        _ => None,
    };
    Ok(GridPlan {
        manifest: GridManifest::new(&spec, &settings, reference.as_ref()),
    })
}

/// Register this module's classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<GridPlan>()?;
    m.add_function(wrap_pyfunction!(grid_plan, m)?)?;
    Ok(())
}
