"""Shared fixtures: the real FMU built by `make fmu`, never a stand-in.

Markers (registered in pyproject.toml, ``--strict-markers``): every test that
uses an FMU fixture (directly or through another fixture) is marked ``fmu``
here, so ``pytest -m "not fmu"`` runs the pure-Python tests on a machine
without rumoca; modules that run FMUs otherwise (through the command line)
set ``pytestmark`` themselves. ``ecos`` and ``slow`` are set where they apply.
"""

import contextlib
import json
import os
import pathlib
import subprocess
import sys
import time

import pytest

from cosim import tables

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: Every FMU `make fmu` builds, by name: the list is cosim.tables.FMUS.
FMU_PATHS = {f.name: ROOT / f.path for f in tables.FMUS}
LEG_FMU = FMU_PATHS["HexapodLeg"]
DYN_FMU = FMU_PATHS["HexapodLegDynamic"]
#: The environment a command of ours runs in from a test: this tree's package first.
ENV = dict(os.environ, PYTHONPATH=str(ROOT))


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
    return subprocess.run([sys.executable, "-m", "cosim", *map(str, args)], cwd=cwd or ROOT,
                          capture_output=True, text=True, env=ENV, timeout=600)


@contextlib.contextmanager
def dask_processes(cwd, workers=1, nthreads=1, tls=(), worker_args=lambda i: ()):
    """A real `dask scheduler` and ``workers`` `dask worker` processes on 127.0.0.1 (random ports), started as a
    user starts them, in ``cwd``; stopped on exit.

    ``tls``: the certificate options both take (the scheduler then speaks TLS); ``worker_args(i)``: more options
    of worker ``i``. Yields the scheduler's address and the worker processes (each a nanny).
    """
    info = pathlib.Path(cwd) / "scheduler.json"
    quiet = dict(cwd=cwd, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                               "--port", "0", "--no-dashboard", "--dashboard-address", "127.0.0.1:0",
                               "--scheduler-file", str(info), *(["--protocol", "tls", *tls] if tls else [])],
                              **quiet)]
    try:
        deadline = time.monotonic() + 30
        while not info.is_file() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        for i in range(workers):
            procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads",
                                           str(nthreads), "--host", "127.0.0.1", "--no-dashboard", *tls,
                                           *worker_args(i)], **quiet))
        yield address, procs[1:]
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
