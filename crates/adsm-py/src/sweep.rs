//! `sweep` and `SweepResult`: a thin wrapper of `adsm_core::sweep` (the continuation
//! policy, the chains and their parallel run all live in the core).

use crate::reference::Reference;
use crate::{error, vector, Count, Solution};
use adsm_core::summary::{Summary, Value};
use adsm_core::sweep::{
    run_sweep, table1_held, table1_values, with_threads, PointEvent, Retry, SweepParam, SweepSpec,
    TABLE1_SPEED, TABLE1_STEP_LENGTH,
};
use adsm_core::{Params, Settings};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyImportError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple, PyType};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A finished parameter sweep: one row per swept value, in order.
///
/// Returned by :func:`adsm.sweep`. Immutable; ``rows``, ``curves`` and
/// ``solutions`` are built fresh on every access. Supports ``len()``, ``==`` and
/// :func:`pickle` (through JSON).
#[pyclass(module = "adsm", name = "SweepResult", frozen, eq)]
#[derive(PartialEq)]
pub struct SweepResult {
    inner: adsm_core::sweep::SweepResult,
}

fn retry_text(r: &Retry) -> Option<String> {
    match r {
        Retry::None => None,
        Retry::WarmFailed => Some("warm_failed".into()),
        Retry::Jump(what) => Some(format!("jump: {what}")),
        Retry::Always => Some("always".into()),
    }
}

/// The summary's columns into `d` ([`Summary::COLUMNS`]: floats, ``n_peaks`` an int).
pub(crate) fn set_summary(d: &Bound<'_, PyDict>, s: &Summary) -> PyResult<()> {
    for (name, v) in Summary::COLUMNS.iter().zip(s.values()) {
        match v {
            Value::Real(x) => d.set_item(name, x)?,
            Value::Count(n) => d.set_item(name, n)?,
        }
    }
    Ok(())
}

#[pymethods]
impl SweepResult {
    /// The swept parameter: ``"k"``, ``"c"`` or ``"alpha"``.
    #[getter]
    fn param(&self) -> &'static str {
        self.inner.spec.param.name()
    }

    /// The swept values in sweep order, float64 shape ``(n,)``.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.spec.values)
    }

    /// Whether points were warm-started from their neighbour (continuation).
    #[getter]
    fn warm(&self) -> bool {
        self.inner.spec.warm
    }

    /// Starts per cold solve (1: the default guess only).
    #[getter]
    fn starts(&self) -> usize {
        self.inner.spec.starts
    }

    /// The base parameters (the held values; the swept field is overwritten per
    /// point), as a dict.
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.inner.spec.base)
    }

    /// ``source`` of the reference that ``r`` and ``rmse`` compare with (None: none).
    #[getter]
    fn reference(&self) -> Option<String> {
        self.inner.reference.clone()
    }

    /// One dict per point, in sweep order.
    ///
    /// Keys: ``value`` (float), ``status`` (str), ``iterations`` (int, of the kept
    /// solve), ``total_iterations`` (int, of every attempt), ``J``, ``J_w``, ``J_f``,
    /// ``T_DS``, ``T_stance``, ``peak_vgrf`` (float), ``n_peaks`` (int), ``r`` and
    /// ``rmse`` (float, or None when undefined), ``time`` (s, all attempts),
    /// ``start`` (``"cold"``, ``"neighbour"`` or ``"next_neighbour"``: where the kept
    /// solve started; ``"family_I"``: start I of a multi-start family;
    /// ``"perturbed"``: a seeded perturbation of the point's kept solution in a
    /// multi-start sweep's smoothing pass; ``"shared_P"``: the same problem's solution
    /// in sweep P of the run), ``retry``
    /// (None, ``"warm_failed"``, ``"jump: ..."`` or ``"always"``: why a warm-started
    /// point was also solved cold), ``optima`` (the distinct local optima found at
    /// the point, as in :attr:`Solution.optima`) and ``model`` (the walking model with
    /// its options, e.g. ``"adsm"``, ``"slip l0=1.21"``).
    #[getter]
    fn rows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for r in &self.inner.rows {
            let d = PyDict::new(py);
            d.set_item("value", r.value)?;
            d.set_item("status", r.status.to_string())?;
            d.set_item("iterations", r.iterations)?;
            d.set_item("total_iterations", r.total_iterations)?;
            set_summary(&d, &r.summary)?;
            d.set_item("r", r.r)?;
            d.set_item("rmse", r.rmse)?;
            d.set_item("time", r.time)?;
            d.set_item("start", r.start.to_string())?;
            d.set_item("retry", retry_text(&r.retry))?;
            d.set_item("model", r.solution.params.model.label())?;
            d.set_item("optima", crate::to_python(py, &r.optima)?)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// vGRF at 0, 1, ..., 100 % stance of every point: float64 shape ``(n, 101)``
    /// (BW), row ``i`` is ``solutions[i].vgrf_101``.
    #[getter]
    fn curves<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let rows = &self.inner.rows;
        let flat: Vec<f64> = rows
            .iter()
            .flat_map(|r| r.solution.vgrf_101.iter().copied())
            .collect();
        Array2::from_shape_vec((rows.len(), flat.len() / rows.len().max(1)), flat)
            .expect("every curve has 101 points")
            .into_pyarray(py)
    }

    /// The kept solution of every point (a list of :class:`Solution`).
    #[getter]
    fn solutions(&self, py: Python<'_>) -> PyResult<Vec<Py<Solution>>> {
        self.inner
            .rows
            .iter()
            .map(|r| {
                Py::new(
                    py,
                    Solution {
                        inner: r.solution.clone(),
                    },
                )
            })
            .collect()
    }

    /// Number of points that did not converge.
    #[getter]
    fn failed(&self) -> usize {
        self.inner.failed()
    }

    /// :attr:`rows` as a ``pandas.DataFrame`` (one row per point, the dict keys as
    /// columns).
    ///
    /// Returns
    /// -------
    /// pandas.DataFrame
    ///
    /// Raises
    /// ------
    /// ImportError
    ///     If pandas is not installed (it is optional: ``pip install pandas``).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|e| {
            PyImportError::new_err(format!(
                "SweepResult.to_pandas() needs pandas, which is not installed \
                 (pip install pandas); use SweepResult.rows for plain dicts ({e})"
            ))
        })?;
        pandas.getattr("DataFrame")?.call1((self.rows(py)?,))
    }

    /// The whole sweep (spec, reference source, rows with their solutions) as JSON.
    ///
    /// Returns
    /// -------
    /// str
    ///     One element of the ``sweeps`` array of the CLI's ``results.json``.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Load a sweep from :meth:`to_json`'s text (or one element of the ``sweeps``
    /// array of ``adsm sweep --out``'s ``results.json``).
    ///
    /// Parameters
    /// ----------
    /// text : str
    ///
    /// Returns
    /// -------
    /// SweepResult
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     If the text is not a sweep.
    #[classmethod]
    fn from_json(_cls: &Bound<'_, PyType>, text: &str) -> PyResult<Self> {
        serde_json::from_str(text)
            .map(|inner| SweepResult { inner })
            .map_err(|e| PyValueError::new_err(format!("not a sweep result: {e}")))
    }

    /// Plot the sweep with matplotlib (optional: ``pip install matplotlib``).
    ///
    /// The same as :func:`adsm.plot_sweep` (see there for the figures).
    ///
    /// Parameters
    /// ----------
    /// kind : {"family", "summary"}
    ///     ``"family"``: the vGRF curve of every point against % stance (Fig. 2);
    ///     ``"summary"``: r, J_w, T_stance and peak vGRF against the swept value
    ///     (Fig. 3; log axis for alpha).
    /// reference : Reference, optional
    ///     Drawn as mean ± sd behind the family (``kind="family"`` only).
    /// ax : matplotlib.axes.Axes, optional
    ///     Draw into these axes (``kind="family"`` only).
    ///
    /// Returns
    /// -------
    /// matplotlib.figure.Figure
    ///
    /// Raises
    /// ------
    /// ImportError
    ///     If matplotlib is not installed.
    /// ValueError
    ///     For an unknown ``kind``, or ``reference``/``ax`` with ``kind="summary"``.
    #[pyo3(signature = (kind="family", reference=None, ax=None))]
    fn plot<'py>(
        slf: &Bound<'py, Self>,
        kind: &str,
        reference: Option<Bound<'py, PyAny>>,
        ax: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        slf.py()
            .import("adsm.plotting")?
            .getattr("plot_sweep")?
            .call1((slf, kind, reference, ax))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        crate::reduce_via_json(slf, slf.get().to_json()?)
    }

    fn __len__(&self) -> usize {
        self.inner.rows.len()
    }

    fn __repr__(&self) -> String {
        let s = &self.inner.spec;
        let b = &s.base;
        let held: Vec<String> = [("k", b.k), ("c", b.c), ("alpha", b.alpha)]
            .iter()
            .filter(|(name, _)| *name != s.param.name())
            .map(|(name, v)| format!("{name}={v}"))
            .collect();
        let (lo, hi) = s
            .values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        format!(
            "SweepResult(param='{}', points={}, range=[{lo}, {hi}], failed={}, speed={}, {}, n_ds={}, n_ss={})",
            s.param,
            self.inner.rows.len(),
            self.inner.failed(),
            b.speed,
            held.join(", "),
            b.mesh.n_ds,
            b.mesh.n_ss
        )
    }
}

/// The `reference=` argument: None (the bundled curve at `speed`, else the template),
/// a Reference, or a path or `wbds:SPEED`.
pub(crate) fn reference_arg(
    py: Python<'_>,
    arg: Option<&Bound<'_, PyAny>>,
    speed: f64,
) -> PyResult<adsm_core::reference::Reference> {
    let Some(arg) = arg else {
        return Ok(adsm_core::datasets::default_reference(speed));
    };
    if let Ok(r) = arg.cast::<Reference>() {
        return Ok(r.get().inner.clone());
    }
    let path: PathBuf = arg.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "reference must be None, an adsm.Reference or a path, not {}",
            arg.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    py.detach(|| crate::reference::load_path_or_spec(&path))
        .map_err(error::to_py)
}

/// The settings of a sweep or grid from its keywords (None: the default).
pub(crate) fn run_settings(
    max_iter: Option<i64>,
    tol: Option<f64>,
    active_set_rounds: Option<i64>,
    method: &str,
) -> PyResult<Settings> {
    let method = crate::method_arg(method)?;
    let defaults = Settings::default();
    let max_iter = Count::new("max_iter", max_iter.unwrap_or(defaults.max_iter as i64));
    let rounds = Count::new(
        "active_set_rounds",
        active_set_rounds.unwrap_or(defaults.active_set_rounds as i64),
    );
    Settings::builder()
        .max_iter(max_iter.get())
        .tol(tol.unwrap_or(defaults.tol))
        .acceptable_tol(defaults.acceptable_tol)
        .max_time(defaults.max_time)
        .active_set_rounds(rounds.get_or_invalid())
        .method(method)
        .build()
        .map_err(|e| error::to_py(rounds.fix(max_iter.fix(e))))
}

/// Sweep one parameter with continuation (the paper's Table 1 sweeps, docs/formulation.md §7).
///
/// Each point is a full solve; with ``warm=True`` a point starts from the previous
/// converged point and is re-solved cold when that fails or jumps (the core's
/// continuation policy, as ``adsm sweep``). The GIL is released while solving.
/// Results (all but wall times) do not depend on ``threads``.
///
/// Parameters
/// ----------
/// param : {"k", "c", "alpha"}, default "k"
///     The swept parameter.
/// values : sequence of float, optional
///     Its values in sweep order; default the paper's 20 Table 1 values.
/// reference : Reference or str or os.PathLike, optional
///     Measured vGRF for the rows' ``r`` and ``rmse`` (a path or ``"wbds:SPEED"``
///     is read with :func:`load_reference`); default the bundled WBDS curve at
///     ``speed`` (:func:`adsm.datasets.default_reference`: the template at speeds
///     without one), as the CLI.
/// warm : bool, default True
///     Continuation from the neighbour; False solves every point cold.
/// threads : int, optional
///     Worker threads for the independent chains, in [1, 1024]; default all cores.
/// progress : bool, default False
///     Print one line per finished point to stderr.
/// speed : float, default 1.25
///     Walking speed (m/s).
/// step_length : float, optional
///     Step length (m); default 0.62 at 1.25 m/s (Table 1), the paper's at 1.0 and
///     1.5 m/s; required at other speeds.
/// k, c, alpha : float, optional
///     The held parameters; default the Table 1 values of the sweep (stiffness:
///     c = 100, alpha = 0; damping: k = 2e4, alpha = 0; weight: k = 5e4, c = 100).
///     The swept one must not be given.
/// n_ds, n_ss : int, default 20, 40
///     Collocation intervals in double and single support, each in [2, 2000].
/// max_iter : int, optional
///     Maximal iterations per solve (default 1000).
/// segments : int, default 1
///     Split the values into this many independent contiguous chains (each starts
///     cold), run in parallel. Results depend on ``segments``, never on ``threads``.
/// tol : float, optional
///     Scaled KKT tolerance (default 1e-6).
/// active_set_rounds : int, optional
///     Working sets each subproblem tries on the previous one's active set (one
///     LDLᵀ solve each) before the interior-point solver takes it; 0 turns it off
///     (default 8, at most 1000). Used where alpha > 0.
/// method : {"sqp", "interior-point"}, default "interior-point"
///     The NLP solver: the primal–dual interior point on the NLP (one Newton step
///     per iteration; where it fails, the SQP from the same start), or the SQP.
/// guard : {"always", "jumps"}, default "always"
///     When a warm point is also solved from the default guess: at every point (the
///     row keeps the lower J, so no point ends above its own cold solve; about twice
///     the work of ``warm=False``), or only when the warm solve failed or J, T_DS or
///     T_stance jumped (faster; a chain can then follow a worse branch of optima).
/// starts : int, default 1
///     Starting points per cold solve (the default guess, alpha and damping
///     homotopies, the other method's solve, shaped guesses), solved in parallel, the
///     best kept; above 1 the single-start chain runs too, by both methods, and the
///     backward pass becomes the smoothing pass (every point re-solved from its
///     neighbours' three best solutions and from seeded perturbations of its own
///     until nothing new is found), so no point ends above ``starts=1``. In
///     [1, 256]. Results do not depend on ``threads``.
///
/// Returns
/// -------
/// SweepResult
///     A point that does not converge is a row with its status, never an error.
///
/// Raises
/// ------
/// InvalidParameterError
///     A parameter out of range (``field`` names it: ``"param"``, ``"values"``,
///     ``"k"``, ``"threads"``, ...), or the swept parameter given as held.
/// ReferenceFileError
///     ``reference`` is a path to a malformed file.
///
/// Examples
/// --------
/// >>> import adsm
/// >>> res = adsm.sweep("k", [4e4, 5e4], n_ds=3, n_ss=4)
/// >>> res.curves.shape
/// (2, 101)
#[pyfunction]
#[pyo3(signature = (
    param = "k", values = None, reference = None, warm = true, threads = None,
    progress = false, speed = 1.25, step_length = None, k = None, c = None,
    alpha = None, n_ds = 20, n_ss = 40, max_iter = None, *, segments = 1, tol = None,
    guard = "always", active_set_rounds = None, starts = 1, method = "interior-point",
    model = "adsm", contact_rate = None, l0 = None, free = None
))]
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    param: &str,
    values: Option<Vec<f64>>,
    reference: Option<Bound<'_, PyAny>>,
    warm: bool,
    threads: Option<i64>,
    progress: bool,
    speed: f64,
    step_length: Option<f64>,
    k: Option<f64>,
    c: Option<f64>,
    alpha: Option<f64>,
    n_ds: i64,
    n_ss: i64,
    max_iter: Option<i64>,
    segments: i64,
    tol: Option<f64>,
    guard: &str,
    active_set_rounds: Option<i64>,
    starts: i64,
    method: &str,
    model: &str,
    contact_rate: Option<String>,
    l0: Option<f64>,
    free: Option<Vec<String>>,
) -> PyResult<SweepResult> {
    let guard = match guard {
        "jumps" => adsm_core::sweep::Guard::Jumps,
        "always" => adsm_core::sweep::Guard::Always,
        other => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "invalid guard = {other:?}: must be \"jumps\" or \"always\""
            )))
        }
    };
    let p: SweepParam = param.parse().map_err(|m: String| {
        error::invalid_parameter(py, m, "param", None, "one of \"k\", \"c\", \"alpha\"")
    })?;
    let given = match p {
        SweepParam::K => k,
        SweepParam::C => c,
        SweepParam::Alpha => alpha,
    };
    if let Some(v) = given {
        return Err(error::invalid_parameter(
            py,
            format!(
                "{p} = {v} given, but {p} is the swept parameter: give its values with values="
            ),
            p.name(),
            Some(v),
            "not given when it is the swept parameter",
        ));
    }
    let (pk, pc) = (p == SweepParam::K, p == SweepParam::C);
    let model = crate::model::model_kind(
        model,
        contact_rate,
        l0,
        free,
        k.is_some() || pk,
        c.is_some() || pc,
    )?;
    let (hk, hc, ha) = table1_held(p);
    let (n_ds, n_ss) = (Count::new("n_ds", n_ds), Count::new("n_ss", n_ss));
    let step_length =
        step_length.or(((speed - TABLE1_SPEED).abs() < 1e-12).then_some(TABLE1_STEP_LENGTH));
    let base = Params::builder()
        .speed(speed)
        .step_length_opt(step_length)
        .k(k.unwrap_or(hk))
        .c(c.unwrap_or(hc))
        .alpha(alpha.unwrap_or(ha))
        .mesh(n_ds.get(), n_ss.get())
        .model(model)
        .build()
        .map_err(|e| error::to_py(n_ss.fix(n_ds.fix(e))))?;
    let settings = run_settings(max_iter, tol, active_set_rounds, method)?;
    let values = values.unwrap_or_else(|| table1_values(p));
    let mut spec = SweepSpec::new(p, values, base);
    spec.warm = warm;
    spec.guard = guard;
    let segments = Count::new("segments", segments);
    spec.segments = segments.get();
    let starts = Count::new("starts", starts);
    spec.starts = starts.get();
    let threads = threads.map(|t| Count::new("threads", t));
    let reference = reference_arg(py, reference.as_ref(), speed)?;

    let total = spec.values.len();
    let done = AtomicUsize::new(0);
    let on_point = |e: &PointEvent| {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        if progress {
            eprintln!(
                "adsm.sweep: {n}/{total} points ({} = {}: {})",
                e.param,
                e.value,
                if e.success { "converged" } else { "failed" }
            );
        }
    };
    let n_threads = threads.as_ref().map(|t| t.get());
    let result = py
        .detach(|| {
            with_threads(n_threads, || {
                run_sweep(&spec, &settings, Some(&reference), &on_point)
            })
        })
        .and_then(|r| r)
        .map_err(|e| {
            let e = starts.fix(segments.fix(e));
            error::to_py(match &threads {
                Some(t) => t.fix(e),
                None => e,
            })
        })?;
    Ok(SweepResult { inner: result })
}

/// Register this module's classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<SweepResult>()?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    Ok(())
}
