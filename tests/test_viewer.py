"""The interactive 3D viewer (cosim.figures.viewer): pages opened in headless Chromium, read back against results.csv."""

import re

import numpy as np
import pytest
from PIL import Image

from cosim import figures
from cosim.engine import results
from cosim.figures import viewer
from cosim.jobs import runs, specs
from cosim.report import browser

FMU_TOL = 1e-9  # m: the page's feet against results.csv


def test_frames_are_every_stride_th_point_with_the_last():
    time = np.arange(8001) * 1e-3
    k = viewer.frame_indices(time, min_dt=0.01)
    assert k[0] == 0 and k[-1] == 8000 and len(k) == 801
    assert set(np.diff(k)) == {10}
    k = viewer.frame_indices(np.arange(1003) * 1e-3, min_dt=0.01)
    assert k[-1] == 1002 and set(np.diff(k[:-1])) == {10} and k[-1] - k[-2] == 2
    assert len(viewer.frame_indices(time, min_dt=1e-3, max_frames=1000)) <= 1001


def test_three_is_one_classic_script():
    src = viewer.three_source()
    # No module syntax left at the top level of any inlined file: the page loads it with a plain <script>.
    assert not re.search(r"^(import|export) ", src, re.M)
    assert "</script" not in src
    assert src.count("var THREE = ") == 1 and src.count("var OrbitControls = ") == 1


def test_missing_three_says_how_to_get_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(viewer, "VENDOR", str(tmp_path / "none"))
    assert viewer.walk_viewer_writer(None, lambda name: tmp_path / name) == []
    assert "tools/vendor_three.sh" in capsys.readouterr().err


@pytest.fixture(scope="module")
def walk_page(tmp_path_factory, dyn_fmu):
    """A one-cycle tripod walk of the dynamic leg: results.csv and walk.html."""
    out = tmp_path_factory.mktemp("walk")
    res = runs.walk_run(specs.WalkSpec(fmu=dyn_fmu, cycles=1.0))
    results.write_results(res, out, writers=(viewer.walk_viewer_writer,))
    return out, res


def _csv_feet(path, t, legs):
    """The feet at time ``t`` from results.csv (the row with that time), shape (legs, 3), m."""
    data = results.read_csv(path)
    k = np.flatnonzero(np.abs(data["time"] - t) < 1e-12)
    assert len(k) == 1, f"t = {t!r} s is no row of {path}"
    return np.array([[data[f"{p}foot_{a}"][k[0]] for a in "xyz"] for p in legs])


SIZE = "size=1100x600"  # the viewer's size in both the DOM dump and the screenshot


def _load(path, t, screenshot=None):
    run = browser.open_page(browser.page_url(path, f"t={t}&{SIZE}"), screenshot=screenshot)
    state = run.state()
    assert state is not None and state["ready"], run.console
    assert state["errors"] == [] and browser.console_errors(run) == []
    assert state["webgl"]
    return state


@pytest.mark.slow
def test_walk_page_shows_the_run_at_the_time_asked_and_its_feet_are_the_csvs(walk_page):
    out, res = walk_page
    page = out / "walk.html"
    assert page.stat().st_size < 5e6
    for t_asked in (0.0, 1.7351):
        state = _load(page, t_asked)
        t = state["t"]
        assert abs(t - t_asked) <= viewer.FRAME_DT / 2 + 1e-12  # the nearest frame
        feet = _csv_feet(out / "results.csv", t, [f"leg{i + 1}_" for i in range(6)])
        np.testing.assert_allclose(np.array(state["feet"]), feet, rtol=0, atol=FMU_TOL)


def _changed(a, b, threshold=24):
    """Pixels where two screenshots differ in any channel by more than ``threshold``: bool (H, W)."""
    return np.abs(a.astype(int) - b.astype(int)).max(axis=2) > threshold


@pytest.mark.slow
def test_screenshots_at_two_times_differ_where_the_legs_moved(walk_page, tmp_path):
    out, res = walk_page
    page = out / "walk.html"
    times = (0.15, 1.2)  # early and late in the first tripod's swing
    shots, states = [], []
    for t in times:
        png = tmp_path / f"t{t}.png"
        states.append(_load(page, t, screenshot=png))
        shots.append(np.asarray(Image.open(png).convert("RGB")))
    x0, y0, w, h = (int(round(v)) for v in states[0]["screen"]["canvas"])
    view = [s[y0:y0 + h, x0:x0 + w] for s in shots]
    diff = _changed(*view)
    assert diff.sum() > 2000, "the 3D view did not change between the two times"
    # Everything that moves lies in the box spanned by the legs' points (and the force arrows) at either time.
    pts = np.array([p for s in states for leg in s["screen"]["legs"] for p in leg]
                   + [p for s in states for p in s["screen"]["arrow_tips"]]) - [x0, y0]
    lo, hi = np.floor(pts.min(axis=0) - 25).astype(int), np.ceil(pts.max(axis=0) + 25).astype(int)
    inside = np.zeros_like(diff)
    inside[max(lo[1], 0):hi[1], max(lo[0], 0):hi[0]] = True
    assert diff[~inside].sum() <= 0.02 * diff.sum()
    # And each foot that moved on the screen left its old place and reached its new one.
    feet = [np.array([leg[3] for leg in s["screen"]["legs"]]) - [x0, y0] for s in states]
    moved = np.linalg.norm(feet[1] - feet[0], axis=1) > 12
    assert moved.sum() >= 3  # a tripod swung
    for i in np.flatnonzero(moved):
        for p in (feet[0][i], feet[1][i]):
            x, y = np.round(p).astype(int)
            assert diff[y - 4:y + 5, x - 4:x + 5].mean() > 0.3, f"leg{i + 1}'s foot at {p} did not change"


@pytest.mark.slow
def test_leg_page_of_a_simulate_run(leg_fmu, tmp_path):
    res = runs.simulate_run(specs.SimulateSpec(fmu=leg_fmu, scenario="step"))
    written = results.write_results(res, tmp_path, writers=(figures.leg_viewer_writer,))
    assert str(tmp_path / "leg.html") in written
    t_end = float(res.time[-1])
    state = _load(tmp_path / "leg.html", 0.5 * t_end)
    np.testing.assert_allclose(np.array(state["feet"]), _csv_feet(tmp_path / "results.csv", state["t"], [""]),
                               rtol=0, atol=FMU_TOL)


@pytest.mark.slow
def test_the_report_embeds_the_same_viewer(walk_page, tmp_path):
    from cosim.report import html, sections_hexapod

    out, res = walk_page
    body = sections_hexapod._viewer(res, "11", [0])
    assert 'id="viewer-11"' in body and "Figure 11.1" in body
    page = tmp_path / "report.html"
    page.write_text(html.page("report", "a section", [("The hexapod", body)]), encoding="utf-8")
    run = browser.open_page(browser.page_url(page, "t=0.5"))
    state = run.state("viewer-11")
    assert state is not None and state["ready"] and state["errors"] == [] and browser.console_errors(run) == []
    feet = _csv_feet(out / "results.csv", state["t"], [f"leg{i + 1}_" for i in range(6)])
    np.testing.assert_allclose(np.array(state["feet"]), feet, rtol=0, atol=FMU_TOL)
