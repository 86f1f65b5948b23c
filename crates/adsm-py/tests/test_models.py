"""The model family from Python (docs/formulation.md §8): model= on solve, sweep and
fit, the model recorded in the solution, options a model does not read refused."""

import json

import pytest

import adsm


def test_each_model_solves_and_records_itself():
    for model, kw in [
        ("kelvin-voigt", dict(k=5e4, c=2e4)),
        ("minimal-biped", dict()),
        ("slip", dict(k=2e4)),
    ]:
        sol = adsm.solve(model=model, **kw)
        assert sol.converged, (model, sol.status)
        assert json.loads(sol.to_json())["params"]["model"]["name"] == model
        assert sol.info["constraint_violation"] < 1e-6


def test_the_slip_does_no_work_and_has_no_gait_at_5e4():
    sol = adsm.solve(model="slip", k=2e4)
    assert sol.J_w == 0.0
    bad = adsm.solve(model="slip", k=5e4)
    assert bad.status == "Infeasible"
    assert bad.info["smallest_violation"] > 1e-3


def test_a_free_contact_rate_lands_with_a_force_jump():
    sol = adsm.solve(model="kelvin-voigt", k=5e4, c=2e4, contact_rate="free")
    assert sol.converged
    assert sol.vgrf_101[0] > 0.5


def test_options_a_model_does_not_read_are_refused_by_name():
    with pytest.raises(ValueError, match=r"k=.*minimal-biped"):
        adsm.solve(model="minimal-biped", k=5e4)
    with pytest.raises(ValueError, match=r"c=.*slip"):
        adsm.solve(model="slip", c=100.0)
    with pytest.raises(ValueError, match="walker"):
        adsm.solve(model="walker")
    with pytest.raises(ValueError, match=r"l0=.*adsm"):
        adsm.solve(l0=1.0)
    with pytest.raises(ValueError, match=r"k=.*minimal-biped"):
        adsm.sweep("k", [4e4], model="minimal-biped")


def test_a_slip_stiffness_sweep_delivers_every_point_with_its_status():
    res = adsm.sweep("k", [2e4, 5e4], model="slip", threads=1)
    statuses = [row["status"] for row in res.rows]
    assert statuses[0] == "Converged"
    assert statuses[1] == "Infeasible"
    assert [row["model"] for row in res.rows] == ["slip l0=1.21"] * 2


def test_a_grid_runs_each_model_over_its_own_parameters():
    mb = adsm.grid(alpha=[2.2e-4, 1e-3], model="minimal-biped", threads=1)
    assert [row["model"] for row in mb.rows] == ["minimal-biped"] * 2
    assert mb.failed == 0
    # the minimal biped's mid-stance peak goes as alpha grows (docs/models.md)
    assert [row["n_peaks"] for row in mb.rows][0] > [row["n_peaks"] for row in mb.rows][1]
    slip = adsm.grid(k=[2e4, 5e4], alpha=2.2e-4, model="slip", threads=1)
    by_k = {row["k"]: row for row in slip.rows}
    assert by_k[2e4]["status"] == "Converged" and by_k[2e4]["c"] == 0.0
    assert by_k[5e4]["status"] == "Infeasible"
    assert slip.manifest["spec"]["model"]["name"] == "slip"
    with pytest.raises(ValueError, match=r"k=.*minimal-biped"):
        adsm.grid(k=5e4, alpha=0.0, model="minimal-biped")
    with pytest.raises(ValueError, match=r"k is required for the slip model"):
        adsm.grid(alpha=0.0, model="slip")


def test_models_puts_the_family_side_by_side_against_the_reference():
    res = adsm.models(speed=1.25)
    rows = res.rows
    assert [r["model"] for r in rows] == ["adsm", "kelvin-voigt", "minimal-biped", "slip"]
    assert all(r["status"] == "Converged" for r in rows)
    # each row is its solution's summary and its match to the bundled curve
    ref = adsm.load_reference("wbds:1.25")
    for r, sol in zip(rows, res.solutions):
        assert r["J"] == sol.J and r["T_DS"] == sol.T_DS
        assert abs(r["r"] - adsm.correlation(sol, ref)) < 1e-12
    assert res.curves.shape == (4, 101)
    # the ADSM's row is the paper's Fig. 4 best fit at 1.25 m/s, as adsm.solve gives it
    assert rows[0]["J"] == adsm.solve(speed=1.25, k=5e4, c=2e4, alpha=2.2e-4).J
    # without a free contact rate every model lands at rest
    assert all(r["heel_strike_vgrf"] == 0.0 for r in rows)
    assert rows[2]["k"] is None and rows[2]["c"] is None  # the minimal biped reads neither
    assert rows[3]["l0"] == 1.21 and rows[3]["J_w"] == 0.0  # the passive SLIP
    assert res.to_csv().splitlines()[0].startswith("model,k,c,alpha,l0,status")
    assert len(res.to_csv().splitlines()) == 5
