"""Figures of a sweep: each metric over the swept parameters, and the best designs.

One parameter: the metric against it. Two: a heat map when the points form
a full grid, else a scatter coloured by the metric. More: a scatter matrix
(each pair of parameters, coloured by the metric). Figures are built on
:class:`matplotlib.figure.Figure`; no backend is chosen here.
Lengths read in mm, as a person reads them; the table stays in SI.
"""

from __future__ import annotations

import math

import numpy as np

#: Suffix of a column name -> (factor, unit shown) for axes a person reads.
_SHOWN = (("_m3", 1e9, "mm³"), ("_mm", 1.0, "mm"), ("_m", 1e3, "mm"), ("_rad_s", 1.0, "rad/s"), ("_s", 1.0, "s"),
          ("_kg", 1.0, "kg"), ("_Nm", 1.0, "N·m"), ("_N", 1.0, "N"), ("_J", 1.0, "J"), ("_percent", 1.0, "%"))
#: Parameters that are link lengths in m (one value of --lengths).
_LENGTHS = ("L1", "L2", "L3")


def shown(name, values):
    """``values`` (SI) in the unit a person reads, and the axis label."""
    v = np.asarray(values, dtype=float)
    if name in _LENGTHS:
        return v * 1e3, f"{name} (mm)"
    for suffix, factor, unit in _SHOWN:
        if name.endswith(suffix):
            return v * factor, f"{name.removesuffix(suffix)} ({unit})"
    if name.endswith("cost_of_transport"):  # a pure number: the servos' work over weight times distance
        return v, f"{name.removesuffix('cost_of_transport').replace('_', ' ')}cost of transport (E / m g d)"
    return v, name


def _norm(z):
    """A log colour scale for a positive metric spanning more than three decades (errors), else linear."""
    from matplotlib.colors import LogNorm

    z = np.asarray(z, dtype=float)
    z = z[np.isfinite(z)]
    if z.size and np.all(z > 0) and z.max() / z.min() > 1e3:
        return LogNorm(vmin=z.min(), vmax=z.max())
    return None


def _numeric(rows, name):
    """Column ``name`` as floats; a string column as category codes with their labels."""
    vals = [r[name] for r in rows]
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
        return np.array(vals, dtype=float), None
    labels = sorted({str(v) for v in vals})
    return np.array([labels.index(str(v)) for v in vals], dtype=float), labels


def metric_figure(rows, params, metric):
    """One metric over the swept parameters.

    Parameters
    ----------
    rows : list of dict
        The sweep's rows (``status`` ok only are drawn).
    params : list of str
        Swept parameter names (columns of ``rows``).
    metric : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    ok = [r for r in rows if r["status"] == "ok" and not math.isnan(r[metric])]
    z, zlabel = shown(metric, [r[metric] for r in ok])
    if len(params) == 1:
        fig = Figure(figsize=(6, 4), layout="constrained")
        ax = fig.add_subplot()
        x, labels = _numeric(ok, params[0])
        xs, xlabel = shown(params[0], x) if labels is None else (x, params[0])
        order = np.argsort(xs, kind="stable")
        ax.plot(xs[order], z[order], "o-")
        _ticks(ax.xaxis, labels)
        ax.set(xlabel=xlabel, ylabel=zlabel, title=zlabel)
        ax.grid(True, alpha=0.3)
        return fig
    if len(params) == 2:
        fig = Figure(figsize=(6.4, 5), layout="constrained")
        ax = fig.add_subplot()
        _pair(fig, ax, ok, params[0], params[1], z, zlabel, colorbar=True)
        ax.set_title(zlabel)
        return fig
    n = len(params)
    # The lower triangle and the diagonal only (the upper one mirrors it); no constrained
    # layout, which costs seconds on a grid of axes.
    fig = Figure(figsize=(2.2 * n + 1.2, 2.2 * n))
    axes = fig.subplots(n, n, squeeze=False)
    fig.subplots_adjust(left=0.09, right=0.86, bottom=0.08, top=0.93, wspace=0.08, hspace=0.08)
    mappable = None
    for i, pi in enumerate(params):
        for j, pj in enumerate(params):
            ax = axes[i, j]
            if j > i:
                ax.set_visible(False)
                continue
            if i == j:
                x, labels = _numeric(ok, pj)
                xs = shown(pj, x)[0] if labels is None else x
                ax.plot(xs, z, ".", ms=4)
                _ticks(ax.xaxis, labels)
                ax.yaxis.tick_right()
                if _norm(z) is not None:
                    ax.set_yscale("log")
            else:
                mappable = _scatter(ax, ok, pj, pi, z)
            if i == n - 1:
                ax.set_xlabel(_label(ok, pj))
            else:
                ax.tick_params(labelbottom=False)
            if j == 0 and i != j:
                ax.set_ylabel(_label(ok, pi))
            elif i != j:
                ax.tick_params(labelleft=False)
    if mappable is not None:
        fig.colorbar(mappable, cax=fig.add_axes((0.89, 0.2, 0.02, 0.6)), label=zlabel)
    fig.suptitle(f"{zlabel} over the swept parameters (diagonal: {zlabel} itself)")
    return fig


def _label(rows, name):
    x, labels = _numeric(rows, name)
    return shown(name, x)[1] if labels is None else name


def _ticks(axis, labels):
    if labels is not None:
        axis.set_ticks(range(len(labels)), labels)


def _scatter(ax, rows, px, py, z):
    x, lx = _numeric(rows, px)
    y, ly = _numeric(rows, py)
    xs = shown(px, x)[0] if lx is None else x
    ys = shown(py, y)[0] if ly is None else y
    m = ax.scatter(xs, ys, c=z, s=18, cmap="viridis", norm=_norm(z))
    _ticks(ax.xaxis, lx)
    _ticks(ax.yaxis, ly)
    return m


def _pair(fig, ax, rows, px, py, z, zlabel, colorbar):
    x, lx = _numeric(rows, px)
    y, ly = _numeric(rows, py)
    xs, xlabel = shown(px, x) if lx is None else (x, px)
    ys, ylabel = shown(py, y) if ly is None else (y, py)
    ux, uy = np.unique(xs), np.unique(ys)
    grid = len(ux) * len(uy) == len(rows) and len({(a, b) for a, b in zip(xs, ys)}) == len(rows)
    if grid and len(ux) > 1 and len(uy) > 1:
        Z = np.full((len(uy), len(ux)), np.nan)
        Z[np.searchsorted(uy, ys), np.searchsorted(ux, xs)] = z
        m = ax.pcolormesh(_edges(ux), _edges(uy), Z, cmap="viridis", shading="flat", norm=_norm(z))
        if len(ux) * len(uy) <= 120:
            for (iy, ix), v in np.ndenumerate(Z):
                ax.text(ux[ix], uy[iy], f"{v:.3g}", ha="center", va="center", fontsize=7, color="w")
    else:
        m = ax.scatter(xs, ys, c=z, s=30, cmap="viridis", norm=_norm(z))
    _ticks(ax.xaxis, lx)
    _ticks(ax.yaxis, ly)
    ax.set(xlabel=xlabel, ylabel=ylabel)
    if colorbar:
        fig.colorbar(m, ax=ax, label=zlabel)


def _edges(u):
    if len(u) == 1:
        return np.array([u[0] - 0.5, u[0] + 0.5])
    mid = (u[1:] + u[:-1]) / 2
    return np.concatenate([[2 * u[0] - mid[0]], mid, [2 * u[-1] - mid[-1]]])


def best_figure(best, params, objective, goal):
    """The best designs as bars of the objective, each labelled with its parameters.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 0.45 * len(best) + 1.5), layout="constrained")
    ax = fig.add_subplot()
    z, zlabel = shown(objective, [r[objective] for r in best])
    labels = []
    for r in best:
        parts = []
        for p in params:
            v = r[p]
            if isinstance(v, float):
                vs, lab = shown(p, [v])
                unit = lab[len(p):].strip(" ()")
                parts.append(f"{p} {vs[0]:.4g}{(' ' + unit) if unit else ''}")
            else:
                parts.append(f"{p} {v}")
        labels.append(f"point {r['point']}: " + ", ".join(parts))
    y = np.arange(len(best))[::-1]
    ax.barh(y, z)
    ax.set_yticks(y, labels, fontsize=8)
    which = "smallest" if goal == "min" else "largest"
    ax.set(xlabel=zlabel, title=f"best {len(best)} designs by {objective} ({which})")
    return fig


def write_figures(rows, params, metrics, target, objective=None, goal="min", best=()):
    """Write ``metric_NAME.png`` for every metric that varies, and ``best.png``; return the names written.

    ``target(name)`` gives the path to write ``name`` to (see
    :func:`cosim.engine.results.atomic_outputs`).
    """
    written = []
    ok = [r for r in rows if r["status"] == "ok"]
    for m in metrics:
        vals = np.array([r[m] for r in ok], dtype=float)
        vals = vals[np.isfinite(vals)]
        if vals.size < 2 or np.all(vals == vals[0]):
            continue  # a constant (steps, step size) says nothing about the design
        name = f"metric_{m.replace('.', '_')}.png"
        metric_figure(rows, params, m).savefig(target(name), dpi=110)
        written.append(name)
    if best and objective:
        best_figure(list(best), params, objective, goal).savefig(target("best.png"), dpi=110)
        written.append("best.png")
    return written
