"""Tests of ``adsm.load_reference``, ``adsm.template``, ``adsm.correlation``,
``adsm.rmse`` and ``adsm.sweep`` (tiny mesh n_ds=3, n_ss=4: fast).

The measured reference is the bundled WBDS curve (``adsm.datasets``), the same as the
repository's ``data/wbds/`` files.
"""

from __future__ import annotations

import os
import pickle
import sys
import threading
import time
from pathlib import Path
from typing import Any, Dict, List

import numpy as np
import pytest

import adsm

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
REFERENCE_DIR = REPO / "data" / "wbds"
REFERENCE_125 = REFERENCE_DIR / "vgrf_1.25.csv"
TINY: Dict[str, Any] = dict(n_ds=3, n_ss=4, max_iter=50)
ROW_KEYS = {
    "value", "status", "iterations", "total_iterations", "J", "J_w", "J_f", "T_DS",
    "T_stance", "peak_vgrf", "n_peaks", "r", "rmse", "time", "start", "retry", "optima",
    "model",
}


@pytest.fixture(scope="module")
def ref() -> adsm.Reference:
    return adsm.load_reference(REFERENCE_125)


@pytest.fixture(scope="module")
def sol() -> adsm.Solution:
    s = adsm.solve(n_ds=3, n_ss=4, max_iter=20)
    assert s.converged, s
    return s


@pytest.fixture(scope="module")
def swept(ref: adsm.Reference) -> adsm.SweepResult:
    return adsm.sweep("k", [4e4, 5e4, 6e4], reference=ref, **TINY)


def without_times(rows: List[Dict[str, Any]]) -> List[Dict[str, Any]]:
    return [{k: v for k, v in r.items() if k != "time"} for r in rows]


# ---------------------------------------------------------------------------
# References
# ---------------------------------------------------------------------------


def test_load_real_reference(ref: adsm.Reference) -> None:
    for a in (ref.stance_pct, ref.mean_bw):
        assert a.dtype == np.float64 and a.shape == (len(ref),)
    assert len(ref) >= 2
    assert np.all(np.diff(ref.stance_pct) > 0)
    assert ref.stance_pct[0] >= 0 and ref.stance_pct[-1] <= 100
    assert ref.sd_bw is not None and ref.sd_bw.shape == ref.mean_bw.shape
    assert np.all(ref.sd_bw >= 0)
    assert ref.source == str(REFERENCE_125)
    assert not ref.is_template
    # an M-shaped curve of about 1 BW
    assert 0.9 < ref.mean_bw.max() < 1.4
    # str and os.PathLike both work
    assert adsm.load_reference(str(REFERENCE_125)) == ref


def test_reference_arrays_are_copies(ref: adsm.Reference) -> None:
    a = ref.mean_bw
    a[:] = -1.0
    assert ref.mean_bw[0] != -1.0


def test_reference_round_trips(ref: adsm.Reference) -> None:
    assert pickle.loads(pickle.dumps(ref)) == ref
    assert adsm.Reference.from_json(ref.to_json()) == ref
    with pytest.raises(ValueError):
        adsm.Reference.from_json("{}")


def test_malformed_reference_names_the_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("# comment\nstance_pct,mean_bw,sd_bw\n0,0,0\n50,oops,0.1\n100,0,0\n")
    with pytest.raises(adsm.ReferenceFileError) as info:
        adsm.load_reference(bad)
    e = info.value
    assert isinstance(e, ValueError) and isinstance(e, adsm.AdsmError)
    assert e.line == 4
    assert e.path == str(bad)
    assert "oops" in str(e) and "line 4" in str(e)
    again = pickle.loads(pickle.dumps(e))
    assert (again.path, again.line, str(again)) == (e.path, e.line, str(e))


@pytest.mark.parametrize(
    "text, line",
    [
        ("stance,mean_bw\n0,0\n100,0\n", 1),  # missing column in the header
        ("stance_pct,mean_bw\n0,0\n50,1\n40,1\n", 4),  # not increasing
        ("stance_pct,mean_bw\n0,0\n120,1\n", 3),  # outside [0, 100]
        ("stance_pct,mean_bw\n0,0,1\n", 2),  # field count
        ("# only comments\n\n", 0),  # no header at all
    ],
)
def test_reference_errors(tmp_path: Path, text: str, line: int) -> None:
    f = tmp_path / "r.csv"
    f.write_text(text)
    with pytest.raises(adsm.ReferenceFileError) as info:
        adsm.load_reference(f)
    assert info.value.line == line


def test_missing_reference_file(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        adsm.load_reference(tmp_path / "nope.csv")


def test_template() -> None:
    t = adsm.template(1.25)
    assert t.is_template and t.source.startswith("TEMPLATE, not measured")
    assert t.sd_bw is None
    np.testing.assert_array_equal(t.stance_pct, np.arange(101.0))
    assert t.mean_bw[0] == 0.0 and abs(t.mean_bw[100]) < 1e-12
    np.testing.assert_array_equal(t.resampled_101(), t.mean_bw)
    assert adsm.template() == t
    assert adsm.template(1.5) != t


def test_correlation_matches_numpy(sol: adsm.Solution, ref: adsm.Reference) -> None:
    resampled = np.interp(np.arange(101.0), ref.stance_pct, ref.mean_bw)
    np.testing.assert_allclose(ref.resampled_101(), resampled, rtol=0, atol=1e-12)
    expected = np.corrcoef(sol.vgrf_101, resampled)[0, 1]
    r = adsm.correlation(sol, ref)
    assert isinstance(r, float)
    assert abs(r - expected) < 1e-12
    e = adsm.rmse(sol, ref)
    assert abs(e - float(np.sqrt(np.mean((sol.vgrf_101 - resampled) ** 2)))) < 1e-12


def test_correlation_with_template(sol: adsm.Solution) -> None:
    t = adsm.template(1.25)
    assert adsm.correlation(sol, t) == pytest.approx(
        np.corrcoef(sol.vgrf_101, t.mean_bw)[0, 1], abs=1e-12
    )
    with pytest.raises(TypeError):
        adsm.correlation(t, sol)  # type: ignore[arg-type]


# ---------------------------------------------------------------------------
# Sweeps
# ---------------------------------------------------------------------------


def test_sweep_shapes(swept: adsm.SweepResult, ref: adsm.Reference) -> None:
    assert len(swept) == 3 and swept.param == "k"
    np.testing.assert_array_equal(swept.values, [4e4, 5e4, 6e4])
    rows = swept.rows
    assert len(rows) == 3
    for row, v in zip(rows, [4e4, 5e4, 6e4]):
        assert set(row) == ROW_KEYS
        assert row["value"] == v
        assert row["status"] in ("Converged", "Acceptable")
        assert isinstance(row["iterations"], int) and isinstance(row["n_peaks"], int)
        assert row["start"] in ("cold", "neighbour", "next_neighbour")
    curves = swept.curves
    assert curves.dtype == np.float64 and curves.shape == (3, 101)
    sols = swept.solutions
    assert len(sols) == 3 and all(isinstance(s, adsm.Solution) for s in sols)
    for i, (row, s) in enumerate(zip(rows, sols)):
        np.testing.assert_array_equal(curves[i], s.vgrf_101)
        assert s.params["k"] == row["value"]
        assert row["J"] == s.J and row["T_DS"] == s.T_DS and row["status"] == s.status
        assert row["r"] == adsm.correlation(s, ref)
        assert row["rmse"] == adsm.rmse(s, ref)
    assert swept.reference == ref.source
    assert swept.failed == 0
    # held values default to Table 1's stiffness sweep
    assert (swept.base["c"], swept.base["alpha"], swept.base["step_length"]) == (100.0, 0.0, 0.62)


def test_sweep_round_trips(swept: adsm.SweepResult) -> None:
    assert pickle.loads(pickle.dumps(swept)) == swept
    assert adsm.SweepResult.from_json(swept.to_json()) == swept


@pytest.mark.parametrize("segments", [1, 3])
def test_sweep_threads_do_not_change_rows(ref: adsm.Reference, segments: int) -> None:
    runs = [
        adsm.sweep("k", [4e4, 5e4, 6e4], reference=ref, threads=t, segments=segments, **TINY)
        for t in (1, 2)
    ]
    assert without_times(runs[0].rows) == without_times(runs[1].rows)
    np.testing.assert_array_equal(runs[0].curves, runs[1].curves)


def test_sweep_defaults_to_table1_and_the_bundled_curve() -> None:
    res = adsm.sweep("c", n_ds=3, n_ss=4, max_iter=30, warm=False)
    assert len(res) == 20
    assert res.values[:4].tolist() == [0.0, 1e3, 2.5e3, 5e3]
    assert res.curves.shape == (20, 101)
    assert res.reference == "wbds:1.25"
    # at a speed without a bundled curve: the template, labelled as one
    off = adsm.sweep("k", [5e4], speed=1.1, step_length=0.6, **TINY)
    assert off.reference is not None and off.reference.startswith("TEMPLATE")
    assert all(r["start"] == "cold" and r["retry"] is None for r in res.rows)
    assert (res.base["k"], res.base["alpha"]) == (2e4, 0.0)


def test_sweep_guard_always_solves_every_warm_point_cold_too() -> None:
    res = adsm.sweep("k", [4e4, 5e4, 6e4], guard="always", **TINY)
    cold = adsm.sweep("k", [4e4, 5e4, 6e4], warm=False, **TINY)
    # every warm point has a cold attempt: "always", or the jump that came first
    assert all(r["retry"] is not None for r in res.rows[1:])
    assert "always" in [r["retry"] for r in res.rows]
    for r, c in zip(res.rows, cold.rows):
        assert r["J"] <= c["J"]
    with pytest.raises(ValueError, match="guard"):
        adsm.sweep("k", [4e4], guard="never", **TINY)  # type: ignore[arg-type]


def test_sweep_held_values_and_reference_path() -> None:
    res = adsm.sweep("alpha", [1e-4, 2.2e-4], reference=REFERENCE_125, k=5e4, c=2e4, **TINY)
    assert res.reference == str(REFERENCE_125)
    assert [s.params["alpha"] for s in res.solutions] == [1e-4, 2.2e-4]
    assert all((s.params["k"], s.params["c"]) == (5e4, 2e4) for s in res.solutions)


def test_sweep_progress_prints(capfd: pytest.CaptureFixture[str]) -> None:
    adsm.sweep("k", [4e4, 5e4], progress=True, **TINY)
    err = capfd.readouterr().err
    assert "2/2 points" in err


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(param="x"), "param"),
        (dict(param="k", k=3e4), "k"),
        (dict(values=[4e4, -1.0]), "k"),
        (dict(param="alpha", values=[2.0]), "alpha"),
        (dict(values=[]), "values"),
        (dict(threads=0), "threads"),
        (dict(threads=-2), "threads"),
        (dict(segments=0), "segments"),
        (dict(segments=4), "segments"),
        (dict(n_ds=1), "n_ds"),
        (dict(n_ss=-1), "n_ss"),
        (dict(max_iter=0), "max_iter"),
        (dict(speed=1.1), "step_length"),
    ],
)
def test_sweep_invalid_parameters(kwargs: Dict[str, Any], field: str) -> None:
    args: Dict[str, Any] = dict(values=[4e4, 5e4, 6e4], n_ds=3, n_ss=4)
    args.update(kwargs)
    with pytest.raises(adsm.InvalidParameterError) as info:
        adsm.sweep(**args)
    assert info.value.field == field


def test_sweep_bad_reference(tmp_path: Path) -> None:
    with pytest.raises(TypeError):
        adsm.sweep(values=[4e4], reference=3, **TINY)  # type: ignore[arg-type]
    bad = tmp_path / "bad.csv"
    bad.write_text("stance_pct,mean_bw\n0,0\n")
    with pytest.raises(adsm.ReferenceFileError) as info:
        adsm.sweep(values=[4e4], reference=bad, **TINY)
    assert info.value.path == str(bad)


def test_to_pandas_without_pandas(
    swept: adsm.SweepResult, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)  # makes `import pandas` fail
    with pytest.raises(ImportError, match="pip install pandas"):
        swept.to_pandas()


def test_to_pandas_with_pandas(swept: adsm.SweepResult) -> None:
    pd = pytest.importorskip("pandas")
    df = swept.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert df.shape == (3, len(ROW_KEYS))
    assert df["value"].tolist() == [4e4, 5e4, 6e4]


def test_gil_released_during_sweep() -> None:
    """A Python thread counts while another thread is inside a sweep."""
    started = threading.Event()
    box: Dict[str, Any] = {}

    def work() -> None:
        started.set()
        t0 = time.perf_counter()
        # (80, 160) and 30 iterations: each solve ~0.2 s, so the sweep is long
        # enough to tell
        box["res"] = adsm.sweep("k", [4e4, 5e4], max_iter=30, n_ds=80, n_ss=160, threads=1)
        box["elapsed"] = time.perf_counter() - t0

    worker = threading.Thread(target=work)
    worker.start()
    started.wait()
    time.sleep(0.05)
    count = 0
    while worker.is_alive():
        count += 1
    worker.join()
    assert len(box["res"]) == 2
    assert box["elapsed"] > 0.1, "sweep too fast to tell"
    assert count > 10_000, f"only {count} increments in {box['elapsed']:.2f} s"
