"""Tests of ``adsm.plot_solution`` / ``adsm.plot_sweep`` and the ``plot()`` methods
(matplotlib's Agg backend; tiny mesh n_ds=3, n_ss=4)."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any, Callable, Iterator, List

import pytest

import adsm

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
REFERENCE_DIR = REPO / "data" / "wbds"
REFERENCE_125 = REFERENCE_DIR / "vgrf_1.25.csv"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(autouse=True)
def close_figures() -> Iterator[None]:
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def sol() -> adsm.Solution:
    s = adsm.solve(n_ds=3, n_ss=4, max_iter=20)
    assert s.converged, s
    return s


@pytest.fixture(scope="module")
def measured() -> adsm.Reference:
    return adsm.load_reference(REFERENCE_125)


@pytest.fixture(scope="module")
def swept() -> adsm.SweepResult:
    return adsm.sweep("k", [4e4, 5e4, 6e4], n_ds=3, n_ss=4, max_iter=50)


@pytest.fixture(scope="module")
def swept_alpha() -> adsm.SweepResult:
    return adsm.sweep("alpha", [0.0, 1e-4, 1e-3], n_ds=3, n_ss=4, max_iter=50)


def saves_png(fig: Any, tmp_path: Path, name: str) -> None:
    out = tmp_path / f"{name}.png"
    fig.savefig(out, dpi=60)
    data = out.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 1000
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    w_in, h_in = fig.get_size_inches()
    assert (width, height) == (round(w_in * 60), round(h_in * 60))


def test_grf_defaults_to_the_bundled_curve(sol: adsm.Solution) -> None:
    fig = sol.plot()
    (ax,) = fig.axes
    assert len(ax.lines) == 2 and len(ax.collections) == 1  # measured mean, sd band
    labels = " ".join(t.get_text() for t in ax.get_legend().get_texts())
    assert "measured: wbds:1.25" in labels and "template" not in labels
    r = adsm.correlation(sol, adsm.datasets.wbds(1.25))
    assert f"r = {r:.3f}" in labels


def test_grf_with_template(sol: adsm.Solution, tmp_path: Path) -> None:
    fig = sol.plot(adsm.template(1.25))
    assert isinstance(fig, matplotlib.figure.Figure)
    (ax,) = fig.axes
    assert len(ax.lines) == 2  # template mean, solution
    assert len(ax.collections) == 0  # the template has no sd
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("template" in t and "not a measurement" in t for t in labels)
    r = adsm.correlation(sol, adsm.template(1.25))
    assert f"r = {r:.3f}" in " ".join(labels)
    assert "%" in ax.get_xlabel() and "(BW)" in ax.get_ylabel()
    assert list(ax.lines[1].get_ydata()) == list(sol.vgrf_101)
    saves_png(fig, tmp_path, "grf")


def test_grf_with_measured_band(sol: adsm.Solution, measured: adsm.Reference,
                                tmp_path: Path) -> None:
    fig = adsm.plot_solution(sol, measured, kind="grf")
    (ax,) = fig.axes
    assert len(ax.lines) == 2
    assert len(ax.collections) == 1  # mean ± sd band
    labels = " ".join(t.get_text() for t in ax.get_legend().get_texts())
    assert "measured" in labels and "sd" in labels and "template" not in labels
    saves_png(fig, tmp_path, "grf_measured")


def test_grf_into_given_axes(sol: adsm.Solution) -> None:
    fig, (a, b) = plt.subplots(1, 2)
    assert sol.plot(ax=b) is fig
    assert len(a.lines) == 0 and len(b.lines) == 2


def test_trajectory(sol: adsm.Solution, tmp_path: Path) -> None:
    fig = sol.plot(kind="trajectory")
    assert len(fig.axes) == 5
    com, *legs = fig.axes
    assert len(com.lines) == 2  # path and start marker
    assert [len(ax.lines) for ax in legs] == [2, 2, 2, 3]  # leg 1, leg 2 (+ zero line)
    n_ds = len(sol.leg2_states)
    for ax in legs:
        assert len(ax.lines[0].get_xdata()) == len(sol.t)
        assert len(ax.lines[1].get_xdata()) == n_ds
        assert "(s)" in ax.get_xlabel() and "(" in ax.get_ylabel()
    assert "(m)" in com.get_xlabel() and "(m)" in com.get_ylabel()
    assert [ax.get_ylabel()[-3:] for ax in legs] == ["(m)", "(m)", "(N)", "(W)"]
    saves_png(fig, tmp_path, "trajectory")


def test_family(swept: adsm.SweepResult, measured: adsm.Reference, tmp_path: Path) -> None:
    fig = swept.plot()
    (ax,) = fig.axes
    assert len(ax.lines) == len(swept) == 3
    assert len(ax.collections) == 0
    assert len(ax.get_legend().get_texts()) == 3
    saves_png(fig, tmp_path, "family")
    fig = adsm.plot_sweep(swept, "family", reference=measured)
    (ax,) = fig.axes
    assert len(ax.lines) == 4 and len(ax.collections) == 1


def test_summary(swept: adsm.SweepResult, tmp_path: Path) -> None:
    fig = swept.plot("summary")
    assert len(fig.axes) == 4
    assert all(len(ax.lines) == 1 for ax in fig.axes)
    assert [ax.get_xscale() for ax in fig.axes] == ["linear"] * 4
    assert "(N/m)" in fig.axes[3].get_xlabel()
    ylabels = [ax.get_ylabel() for ax in fig.axes]
    assert ["r" in ylabels[0], "(J)" in ylabels[1], "(s)" in ylabels[2],
            "(BW)" in ylabels[3]] == [True] * 4
    peaks = [row["peak_vgrf"] for row in swept.rows]
    assert list(fig.axes[3].lines[0].get_ydata()) == peaks
    saves_png(fig, tmp_path, "summary")


def test_summary_alpha_log_axis_with_zero(swept_alpha: adsm.SweepResult,
                                          tmp_path: Path) -> None:
    fig = swept_alpha.plot("summary")
    assert [ax.get_xscale() for ax in fig.axes] == ["symlog"] * 4  # alpha = 0 is a point
    assert len(fig.axes[0].lines[0].get_xdata()) == 3
    saves_png(fig, tmp_path, "summary_alpha")


def test_summary_alpha_positive_is_log() -> None:
    res = adsm.sweep("alpha", [1e-4, 1e-3], n_ds=3, n_ss=4, max_iter=50)
    fig = adsm.plot_sweep(res, kind="summary")
    assert [ax.get_xscale() for ax in fig.axes] == ["log"] * 4


def test_bad_arguments(sol: adsm.Solution, swept: adsm.SweepResult) -> None:
    with pytest.raises(ValueError, match="kind"):
        sol.plot(kind="nope")
    with pytest.raises(ValueError, match="kind"):
        swept.plot("nope")
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match="ax"):
        sol.plot(kind="trajectory", ax=ax)
    with pytest.raises(ValueError, match="ax"):
        swept.plot("summary", ax=ax)


def test_import_error_without_matplotlib(sol: adsm.Solution, swept: adsm.SweepResult,
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    calls: List[Callable[[], Any]] = [
        lambda: sol.plot(), lambda: sol.plot(kind="trajectory"),
        lambda: swept.plot(), lambda: adsm.plot_sweep(swept, "summary"),
    ]
    for call in calls:
        with pytest.raises(ImportError, match="pip install matplotlib"):
            call()
    # Importing adsm itself never needs matplotlib.
    assert adsm.plot_solution is adsm.plotting.plot_solution
