"""Tests of the Python package ``adsm`` (run: ``python3 -m pytest -q crates/adsm-py/tests``).

Every solve here uses a tiny mesh (n_ds=3, n_ss=4) and few iterations: the default
mesh takes seconds to minutes to converge.
"""

from __future__ import annotations

import copy
import json
import math
import pickle
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Dict, List

import numpy as np
import pytest

import adsm

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
TINY: Dict[str, Any] = dict(n_ds=3, n_ss=4, max_iter=20)


def numbers(s: adsm.Solution) -> Dict[str, Any]:
    """Everything in a solution but the wall-clock timings."""
    d = s.to_dict()
    del d["info"]["times"]
    return d


@pytest.fixture(scope="module")
def sol() -> adsm.Solution:
    s = adsm.solve(**TINY)
    assert s.converged, s
    return s


# ---------------------------------------------------------------------------
# Shapes, dtypes, scalars
# ---------------------------------------------------------------------------


def test_scalars(sol: adsm.Solution) -> None:
    assert sol.status == "Converged"
    assert sol.converged is True
    assert isinstance(sol.iterations, int) and sol.iterations > 0
    for name in ["J", "J_w", "J_f", "T_DS", "T_step", "T_stance", "peak_vgrf"]:
        v = getattr(sol, name)
        assert isinstance(v, float) and math.isfinite(v), name
    assert isinstance(sol.n_peaks, int)
    assert sol.T_stance == pytest.approx(sol.T_step + sol.T_DS)
    p = sol.params
    assert sol.J == pytest.approx((1 - p["alpha"]) * sol.J_w + p["alpha"] * sol.J_f, rel=1e-12)
    assert sol.info["iterations"] == sol.iterations
    assert sol.settings["max_iter"] == 20
    assert p["mesh"] == {"n_ds": 3, "n_ss": 4}
    assert "Converged" in repr(sol)


def test_array_shapes_and_dtypes(sol: adsm.Solution) -> None:
    n_ds, n_ss = 3, 4
    n = n_ds + n_ss
    n_stance = n + 1 + n_ds
    expected = {
        "t": (n + 1,),
        "stance_time": (n_stance,),
        "stance_pct": (n_stance,),
        "vgrf": (n_stance,),
        "hgrf": (n_stance,),
        "vgrf_101": (101,),
        "hgrf_101": (101,),
        "states": (n + 1, 6),
        "leg2_states": (n_ds + 1, 2),
        "controls": (n, 2),
        "leg_forces": (n + 1, 2),
        "actuator_length": (n + 1, 2),
        "spring_deflection": (n + 1, 2),
        "leg_power": (n + 1, 2),
    }
    for name, shape in expected.items():
        a = getattr(sol, name)
        assert isinstance(a, np.ndarray), name
        assert a.dtype == np.float64, name
        assert a.shape == shape, name
        assert np.all(np.isfinite(a)), name
    assert sol.stance_pct[0] == 0.0 and sol.stance_pct[-1] == pytest.approx(100.0)
    assert sol.t[-1] == pytest.approx(sol.T_step)


def test_arrays_match_json(sol: adsm.Solution) -> None:
    d = json.loads(sol.to_json())
    assert sol.J == d["j"] and sol.T_DS == d["t_ds"]
    for name in ["t", "vgrf_101", "states", "controls", "leg_forces", "leg_power"]:
        np.testing.assert_array_equal(getattr(sol, name), np.asarray(d[name]), err_msg=name)


def test_arrays_are_copies(sol: adsm.Solution) -> None:
    a = sol.vgrf_101
    a[:] = -1.0
    assert sol.vgrf_101[0] != -1.0


# ---------------------------------------------------------------------------
# Round trips
# ---------------------------------------------------------------------------


def test_to_dict_round_trip(sol: adsm.Solution) -> None:
    d = sol.to_dict()
    assert d == json.loads(sol.to_json())
    assert d["j"] == sol.J and d["status"] == "Converged"
    back = adsm.Solution.from_dict(d)
    assert back == sol
    assert back.to_dict() == d
    np.testing.assert_array_equal(back.states, sol.states)


def test_json_round_trip(sol: adsm.Solution) -> None:
    assert adsm.Solution.from_json(sol.to_json()) == sol


def test_pickle_and_copy(sol: adsm.Solution) -> None:
    for protocol in range(pickle.HIGHEST_PROTOCOL + 1):
        back = pickle.loads(pickle.dumps(sol, protocol=protocol))
        assert isinstance(back, adsm.Solution)
        assert back == sol
    assert copy.deepcopy(sol) == sol
    assert copy.copy(sol) == sol


def test_bad_json_raises_invalid_guess() -> None:
    with pytest.raises(adsm.InvalidGuessError):
        adsm.Solution.from_json("{not json")
    with pytest.raises(adsm.InvalidGuessError):
        adsm.Solution.from_dict({"j": 1.0})
    assert issubclass(adsm.InvalidGuessError, ValueError)


def test_warm_start_restarts_converged(sol: adsm.Solution) -> None:
    again = adsm.solve(init=sol, **TINY)
    assert again.converged
    assert again.iterations == 0
    assert again.J == pytest.approx(sol.J, rel=1e-9)
    neighbour = adsm.solve(k=5.5e4, init=sol, **TINY)
    assert neighbour.converged


# ---------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------

INVALID = [
    ("speed", -1.0),
    ("speed", 0.0),
    ("speed", math.nan),
    ("speed", math.inf),
    ("k", 0.0),
    ("k", -5e4),
    ("k", math.nan),
    ("c", -1.0),
    ("c", math.inf),
    ("alpha", -0.1),
    ("alpha", 1.5),
    ("alpha", math.nan),
    ("step_length", 0.0),
    ("step_length", -0.6),
    ("step_length", 5.0),
    ("step_length", math.nan),
    ("n_ds", 1),
    ("n_ds", 0),
    ("n_ds", -3),
    ("n_ds", 2001),
    ("n_ss", 1),
    ("n_ss", -1),
    ("n_ss", 10**6),
    ("max_iter", 0),
    ("max_iter", -5),
    ("max_iter", 10**6),
    ("active_set_rounds", -1),
    ("active_set_rounds", 1001),
    ("tol", 0.0),
    ("tol", -1e-6),
    ("tol", math.nan),
    ("acceptable_tol", 0.0),
    ("max_time", 0.0),
    ("max_time", -1.0),
    ("starts", 0),
    ("starts", -1),
    ("starts", 257),
]


@pytest.mark.parametrize("field,value", INVALID, ids=[f"{f}={v}" for f, v in INVALID])
def test_invalid_parameter_names_field(field: str, value: float) -> None:
    with pytest.raises(adsm.InvalidParameterError) as info:
        adsm.solve(**{"n_ds": 3, "n_ss": 4, "max_iter": 1, field: value})
    e = info.value
    assert isinstance(e, ValueError) and isinstance(e, adsm.AdsmError)
    assert e.field == field
    assert e.value is not None
    if math.isnan(value):
        assert math.isnan(e.value)
    else:
        assert e.value == value
    assert e.range and e.range in str(e)
    assert field in str(e)
    again = pickle.loads(pickle.dumps(e))
    assert (again.field, str(again)) == (e.field, str(e))


def test_missing_step_length_names_field() -> None:
    with pytest.raises(adsm.InvalidParameterError) as info:
        adsm.solve(speed=1.1, n_ds=3, n_ss=4, max_iter=1)
    assert info.value.field == "step_length"
    assert info.value.value is None
    assert "step length" in str(info.value)
    # Given, it is accepted.
    s = adsm.solve(speed=1.1, step_length=0.6, n_ds=3, n_ss=4, max_iter=1)
    assert s.params["step_length"] == 0.6


def test_globalization_choice() -> None:
    kw: Dict[str, Any] = dict(speed=1.0, k=4e4, c=1e4, n_ds=10, n_ss=20)
    filt = adsm.solve(**kw)
    merit = adsm.solve(globalization="merit", **kw)
    assert filt.converged and merit.converged
    assert abs(filt.J - merit.J) <= 1e-6 * filt.J
    assert merit.settings["globalization"] == "Merit"
    with pytest.raises(ValueError, match="globalization"):
        adsm.solve(globalization="trust", **TINY)  # type: ignore[arg-type]


def test_method_choice() -> None:
    # The NLP interior point (the default) reaches the SQP's optimum on a Fig. 4
    # case, and says so.
    kw: Dict[str, Any] = dict(speed=1.25, k=5e4, c=2e4, alpha=2.2e-4)
    sqp = adsm.solve(method="sqp", **kw)
    ip = adsm.solve(**kw)
    assert sqp.converged and ip.converged
    assert abs(ip.J - sqp.J) <= 1e-6 * sqp.J
    assert ip.info["solved_by"] == "InteriorPoint"
    assert sqp.info["solved_by"] == "Sqp"
    assert ip.settings["method"] == "InteriorPoint"
    res = adsm.sweep("k", values=[5e4, 5.5e4], c=2e4, alpha=2.2e-4, method="sqp")
    assert all(r["status"] == "Converged" for r in res.rows)
    assert all(s.info["solved_by"] == "Sqp" for s in res.solutions)
    with pytest.raises(ValueError, match="method"):
        adsm.solve(method="newton", **TINY)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="method"):
        adsm.sweep("k", values=[5e4], method="newton")  # type: ignore[arg-type]


def test_active_set_rounds_choice() -> None:
    # The active-set solve of the SQP's subproblems changes the cost, not the answer.
    kw: Dict[str, Any] = dict(speed=1.0, k=4e4, c=1e4, n_ds=10, n_ss=20, method="sqp")
    on = adsm.solve(**kw)
    off = adsm.solve(active_set_rounds=0, **kw)
    assert on.converged and off.converged
    assert abs(on.J - off.J) <= 1e-6 * off.J
    assert on.info["active_set_solves"] > 0 and off.info["active_set_solves"] == 0
    assert off.settings["active_set_rounds"] == 0


def test_wrong_types_raise_type_error() -> None:
    with pytest.raises(TypeError):
        adsm.solve(k="stiff")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        adsm.solve(n_ds=3.5)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        adsm.solve(init={"j": 1.0})  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        adsm.solve(1.25, 5e4, 2e4, 2.2e-4, None, 3, 4, None, 20)  # type: ignore[misc]


def test_not_converged_returns_status_or_raises() -> None:
    s = adsm.solve(n_ds=3, n_ss=4, max_iter=1)
    assert s.status == "MaxIterations" and not s.converged
    with pytest.raises(adsm.SolveError) as info:
        adsm.solve(n_ds=3, n_ss=4, max_iter=1, raise_on_failure=True)
    e = info.value
    assert isinstance(e, RuntimeError) and isinstance(e, adsm.AdsmError)
    assert e.status == "MaxIterations" and "MaxIterations" in str(e)
    assert numbers(e.solution) == numbers(s)
    assert pickle.loads(pickle.dumps(e)).solution == e.solution


def test_exception_hierarchy() -> None:
    assert issubclass(adsm.InvalidParameterError, ValueError)
    assert issubclass(adsm.ReferenceFileError, ValueError)
    assert issubclass(adsm.SolveError, adsm.AdsmError)
    e = adsm.ReferenceFileError("ref.csv: line 3: bad number", "ref.csv", 3)
    assert (e.path, e.line) == ("ref.csv", 3)
    assert pickle.loads(pickle.dumps(e)).line == 3


# ---------------------------------------------------------------------------
# The GIL is released while solving
# ---------------------------------------------------------------------------


def test_gil_released_during_solve() -> None:
    """A Python thread counts while another thread is inside a solve.

    With the GIL held for the whole solve (~0.2 s on the (80, 160) mesh with
    max_iter=30, short of the 37 iterations it needs; coarser meshes take less than
    the 0.1 s this test needs to tell), the counting thread could not run at all
    meanwhile.
    """
    started = threading.Event()
    box: Dict[str, Any] = {}

    def work() -> None:
        started.set()
        t0 = time.perf_counter()
        box["sol"] = adsm.solve(max_iter=30, n_ds=80, n_ss=160)
        box["elapsed"] = time.perf_counter() - t0

    worker = threading.Thread(target=work)
    worker.start()
    started.wait()
    time.sleep(0.05)  # let the worker enter the solve
    count = 0
    while worker.is_alive():
        count += 1
    worker.join()
    assert box["sol"].iterations == 30
    assert box["elapsed"] > 0.1, "solve too fast to tell"
    # Counting runs at millions per second when free; with the GIL held it stops.
    assert count > 10_000, f"only {count} increments in {box['elapsed']:.2f} s"


def test_thread_pool_gives_same_results() -> None:
    ks = [4e4, 5e4, 6e4, 7e4]
    serial = [adsm.solve(k=k, **TINY) for k in ks]
    with ThreadPoolExecutor(max_workers=2) as pool:
        parallel = list(pool.map(lambda k: adsm.solve(k=k, **TINY), ks))
    assert [numbers(s) for s in parallel] == [numbers(s) for s in serial]


# ---------------------------------------------------------------------------
# Python and the CLI agree
# ---------------------------------------------------------------------------

CLI_CASES = [
    {},
    {"speed": 1.1, "step_length": 0.6, "k": 3e4, "c": 1e4, "alpha": 0.1},
]


@pytest.mark.parametrize("case", CLI_CASES, ids=["default", "custom"])
def test_python_and_cli_agree(case: Dict[str, float], adsm_cli: List[str], tmp_path: Path) -> None:
    out = tmp_path / "sol.json"
    args = [*adsm_cli, "solve"]
    for key, value in case.items():
        args += [f"--{key.replace('_', '-')}", repr(value)]
    args += ["--n-ds", "3", "--n-ss", "4", "--max-iter", "20", "--out", str(out)]
    run = subprocess.run(args, cwd=REPO, capture_output=True, text=True, timeout=900)
    assert run.returncode in (0, 3), run.stderr
    cli = json.loads(out.read_text())
    py = adsm.solve(n_ds=3, n_ss=4, max_iter=20, **case)  # type: ignore[arg-type]
    # A mismatch here usually means the installed package is stale: reinstall it with
    # `python3 -m pip install ./crates/adsm-py` after changing the core.
    assert py.status == cli["status"]
    assert py.iterations == cli["info"]["iterations"]
    assert math.isclose(py.J, cli["j"], rel_tol=1e-12, abs_tol=0.0)
    np.testing.assert_allclose(py.vgrf_101, cli["vgrf_101"], rtol=1e-12, atol=0.0)
    # The CLI's file loads as the same Solution and warm-starts a Python solve
    # exactly as the Python result does.
    loaded = adsm.Solution.from_json(out.read_text())
    assert numbers(loaded) == numbers(py)
    warm = [adsm.solve(n_ds=3, n_ss=4, max_iter=5, init=s, **case) for s in (loaded, py)]  # type: ignore[arg-type]
    assert numbers(warm[0]) == numbers(warm[1])


# ---------------------------------------------------------------------------
# The stub matches the module
# ---------------------------------------------------------------------------


def _mypy(*args: str) -> subprocess.CompletedProcess[str]:
    pytest.importorskip("mypy")
    return subprocess.run(
        [sys.executable, "-m", *args], cwd=HERE, capture_output=True, text=True, timeout=600
    )


def test_stubtest() -> None:
    run = _mypy("mypy.stubtest", "adsm")
    assert run.returncode == 0, run.stdout + run.stderr


def test_mypy_strict_on_example() -> None:
    run = _mypy("mypy", "--strict", "--no-incremental", "typed_example.py")
    assert run.returncode == 0, run.stdout + run.stderr


def test_typed_example_runs() -> None:
    run = subprocess.run(
        [sys.executable, "typed_example.py"], cwd=HERE, capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, run.stdout + run.stderr


def _readme_python_examples() -> str:
    """The ```python blocks of the README's "## Python" section, joined."""
    readme = REPO / "README.md"
    if not readme.is_file():
        return ""
    section = readme.read_text(encoding="utf-8").split("\n## Python", 1)
    if len(section) < 2:
        return ""
    body = section[1].split("\n## ", 1)[0]
    blocks = [b.split("```", 1)[0] for b in body.split("```python\n")[1:]]
    return "\n".join(blocks)


def test_readme_examples_run_and_type_check(tmp_path: Path) -> None:
    code = _readme_python_examples()
    if not code:
        pytest.skip("README has no Python examples")
    example = tmp_path / "readme_example.py"
    example.write_text(code, encoding="utf-8")
    run = subprocess.run(
        [sys.executable, str(example)], capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, run.stdout + run.stderr
    checked = _mypy("mypy", "--strict", "--no-incremental", str(example))
    assert checked.returncode == 0, checked.stdout + checked.stderr


def test_multistart_solve_lists_its_optima() -> None:
    one = adsm.solve(k=1e5, c=100.0, alpha=0.0, n_ds=5, n_ss=10)
    assert one.optima == []
    many = adsm.solve(k=1e5, c=100.0, alpha=0.0, n_ds=5, n_ss=10, starts=3)
    assert many.converged
    assert many.optima and many.optima[0]["j"] == many.J
    assert many.J <= one.J
    assert [o["j"] for o in many.optima] == sorted(o["j"] for o in many.optima)
    assert {"j", "j_w", "j_f", "t_ds", "t_stance", "peak_vgrf", "n_peaks", "start", "found"} <= set(
        many.optima[0]
    )
    res = adsm.sweep("k", [9e4, 1e5], n_ds=3, n_ss=4, starts=2, c=100.0, alpha=0.0)
    assert res.starts == 2
    assert all(isinstance(r["optima"], list) for r in res.rows)
