"""Shared fixtures: the repository root and the CLI binary the package is compared with."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli() -> str:
    """The `swarmfield` binary: $SWARMFIELD_BIN, else one built in target/, else built now."""
    given = os.environ.get("SWARMFIELD_BIN")
    if given:
        return given
    for profile in ("release", "debug"):
        exe = ROOT / "target" / profile / "swarmfield"
        if exe.is_file():
            return str(exe)
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("no swarmfield binary (set SWARMFIELD_BIN) and no cargo to build one")
    subprocess.run([cargo, "build", "--bin", "swarmfield"], cwd=ROOT, check=True)
    return str(ROOT / "target" / "debug" / "swarmfield")
