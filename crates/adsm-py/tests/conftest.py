"""Shared fixtures of the Python tests."""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import List

import pytest

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def adsm_cli() -> List[str]:
    """The command that runs the ``adsm`` CLI, as an argument list to extend.

    ``$ADSM_BIN`` when set (the README's test command points it at the binary that
    ``cargo test --profile ci`` built, so the CLI is not compiled again), which must
    then exist; otherwise ``cargo run --release`` in the repository (building the CLI
    if needed), and the test is skipped without cargo or the repository.
    """
    env = os.environ.get("ADSM_BIN")
    if env:
        path = Path(env).resolve()
        if not path.is_file():
            pytest.fail(f"ADSM_BIN={env}: no such file")
        return [str(path)]
    if shutil.which("cargo") is None:
        pytest.skip("needs cargo (or $ADSM_BIN)")
    if not (REPO / "crates" / "adsm-cli").is_dir():
        pytest.skip("needs the repository (or $ADSM_BIN)")
    return ["cargo", "run", "--release", "-q", "--manifest-path",
            str(REPO / "crates" / "adsm-cli" / "Cargo.toml"), "--"]
