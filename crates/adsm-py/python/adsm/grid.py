"""Parameter grids: :func:`grid` and :class:`GridResult`.

The grid is the product k × c × alpha × speed, solved by the Rust core as chains
along alpha (one chain per (speed, k, c), warm-started from point to point; see
``docs/grid.md``). Locally the chains run in parallel on the core's thread pool; with a
``dask.distributed.Client`` each chain is one Dask task (the GIL is released inside),
so Dask schedules, retries on lost workers and shows progress. Rows are identical
whichever way the grid ran (all but the wall times in ``time``), and identical to the
files ``adsm grid`` writes.
"""

from __future__ import annotations

import importlib
import json
import os
import tempfile
import uuid
from typing import Any, Dict, List, Literal, Optional, Sequence, Union

import numpy as np

from . import _adsm

__all__ = ["GridResult", "grid"]

Number = Union[int, float]
Values = Union[Number, Sequence[Number]]

#: Parquet/Arrow schema metadata key of the manifest (as ``adsm grid`` writes it).
META_GRID = "adsm.grid"

_INT = {"point", "chain", "iterations", "total_iterations", "n_peaks"}
_STR = {"status", "start", "model"}
_NULLABLE = {"r", "rmse"}


def _optional(module: str) -> Any:
    """An optional dependency (pyarrow, pandas): ImportError naming the extra."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(
            f"{module} is needed for this: pip install pyarrow pandas "
            '(or the package\'s extra: pip install "adsm[parquet]")'
        ) from e


def _schema(metadata: Optional[Dict[str, str]] = None) -> Any:
    """The Arrow schema of the table (the one the ``adsm`` CLI writes)."""
    pa = _optional("pyarrow")

    fields = []
    for name in _adsm.GridPlan.columns:
        if name in _INT:
            t = pa.int64()
        elif name in _STR:
            t = pa.string()
        elif name == "vgrf_101":
            t = pa.list_(pa.float64())
        else:
            t = pa.float64()
        fields.append(pa.field(name, t, nullable=name in _NULLABLE))
    return pa.schema(fields, metadata=metadata)


class GridResult:
    """A finished grid: one row per point, in point order (alpha fastest, then c,
    k, speed).

    Columns: ``point``, ``chain``, ``speed``, ``step_length``, ``k``, ``c``,
    ``alpha``, ``status``, ``iterations``, ``total_iterations``, ``J``, ``J_w``,
    ``J_f``, ``T_DS``, ``T_stance``, ``peak_vgrf``, ``n_peaks``, ``r``, ``rmse``
    (None without a reference), ``time`` (s, wall), ``start`` and ``vgrf_101``
    (101 values, BW).
    """

    def __init__(self, manifest_json: str, chains: List[Dict[str, List[Any]]]) -> None:
        self._manifest_json = manifest_json
        ordered = sorted(chains, key=lambda c: c["chain"][0] if c["chain"] else -1)
        self._columns: Dict[str, List[Any]] = {
            name: [v for c in ordered for v in c[name]] for name in _adsm.GridPlan.columns
        }
        points = self._columns["point"]
        if points != list(range(len(points))):
            raise ValueError("chains do not cover the grid exactly once")

    @property
    def manifest(self) -> Dict[str, Any]:
        """The grid, settings, version and chain partition (``grid.json`` of the CLI)."""
        result: Dict[str, Any] = json.loads(self._manifest_json)
        return result

    def manifest_json(self) -> str:
        """The manifest as JSON text (byte for byte what ``adsm grid`` writes as
        ``grid.json`` for the same grid)."""
        return self._manifest_json

    @property
    def columns(self) -> Dict[str, List[Any]]:
        """The table as a dict of lists (a copy)."""
        return {k: list(v) for k, v in self._columns.items()}

    @property
    def rows(self) -> List[Dict[str, Any]]:
        """One dict per point."""
        names = list(self._columns)
        return [dict(zip(names, vals)) for vals in zip(*self._columns.values())]

    @property
    def curves(self) -> "np.ndarray[Any, np.dtype[np.float64]]":
        """vGRF at 0..100 % stance per point, shape ``(n, 101)`` (BW)."""
        return np.array(self._columns["vgrf_101"], dtype=np.float64).reshape(-1, 101)

    @property
    def failed(self) -> int:
        """Number of points that did not converge."""
        return sum(s not in ("Converged", "Acceptable") for s in self._columns["status"])

    def __len__(self) -> int:
        return len(self._columns["point"])

    def __repr__(self) -> str:
        return f"GridResult({len(self)} points, {self.failed} failed)"

    def to_arrow(self) -> Any:
        """The table as a ``pyarrow.Table`` (the schema of ``adsm grid``'s files, the
        manifest in the schema metadata); ImportError without pyarrow."""
        pa = _optional("pyarrow")

        return pa.Table.from_pydict(
            self._columns, schema=_schema({META_GRID: self._manifest_json})
        )

    def to_pandas(self) -> Any:
        """The table as a ``pandas.DataFrame`` (``vgrf_101``: one float64 array per
        row); ImportError without pandas."""
        pd = _optional("pandas")

        data: Dict[str, Any] = dict(self._columns)
        data["vgrf_101"] = list(self.curves)
        return pd.DataFrame(data, columns=list(self._columns))

    def to_parquet(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Write the table as one Parquet file (pyarrow), atomically: a temporary file
        in the same directory, then a rename, so ``path`` is never a partial file."""
        pq = _optional("pyarrow.parquet")

        path = os.fspath(path)
        folder = os.path.dirname(os.path.abspath(path))
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", dir=folder)
        try:
            with os.fdopen(fd, "wb") as f:
                pq.write_table(self.to_arrow(), f, compression="snappy")
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise


def _listed(name: str, v: Values) -> List[float]:
    if isinstance(v, (int, float)):
        return [float(v)]
    if isinstance(v, (str, bytes)):
        raise TypeError(f"{name} must be a number or a sequence of numbers, not a string")
    return [float(x) for x in v]


def _run_chain(plan: Any, j: int, threads: int) -> Dict[str, List[Any]]:
    """One Dask task: chain ``j`` of ``plan``."""
    result: Dict[str, List[Any]] = plan.run_chain(j, threads)
    return result


def grid(
    k: Optional[Values] = None,
    c: Optional[Values] = None,
    alpha: Optional[Values] = None,
    speed: Values = 1.25,
    step_length: Optional[Values] = None,
    reference: Any = None,
    n_ds: int = 20,
    n_ss: int = 40,
    max_iter: Optional[int] = None,
    *,
    tol: Optional[float] = None,
    active_set_rounds: Optional[int] = None,
    warm: bool = True,
    guard: str = "always",
    method: str = "interior-point",
    threads: Optional[int] = None,
    client: Any = None,
    progress: bool = False,
    model: Literal["adsm", "kelvin-voigt", "minimal-biped", "slip"] = "adsm",
    contact_rate: Optional[Literal["fixed", "free"]] = None,
    l0: Optional[float] = None,
    free: Optional[Sequence[str]] = None,
) -> GridResult:
    """Solve the product grid k × c × alpha × speed as chains along alpha.

    Parameters
    ----------
    k, c, alpha, speed : float or sequence of float
        The axes (N/m, N·s/m², -, m/s). One chain per (speed, k, c) runs through every
        alpha, warm-started from the previous point (``warm=False``: every point
        cold). ``k`` and ``c`` are required where the model reads them and refused
        where it does not (``k`` for ``"minimal-biped"``, ``c`` for it and
        ``"slip"``). At 1.25 m/s the step length is 0.62 m (Table 1), at 1.0 and 1.5 m/s
        the paper's.
    step_length : float or sequence of float, optional
        One step length (m) for every speed, or one per speed; required at speeds
        other than 1.0, 1.25, 1.5.
    reference : Reference or path, optional
        Measured vGRF for the ``r`` and ``rmse`` columns (None: they are None).
    n_ds, n_ss, max_iter, tol, active_set_rounds, method
        Mesh and solver settings, as in :func:`adsm.solve`.
    warm, guard
        The continuation policy along a chain, as in :func:`adsm.sweep`.
    threads : int, optional
        Without ``client``: threads for the chains (default: all cores). With a
        ``client``: threads per chain task (default 1, one task per core, as Dask
        expects with ``threads_per_worker=1``).
    client : dask.distributed.Client, optional
        Run each chain as one task on this client's cluster; results are gathered as
        they finish. A chain lost with a worker is re-run by Dask, with the same rows.
    progress : bool
        Without ``client``: one line per point on stderr. With a ``client``: Dask's
        progress bar (``dask.distributed.progress``); the dashboard shows it too.
    model, contact_rate, l0, free
        The walking model of every point and its options, as in :func:`adsm.solve`;
        the table's ``model`` column holds it.

    Returns
    -------
    GridResult

    Raises
    ------
    InvalidParameterError
        An empty axis, a bad value (naming it), a bad mesh or setting.
    """
    if alpha is None:
        raise TypeError("grid() needs alpha, the chain axis (a value or a sequence)")
    step = None if step_length is None else _listed("step_length", step_length)
    plan = _adsm.grid_plan(
        None if k is None else _listed("k", k),
        None if c is None else _listed("c", c),
        _listed("alpha", alpha),
        _listed("speed", speed),
        step,
        reference,
        n_ds,
        n_ss,
        max_iter,
        tol,
        active_set_rounds,
        warm,
        guard,
        method,
        model,
        contact_rate,
        l0,
        None if free is None else list(free),
    )
    if client is None:
        return GridResult(plan.manifest_json(), plan.run(threads, progress))
    return GridResult(plan.manifest_json(), _run_on_dask(client, plan, threads, progress))


def _run_on_dask(
    client: Any, plan: Any, threads: Optional[int], progress: bool
) -> List[Dict[str, List[Any]]]:
    distributed = importlib.import_module("distributed")  # present: a client was given

    per_task = 1 if threads is None else threads
    run_id = uuid.uuid4().hex[:12]
    futures = [
        client.submit(
            _run_chain, plan, j, per_task, key=f"adsm-grid-{run_id}-chain-{j}", pure=False
        )
        for j in range(plan.n_chains)
    ]
    if progress:
        distributed.progress(futures)
    done: Dict[int, Dict[str, List[Any]]] = {}
    try:
        for future, chain in distributed.as_completed(futures, with_results=True):
            done[chain["chain"][0]] = chain
            future.release()
    finally:
        for f in futures:
            f.release()
    return [done[j] for j in sorted(done)]
