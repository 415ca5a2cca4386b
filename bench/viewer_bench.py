"""The 3D viewer page of ``make walk`` (cosim.figures.viewer): its size, and how soon headless Chromium draws it.

The 3-cycle tripod walk (``make walk``'s default) is run once; its walk.html is
written to a temporary directory and opened ``repeats`` times in headless
Chromium (cosim.report.browser). The first-frame time is the page's own
``performance.now()`` when its first frame was drawn: from the start of the
navigation to the robot drawn, three.js parsed and the data decoded on the way.
The browser's whole run (start-up, load, DOM dump, exit) is given beside it.
Goals (issue 21): page at most 5 MB, first frame under 2 s.
"""

from __future__ import annotations

import os
import tempfile

from cosim.engine import results
from cosim.figures import viewer
from cosim.jobs import runs, specs
from cosim.report import browser

GOAL_MB = 5.0
GOAL_FIRST_FRAME_S = 2.0


def measure_viewer(fmu_path, repeats, log):
    """Size (MB) and first-frame time (s, per repeat) of the 3-cycle tripod walk's walk.html; {"failed": ...} on failure."""
    from cosim.errors import CosimError

    try:
        res = runs.walk_run(specs.WalkSpec(fmu=fmu_path, gait="tripod", cycles=3.0))
        with tempfile.TemporaryDirectory(prefix="bench-viewer-") as tmp:
            results.write_results(res, tmp, writers=(viewer.walk_viewer_writer,))
            page = os.path.join(tmp, "walk.html")
            if not os.path.isfile(page):
                return {"failed": "no walk.html (three.js not vendored: bash tools/vendor_three.sh)"}
            size = os.path.getsize(page)
            first, wall, errors = [], [], []
            for i in range(repeats):
                run = browser.open_page(browser.page_url(page))
                state = run.state() or {}
                errors += state.get("errors", []) + browser.console_errors(run)
                if state.get("ready"):
                    first.append(1e-3 * state["first_frame_ms"])
                wall.append(run.seconds)
                log(f"bench: viewer page {i + 1}/{repeats}: first frame {first[-1] if first else float('nan'):.2f} s, "
                    f"browser {run.seconds:.2f} s")
    except CosimError as exc:
        return {"failed": str(exc)}
    return {"page_mb": size / 1e6, "frames": int(state.get("frames", 0)), "steps": len(res.time) - 1,
            "first_frame_s": first, "browser_s": wall, "errors": errors,
            "goal_page_mb": GOAL_MB, "goal_first_frame_s": GOAL_FIRST_FRAME_S}


def lines(v, stats, fmt):
    """The bench table's lines for :func:`measure_viewer`'s result ``v``."""
    if "failed" in v:
        return [f"3D viewer page (walk.html): not measured: {v['failed']}"]
    s, w = stats(v["first_frame_s"]), stats(v["browser_s"])
    ok_size = "met" if v["page_mb"] <= v["goal_page_mb"] else "NOT met"
    ok_time = "met" if s["median"] is not None and s["median"] < v["goal_first_frame_s"] else "NOT met"
    return [
        f"3D viewer page, 3-cycle tripod walk (walk.html, {v['frames']} frames of {v['steps']} steps):",
        f"  page size {v['page_mb']:.2f} MB   goal <= {v['goal_page_mb']:g} MB: {ok_size}",
        f"  headless Chromium, load to first frame drawn (s)  median {fmt(s['median'])}  min {fmt(s['min'])}  "
        f"max {fmt(s['max'])}   goal < {v['goal_first_frame_s']:g} s: {ok_time}",
        f"  the browser's whole run (start, load, exit; s)    median {fmt(w['median'])}; "
        f"console errors: {len(v['errors'])}",
    ]
