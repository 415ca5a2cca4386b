"""A sweep's answers (issue 36): a point's status, the counts of each, the best designs.

A row is ``ok`` when its run gave numbers, ``infeasible`` when the design cannot be built or walked (a
foot out of reach: an answer of the sweep), ``error`` when the run failed (docs/sweeps.md); the best
designs are the ``ok`` rows with a number for the objective, smallest first for ``goal = "min"``,
largest first for ``"max"``, ties in point order. Every expected value here is read off the rows built
for the case.
"""

import hashlib
import math
import os
import time

import pytest

from conftest import LEG_FMU
from cosim.jobs import specs
from cosim.sweep.cli import best_rows, counts_text, status_counts
from cosim.sweep.worker import STATUSES, error_row, fmu_pool, run_point


def rows_of(*pairs):
    return [{"point": i, "status": s, "e": e} for i, (s, e) in enumerate(pairs)]


def test_the_statuses_are_ok_infeasible_and_error():
    assert STATUSES == ("ok", "infeasible", "error")


def test_counts_name_every_status_zero_or_not():
    assert status_counts([]) == {"ok": 0, "infeasible": 0, "error": 0}
    rows = rows_of(("ok", 1.0), ("error", 0.0), ("ok", 2.0), ("infeasible", 0.0), ("ok", 3.0), ("error", 0.0))
    assert status_counts(rows) == {"ok": 3, "infeasible": 1, "error": 2}
    assert list(status_counts(rows)) == ["ok", "infeasible", "error"]
    assert counts_text(status_counts(rows)) == "3 ok, 1 infeasible, 2 error"
    assert counts_text({"ok": 0, "infeasible": 7, "error": 1}) == "0 ok, 7 infeasible, 1 error"
    # A status of a journal written by another version is counted under its own name, not lost.
    assert status_counts([{"status": "skipped"}, {"status": "ok"}, {"status": "skipped"}]) == {
        "ok": 1, "infeasible": 0, "error": 0, "skipped": 2}


def test_best_rows_are_the_ok_rows_with_a_number_best_first():
    rows = rows_of(("ok", 3.0), ("ok", 1.0), ("error", -5.0), ("ok", 2.0), ("ok", math.nan), ("infeasible", 0.5),
                   ("ok", None), ("ok", -1.0))
    # Smallest first; the error and infeasible rows, NaN and None never, however good their number.
    assert [r["point"] for r in best_rows(rows, "e", "min", 10)] == [7, 1, 3, 0]
    assert [r["point"] for r in best_rows(rows, "e", "max", 10)] == [0, 3, 1, 7]
    # The k best only.
    assert [r["point"] for r in best_rows(rows, "e", "min", 2)] == [7, 1]
    assert [r["point"] for r in best_rows(rows, "e", "max", 1)] == [0]
    assert best_rows(rows, "e", "min", 0) == []
    # A row without the objective is not a best design.
    assert best_rows([{"point": 0, "status": "ok"}], "e", "min", 3) == []


def test_ties_go_in_point_order_for_either_goal():
    rows = [{"point": p, "status": "ok", "e": e} for p, e in ((4, 1.0), (2, 1.0), (3, 0.5), (1, 1.0))]
    assert [r["point"] for r in best_rows(rows, "e", "min", 4)] == [3, 1, 2, 4]
    assert [r["point"] for r in best_rows(rows, "e", "max", 4)] == [1, 2, 4, 3]


@pytest.mark.fmu
def test_a_points_status_is_what_its_run_gave():
    ok = specs.from_user(specs.SimulateSpec, {"fmu": str(LEG_FMU), "stroke": 10.0, "speed": 20.0})
    t0 = time.perf_counter()
    row = run_point("simulate", ok, {}, {})
    took = time.perf_counter() - t0
    assert row["status"] == "ok" and row["error"] == "" and row["metrics"]["steps"] > 0
    assert 0 < row["wall_s"] <= took  # the point's own time, within the call's
    # A 400 mm stroke is beyond a leg of 50 + 100 + 100 mm: a design that cannot walk, not a failure.
    far = ok.replace(stroke=0.4)
    row = run_point("simulate", far, {}, {})
    assert row["status"] == "infeasible" and "out of the leg's reach" in row["error"] and row["metrics"] == {}
    # A start value the FMU does not have: the run failed, and says why in one line.
    row = run_point("simulate", ok, {"no_such_parameter": 1.0}, {})
    assert row["status"] == "error" and "no_such_parameter" in row["error"] and "\n" not in row["error"]
    assert row["metrics"] == {}
    # A failure the run did not foresee is an error too, named by its type.
    row = run_point("simulate", None, {}, {})
    assert row["status"] == "error" and row["error"].startswith("unexpected AttributeError: ")
    assert row["error"] == "unexpected AttributeError: 'NoneType' object has no attribute 'max_steps'"
    # Outside a Dask worker, the worker is this process.
    assert row["worker"] == f"local-{os.getpid()}"


@pytest.mark.fmu
def test_a_point_on_a_pool_or_with_its_files_sent_gives_the_row_of_a_plain_run():
    ok = specs.from_user(specs.SimulateSpec, {"fmu": str(LEG_FMU), "stroke": 10.0, "speed": 20.0})
    plain = run_point("simulate", ok, {}, {})
    with fmu_pool() as pool:
        assert run_point("simulate", ok, {}, {}, pool=pool)["metrics"] == plain["metrics"]
        row = run_point("simulate", ok, {"no_such_parameter": 1.0}, {}, pool=pool)
        assert row["status"] == "error" and "no_such_parameter" in row["error"]
    # The FMU named by a path only the client has, its bytes sent with the point: the worker's copy runs.
    data = LEG_FMU.read_bytes()
    away = ok.replace(fmu="/nowhere/HexapodLeg.fmu")
    assert run_point("simulate", away, {}, {})["status"] == "error"
    sent = run_point("simulate", away, {}, {"fmu": (hashlib.sha256(data).hexdigest(), "HexapodLeg.fmu")}, data)
    assert sent["status"] == "ok" and sent["metrics"] == plain["metrics"]


@pytest.mark.fmu
def test_a_trajectory_file_sent_with_the_point_is_the_one_walked(tmp_path):
    # A file the worker has never seen (its SHA-256 made new by a comment of this test's own path): it is
    # written from the bytes sent, and the run is the run of the client's file.
    text = (f"# {tmp_path}\nunits = \"mm\"\nspeed = 20.0\n"
            "points = [[40.0, 37.67, -140.88], [40.0, 37.67, -130.88]]\n")
    path = tmp_path / "t.toml"
    path.write_text(text)
    spec = specs.from_user(specs.SimulateSpec, {"fmu": str(LEG_FMU), "trajectory": str(path)})
    here = run_point("simulate", spec, {}, {})
    data = text.encode()
    away = spec.replace(trajectory=str(tmp_path / "gone" / "t.toml"))
    sent = run_point("simulate", away, {}, {"trajectory": (hashlib.sha256(data).hexdigest(), "t.toml")}, data)
    assert here["status"] == sent["status"] == "ok", (here, sent)
    assert sent["metrics"] == here["metrics"]


def test_a_row_without_a_run_is_an_error_with_no_numbers():
    row = error_row("timed out after 5 s", 5.0, worker="tcp://w:1", timed_out=True)
    assert row == {"status": "error", "error": "timed out after 5 s", "wall_s": 5.0, "worker": "tcp://w:1",
                   "metrics": {}, "timed_out": True}
    row = error_row("died")
    assert math.isnan(row["wall_s"]) and row["worker"] == f"local-{os.getpid()}" and set(row) == {
        "status", "error", "wall_s", "worker", "metrics"}
