"""Independent searches on every core (cosim.jobs.parallel): the answers of one after the other, in order."""

import json
import math

import pytest

from conftest import ROOT, run_cli
from cosim.jobs import parallel


def test_a_map_over_processes_keeps_the_order_and_raises_the_first_error():
    assert parallel.map_runs(math.factorial, [6, 3, 5, 1], workers=2) == [720, 6, 120, 1]
    seen = []
    parallel.map_runs(math.factorial, [4, 2], workers=2, done=lambda k, r: seen.append((k, r)))
    assert sorted(seen) == [(0, 24), (1, 2)]
    with pytest.raises(ValueError, match="math domain error"):
        parallel.map_runs(math.sqrt, [4.0, -1.0, 9.0], workers=2)
    assert parallel.map_runs(math.sqrt, [9.0], workers=4) == [3.0]  # one task: run here
    assert parallel.workers_for(0, 10) >= 1 and parallel.workers_for(3, 2) == 2 and parallel.workers_for(1, 9) == 1


@pytest.mark.fmu
@pytest.mark.slow
def test_slope_searches_at_once_give_the_answers_of_one_after_the_other(tmp_path):
    """payload --body dynamic --slopes on two processes and on one: the same searches, walk for walk."""
    runs = {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        proc = run_cli("payload", "--body", "dynamic", "--robot-fmu", ROOT / "fmus/HexapodRobotDynamic.fmu",
                       "--slopes", "0", "6", "--slope-directions", "up", "across", "--workers", workers,
                       "--tolerance-rel", "0.05", "--out", out, "--no-plot", "--quiet")
        assert proc.returncode == 0, proc.stderr
        runs[workers] = json.loads((out / "slopes.json").read_text())["searches"]
    one, two = runs[1], runs[2]
    assert [(r["direction"], r["angle_rad"]) for r in one] == [(r["direction"], r["angle_rad"]) for r in two]
    assert len(one) == 4
    for a, b in zip(one, two):
        assert a["payload_kg"] == b["payload_kg"] and a["limiting"] == b["limiting"]
        strip = lambda steps: [{k: v for k, v in s.items() if k != "seconds"} for s in steps]  # noqa: E731
        assert strip(a["steps"]) == strip(b["steps"])
    # The flat ground is one search, met twice (0 deg up and across).
    assert one[0]["steps"] == one[2]["steps"]


def test_a_process_that_dies_is_one_line_not_a_hang():
    import signal

    from cosim.jobs.parallel import WorkerDied

    with pytest.raises(WorkerDied, match="died .* run them one at a time"):
        parallel.map_runs(_die, [signal.SIGKILL] * 2, workers=2)


def _die(sig):
    """Kill this process (a worker of the map) as a crash in an FMU would."""
    import os

    os.kill(os.getpid(), sig)
