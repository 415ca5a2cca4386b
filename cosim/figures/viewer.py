"""The interactive 3D viewer: one self-contained HTML page per run (walk.html, leg.html), drawn by three.js.

The page holds everything it needs: three.js (vendored by ``tools/vendor_three.sh``
from the npm registry, inlined, nothing from a CDN), the viewer's own script
(``viewer.js``, package data) and the run's data. It opens from disk, offline.

What the page draws comes from the run's outputs, not from kinematics redone in
the browser: every leg's hip, knee, ankle and foot per frame (the FMU's outputs
carried into the world, :attr:`cosim.hexapod.walk.WalkResults.joints`), the body
through the hips, the support polygon (:func:`cosim.hexapod.stability.support_polygon`),
the centre of mass's ground projection, the feet's forces, and beside the 3D view
plots over time (gait diagram, stability margin, servo torques) with a cursor.

Data: positions and times as little-endian float64 (base64), so the page's
read-back of a foot equals ``results.csv`` to the last bit; forces, torques and
plot curves as float32 (drawing only). A frame is every ``stride``-th
communication point, at least :data:`FRAME_DT` apart and at most
:data:`MAX_FRAMES` in all; the last point is always a frame.

The page's URL fragment sets the time (``walk.html#t=1.5`` shows the frame
nearest 1.5 s). After each drawn frame the page writes its state (time, frame,
the feet as drawn, any script error, the time to its first frame) as JSON into
the element ``#viewer-state``, which a headless browser's ``--dump-dom`` reads.

Lengths in the data are m (SI); the scene is drawn in mm.
"""

from __future__ import annotations

import base64
import json
import math
import os
import re
import sys

import numpy as np

from cosim.errors import CosimError

HERE = os.path.dirname(os.path.abspath(__file__))
#: Where ``tools/vendor_three.sh`` puts three.js (git-ignored).
VENDOR = os.path.join(HERE, "vendor", "three")
#: The three.js release the viewer is written against (``tools/vendor_three.sh`` fetches it).
THREE_VERSION = "0.187.0"
#: Shortest time between two frames of a page, s: a display shows at most ~60 frames per second.
FRAME_DT = 0.01
#: Most frames in one page (longer runs get a larger stride).
MAX_FRAMES = 4000
#: One colour per leg, in robot-file order (matplotlib's tab10, as the PNG figures).
LEG_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
JOINTS = ("hip", "knee", "ankle")


# --- three.js, inlined -------------------------------------------------------------------------------

def _read(name, directory):
    path = os.path.join(directory, name)
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except OSError:
        raise CosimError(f"three.js not found ({path}): run 'make setup' or 'bash tools/vendor_three.sh' "
                         f"(fetches three@{THREE_VERSION} with npm)") from None


_EXPORT = re.compile(r"^export \{([^}]*)\};\n?", re.M)
_IMPORT = re.compile(r"^import \{([^}]*)\} from '([^']+)';\n?", re.M)
_REEXPORT = re.compile(r"^export \{([^}]*)\} from '([^']+)';\n?", re.M)


def _names(listing):
    names = [n.strip() for n in listing.split(",") if n.strip()]
    if any(" " in n for n in names):
        # An aliased name ("a as b") would need a rename; this release has none.
        raise CosimError(f"three.js {THREE_VERSION}'s module layout changed (an aliased export); "
                         "update cosim/figures/viewer.py for it")
    return names


def three_source(directory=VENDOR):
    """three.js and its OrbitControls as one classic script that defines ``THREE`` and ``OrbitControls``.

    The npm package ships ES modules only (``three.module.js`` importing
    ``three.core.js``); an ES module cannot be inlined into a page opened from
    disk with its imports intact, so each file's body runs in its own function
    scope, its imports read from the object the other returns.

    Returns
    -------
    str
        JavaScript, about 2.2 MB.
    """
    core = _read("three.core.js", directory)
    module = _read("three.module.js", directory)
    orbit = _read("OrbitControls.js", directory)
    version = json.loads(_read("package.json", directory)).get("version")
    if version != THREE_VERSION:
        raise CosimError(f"three.js {version} in {directory}, the viewer needs {THREE_VERSION}: "
                         "run 'bash tools/vendor_three.sh'")

    core_exports = _names(_EXPORT.findall(core)[-1])
    core = _EXPORT.sub("", core)
    imports = [_names(m[0]) for m in _IMPORT.findall(module) if m[1] == "./three.core.js"]
    reexports = [_names(m[0]) for m in _REEXPORT.findall(module) if m[1] == "./three.core.js"]
    module = _REEXPORT.sub("", _IMPORT.sub("", module))
    own = _names(_EXPORT.findall(module)[-1])
    module = _EXPORT.sub("", module)
    orbit_imports = _names(_IMPORT.findall(orbit)[0][0])
    orbit = _EXPORT.sub("", _IMPORT.sub("", orbit))
    imported = sorted({n for names in imports for n in names})
    passed = sorted({n for names in reexports for n in names})
    return (
        f"/* three.js {THREE_VERSION} (MIT, https://threejs.org), from the npm registry, inlined by "
        "cosim/figures/viewer.py */\n"
        "var THREE = (function () {\n\"use strict\";\n"
        f"var core = (function () {{\n{core}\nreturn {{{', '.join(core_exports)}}};\n}})();\n"
        "return (function () {\n"
        f"const {{{', '.join(imported)}}} = core;\n{module}\n"
        f"return Object.assign({{{', '.join(f'{n}: core.{n}' for n in passed)}}}, {{{', '.join(own)}}});\n"
        "})();\n})();\n"
        "var OrbitControls = (function () {\n\"use strict\";\n"
        f"const {{{', '.join(orbit_imports)}}} = THREE;\n{orbit}\nreturn OrbitControls;\n}})();\n"
    )


# --- the run's data ----------------------------------------------------------------------------------

def frame_indices(time, min_dt=FRAME_DT, max_frames=MAX_FRAMES):
    """Indices of the points a page shows: every ``stride``-th, the last always included.

    Parameters
    ----------
    time : 1D array, shape (N,), s
    min_dt : float
        Shortest time between frames, s.
    max_frames : int

    Returns
    -------
    1D int array
    """
    n = len(time)
    step = float(time[1] - time[0]) if n > 1 else 1.0
    stride = max(1, int(round(min_dt / step)), math.ceil(n / max_frames))
    k = np.arange(0, n, stride)
    return k if k[-1] == n - 1 else np.append(k, n - 1)


#: The page's array types: its name in the data -> numpy's little-endian dtype (viewer.js decodes each).
DTYPES = {"f64": "<f8", "f32": "<f4", "u8": "u1"}


def _array(a, dtype):
    """``a`` for the page: its bytes as ``dtype`` (a key of :data:`DTYPES`) in base64, row-major, and its shape."""
    raw = np.ascontiguousarray(a, dtype=DTYPES[dtype]).tobytes()
    return {"dtype": dtype, "shape": list(np.shape(a)), "b64": base64.b64encode(raw).decode()}


def _f64(a):
    return _array(a, "f64")


def _f32(a):
    return _array(a, "f32")


def _u8(a):
    return _array(a, "u8")


def _series(name, values, colour, dash=False):
    return {"name": name, "values": _f32(values), "colour": colour, "dash": dash}


def walk_data(res, min_dt=FRAME_DT, max_frames=MAX_FRAMES):
    """The page's data for a walk (:class:`cosim.hexapod.walk.WalkResults`), as a JSON-ready dict."""
    from cosim.hexapod.stability import support_polygon

    k = frame_indices(res.time, min_dt, max_frames)
    n_legs = res.joints.shape[0]
    # Support polygons, padded to one per leg with NaN (a polygon has at most one vertex per foot).
    poly = np.full((len(k), n_legs, 2), np.nan)
    for j, kk in enumerate(k):
        p = support_polygon(res.foot[res.stance[kk], kk])
        poly[j, :len(p)] = p
    names = res.meta["leg_names"]
    m = res.meta
    c = m["command"]
    plots = [{"title": "Gait: feet on the ground", "kind": "bars", "unit": "",
              "rows": [f"leg{i + 1} {n}" for i, n in enumerate(names)]},
             {"title": "Stability margin (mm)", "kind": "lines", "unit": "mm",
              "series": [_series("margin", 1e3 * res.margin[k], "#1f77b4")]}]
    tau = [[res.outputs[i].get(f"tau_{j}") for j in (1, 2, 3)] for i in range(n_legs)]
    if all(t is not None for row in tau for t in row):
        stall = m.get("stall_torque_Nm")
        for j, joint in enumerate(JOINTS):
            series = [_series(f"leg{i + 1}", np.asarray(tau[i][j])[k], LEG_COLOURS[i % 6]) for i in range(n_legs)]
            if stall:
                series += [_series("stall", np.full(len(k), s), "#000000", dash=True) for s in (stall[j], -stall[j])]
            plots.append({"title": f"{joint} servo torque (N m)", "kind": "lines", "unit": "N m", "series": series})
    forces = None if res.forces is None else _f32(np.transpose(res.forces[:, k], (1, 0, 2)))
    return {
        "kind": "walk",
        "title": f"Hexapod walk: {m['gait']['name']} gait",
        "caption": (f"{m['gait']['name']} gait, {1e3 * c['speed']:g} mm/s at {math.degrees(c['heading']):g} deg, "
                    f"yaw rate {math.degrees(c['yaw_rate']):g} deg/s, step {1e3 * m['step']:g} ms, "
                    f"FMU {os.path.basename(str(m['fmu']))}; {len(k)} of its {len(res.time)} points drawn"),
        "legs": [f"leg{i + 1} {n}" for i, n in enumerate(names)],
        "colours": [LEG_COLOURS[i % 6] for i in range(n_legs)],
        "body_order": [0, 1, 2, 5, 4, 3] if n_legs == 6 else list(range(n_legs)),
        "t": _f64(res.time[k]),
        # (frames, legs, [hip, knee, ankle, foot], xyz), m: the FMUs' outputs in the world.
        "points": _f64(np.transpose(res.joints[:, k], (1, 0, 2, 3))),
        "stance": _u8(res.stance[k]),
        "com": _f64(res.com[k]),
        "polygon": _f32(poly),
        "forces": forces,
        "plots": plots,
    }


def leg_data(results, min_dt=FRAME_DT, max_frames=MAX_FRAMES):
    """The page's data for one leg's run (:class:`cosim.engine.results.Results`): a walk of one leg in its base frame."""
    from cosim.engine.results import has_torques

    k = frame_indices(results.time, min_dt, max_frames)
    n = len(results.time)
    pts = np.stack([np.zeros((n, 3)), results.knee, results.ankle, results.foot], axis=1)[k, None]
    plots = [{"title": "Foot tracking error (mm)", "kind": "lines", "unit": "mm",
              "series": [_series("|foot - foot_des|", 1e3 * results.error[k], "#d62728")]},
             {"title": "Joint angles (deg)", "kind": "lines", "unit": "deg",
              "series": [_series(f"q{j + 1} {name}", np.degrees(results.q[k, j]), LEG_COLOURS[j])
                         for j, name in enumerate(JOINTS)]}]
    if has_torques(results):
        plots.append({"title": "Joint torques (N m)", "kind": "lines", "unit": "N m",
                      "series": [_series(f"tau{j} {name}", results.outputs[f"tau_{j}"][k], LEG_COLOURS[j - 1])
                                 for j, name in zip((1, 2, 3), JOINTS)]})
    m = results.meta
    return {
        "kind": "leg",
        "title": f"Leg run: {m.get('scenario', 'run')}",
        "caption": (f"scenario {m.get('scenario')}, controller {m.get('controller')}, step {1e3 * m['step']:g} ms, "
                    f"FMU {os.path.basename(str(m.get('fmu', '')))}; {len(k)} of its {n} points drawn; base frame"),
        "legs": ["leg"],
        "colours": [LEG_COLOURS[0]],
        "body_order": [],
        "t": _f64(results.time[k]),
        "points": _f64(pts),
        "foot_des": _f64(results.foot_des[k]),
        "ground_z": float(results.foot[:, 2].min()),
        "plots": plots,
    }


# --- the page ----------------------------------------------------------------------------------------

def _script(name):
    with open(os.path.join(HERE, name), encoding="utf-8") as f:
        return f.read()


def _json(data):
    # Inside <script type="application/json">: only "</" could end the element early.
    return json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


def fragment(data, element_id="viewer", library=True, height=None):
    """The viewer as an HTML fragment for a page of its own or inside another (the report).

    Parameters
    ----------
    data : dict
        :func:`walk_data` or :func:`leg_data`.
    element_id : str
        The id of the viewer's element; two viewers on one page need two ids.
    library : bool
        Include three.js (once per page).
    height : str, optional
        The viewer's CSS height inside another page (e.g. ``"560px"``); a page of its own fills the window.
    """
    lib = f"<script>\n{three_source()}</script>\n" if library else ""
    style = f' style="height: {height}"' if height else ""
    return (f'<div class="cosim-viewer" id="{element_id}"{style}></div>\n'
            f'<script type="application/json" id="{element_id}-data">{_json(data)}</script>\n'
            f"{lib}<script>\n{_script('viewer.js')}\ncosimViewer(\"{element_id}\");\n</script>\n")


def page(data):
    """The whole page: a self-contained HTML document of the viewer alone."""
    title = data["title"].replace("&", "&amp;").replace("<", "&lt;")
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{title}</title>\n"
            "<style>html, body { margin: 0; height: 100%; font: 13px system-ui, sans-serif; }"
            " .cosim-viewer { height: 100vh; }</style>\n"
            f"</head>\n<body>\n{fragment(data)}</body>\n</html>\n")


def _write(text, path):
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def available():
    """Whether three.js is vendored; if not, say once on stderr how to get it (the run's other files stand)."""
    if os.path.isfile(os.path.join(VENDOR, "package.json")):
        return True
    print(f"note: no 3D viewer page written: three.js is not in {VENDOR}; run 'make setup' or "
          "'bash tools/vendor_three.sh'", file=sys.stderr)
    return False


def walk_viewer_writer(res, target):
    """walk.html, the walk in the interactive viewer; a writer for :func:`cosim.engine.results.write_results`."""
    if not available():
        return []
    _write(page(walk_data(res)), target("walk.html"))
    return ["walk.html"]


def leg_viewer_writer(results, target):
    """leg.html, one leg's run in the interactive viewer; a writer for :func:`cosim.engine.results.write_results`."""
    if not available():
        return []
    _write(page(leg_data(results)), target("leg.html"))
    return ["leg.html"]


# What a progress bar over the writers shows while each runs (cosim.jobs.progress.counted).
walk_viewer_writer.label = "walk.html"
leg_viewer_writer.label = "leg.html"
