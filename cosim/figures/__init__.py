"""Every figure the project makes, built on :class:`matplotlib.figure.Figure` (no pyplot, no backend switch).

* :mod:`cosim.figures.common` -- a pyplot-free figure, saving, captions, the one equal-axes 3D helper;
* :mod:`cosim.figures.foot_path` -- a run's foot path against the desired one, and its tracking error;
* :mod:`cosim.figures.torques` -- a dynamic leg run's joint torques against the stall torque;
* :mod:`cosim.figures.leg` -- the leg drawn in 3D: one pose, stills of a run, the run as a GIF;
* :mod:`cosim.figures.gain` -- the gain design's Bode plot and target step;
* :mod:`cosim.figures.report` -- the report's figures, as PNG bytes;
* :mod:`cosim.figures.viewer` -- a run in an interactive 3D page (walk.html, leg.html), drawn by three.js.

The writers below are what :func:`cosim.engine.results.write_results` calls: each
is ``writer(results, target) -> list of file names``, writing through
``target(name) -> path`` into the same atomic output as the data, so a
figure that fails leaves no output at all. The submodules are imported
when a writer runs, so choosing writers costs no matplotlib import.
"""

from __future__ import annotations


def foot_path_writer(results, target):
    """foot_path.png and foot_path.svg (:func:`cosim.figures.foot_path.foot_path_figure`)."""
    from cosim.figures.foot_path import foot_path_figure

    names = ["foot_path.png", "foot_path.svg"]
    for name in names:
        foot_path_figure(results, target(name))
    return names


def torque_writer(results, target):
    """torques.png for a run with actuator torques (a dynamic leg); nothing for any other run."""
    from cosim.engine.results import has_torques

    if not has_torques(results):
        return []
    from cosim.figures.torques import torque_figure

    torque_figure(results, target("torques.png"))
    return ["torques.png"]


def leg_writer(results, target):
    """leg_stills.png (poses at several instants) and leg.gif (the run animated), from the FMU's outputs."""
    from cosim.figures.leg import animate, stills_figure

    stills_figure(results, target("leg_stills.png"))
    animate(results, target("leg.gif"))
    return ["leg_stills.png", "leg.gif"]


def leg_viewer_writer(results, target):
    """leg.html: the run in the interactive 3D viewer (:mod:`cosim.figures.viewer`, three.js)."""
    from cosim.figures.viewer import leg_viewer_writer as write

    return write(results, target)


def walk_writers():
    """The writers of a walk: one per figure (:data:`cosim.figures.hexapod.WALK_FIGURES`), then walk.html."""
    from cosim.figures.hexapod import WALK_FIGURES, figure_writer
    from cosim.figures.viewer import walk_viewer_writer

    return tuple(figure_writer(name, draw) for name, draw in WALK_FIGURES) + (walk_viewer_writer,)


def run_writers(plot=True, draw_leg=False):
    """The writers of a ``simulate`` run: foot path and torques with ``plot``; the leg (stills, GIF, leg.html) with ``draw_leg``.

    Returns
    -------
    tuple of callables
        For :func:`cosim.engine.results.write_results`.
    """
    return ((foot_path_writer, torque_writer) if plot else ()) + ((leg_writer, leg_viewer_writer) if draw_leg else ())
