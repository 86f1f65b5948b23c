"""Figures of solutions and sweeps with matplotlib (an optional dependency).

matplotlib is imported only when a function here is called; without it they raise
:class:`ImportError` (``pip install matplotlib``). Every function returns the
``matplotlib.figure.Figure`` it drew on; nothing is shown or saved.

Functions
---------
plot_solution
    ``kind="grf"``: vGRF against % stance with the reference mean ± sd band (the
    paper's Fig. 4); ``kind="trajectory"``: CoM path, actuator length, spring
    deflection, leg forces and leg power (Fig. 5). Also :meth:`Solution.plot`.
plot_sweep
    ``kind="family"``: the vGRF curves of a sweep's points (Fig. 2);
    ``kind="summary"``: r, J_w, T_stance and peak vGRF against the swept parameter
    (Fig. 3). Also :meth:`SweepResult.plot`.
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, Any, List, Optional, Tuple

import numpy as np

if TYPE_CHECKING:
    from ._adsm import Reference, Solution, SweepResult

__all__ = ["plot_solution", "plot_sweep"]

STANCE_LABEL = "stance (%)"
VGRF_LABEL = "vertical GRF per leg (BW)"
PARAM_LABELS = {
    "k": "leg stiffness k (N/m)",
    "c": "leg damping c (N·s/m²)",
    "alpha": "objective weight α (–)",
}


def _pyplot() -> Any:
    """``matplotlib.pyplot``, or ImportError saying how to install it."""
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise ImportError(
            "adsm plotting needs matplotlib, which is not installed: pip install matplotlib"
        ) from e
    return plt


def _new_axes(plt: Any, ax: Any) -> Tuple[Any, Any]:
    """(figure, axes): ``ax`` and its figure, or a new single-panel figure."""
    if ax is not None:
        return ax.get_figure(), ax
    fig, ax = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    return fig, ax


def _short_source(source: str) -> str:
    """A legend-sized name of a reference ``source`` (a path or the template text)."""
    if source.upper().startswith("TEMPLATE"):
        return "template (not a measurement)"
    name = os.path.basename(source) or source
    return name if len(name) <= 40 else name[:37] + "..."


def _reference_label(reference: "Reference") -> str:
    if reference.is_template:
        return "template (not a measurement)"
    return f"measured: {_short_source(reference.source)}"


def _draw_reference(ax: Any, reference: "Reference") -> None:
    """The reference mean (dashed black line) and its ± sd band when it has one."""
    pct, mean, sd = reference.stance_pct, reference.mean_bw, reference.sd_bw
    label = _reference_label(reference)
    if sd is not None:
        ax.fill_between(pct, mean - sd, mean + sd, color="0.8", alpha=0.7, lw=0,
                        label=f"{label} (mean ± sd)")
        label = "_nolegend_"
    ax.plot(pct, mean, color="black", ls="--", lw=1.5, label=label)


def plot_solution(
    solution: "Solution",
    reference: Optional["Reference"] = None,
    kind: str = "grf",
    ax: Any = None,
) -> Any:
    """Plot one solution.

    Parameters
    ----------
    solution : Solution
        The solution to draw.
    reference : Reference, optional
        The measured vGRF for ``kind="grf"``; None: the bundled WBDS curve at the
        solution's speed (:func:`adsm.datasets.default_reference`), or the template
        at other speeds, labelled as a template (not a measurement).
    kind : {"grf", "trajectory"}
        ``"grf"``: ``vgrf_101`` (BW) against % stance with the reference mean ± sd
        band and r in the legend (the paper's Fig. 4). ``"trajectory"``: five panels
        (Fig. 5): CoM path y against x (m), actuator length (m), spring deflection
        (m), leg forces (N) and leg power (W) against time (s), leg 1 over the step
        and leg 2 over double support.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (``kind="grf"`` only); None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on (``ax``'s figure when given).

    Raises
    ------
    ImportError
        If matplotlib is not installed.
    ValueError
        For an unknown ``kind``, or ``ax`` with ``kind="trajectory"``.

    Examples
    --------
    >>> import adsm
    >>> sol = adsm.solve(n_ds=3, n_ss=4)
    >>> fig = adsm.plot_solution(sol)            # or sol.plot()
    >>> fig.savefig("grf.png")
    """
    if kind == "grf":
        return _plot_grf(solution, reference, ax)
    if kind == "trajectory":
        if ax is not None:
            raise ValueError("kind='trajectory' draws five panels: ax must be None")
        return _plot_trajectory(solution)
    raise ValueError(f"unknown kind {kind!r}: expected 'grf' or 'trajectory'")


def _plot_grf(solution: "Solution", reference: Optional["Reference"], ax: Any) -> Any:
    from . import correlation
    from .datasets import default_reference

    plt = _pyplot()
    if reference is None:
        reference = default_reference(float(solution.params["speed"]))
    fig, ax = _new_axes(plt, ax)
    _draw_reference(ax, reference)
    r = correlation(solution, reference)
    ax.plot(np.arange(101.0), solution.vgrf_101, color="C0", lw=2,
            label=f"ADSM (r = {r:.3f})")
    p = solution.params
    ax.set_title(f"vGRF at {p['speed']:g} m/s, k = {p['k']:g} N/m, c = {p['c']:g} N·s/m², "
                 f"α = {p['alpha']:g}", fontsize="medium")
    ax.set_xlabel(STANCE_LABEL)
    ax.set_ylabel(VGRF_LABEL)
    ax.set_xlim(0, 100)
    ax.legend(loc="lower center", fontsize="small")
    return fig


def _plot_trajectory(solution: "Solution") -> Any:
    plt = _pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(9.6, 9.0), layout="constrained")
    flat: List[Any] = list(axes.flat)
    fig.delaxes(flat[5])
    t = solution.t
    ds = len(solution.leg2_states)  # leg 2 is on the ground at nodes 0..n_ds
    states = solution.states

    com = flat[0]
    com.plot(states[:, 0], states[:, 1], color="C2", lw=2, label="CoM")
    com.plot(states[0, 0], states[0, 1], "o", color="C2", label="start")
    com.set_title("CoM path")
    com.set_xlabel("horizontal position x (m)")
    com.set_ylabel("height y (m)")
    com.legend(fontsize="small")

    panels = [
        (flat[1], solution.actuator_length, "actuator length", "actuator length (m)"),
        (flat[2], solution.spring_deflection, "spring deflection", "spring deflection (m)"),
        (flat[3], solution.leg_forces, "leg forces", "leg force (N)"),
        (flat[4], solution.leg_power, "leg power", "actuator power (W)"),
    ]
    for ax, data, title, ylabel in panels:
        ax.plot(t, data[:, 0], color="C0", lw=2, label="leg 1 (leading)")
        ax.plot(t[:ds], data[:ds, 1], color="C1", lw=2, label="leg 2 (trailing, DS)")
        ax.axvspan(t[0], t[ds - 1], color="0.9", lw=0, label="_nolegend_")
        ax.set_title(title)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize="small")
    flat[4].axhline(0.0, color="0.5", lw=0.8)
    fig.suptitle(f"Trajectory (status {solution.status}; shaded: double support)")
    return fig


def plot_sweep(
    result: "SweepResult",
    kind: str = "family",
    reference: Optional["Reference"] = None,
    ax: Any = None,
) -> Any:
    """Plot a sweep.

    Parameters
    ----------
    result : SweepResult
        The sweep to draw.
    kind : {"family", "summary"}
        ``"family"``: the vGRF curve (BW) of every point against % stance, coloured
        by the swept value (the paper's Fig. 2). ``"summary"``: four panels against
        the swept parameter: r (–), J_w (J), T_stance (s) and peak vGRF (BW)
        (Fig. 3); failed points are drawn hollow. The x axis is logarithmic for
        alpha (symmetric-log with a linear part below the smallest positive value
        when alpha = 0 is among the values).
    reference : Reference, optional
        Drawn as mean ± sd behind the family (``kind="family"`` only).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (``kind="family"`` only); None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ImportError
        If matplotlib is not installed.
    ValueError
        For an unknown ``kind``, or ``reference``/``ax`` with ``kind="summary"``.

    Examples
    --------
    >>> import adsm
    >>> res = adsm.sweep("k", [3e4, 5e4, 7e4], n_ds=3, n_ss=4)
    >>> fig = adsm.plot_sweep(res, "summary")    # or res.plot("summary")
    """
    if kind == "family":
        return _plot_family(result, reference, ax)
    if kind == "summary":
        if ax is not None or reference is not None:
            raise ValueError("kind='summary' draws four panels: ax and reference must be None")
        return _plot_summary(result)
    raise ValueError(f"unknown kind {kind!r}: expected 'family' or 'summary'")


def _value_text(param: str, value: float) -> str:
    unit = {"k": " N/m", "c": " N·s/m²", "alpha": ""}[param]
    name = "α" if param == "alpha" else param
    return f"{name} = {value:g}{unit}"


def _plot_family(result: "SweepResult", reference: Optional["Reference"], ax: Any) -> Any:
    plt = _pyplot()
    fig, ax = _new_axes(plt, ax)
    if reference is not None:
        _draw_reference(ax, reference)
    curves, values, rows = result.curves, result.values, result.rows
    cmap = plt.get_cmap("viridis")
    pct = np.arange(101.0)
    n = len(values)
    for i, (curve, value, row) in enumerate(zip(curves, values, rows)):
        ok = row["status"] in ("Converged", "Acceptable")
        label = _value_text(result.param, float(value)) + ("" if ok else f" ({row['status']})")
        ax.plot(pct, curve, color=cmap(i / max(n - 1, 1) * 0.9), lw=1.5,
                ls="-" if ok else ":", label=label)
    ax.set_title(f"vGRF family: {result.param} sweep", fontsize="medium")
    ax.set_xlabel(STANCE_LABEL)
    ax.set_ylabel(VGRF_LABEL)
    ax.set_xlim(0, 100)
    ax.legend(fontsize="x-small", ncol=2 if n > 8 else 1, loc="lower center")
    return fig


def _plot_summary(result: "SweepResult") -> Any:
    plt = _pyplot()
    param, rows = result.param, result.rows
    x = np.asarray(result.values, dtype=float)
    ok = np.array([row["status"] in ("Converged", "Acceptable") for row in rows], dtype=bool)

    def column(key: str) -> "np.ndarray[Any, np.dtype[np.float64]]":
        return np.array([math.nan if row[key] is None else float(row[key]) for row in rows])

    panels = [
        ("r", "correlation r with the reference (–)"),
        ("J_w", "actuator work J_w (J)"),
        ("T_stance", "stance time T_stance (s)"),
        ("peak_vgrf", "peak vGRF per leg (BW)"),
    ]
    fig, axes = plt.subplots(2, 2, figsize=(9.6, 7.2), layout="constrained", sharex=True)
    order = np.argsort(x, kind="stable")
    for ax, (key, ylabel) in zip(axes.flat, panels):
        y = column(key)
        ax.plot(x[order], y[order], color="C0", lw=1.5, marker="o", ms=5, label="all points")
        if not ok.all():
            ax.plot(x[~ok], y[~ok], ls="none", marker="o", ms=8, mfc="white", mec="C3",
                    label="not converged")
            ax.legend(fontsize="small")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    if param == "alpha":
        positive = x[x > 0]
        if positive.size == 0:
            pass  # only alpha = 0: a linear axis
        elif positive.size < x.size:
            for ax in axes.flat:
                ax.set_xscale("symlog", linthresh=float(positive.min()))
        else:
            for ax in axes.flat:
                ax.set_xscale("log")
    for ax in axes[1]:
        ax.set_xlabel(PARAM_LABELS.get(param, param))
    ref = _short_source(result.reference) if result.reference else "no reference"
    fig.suptitle(f"{param} sweep ({len(rows)} points; r against {ref})")
    return fig
