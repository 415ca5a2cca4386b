"""Shared fixtures: the real FMU built by `make fmu`, never a stand-in."""

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
LEG_FMU = ROOT / "fmus" / "HexapodLeg.fmu"


DYN_FMU = ROOT / "fmus" / "HexapodLegDynamic.fmu"


def built(path):
    """``str(path)`` of an FMU that `make fmu` builds; the suite fails (not skips) without it."""
    if not path.is_file():
        pytest.fail(f"{path} is missing: run 'make fmu' (make test does it)")
    return str(path)


@pytest.fixture(scope="session")
def leg_fmu():
    """Path of fmus/HexapodLeg.fmu, the kinematic leg."""
    return built(LEG_FMU)


@pytest.fixture(scope="session")
def dyn_fmu():
    """Path of fmus/HexapodLegDynamic.fmu, the dynamic leg (issue #4)."""
    return built(DYN_FMU)


def run_cli(*args, cwd=None):
    """Run `python -m cosim ARGS` as a user would; return the CompletedProcess."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "cosim", *map(str, args)], cwd=cwd or ROOT,
                          capture_output=True, text=True, env=env, timeout=600)
