"""What every figure shares: a pyplot-free Figure, saving by extension, PNG bytes, a run's caption, 3D scaling.

Figures are built on :class:`matplotlib.figure.Figure` with an Agg canvas
attached, never on pyplot's global state: nothing here picks a backend, so
importing this package changes nothing for a program that has its own
display, and a figure is freed with its last reference (nothing to close).
"""

from __future__ import annotations

import io
import os

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: Resolution of the report's PNG figures, dots per inch.
REPORT_DPI = 130


def new_figure(**kwargs):
    """A :class:`~matplotlib.figure.Figure` with an Agg canvas (so it can render to pixels), no pyplot."""
    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def save(fig, path, dpi):
    """Write ``fig`` to ``path``; the format follows the extension (.png, .svg, .pdf; none, or a file object: PNG)."""
    ext = os.path.splitext(os.fspath(path))[1][1:] if isinstance(path, (str, os.PathLike)) else ""
    fig.savefig(path, dpi=dpi, format=ext or "png")


def png_bytes(fig, dpi=REPORT_DPI):
    """The figure as PNG bytes, by default at the report's resolution."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def drawn_png(draw, *args):
    """PNG bytes of ``draw(*args, file)``, for a figure function that writes to a path or file object."""
    buf = io.BytesIO()
    draw(*args, buf)
    return buf.getvalue()


def run_label(meta):
    """Scenario and controller of a run, from its ``meta`` dict."""
    return f"scenario '{meta.get('scenario')}', controller '{meta.get('controller')}'"


def fmu_label(meta):
    """The run's FMU: file name and the start of its SHA-256, from its ``meta`` dict."""
    return f"FMU {os.path.basename(str(meta.get('fmu')))} sha256 {str(meta.get('fmu_sha256'))[:12]}"


def run_caption(meta):
    """Scenario, controller and FMU of a run, on one line."""
    return f"{run_label(meta)}, {fmu_label(meta)}"


def equal_axes_3d(ax, pts, margin=0.0):
    """Equal scaling on the three axes of a 3D plot: one cube around the points.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
    pts : array_like, shape (..., 3)
        Points to enclose, in the axes' unit (mm in this project's figures).
    margin : float
        Extra room around the points as a fraction of the cube's half side.
    """
    pts = np.asarray(pts, dtype=float).reshape(-1, 3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c = (lo + hi) / 2
    r = max(float((hi - lo).max()) / 2 * (1 + margin), 1.0)
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))

