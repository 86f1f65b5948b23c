//! Python bindings for `adsm-core`: the extension module `adsm._adsm`.
//!
//! The bindings convert and call, nothing more: every number comes from the core.
//! `solve` releases the GIL (`Python::detach`) while the core solves, so solves in a
//! Python thread pool run in parallel; `sweep` and `load_reference` release it too.
//! Errors map to Python exceptions in
//! [`error`].

use adsm_core::{AdsmError, Params, Settings};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple, PyType};

mod error;
mod fit;
mod grid;
mod model;
mod models;
mod reference;
mod sweep;

/// Result of one solve: status, objective, timings, peaks and the trajectory.
///
/// Returned by :func:`adsm.solve`; never constructed directly (use
/// :meth:`Solution.from_json` to load one). Immutable. Every array property
/// returns a fresh ``numpy.float64`` array (a copy: writing to it does not
/// change the solution). ``N = n_ds + n_ss`` is the number of intervals; the
/// stance curves have ``N + 1 + n_ds`` points (leg 1 over the step, then leg 2
/// over its double support).
///
/// Supports ``==``, :func:`pickle` (through JSON) and :func:`copy.deepcopy`.
#[pyclass(module = "adsm", name = "Solution", frozen, eq)]
#[derive(PartialEq)]
pub struct Solution {
    inner: adsm_core::Solution,
}

/// An `(n, C)` float64 array from rows of `C` columns.
fn rows<'py, const C: usize>(py: Python<'py>, r: &[[f64; C]]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = r.iter().flatten().copied().collect();
    Array2::from_shape_vec((r.len(), C), flat)
        .expect("rows have C columns")
        .into_pyarray(py)
}

/// A float64 vector.
pub(crate) fn vector<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A serde value as plain Python objects (dicts, lists, floats), through JSON.
/// `__reduce__` for classes pickled through their JSON: `(type(obj).from_json, (text,))`.
pub(crate) fn reduce_via_json<'py, T: pyo3::PyClass>(
    slf: &Bound<'py, T>,
    text: String,
) -> PyResult<Bound<'py, PyTuple>> {
    let py = slf.py();
    let load = slf.as_any().get_type().getattr("from_json")?;
    PyTuple::new(py, [load.into_any(), PyTuple::new(py, [text])?.into_any()])
}

pub(crate) fn to_python<'py, T: serde::Serialize>(
    py: Python<'py>,
    v: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

#[pymethods]
impl Solution {
    /// Why the solver stopped: ``"Converged"``, ``"Acceptable"``, ``"MaxIterations"``,
    /// ``"MaxTime"``, ``"Infeasible"``, ``"LineSearchFailed"`` or ``"NumericalError"``.
    #[getter]
    fn status(&self) -> String {
        self.inner.status.to_string()
    }

    /// Whether the result is a trusted local optimum (status ``"Converged"`` or
    /// ``"Acceptable"``).
    #[getter]
    fn converged(&self) -> bool {
        self.inner.status.is_success()
    }

    /// The distinct local optima found by a multi-start solve (``starts`` > 1, or
    /// ``init`` with ``starts``), lowest J first: one dict each with ``j``, ``j_w``,
    /// ``j_f``, ``t_ds``, ``t_stance``, ``peak_vgrf``, ``n_peaks``, ``start`` (the
    /// first start that found it) and ``found`` (how many starts did). Empty for a
    /// plain solve.
    #[getter]
    fn optima<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.optima)
    }

    /// Iterations taken (SQP or interior-point).
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.info.iterations
    }

    /// Objective J = (1 − alpha)·J_w + alpha·J_f.
    #[getter(J)]
    fn j(&self) -> f64 {
        self.inner.j
    }

    /// Positive/negative actuator work cost J_w (J).
    #[getter(J_w)]
    fn j_w(&self) -> f64 {
        self.inner.j_w
    }

    /// Force-rate cost J_f (N/s^1.5).
    #[getter(J_f)]
    fn j_f(&self) -> f64 {
        self.inner.j_f
    }

    /// Double-support time T_DS (s).
    #[getter(T_DS)]
    fn t_ds(&self) -> f64 {
        self.inner.t_ds
    }

    /// Step time T = step_length / speed (s).
    #[getter(T_step)]
    fn t_step(&self) -> f64 {
        self.inner.t_step
    }

    /// Stance time T + T_DS (s).
    #[getter(T_stance)]
    fn t_stance(&self) -> f64 {
        self.inner.t_stance
    }

    /// Maximal per-leg vertical GRF over the stance (body weights).
    #[getter]
    fn peak_vgrf(&self) -> f64 {
        self.inner.peak_vgrf
    }

    /// Number of peaks of ``vgrf_101`` with prominence >= 0.02 BW.
    #[getter]
    fn n_peaks(&self) -> usize {
        self.inner.n_peaks
    }

    /// Node times of the step, shape ``(N + 1,)`` (s).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.t)
    }

    /// Time through one leg's whole stance, shape ``(N + 1 + n_ds,)`` (s).
    #[getter]
    fn stance_time<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.stance_time)
    }

    /// ``stance_time`` in % of stance, shape ``(N + 1 + n_ds,)``.
    #[getter]
    fn stance_pct<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.stance_pct)
    }

    /// Per-leg vertical GRF over the stance, shape ``(N + 1 + n_ds,)`` (BW).
    #[getter]
    fn vgrf<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.vgrf)
    }

    /// Per-leg horizontal GRF over the stance, shape ``(N + 1 + n_ds,)`` (BW).
    #[getter]
    fn hgrf<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.hgrf)
    }

    /// vGRF at 0, 1, ..., 100 % stance, shape ``(101,)`` (BW).
    #[getter]
    fn vgrf_101<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.vgrf_101)
    }

    /// hGRF at 0, 1, ..., 100 % stance, shape ``(101,)`` (BW).
    #[getter]
    fn hgrf_101<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.hgrf_101)
    }

    /// States ``(x, y, ẋ, ẏ, s1, ṡ1)`` at every node, shape ``(N + 1, 6)`` (m, m/s).
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.states)
    }

    /// Leg-2 spring states ``(s2, ṡ2)`` at the double-support nodes, shape
    /// ``(n_ds + 1, 2)`` (m, m/s).
    #[getter]
    fn leg2_states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.leg2_states)
    }

    /// Controls ``(s̈1, s̈2)`` per interval, shape ``(N, 2)`` (m/s²; s̈2 = 0 in single
    /// support).
    #[getter]
    fn controls<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.controls)
    }

    /// Leg forces ``(F1, F2)`` at every node, shape ``(N + 1, 2)`` (N; F2 = 0 in single
    /// support).
    #[getter]
    fn leg_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.leg_forces)
    }

    /// Actuator lengths ``a_i = L_i − s_i`` at every node, shape ``(N + 1, 2)`` (m; leg 2
    /// is 0 after lift-off).
    #[getter]
    fn actuator_length<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.actuator_length)
    }

    /// Spring deflections ``s_i`` at every node, shape ``(N + 1, 2)`` (m; leg 2 is 0
    /// after lift-off).
    #[getter]
    fn spring_deflection<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.spring_deflection)
    }

    /// Actuator powers ``P_i`` at every node, shape ``(N + 1, 2)`` (W; leg 2 is 0 after
    /// lift-off).
    #[getter]
    fn leg_power<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.leg_power)
    }

    /// Solver diagnostics as a dict: iterations, constraint violation (scaled and
    /// physical), the worst constraint's name, stationarity, evaluation counts, timings.
    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.info)
    }

    /// Parametric sensitivities of the optimum (``adsm.solve(..., sensitivities=True)``),
    /// or None. A dict: ``status`` (``"ok"``, ``"degenerate"``, ``"singular"``,
    /// ``"not_converged"``), ``note``, ``kkt_size``, ``pivot_ratio``,
    /// ``solve_residual``, ``stationarity``, and ``params``: for each of ``"k"``,
    /// ``"c"``, ``"alpha"``, ``"speed"``, ``"step_length"`` a dict with ``value``,
    /// ``dj`` (dJ*/dp, envelope theorem), ``dj_chain`` (chain rule), ``dt_ds``,
    /// ``dt_stance`` and ``dvgrf_101`` (a numpy array of 101 values, BW per unit of p).
    #[getter]
    fn sensitivities<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(s) = &self.inner.sensitivities else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("status", to_python(py, &s.status)?)?;
        d.set_item("note", &s.note)?;
        d.set_item("kkt_size", s.kkt_size)?;
        d.set_item("pivot_ratio", s.pivot_ratio)?;
        d.set_item("solve_residual", s.solve_residual)?;
        d.set_item("stationarity", s.stationarity)?;
        d.set_item("active_inequalities", s.active_inequalities)?;
        d.set_item("active_bounds", s.active_bounds)?;
        d.set_item("weakly_active", s.weakly_active)?;
        let ps = PyDict::new(py);
        for p in &s.params {
            let e = PyDict::new(py);
            e.set_item("value", p.value)?;
            e.set_item("dj", p.dj)?;
            e.set_item("dj_chain", p.dj_chain)?;
            e.set_item("dt_ds", p.dt_ds)?;
            e.set_item("dt_stance", p.dt_stance)?;
            e.set_item("dvgrf_101", vector(py, &p.dvgrf_101))?;
            ps.set_item(&p.param, e)?;
        }
        d.set_item("params", ps)?;
        Ok(Some(d))
    }

    /// The parameters solved, as a dict (mass, speed, step_length, k, c, alpha, mesh, ...).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.params)
    }

    /// The solver settings used, as a dict.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.settings)
    }

    /// The whole solution as plain Python objects.
    ///
    /// Returns
    /// -------
    /// dict
    ///     The same keys and values as :meth:`to_json` (``"j"``, ``"t_ds"``,
    ///     ``"states"``, ``"trajectory"``, ...): arrays are nested lists of floats
    ///     here (use the properties for numpy arrays).
    ///     ``Solution.from_dict(s.to_dict()) == s``.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner)
    }

    /// The whole solution as JSON text.
    ///
    /// Returns
    /// -------
    /// str
    ///     The format that ``adsm solve --out FILE.json`` writes and ``--init`` reads.
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    /// Load a solution from JSON text (:meth:`to_json`, or a CLI ``--out`` file).
    ///
    /// Parameters
    /// ----------
    /// text : str
    ///     The JSON text.
    ///
    /// Returns
    /// -------
    /// Solution
    ///
    /// Raises
    /// ------
    /// InvalidGuessError
    ///     If the text is not a solution.
    #[classmethod]
    fn from_json(_cls: &Bound<'_, PyType>, text: &str) -> PyResult<Self> {
        adsm_core::Solution::from_json(text)
            .map(|inner| Solution { inner })
            .map_err(error::to_py)
    }

    /// Rebuild a solution from :meth:`to_dict`'s output.
    ///
    /// Parameters
    /// ----------
    /// d : dict
    ///     A dict as returned by :meth:`to_dict`.
    ///
    /// Returns
    /// -------
    /// Solution
    ///
    /// Raises
    /// ------
    /// InvalidGuessError
    ///     If the dict is not a solution.
    #[classmethod]
    fn from_dict(cls: &Bound<'_, PyType>, d: &Bound<'_, PyDict>) -> PyResult<Self> {
        let text: String = cls
            .py()
            .import("json")?
            .call_method1("dumps", (d,))?
            .extract()?;
        Self::from_json(cls, &text)
    }

    /// Plot the solution with matplotlib (optional: ``pip install matplotlib``).
    ///
    /// The same as :func:`adsm.plot_solution` (see there for the figures).
    ///
    /// Parameters
    /// ----------
    /// reference : Reference, optional
    ///     Measured vGRF for ``kind="grf"``; None: the bundled WBDS curve at the
    ///     solution's speed, else the template (labelled as a template).
    /// kind : {"grf", "trajectory"}
    ///     ``"grf"``: vGRF against % stance with the reference mean ± sd (Fig. 4);
    ///     ``"trajectory"``: CoM path, actuator length, spring deflection, leg forces and
    ///     leg power (Fig. 5).
    /// ax : matplotlib.axes.Axes, optional
    ///     Draw into these axes (``kind="grf"`` only).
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
    ///     For an unknown ``kind``, or ``ax`` with ``kind="trajectory"``.
    #[pyo3(signature = (reference=None, kind="grf", ax=None))]
    fn plot<'py>(
        slf: &Bound<'py, Self>,
        reference: Option<Bound<'py, PyAny>>,
        kind: &str,
        ax: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        slf.py()
            .import("adsm.plotting")?
            .getattr("plot_solution")?
            .call1((slf, reference, kind, ax))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let text = serde_json::to_string(&slf.get().inner)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        reduce_via_json(slf, text)
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Solution(status='{}', J={:.6e}, T_DS={:.4}, iterations={}, speed={}, k={}, c={}, alpha={}, n_ds={}, n_ss={})",
            s.status,
            s.j,
            s.t_ds,
            s.info.iterations,
            s.params.speed,
            s.params.k,
            s.params.c,
            s.params.alpha,
            s.params.mesh.n_ds,
            s.params.mesh.n_ss
        )
    }
}

/// A count argument: negative values become 0 (which the core rejects) and are put
/// back in the error afterwards, so the message shows what the user passed.
pub(crate) struct Count {
    field: &'static str,
    given: i64,
}

impl Count {
    fn new(field: &'static str, given: i64) -> Self {
        Count { field, given }
    }
    fn get(&self) -> usize {
        usize::try_from(self.given).unwrap_or(0)
    }
    /// For counts where 0 is valid: a negative value becomes one the core rejects.
    fn get_or_invalid(&self) -> usize {
        usize::try_from(self.given).unwrap_or(usize::MAX)
    }
    fn fix(&self, e: AdsmError) -> AdsmError {
        match e {
            AdsmError::InvalidParameter { field, range, .. }
                if field == self.field && self.given < 0 =>
            {
                AdsmError::InvalidParameter {
                    field,
                    value: self.given as f64,
                    range,
                }
            }
            other => other,
        }
    }
}

/// Solve one ADSM walking problem by trajectory optimization (by default a primal–dual
/// interior point on the NLP).
///
/// The GIL is released while the core solves: solves in a thread pool run in
/// parallel.
///
/// Parameters
/// ----------
/// speed : float, default 1.25
///     Walking speed v (m/s). At 1.0, 1.25 and 1.5 the paper's step length is used
///     unless ``step_length`` is given.
/// k : float, default 5e4
///     Leg stiffness (N/m), > 0.
/// c : float, default 2e4
///     Leg damping (N·s/m², Hunt–Crossley), >= 0.
/// alpha : float, default 2.2e-4
///     Objective weight in [0, 1]: J = (1 − alpha)·J_w + alpha·J_f.
/// step_length : float, optional
///     Step length (m) in (0, 2·l_max); required at speeds other than 1.0, 1.25, 1.5.
/// n_ds, n_ss : int, default 20, 40
///     Collocation intervals in double and single support, each in [2, 2000].
/// init : Solution, optional
///     Earlier solution to warm-start from (any mesh; on the same mesh its
///     multipliers are reused too).
/// max_iter : int, optional
///     Maximal iterations (default 1000).
/// tol : float, optional
///     Scaled KKT tolerance (default 1e-6).
/// acceptable_tol : float, optional
///     Looser tolerance accepted when progress stalls (default 1e-4).
/// max_time : float, optional
///     Wall-time limit in seconds (default 300).
/// globalization : {"filter", "merit"}, default "filter"
///     Step acceptance of the SQP line search: IPOPT's filter rules (the ℓ1
///     merit decides where the filter rejects), or the ℓ1 merit function only.
/// active_set_rounds : int, optional
///     Working sets each subproblem tries on the previous one's active set (one
///     LDLᵀ solve each) before the interior-point solver takes it; 0 turns it off
///     (default 8, at most 1000). Used where alpha > 0.
/// verbose : bool, default False
///     Print one line per iteration to stderr.
/// raise_on_failure : bool, default False
///     Raise :class:`SolveError` instead of returning a solution that did not
///     converge.
/// starts : int, default 1
///     Starting points (the default guess, alpha and damping homotopies, the other
///     method's solve, shaped guesses),
///     solved in parallel, the best kept; every distinct optimum is listed in
///     ``solution.optima``. With ``init`` the warm start is tried too. In [1, 256].
/// method : {"sqp", "interior-point"}, default "interior-point"
///     The NLP solver: the primal–dual interior point on the NLP (one Newton step
///     per iteration; where it fails, the SQP from the same start), or the SQP.
///     ``solution.info["solved_by"]`` says which solver's result it is.
/// model : {"adsm", "kelvin-voigt", "minimal-biped", "slip"}, default "adsm"
///     The walking model (docs/formulation.md §8). ``k`` (default 5e4) is refused for
///     the minimal biped, ``c`` (default 2e4) for it and the SLIP.
/// contact_rate : {"fixed", "free"}, optional
///     kelvin-voigt only: the spring's rate at heel strike at rest (default) or free.
/// l0 : float, optional
///     slip only: the rest length (m, default 1.21).
/// free : list of {"k", "l0"}, optional
///     slip only: parameters the optimizer chooses within bounds.
///
/// Returns
/// -------
/// Solution
///     Check ``solution.converged`` (or ``status``) unless ``raise_on_failure``.
///
/// Raises
/// ------
/// InvalidParameterError
///     A parameter or setting out of range; ``field`` names it.
/// InvalidGuessError
///     ``init`` cannot be used as a guess.
/// SolveError
///     Only with ``raise_on_failure=True``, when the solve did not converge.
///
/// Examples
/// --------
/// >>> import adsm
/// >>> sol = adsm.solve(k=5e4, c=2e4, n_ds=3, n_ss=4, max_iter=20)
/// >>> sol.states.shape
/// (8, 6)
/// The `method` keyword: "sqp" or "interior-point".
pub(crate) fn method_arg(method: &str) -> PyResult<adsm_core::Method> {
    match method {
        "sqp" => Ok(adsm_core::Method::Sqp),
        "interior-point" => Ok(adsm_core::Method::InteriorPoint),
        other => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "invalid method = {other:?}: must be \"sqp\" or \"interior-point\""
        ))),
    }
}

#[pyfunction]
#[pyo3(signature = (
    speed = 1.25, k = None, c = None, alpha = 2.2e-4, step_length = None,
    n_ds = 20, n_ss = 40, init = None, *, max_iter = None, tol = None,
    acceptable_tol = None, max_time = None, globalization = "filter", verbose = false,
    raise_on_failure = false, active_set_rounds = None, starts = 1, sensitivities = false,
    method = "interior-point", model = "adsm", contact_rate = None, l0 = None, free = None
))]
#[allow(clippy::too_many_arguments)]
fn solve(
    py: Python<'_>,
    speed: f64,
    k: Option<f64>,
    c: Option<f64>,
    alpha: f64,
    step_length: Option<f64>,
    n_ds: i64,
    n_ss: i64,
    init: Option<Bound<'_, Solution>>,
    max_iter: Option<i64>,
    tol: Option<f64>,
    acceptable_tol: Option<f64>,
    max_time: Option<f64>,
    globalization: &str,
    verbose: bool,
    raise_on_failure: bool,
    active_set_rounds: Option<i64>,
    starts: i64,
    sensitivities: bool,
    method: &str,
    model: &str,
    contact_rate: Option<String>,
    l0: Option<f64>,
    free: Option<Vec<String>>,
) -> PyResult<Py<Solution>> {
    let method = method_arg(method)?;
    let model = model::model_kind(model, contact_rate, l0, free, k.is_some(), c.is_some())?;
    let globalization = match globalization {
        "filter" => adsm_core::Globalization::Filter,
        "merit" => adsm_core::Globalization::Merit,
        other => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "invalid globalization = {other:?}: must be \"filter\" or \"merit\""
            )))
        }
    };
    let (n_ds, n_ss) = (Count::new("n_ds", n_ds), Count::new("n_ss", n_ss));
    let params = Params::builder()
        .speed(speed)
        .k(k.unwrap_or(5e4))
        .c(c.unwrap_or(2e4))
        .alpha(alpha)
        .model(model)
        .step_length_opt(step_length)
        .mesh(n_ds.get(), n_ss.get())
        .build()
        .map_err(|e| error::to_py(n_ss.fix(n_ds.fix(e))))?;
    let defaults = Settings::default();
    let max_iter = Count::new("max_iter", max_iter.unwrap_or(defaults.max_iter as i64));
    let rounds = Count::new(
        "active_set_rounds",
        active_set_rounds.unwrap_or(defaults.active_set_rounds as i64),
    );
    let settings = Settings::builder()
        .max_iter(max_iter.get())
        .tol(tol.unwrap_or(defaults.tol))
        .acceptable_tol(acceptable_tol.unwrap_or(defaults.acceptable_tol))
        .max_time(max_time.unwrap_or(defaults.max_time))
        .globalization(globalization)
        .verbose(verbose)
        .active_set_rounds(rounds.get_or_invalid())
        .method(method)
        .build()
        .map_err(|e| error::to_py(rounds.fix(max_iter.fix(e))))?;
    let guess = init.as_ref().map(|s| &s.get().inner);
    let starts = Count::new("starts", starts);
    let n_starts = starts.get();
    let inner = py
        .detach(|| {
            let mut s = if n_starts == 1 {
                adsm_core::solve(&params, &settings, guess)
            } else {
                adsm_core::solve_starts(&params, &settings, guess, n_starts)
            }?;
            if sensitivities {
                s.sensitivities = Some(adsm_core::sensitivity::sensitivities(&s)?);
            }
            Ok(s)
        })
        .map_err(|e| error::to_py(starts.fix(e)))?;
    let failed = !inner.status.is_success();
    let message = format!(
        "solve did not converge: status {} after {} iterations (worst constraint {}, \
         scaled violation {:.3e}; stationarity {:.3e})",
        inner.status,
        inner.info.iterations,
        inner.info.worst_constraint,
        inner.info.constraint_violation,
        inner.info.stationarity
    );
    let solution = Py::new(py, Solution { inner })?;
    if raise_on_failure && failed {
        return Err(error::solve_error(py, message, solution.into_any()));
    }
    Ok(solution)
}

/// Extension module `adsm._adsm`; import `adsm` instead.
#[pymodule]
fn _adsm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Solution>()?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    reference::register(m)?;
    sweep::register(m)?;
    grid::register(m)?;
    models::register(m)?;
    fit::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
