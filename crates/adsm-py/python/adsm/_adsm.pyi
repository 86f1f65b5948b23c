"""Type stubs of the extension module ``adsm._adsm`` (see its docstrings at runtime)."""

from typing import Any, Dict, Optional, final

import numpy as np
import numpy.typing as npt

__all__ = ["Solution", "solve", "__version__"]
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
    def iterations(self) -> int:
        """SQP iterations taken."""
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
    def __reduce__(self) -> tuple[Any, ...]: ...
    def __eq__(self, value: object, /) -> bool: ...

def solve(
    speed: float = 1.25,
    k: float = 5e4,
    c: float = 2e4,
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
    verbose: bool = False,
    raise_on_failure: bool = False,
) -> Solution:
    """Solve one ADSM walking problem; releases the GIL while solving."""
