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
