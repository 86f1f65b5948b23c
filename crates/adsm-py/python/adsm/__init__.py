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

Classes
-------
Solution
    Status, objective parts, timings, GRF curves and the trajectory as numpy arrays.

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

from ._adsm import Solution, __version__, solve
from ._errors import (
    AdsmError,
    InvalidGuessError,
    InvalidParameterError,
    ReferenceFileError,
    SolveError,
)

__all__ = [
    "AdsmError",
    "InvalidGuessError",
    "InvalidParameterError",
    "ReferenceFileError",
    "Solution",
    "SolveError",
    "__version__",
    "solve",
]
