"""adsm: the actuated dissipative spring-mass (ADSM) walking model from Python.

Trajectory optimization of one walking step (Li et al., J. Biomech. 2019), solved by
the Rust core (``adsm-core``); this package converts and calls, nothing more.

Examples
--------
>>> import adsm
>>> sol = adsm.solve(speed=1.25, k=5e4, c=2e4, n_ds=3, n_ss=4, max_iter=20)
>>> sol.vgrf_101.shape
(101,)

Functions
---------
solve
    Solve one problem; returns a :class:`Solution`.
grid
    Solve a product grid k × c × alpha × speed as chains along alpha, locally or on a
    Dask cluster (``client=``); returns a :class:`GridResult`.
sweep
    Sweep k, c or alpha with continuation (the paper's Table 1); returns a
    :class:`SweepResult`.
models
    Solve (or fit) every walking model of the family (adsm, kelvin-voigt,
    minimal-biped, slip) at one speed against a measured curve; returns a
    :class:`ModelsResult`.
load_reference
    Read a measured vGRF CSV file (or ``"wbds:1.25"``, a bundled curve); returns a
    :class:`Reference`.
datasets.wbds
    The bundled WBDS treadmill vGRF curve at 1.0, 1.25 or 1.5 m/s (CC BY 4.0).
template
    The template vGRF curve at a speed (not a measurement); a :class:`Reference`.
correlation, rmse
    Pearson r and RMSE of a solution's vGRF against a reference (101 points).
plot_solution, plot_sweep
    matplotlib figures (optional dependency) of a solution (vGRF with the reference
    band, or the trajectory panels) and of a sweep (vGRF family, or r, J_w, T_stance
    and peak vGRF against the swept value); also ``Solution.plot()`` and
    ``SweepResult.plot()``.

Classes
-------
Solution
    Status, objective parts, timings, GRF curves and the trajectory as numpy arrays.
Reference
    A vGRF curve over % stance (``stance_pct``, ``mean_bw``, ``sd_bw``, ``source``).
ModelsResult
    The model family's ``rows``, ``solutions``, ``curves``, ``to_pandas()``.
GridResult
    A grid's table: ``rows``, ``curves``, ``to_pandas()``, ``to_parquet()``.
SweepResult
    A sweep's ``rows`` (dicts), ``curves`` (2-D array), ``solutions`` and
    ``to_pandas()``.

Exceptions
----------
AdsmError
    Base class.
InvalidParameterError
    A parameter out of range (a ``ValueError``), naming the field.
InvalidGuessError
    An unusable warm start or solution JSON (a ``ValueError``).
ReferenceFileError
    An unreadable reference GRF file (a ``ValueError``).
SolveError
    Raised by ``solve(..., raise_on_failure=True)`` when the solve did not converge.
"""

from ._adsm import (
    FitResult,
    ModelsResult,
    Reference,
    Solution,
    SweepResult,
    __version__,
    correlation,
    fit,
    load_reference,
    models,
    rmse,
    solve,
    sweep,
    template,
)
from . import datasets
from .grid import GridResult, grid
from .plotting import plot_solution, plot_sweep
from ._errors import (
    AdsmError,
    InvalidGuessError,
    InvalidParameterError,
    ReferenceFileError,
    SolveError,
)

__all__ = [
    "AdsmError",
    "FitResult",
    "GridResult",
    "InvalidGuessError",
    "InvalidParameterError",
    "ModelsResult",
    "Reference",
    "ReferenceFileError",
    "Solution",
    "SolveError",
    "SweepResult",
    "__version__",
    "correlation",
    "datasets",
    "fit",
    "grid",
    "load_reference",
    "models",
    "plot_solution",
    "plot_sweep",
    "rmse",
    "solve",
    "sweep",
    "template",
]
