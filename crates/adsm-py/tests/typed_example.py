"""Type-checked use of the public API (``mypy --strict`` runs on this file in the tests).

Also runnable: ``python typed_example.py``.
"""

import pickle
import threading
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Dict, List, Optional

import numpy as np
import numpy.typing as npt

import adsm


def fit_curve(k: float, init: Optional[adsm.Solution] = None) -> adsm.Solution:
    return adsm.solve(speed=1.25, k=k, c=2e4, alpha=2.2e-4, n_ds=3, n_ss=4, init=init, max_iter=20)


def main() -> None:
    sol: adsm.Solution = fit_curve(5e4)
    warm = fit_curve(5.5e4, init=sol)
    status: str = warm.status
    ok: bool = warm.converged
    iters: int = warm.iterations
    parts: List[float] = [sol.J, sol.J_w, sol.J_f, sol.T_DS, sol.T_stance, sol.peak_vgrf]
    peaks: int = sol.n_peaks
    curve: npt.NDArray[np.float64] = sol.vgrf_101
    states: npt.NDArray[np.float64] = sol.states
    d: Dict[str, Any] = sol.to_dict()
    again = adsm.Solution.from_dict(d)
    same = adsm.Solution.from_json(sol.to_json())
    assert again == sol and same == sol
    assert pickle.loads(pickle.dumps(sol)) == sol
    with ThreadPoolExecutor(max_workers=2) as pool:
        sols = list(pool.map(fit_curve, [4e4, 6e4]))
    try:
        adsm.solve(k=-1.0)
    except adsm.InvalidParameterError as e:
        field: str = e.field
        value: Optional[float] = e.value
        allowed: str = e.range
        print(field, value, allowed)
    try:
        adsm.solve(n_ds=3, n_ss=4, max_iter=1, raise_on_failure=True)
    except adsm.SolveError as e:
        failed: adsm.Solution = e.solution
        print(e.status, failed.status)
    template: adsm.Reference = adsm.template(1.25)
    r: float = adsm.correlation(sol, template)
    err: float = adsm.rmse(sol, template)
    mean: npt.NDArray[np.float64] = template.mean_bw
    sd: Optional[npt.NDArray[np.float64]] = template.sd_bw
    res: adsm.SweepResult = adsm.sweep("k", [4e4, 5e4], reference=template, n_ds=3, n_ss=4, threads=1)
    rows: List[Dict[str, Any]] = res.rows
    curves: npt.NDArray[np.float64] = res.curves
    kept: List[adsm.Solution] = res.solutions
    try:
        adsm.load_reference("no-such-file.csv")
    except OSError:
        pass
    print(r, err, mean.shape, sd, len(rows), curves.shape, len(kept))
    lock = threading.Lock()
    with lock:
        print(status, ok, iters, parts, peaks, curve.shape, states.shape, len(sols))


if __name__ == "__main__":
    main()
