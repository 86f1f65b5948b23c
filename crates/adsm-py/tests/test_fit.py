"""Tests of ``adsm.fit`` and ``Solution.sensitivities`` (small meshes, few iterations)."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any, Dict

import numpy as np
import pytest

import adsm

SMALL: Dict[str, Any] = dict(n_ds=6, n_ss=10)


def generated(k: float, c: float, alpha: float) -> adsm.Reference:
    """The model's own vGRF as a 101-point reference."""
    sol = adsm.solve(k=k, c=c, alpha=alpha, **SMALL)
    assert sol.converged
    return adsm.Reference.from_json(
        json.dumps(
            {
                "stance_pct": [float(i) for i in range(101)],
                "mean_bw": [float(v) for v in sol.vgrf_101],
                "sd_bw": None,
                "source": "generated",
            }
        )
    )


def test_solve_with_sensitivities() -> None:
    sol = adsm.solve(k=5e4, c=100.0, alpha=5e-4, sensitivities=True, **SMALL)
    sens = sol.sensitivities
    assert sens is not None
    assert sens["status"] == "ok", sens["note"]
    assert set(sens["params"]) == {"k", "c", "alpha", "speed", "step_length"}
    for p in sens["params"].values():
        assert isinstance(p["dvgrf_101"], np.ndarray)
        assert p["dvgrf_101"].shape == (101,)
        assert np.isfinite(p["dj"])
        assert p["dj"] == pytest.approx(p["dj_chain"], rel=1e-6)
    # a round trip keeps them; without the flag there are none
    back = adsm.Solution.from_json(sol.to_json())
    assert back.sensitivities is not None
    assert adsm.solve(k=5e4, c=100.0, alpha=5e-4, **SMALL).sensitivities is None


def test_fit_recovers_a_generated_curve() -> None:
    ref = generated(4.5e4, 2e3, 4e-4)
    res = adsm.fit(ref, speed=1.25, fit=("k", "alpha"), c=2e3, fit_starts=1, iters_per_start=30, **SMALL)
    assert isinstance(res, adsm.FitResult)
    assert res.status in ("converged", "max_iterations")
    assert res.r > 0.9999
    assert set(res.params) >= {"k", "c", "alpha"}
    assert res.params["c"] == 2e3
    assert res.fitted == ["k", "alpha"]
    # The generated curve determines both parameters: measured relative half-widths
    # (identifiable below 0.5) k 0.069, alpha 0.19 from the sensitivities, and k 0.047,
    # alpha 0.12 from the finite differences. At least one must be identifiable by each
    # measure, or the checks of the identified values below would pass on none.
    lin = res.sensitivity_uncertainty
    assert lin is not None
    identified = [u["param"] for u in lin["params"] if u["identifiable"]]
    assert identified, f"no fitted parameter identifiable (sensitivities): {lin['params']}"
    for u in lin["params"]:
        if u["identifiable"]:
            truth = {"k": 4.5e4, "alpha": 4e-4}[u["param"]]
            assert abs(u["value"] / truth - 1) < 0.05
    assert set(identified) <= set(res.fitted)
    fd = [u["param"] for u in res.uncertainty if u["identifiable"]]
    assert fd, f"no fitted parameter identifiable (finite differences): {res.uncertainty}"
    sol = res.solution
    assert sol is not None and sol.sensitivities is not None
    h = res.history
    assert isinstance(h["r"], np.ndarray) and len(h["r"]) == res.evaluations
    df = res.to_pandas()
    assert len(df) == res.evaluations
    assert {"k", "alpha", "r", "kind"} <= set(df.columns)
    back = adsm.FitResult.from_json(res.to_json())
    assert back.r == res.r


def test_fit_method_choice() -> None:
    """The inner solves by the NLP interior point (the default) or the SQP recover
    the same generated curve."""
    ref = generated(4.5e4, 2e3, 4e-4)
    kw: Dict[str, Any] = dict(speed=1.25, fit=("k",), c=2e3, alpha=4e-4, fit_starts=1, iters_per_start=12, **SMALL)
    for method, name in [(None, "InteriorPoint"), ("sqp", "Sqp")]:
        extra: Dict[str, Any] = {} if method is None else dict(method=method)
        res = adsm.fit(ref, **extra, **kw)
        sol = res.solution
        assert sol is not None and sol.settings["method"] == name
        assert res.r > 0.9999
        assert abs(res.params["k"] / 4.5e4 - 1) < 0.05
    with pytest.raises(ValueError, match="method"):
        adsm.fit(ref, method="newton", **kw)  # type: ignore[arg-type]


def test_fit_reads_the_reference_stance_time(tmp_path: Path) -> None:
    """The reference's header stance time, read by the same core function as the CLI."""
    quick: Dict[str, Any] = dict(fit=("k",), fit_starts=1, iters_per_start=2, **SMALL)
    res = adsm.fit("wbds:1.25", speed=1.25, **quick)
    assert res.t_stance_reference == pytest.approx(0.595)
    assert np.isfinite(res.t_stance_model)
    assert json.loads(res.to_json())["t_stance_reference"] == pytest.approx(0.595)
    # the default reference at a bundled speed is the WBDS curve
    assert adsm.fit(speed=1.0, **quick).t_stance_reference == pytest.approx(0.616)
    path = tmp_path / "ref.csv"
    lines = ["# stance_time_s mean=0.7 sd=0.01", "stance_pct,mean_bw"]
    ref = adsm.datasets.wbds(1.25)
    lines += [f"{p},{m}" for p, m in zip(ref.stance_pct, ref.mean_bw)]
    path.write_text("\n".join(lines) + "\n")
    assert adsm.fit(str(path), speed=1.25, **quick).t_stance_reference == pytest.approx(0.7)
    assert adsm.fit(ref, speed=1.25, **quick).t_stance_reference == pytest.approx(0.595)
    assert adsm.fit(generated(4.5e4, 2e3, 4e-4), speed=1.25, **quick).t_stance_reference is None


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(fit=("k", "stiffness")), "fit"),
        (dict(bounds={"q": (0.0, 1.0)}), "bounds"),
        (dict(bounds={"k": (2e5, 1e3)}), "upper bound of k"),
        (dict(metric="mae"), "metric"),
        (dict(fit_starts=0), "fit_starts"),
        (dict(starts=3), "starts"),
        (dict(iters_per_start=0), "iters_per_start"),
    ],
)
def test_fit_bad_input_names_it(kwargs: Dict[str, Any], field: str) -> None:
    with pytest.raises(adsm.InvalidParameterError) as e:
        adsm.fit("wbds:1.25", speed=1.25, **SMALL, **kwargs)
    assert field in e.value.field or field in str(e.value)


def test_fit_starts_is_the_outer_loop_and_starts_is_refused() -> None:
    with pytest.raises(adsm.InvalidParameterError) as e:
        adsm.fit("wbds:1.25", speed=1.25, starts=3, **SMALL)  # type: ignore[arg-type]
    assert e.value.field == "starts"
    assert "fit_starts=3" in str(e.value), str(e.value)


def test_fit_rejects_a_short_reference(tmp_path: Path) -> None:
    p = tmp_path / "short.csv"
    p.write_text("stance_pct,mean_bw\n0,0\n50,1\n100,0\n")
    with pytest.raises(adsm.InvalidParameterError) as e:
        adsm.fit(str(p), speed=1.25, **SMALL)
    assert "at least 10" in str(e.value)


def test_fit_releases_the_gil() -> None:
    ref = generated(5e4, 100.0, 5e-4)
    ticks: list[float] = []
    stop = threading.Event()

    def tick() -> None:
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.01)

    t = threading.Thread(target=tick)
    t.start()
    t0 = time.perf_counter()
    adsm.fit(ref, speed=1.25, fit=("k",), c=100.0, alpha=5e-4, fit_starts=1, iters_per_start=5, **SMALL)
    wall = time.perf_counter() - t0
    stop.set()
    t.join()
    # the ticker ran during the fit
    assert len([x for x in ticks if x > t0 + 0.05]) >= min(5, int(wall / 0.02))
