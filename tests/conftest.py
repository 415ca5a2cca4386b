"""Shared fixtures: the real FMU built by `make fmu`, never a stand-in.

Markers (registered in pyproject.toml, ``--strict-markers``): every test that
uses an FMU fixture (directly or through another fixture) is marked ``fmu``
here, so ``pytest -m "not fmu"`` runs the pure-Python tests on a machine
without rumoca; modules that run FMUs otherwise (through the command line)
set ``pytestmark`` themselves. ``ecos`` and ``slow`` are set where they apply.
"""

import os
import pathlib
import subprocess
import sys

import pytest

from cosim import tables

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: Every FMU `make fmu` builds, by name: the list is cosim.tables.FMUS.
FMU_PATHS = {f.name: ROOT / f.path for f in tables.FMUS}
LEG_FMU = FMU_PATHS["HexapodLeg"]
DYN_FMU = FMU_PATHS["HexapodLegDynamic"]


#: Fixtures that hand out a built FMU.
FMU_FIXTURES = {"leg_fmu", "dyn_fmu"}


def pytest_collection_modifyitems(items):
    """Mark every test that needs an FMU fixture ``fmu`` (see the module docstring)."""
    for item in items:
        if FMU_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.fmu)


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
