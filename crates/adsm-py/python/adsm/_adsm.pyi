"""Type stubs of the extension module ``adsm._adsm`` (see its docstrings at runtime)."""

import os
from typing import Any, Dict, List, Literal, Optional, Sequence, Union, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "FitResult",
    "GridPlan",
    "ModelsResult",
    "Reference",
    "Solution",
    "SweepResult",
    "__version__",
    "correlation",
    "default_reference",
    "fit",
    "grid_plan",
    "load_reference",
    "models",
    "rmse",
    "solve",
    "sweep",
    "template",
    "wbds",
    "wbds_csv",
]
__version__: str

_F64 = npt.NDArray[np.float64]

@final
class Solution:
    """Result of one solve; immutable. Array properties return fresh float64 copies.

    ``N = n_ds + n_ss``; the stance curves have ``N + 1 + n_ds`` points.
    """

    @property
    def status(self) -> str:
        """``"Converged"``, ``"Acceptable"``, ``"MaxIterations"``, ``"MaxTime"``,
        ``"Infeasible"``, ``"LineSearchFailed"`` or ``"NumericalError"``."""
    @property
    def converged(self) -> bool:
        """Status is ``"Converged"`` or ``"Acceptable"``."""
    @property
    def optima(self) -> List[Dict[str, Any]]:
        """Distinct local optima of a multi-start solve, lowest J first (empty for a
        plain solve)."""
    @property
    def iterations(self) -> int:
        """Iterations taken (SQP or interior-point)."""
    @property
    def J(self) -> float:
        """Objective J = (1 - alpha)·J_w + alpha·J_f."""
    @property
    def J_w(self) -> float:
        """Actuator work cost J_w (J)."""
    @property
    def J_f(self) -> float:
        """Force-rate cost J_f (N/s^1.5)."""
    @property
    def T_DS(self) -> float:
        """Double-support time (s)."""
    @property
    def T_step(self) -> float:
        """Step time (s)."""
    @property
    def T_stance(self) -> float:
        """Stance time T + T_DS (s)."""
    @property
    def peak_vgrf(self) -> float:
        """Maximal per-leg vertical GRF (BW)."""
    @property
    def n_peaks(self) -> int:
        """Peaks of ``vgrf_101`` with prominence >= 0.02 BW."""
    @property
    def t(self) -> _F64:
        """Node times, shape ``(N + 1,)`` (s)."""
    @property
    def stance_time(self) -> _F64:
        """Time through one stance, shape ``(N + 1 + n_ds,)`` (s)."""
    @property
    def stance_pct(self) -> _F64:
        """Stance time in %, shape ``(N + 1 + n_ds,)``."""
    @property
    def vgrf(self) -> _F64:
        """Per-leg vertical GRF, shape ``(N + 1 + n_ds,)`` (BW)."""
    @property
    def hgrf(self) -> _F64:
        """Per-leg horizontal GRF, shape ``(N + 1 + n_ds,)`` (BW)."""
    @property
    def vgrf_101(self) -> _F64:
        """vGRF at 0..100 % stance, shape ``(101,)`` (BW)."""
    @property
    def hgrf_101(self) -> _F64:
        """hGRF at 0..100 % stance, shape ``(101,)`` (BW)."""
    @property
    def states(self) -> _F64:
        """``(x, y, xdot, ydot, s1, s1dot)`` per node, shape ``(N + 1, 6)``."""
    @property
    def leg2_states(self) -> _F64:
        """``(s2, s2dot)`` at double-support nodes, shape ``(n_ds + 1, 2)``."""
    @property
    def controls(self) -> _F64:
        """``(s1ddot, s2ddot)`` per interval, shape ``(N, 2)`` (m/s²)."""
    @property
    def leg_forces(self) -> _F64:
        """``(F1, F2)`` per node, shape ``(N + 1, 2)`` (N)."""
    @property
    def actuator_length(self) -> _F64:
        """Actuator lengths per node, shape ``(N + 1, 2)`` (m)."""
    @property
    def spring_deflection(self) -> _F64:
        """Spring deflections per node, shape ``(N + 1, 2)`` (m)."""
    @property
    def leg_power(self) -> _F64:
        """Actuator powers per node, shape ``(N + 1, 2)`` (W)."""
    @property
    def info(self) -> Dict[str, Any]:
        """Solver diagnostics."""
    @property
    def params(self) -> Dict[str, Any]:
        """The parameters solved."""
    @property
    def sensitivities(self) -> Optional[Dict[str, Any]]:
        """Parametric sensitivities (``solve(..., sensitivities=True)``) or None:
        ``status``, ``note``, and ``params[name]`` with ``dj``, ``dj_chain``,
        ``dt_ds``, ``dt_stance`` and ``dvgrf_101`` (numpy, 101 values) for
        ``"k"``, ``"c"``, ``"alpha"``, ``"speed"``, ``"step_length"``."""
    @property
    def settings(self) -> Dict[str, Any]:
        """The solver settings used."""
    def to_dict(self) -> Dict[str, Any]:
        """The whole solution as plain Python objects (the keys of :meth:`to_json`)."""
    def to_json(self) -> str:
        """The whole solution as JSON (the CLI's ``--out`` format)."""
    @classmethod
    def from_json(cls, text: str) -> "Solution":
        """Load a solution from JSON text."""
    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "Solution":
        """Rebuild a solution from :meth:`to_dict`'s output."""
    def plot(
        self, reference: Optional["Reference"] = None, kind: str = "grf", ax: Any = None
    ) -> Any:
        """matplotlib Figure of the vGRF (``"grf"``) or the trajectory (``"trajectory"``);
        see :func:`adsm.plot_solution`."""
    def __reduce__(self) -> tuple[Any, ...]: ...
    def __eq__(self, value: object, /) -> bool: ...

def solve(
    speed: float = 1.25,
    k: Optional[float] = None,
    c: Optional[float] = None,
    alpha: float = 2.2e-4,
    step_length: Optional[float] = None,
    n_ds: int = 20,
    n_ss: int = 40,
    init: Optional[Solution] = None,
    *,
    max_iter: Optional[int] = None,
    tol: Optional[float] = None,
    acceptable_tol: Optional[float] = None,
    max_time: Optional[float] = None,
    globalization: Literal["filter", "merit"] = "filter",
    verbose: bool = False,
    raise_on_failure: bool = False,
    active_set_rounds: Optional[int] = None,
    starts: int = 1,
    sensitivities: bool = False,
    method: Literal["sqp", "interior-point"] = "interior-point",
    model: Literal["adsm", "kelvin-voigt", "minimal-biped", "slip"] = "adsm",
    contact_rate: Optional[Literal["fixed", "free"]] = None,
    l0: Optional[float] = None,
    free: Optional[Sequence[str]] = None,
) -> Solution:
    """Solve one ADSM walking problem; releases the GIL while solving."""

@final
class FitResult:
    """Result of :func:`fit`."""
    @property
    def status(self) -> str: ...
    @property
    def params(self) -> Dict[str, float]:
        """``k``, ``c``, ``alpha``, ``speed``, ``step_length`` of the fitted solution."""
    @property
    def fitted(self) -> List[str]: ...
    @property
    def r(self) -> float: ...
    @property
    def rmse(self) -> float: ...
    @property
    def t_stance_model(self) -> float: ...
    @property
    def t_stance_reference(self) -> Optional[float]:
        """The reference file's ``# stance_time_s mean=`` header value, or None."""
    @property
    def solution(self) -> Optional[Solution]: ...
    @property
    def uncertainty(self) -> List[Dict[str, Any]]:
        """Finite-difference intervals for a 0.001 loss of r (others held)."""
    @property
    def sensitivity_uncertainty(self) -> Optional[Dict[str, Any]]:
        """Intervals and identifiability from the optimum's sensitivities."""
    @property
    def evaluations(self) -> int: ...
    @property
    def wall_s(self) -> float: ...
    @property
    def history(self) -> Dict[str, Any]:
        """Every evaluation: numpy arrays and lists by column (as ``history.csv``)."""
    def to_pandas(self) -> Any:
        """:attr:`history` as a ``pandas.DataFrame``."""
    def to_json(self) -> str: ...
    @classmethod
    def from_json(cls, text: str) -> "FitResult": ...

def fit(
    reference: Union["Reference", str, "os.PathLike[str]", None] = None,
    *,
    speed: float = 1.25,
    fit: Optional[Sequence[str]] = None,
    bounds: Optional[Dict[str, tuple[float, float]]] = None,
    metric: Literal["r", "rmse"] = "r",
    fit_starts: int = 3,
    iters_per_start: int = 40,
    k: float = 5e4,
    c: float = 2e4,
    alpha: float = 2.2e-4,
    step_length: Optional[float] = None,
    n_ds: int = 20,
    n_ss: int = 40,
    max_iter: Optional[int] = None,
    tol: Optional[float] = None,
    method: Literal["sqp", "interior-point"] = "interior-point",
    starts: None = None,
    model: Literal["adsm", "kelvin-voigt", "minimal-biped", "slip"] = "adsm",
    contact_rate: Optional[Literal["fixed", "free"]] = None,
    l0: Optional[float] = None,
    free: Optional[Sequence[str]] = None,
) -> FitResult:
    """Fit k, c, alpha to a vGRF curve; releases the GIL while fitting."""

@final
class Reference:
    """A per-leg vertical GRF curve over stance (BW): measured or template; immutable."""

    @property
    def stance_pct(self) -> _F64:
        """% stance, strictly increasing within [0, 100], shape ``(n,)``."""
    @property
    def mean_bw(self) -> _F64:
        """Mean vGRF (BW) at each ``stance_pct``, shape ``(n,)``."""
    @property
    def sd_bw(self) -> Optional[_F64]:
        """SD (BW) at each ``stance_pct``, shape ``(n,)``; None without the column."""
    @property
    def source(self) -> str:
        """The file path, or the template's description."""
    @property
    def is_template(self) -> bool:
        """Whether this is a generated template rather than a measurement."""
    def resampled_101(self) -> _F64:
        """``mean_bw`` resampled linearly at 0..100 % stance, shape ``(101,)``."""
    def to_json(self) -> str:
        """The reference as JSON text."""
    @classmethod
    def from_json(cls, text: str) -> "Reference":
        """Load a reference from :meth:`to_json`'s text."""
    def __reduce__(self) -> tuple[Any, ...]: ...
    def __len__(self) -> int: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class SweepResult:
    """A finished sweep: one row per swept value, in order; immutable."""

    @property
    def param(self) -> str:
        """The swept parameter: ``"k"``, ``"c"`` or ``"alpha"``."""
    @property
    def values(self) -> _F64:
        """The swept values, shape ``(n,)``."""
    @property
    def warm(self) -> bool:
        """Whether continuation from the neighbour was used."""
    @property
    def starts(self) -> int:
        """Starts per cold solve (1: the default guess only)."""
    @property
    def base(self) -> Dict[str, Any]:
        """The base (held) parameters."""
    @property
    def reference(self) -> Optional[str]:
        """``source`` of the reference compared with."""
    @property
    def rows(self) -> List[Dict[str, Any]]:
        """One dict per point: value, status, iterations, total_iterations, J, J_w,
        J_f, T_DS, T_stance, peak_vgrf, n_peaks, r, rmse, time, start, retry."""
    @property
    def curves(self) -> _F64:
        """vGRF at 0..100 % stance per point, shape ``(n, 101)`` (BW)."""
    @property
    def solutions(self) -> List[Solution]:
        """The kept solution of every point."""
    @property
    def failed(self) -> int:
        """Number of points that did not converge."""
    def plot(
        self, kind: str = "family", reference: Optional[Reference] = None, ax: Any = None
    ) -> Any:
        """matplotlib Figure of the vGRF family (``"family"``) or the summaries
        (``"summary"``); see :func:`adsm.plot_sweep`."""
    def to_pandas(self) -> Any:
        """:attr:`rows` as a ``pandas.DataFrame``; ImportError without pandas."""
    def to_json(self) -> str:
        """The whole sweep as JSON (an element of ``results.json``'s ``sweeps``)."""
    @classmethod
    def from_json(cls, text: str) -> "SweepResult":
        """Load a sweep from :meth:`to_json`'s text."""
    def __reduce__(self) -> tuple[Any, ...]: ...
    def __len__(self) -> int: ...
    def __eq__(self, value: object, /) -> bool: ...

def load_reference(path: Union[str, "os.PathLike[str]"]) -> Reference:
    """Read a measured vGRF CSV (stance_pct, mean_bw[, sd_bw]) or ``"wbds:SPEED"``; ReferenceFileError if malformed."""

def wbds(speed: float) -> Reference:
    """The bundled WBDS treadmill vGRF curve at 1.0, 1.25 or 1.5 m/s."""

def wbds_csv(speed: float) -> str:
    """The bundled WBDS CSV text at 1.0, 1.25 or 1.5 m/s, header lines included."""

def default_reference(speed: float = 1.25) -> Reference:
    """The bundled WBDS curve at ``speed``, else the template."""

def template(speed: float = 1.25) -> Reference:
    """The template vGRF curve at ``speed`` (not a measurement)."""

def correlation(solution: Solution, reference: Reference) -> float:
    """Pearson r of ``solution.vgrf_101`` and ``reference.resampled_101()``."""

def rmse(solution: Solution, reference: Reference) -> float:
    """RMSE (BW) of ``solution.vgrf_101`` against ``reference.resampled_101()``."""

def sweep(
    param: str = "k",
    values: Optional[Sequence[float]] = None,
    reference: Union[Reference, str, "os.PathLike[str]", None] = None,
    warm: bool = True,
    threads: Optional[int] = None,
    progress: bool = False,
    speed: float = 1.25,
    step_length: Optional[float] = None,
    k: Optional[float] = None,
    c: Optional[float] = None,
    alpha: Optional[float] = None,
    n_ds: int = 20,
    n_ss: int = 40,
    max_iter: Optional[int] = None,
    *,
    segments: int = 1,
    tol: Optional[float] = None,
    guard: Literal["always", "jumps"] = "always",
    active_set_rounds: Optional[int] = None,
    starts: int = 1,
    method: Literal["sqp", "interior-point"] = "interior-point",
    model: Literal["adsm", "kelvin-voigt", "minimal-biped", "slip"] = "adsm",
    contact_rate: Optional[Literal["fixed", "free"]] = None,
    l0: Optional[float] = None,
    free: Optional[Sequence[str]] = None,
) -> SweepResult:
    """Sweep k, c or alpha with continuation; releases the GIL while solving."""

@final
class GridPlan:
    """A validated grid with its settings and reference (see :func:`adsm.grid`)."""

    columns: List[str]
    @property
    def n_points(self) -> int: ...
    @property
    def n_chains(self) -> int: ...
    def manifest_json(self) -> str: ...
    def run_chain(self, j: int, threads: Optional[int] = 1) -> Dict[str, List[Any]]:
        """Solve chain ``j``; its rows as a dict of columns. Releases the GIL."""
    def run(self, threads: Optional[int] = None, progress: bool = False) -> List[Dict[str, List[Any]]]:
        """Solve every chain in parallel; one dict of columns per chain, in order."""
    @classmethod
    def from_json(cls, text: str) -> "GridPlan": ...
    def __reduce__(self) -> tuple[Any, ...]: ...

def grid_plan(
    k: Optional[Sequence[float]],
    c: Optional[Sequence[float]],
    alpha: Sequence[float],
    speed: Sequence[float],
    step_length: Optional[Sequence[float]] = None,
    reference: Union[Reference, str, "os.PathLike[str]", None] = None,
    n_ds: int = 20,
    n_ss: int = 40,
    max_iter: Optional[int] = None,
    tol: Optional[float] = None,
    active_set_rounds: Optional[int] = None,
    warm: bool = True,
    guard: str = "always",
    method: str = "interior-point",
    model: Literal["adsm", "kelvin-voigt", "minimal-biped", "slip"] = "adsm",
    contact_rate: Optional[Literal["fixed", "free"]] = None,
    l0: Optional[float] = None,
    free: Optional[Sequence[str]] = None,
) -> GridPlan:
    """Validate a grid; InvalidParameterError naming the bad value."""

@final
class ModelsResult:
    """The model family solved (or fitted) at one speed; see :func:`models`."""

    @property
    def rows(self) -> List[Dict[str, Any]]: ...
    @property
    def solutions(self) -> List[Solution]: ...
    @property
    def curves(self) -> _F64: ...
    @property
    def reference_curve(self) -> tuple[_F64, _F64]: ...
    @property
    def reference(self) -> str: ...
    def to_csv(self) -> str: ...
    def to_pandas(self) -> Any: ...
    def __len__(self) -> int: ...

def models(
    speed: float = 1.25,
    reference: Union[Reference, str, "os.PathLike[str]", None] = None,
    fit: bool = False,
    step_length: Optional[float] = None,
    n_ds: int = 20,
    n_ss: int = 40,
    max_iter: Optional[int] = None,
    *,
    tol: Optional[float] = None,
    active_set_rounds: Optional[int] = None,
    method: Literal["sqp", "interior-point"] = "interior-point",
) -> ModelsResult:
    """Solve (or fit) every model of the family at one speed against a measured curve."""
