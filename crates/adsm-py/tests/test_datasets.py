"""Tests of ``adsm.datasets``: the bundled WBDS curves are the repository's
``data/wbds/`` files, compiled into the extension (so they work from any directory),
and ``"wbds:SPEED"`` names them wherever a reference file is accepted."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import adsm

REPO = Path(__file__).resolve().parents[3]
DATA = REPO / "data" / "wbds"


@pytest.mark.parametrize("speed, name", [(1.0, "1.0"), (1.25, "1.25"), (1.5, "1.5")])
def test_bundled_curves_are_the_data_files(speed: float, name: str) -> None:
    path = DATA / f"vgrf_{name}.csv"
    ref = adsm.datasets.wbds(speed)
    from_file = adsm.load_reference(path)
    assert ref.source == f"wbds:{name}"
    assert not ref.is_template
    for field in ("stance_pct", "mean_bw", "sd_bw"):
        np.testing.assert_array_equal(getattr(ref, field), getattr(from_file, field))
    assert adsm.datasets.wbds_csv(speed) == path.read_text()
    assert adsm.load_reference(f"wbds:{name}") == ref
    assert adsm.datasets.default_reference(speed) == ref
    assert speed in adsm.datasets.WBDS_SPEEDS


def test_measured_shape() -> None:
    ref = adsm.datasets.wbds(1.25)
    assert ref.stance_pct.shape == (101,) and ref.sd_bw is not None
    # two peaks near 1 BW with a trough between them
    assert 0.95 < ref.mean_bw[:50].max() < 1.1 and 0.95 < ref.mean_bw[50:].max() < 1.1
    assert ref.mean_bw[40:60].min() < 0.85


@pytest.mark.parametrize("bad", [0.8, 1.3, 2.0])
def test_unknown_speed_names_the_allowed_ones(bad: float) -> None:
    with pytest.raises(adsm.ReferenceFileError, match=r"1\.0, 1\.25 and 1\.5"):
        adsm.datasets.wbds(bad)
    with pytest.raises(adsm.ReferenceFileError, match="wbds:fast"):
        adsm.load_reference("wbds:fast")


def test_default_reference_elsewhere_is_the_template() -> None:
    assert adsm.datasets.default_reference(1.1).is_template


def test_sweep_takes_a_bundled_spec() -> None:
    res = adsm.sweep("k", [5e4], reference="wbds:1.0", n_ds=3, n_ss=4, max_iter=50)
    assert res.reference == "wbds:1.0"
    want = adsm.correlation(res.solutions[0], adsm.datasets.wbds(1.0))
    assert res.rows[0]["r"] == want


def test_bundled_curves_from_any_directory(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-c", "import adsm; r = adsm.datasets.wbds(1.25); print(r.source, len(r.mean_bw))"],
        cwd=tmp_path, capture_output=True, text=True, check=True,
    )
    assert out.stdout.split() == ["wbds:1.25", "101"]
