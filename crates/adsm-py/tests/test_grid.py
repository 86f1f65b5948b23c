"""Tests of ``adsm.grid`` and ``GridResult``: bad input, a 4 × 4 × 4 grid around the
Fig. 4 point (small mesh) solved locally, on a two-worker Dask ``LocalCluster``, with a
worker killed mid-run, and by the CLI as three shards merged: identical rows.

Dask, pandas and pyarrow are optional extras of the package; without them the tests
that need them are skipped. The CLI comparison runs ``$ADSM_BIN``, or else the CLI
by ``cargo run --release`` (fixture ``adsm_cli`` in ``conftest.py``).
"""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import threading
import time
from pathlib import Path
from typing import Any, Dict, List

import numpy as np
import pytest

import adsm

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]

# 4 × 4 × 4 around the Fig. 4 point (1.25 m/s: k = 5e4, c = 2e4, alpha = 2.2e-4).
K = [4e4, 4.5e4, 5e4, 5.5e4]
C = [1.5e4, 2e4, 2.5e4, 3e4]
ALPHA = [1e-4, 2.2e-4, 5e-4, 1e-3]
MESH: Dict[str, Any] = dict(n_ds=10, n_ss=20)
SAME = ["point", "chain", "speed", "step_length", "k", "c", "alpha", "status",
        "iterations", "total_iterations", "J", "J_w", "J_f", "T_DS", "T_stance",
        "peak_vgrf", "n_peaks", "r", "rmse", "start", "vgrf_101"]


def _same(a: Dict[str, List[Any]], b: Dict[str, List[Any]]) -> None:
    """Every column but the wall time is identical; J also checked to 1e-12."""
    for name in SAME:
        assert a[name] == b[name], name
    assert np.max(np.abs(np.subtract(a["J"], b["J"]))) <= 1e-12


@pytest.fixture(scope="module")
def local() -> adsm.GridResult:
    return adsm.grid(k=K, c=C, alpha=ALPHA, speed=1.25, **MESH)


def test_local_grid_rows(local: adsm.GridResult) -> None:
    assert len(local) == 64
    cols = local.columns
    assert list(cols) == list(adsm._adsm.GridPlan.columns)
    assert cols["point"] == list(range(64))
    # alpha fastest, then c, then k
    assert cols["alpha"][:4] == ALPHA and cols["c"][4] == C[1] and cols["k"][16] == K[1]
    assert set(cols["chain"]) == set(range(16))
    assert local.curves.shape == (64, 101)
    assert all(r is None for r in cols["r"])  # no reference given
    assert local.failed == sum(s not in ("Converged", "Acceptable") for s in cols["status"])
    m = local.manifest
    assert m["chain_axis"] == "alpha" and len(m["chains"]) == 16
    assert m["spec"]["step_length"] == [0.62]


def test_threads_do_not_change_rows(local: adsm.GridResult) -> None:
    one = adsm.grid(k=K[:2], c=C[:1], alpha=ALPHA, **MESH, threads=1)
    cols = local.columns
    sub = {n: v[:4] + v[16:20] for n, v in cols.items()}
    sub["point"] = list(range(8))
    sub["chain"] = [0] * 4 + [1] * 4
    _same(one.columns, sub)


def test_bad_input_names_the_value() -> None:
    cases = [
        (dict(k=[]), "k (number of values)"),
        (dict(k=[-1.0]), "k"),
        (dict(alpha=[2.0]), "alpha"),
        (dict(speed=[1.1]), "step_length"),
        (dict(n_ds=1), "n_ds"),
        (dict(max_iter=-3), "max_iter"),
    ]
    for kw, field in cases:
        args: Dict[str, Any] = dict(k=K[:1], c=C[:1], alpha=ALPHA[:1], **MESH)
        args.update(kw)
        with pytest.raises(adsm.InvalidParameterError) as e:
            adsm.grid(**args)
        assert e.value.field == field, (kw, e.value.field)
    with pytest.raises(TypeError):
        adsm.grid(k="5e4", c=C, alpha=ALPHA)


def test_plan_pickles_exactly() -> None:
    plan = adsm._adsm.grid_plan([1 / 3], [0.1 + 0.2], [2.2e-4], [1.25], None, None, 3, 4)
    again = pickle.loads(pickle.dumps(plan))
    assert again.manifest_json() == plan.manifest_json()
    assert '"k": [\n      0.3333333333333333' in plan.manifest_json()


def test_pandas_and_parquet(local: adsm.GridResult, tmp_path: Path) -> None:
    pd = pytest.importorskip("pandas")
    pq = pytest.importorskip("pyarrow.parquet")
    df = local.to_pandas()
    assert list(df.columns) == list(local.columns) and len(df) == 64
    assert df["vgrf_101"].iloc[3].shape == (101,)
    path = tmp_path / "g.parquet"
    local.to_parquet(path)
    assert [p.name for p in tmp_path.iterdir()] == ["g.parquet"]  # no temporary left
    table = pq.read_table(path)
    assert table.schema.metadata[b"adsm.grid"].decode() == local.manifest_json()
    back = table.to_pydict()
    _same(back, local.columns)
    assert isinstance(pd.read_parquet(path), pd.DataFrame)


def _cluster(n: int) -> Any:
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
    )
    return cluster, distributed.Client(cluster)


def test_dask_two_workers_identical(local: adsm.GridResult) -> None:
    cluster, client = _cluster(2)
    try:
        res = adsm.grid(k=K, c=C, alpha=ALPHA, **MESH, client=client)
    finally:
        client.close()
        cluster.close()
    _same(res.columns, local.columns)


def test_dask_killed_worker_every_point_once(local: adsm.GridResult) -> None:
    cluster, client = _cluster(2)
    out: Dict[str, Any] = {}

    def run() -> None:
        try:
            out["result"] = adsm.grid(k=K, c=C, alpha=ALPHA, **MESH, client=client)
        except BaseException as e:  # reported below
            out["error"] = e

    try:
        pids = client.run(os.getpid)
        t = threading.Thread(target=run, daemon=True)
        t.start()
        # kill a worker while it runs a chain, after some chains have finished
        deadline = time.monotonic() + 120
        victim = None
        while victim is None and time.monotonic() < deadline and t.is_alive():
            # chains finished: gathered ones are forgotten by the scheduler
            states = client.run_on_scheduler(
                lambda dask_scheduler: [
                    s.state for k, s in dask_scheduler.tasks.items()
                    if str(k).startswith("adsm-grid-")
                ]
            )
            done = 16 - len(states) + states.count("memory") if states else 0
            busy = {w: ks for w, ks in client.processing().items() if ks}
            if done >= 2 and busy:
                victim = sorted(busy)[0]
                break
            time.sleep(0.05)
        assert victim is not None, "the grid finished before a worker could be killed"
        os.kill(pids[victim], signal.SIGKILL)
        t.join(timeout=300)
        assert not t.is_alive(), "grid did not finish after the kill"
    finally:
        client.close()
        cluster.close()
    assert "error" not in out, out.get("error")
    res = out["result"]
    assert res.columns["point"] == list(range(64))  # every point exactly once
    _same(res.columns, local.columns)


def test_cli_shards_merged_identical(local: adsm.GridResult, adsm_cli: List[str],
                                    tmp_path: Path) -> None:
    pq = pytest.importorskip("pyarrow.parquet")
    out = tmp_path / "grid"
    flags = [
        "--k", ",".join(map(repr, K)), "--c", ",".join(map(repr, C)),
        "--alpha", ",".join(map(repr, ALPHA)), "--speed", "1.25",
        "--n-ds", "10", "--n-ss", "20", "--out", str(out),
    ]
    for s in ("1/3", "2/3", "3/3"):
        # 900 s: without $ADSM_BIN the first shard may compile the CLI.
        r = subprocess.run([*adsm_cli, "grid", *flags, "--shard", s],
                           capture_output=True, text=True, timeout=900)
        assert r.returncode in (0, 3), r.stderr
    r = subprocess.run([*adsm_cli, "merge", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    table = pq.read_table(out / "grid.parquet")
    assert table.schema.remove_metadata() == local.to_arrow().schema.remove_metadata()
    _same(table.to_pydict(), local.columns)
    # the manifest the CLI wrote is the one Python made for the same grid
    assert (out / "grid.json").read_text() == local.manifest_json()
