"""Exceptions raised by :mod:`adsm`.

The Rust extension raises these classes; they are defined in Python so that they
carry typed attributes, pickle, and can be caught without importing the extension.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional, Tuple

if TYPE_CHECKING:
    from ._adsm import Solution

__all__ = [
    "AdsmError",
    "InvalidParameterError",
    "InvalidGuessError",
    "ReferenceFileError",
    "SolveError",
]


class AdsmError(Exception):
    """Base class of every exception raised by :mod:`adsm`."""


class InvalidParameterError(AdsmError, ValueError):
    """A parameter or solver setting outside its allowed range (or not finite).

    Parameters
    ----------
    message : str
        Human-readable message, e.g. ``"invalid k = -1: must be finite and > 0"``.
    field : str
        The keyword argument at fault, spelled as in :func:`adsm.solve`
        (``"k"``, ``"n_ds"``, ``"max_iter"``, ...).
    value : float or None
        The rejected value; ``None`` when the parameter is missing (``step_length``
        at a speed the paper did not measure).
    range : str
        The allowed range, e.g. ``"finite and > 0"`` or ``"[0, 1]"``.

    Attributes
    ----------
    field : str
    value : float or None
    range : str
    """

    def __init__(self, message: str, field: str, value: Optional[float], range: str) -> None:
        super().__init__(message)
        self.field = field
        self.value = value
        self.range = range

    def __reduce__(self) -> Tuple[Any, ...]:
        return (type(self), (str(self), self.field, self.value, self.range))


class InvalidGuessError(AdsmError, ValueError):
    """An initial guess (``init=``) or a solution JSON text that cannot be used."""


class ReferenceFileError(AdsmError, ValueError):
    """A reference GRF file that cannot be parsed.

    Parameters
    ----------
    message : str
        Human-readable message.
    path : str
        The file.
    line : int
        1-based line number of the fault (0: the file as a whole).

    Attributes
    ----------
    path : str
    line : int
    """

    def __init__(self, message: str, path: str, line: int) -> None:
        super().__init__(message)
        self.path = path
        self.line = line

    def __reduce__(self) -> Tuple[Any, ...]:
        return (type(self), (str(self), self.path, self.line))


class SolveError(AdsmError, RuntimeError):
    """A solve that did not converge, raised only with ``raise_on_failure=True``.

    Parameters
    ----------
    message : str
        Human-readable message naming the status.
    solution : Solution
        The (non-converged) result, for inspection or as a warm start.

    Attributes
    ----------
    solution : Solution
    status : str
        ``solution.status``, e.g. ``"MaxIterations"``.
    """

    def __init__(self, message: str, solution: "Solution") -> None:
        super().__init__(message)
        self.solution = solution
        self.status: str = solution.status

    def __reduce__(self) -> Tuple[Any, ...]:
        return (type(self), (str(self), self.solution))
