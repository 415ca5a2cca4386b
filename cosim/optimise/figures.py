"""Figures of an optimisation: how the best design improved trial by trial, and the Pareto front of two objectives."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cosim.optimise import search
from cosim.sweep.figures import shown


def _figure(**kwargs):
    fig = Figure(layout="constrained", **kwargs)
    FigureCanvasAgg(fig)
    return fig


def convergence_figure(opt, rows, path, robust=False):
    """The first objective of every trial (dots; infeasible designs and failed runs marked) and the best so far.

    Parameters
    ----------
    opt : cosim.optimise.spec.Optimisation
    rows : dict of int to dict
        The trial table's rows by trial number.
    path : str
        Output file; the format follows its extension.
    robust : bool
        The objective is each design's worst over the robust samples (the title says so).
    """
    from matplotlib.ticker import MaxNLocator

    o = opt.objectives[0]
    fig = _figure(figsize=(8, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    trials = sorted(rows)
    ok = [k for k in trials if rows[k]["status"] == "ok" and math.isfinite(rows[k][o.name])]
    y, label = shown(o.name, [rows[k][o.name] for k in ok])
    ax.plot(ok, y, "o", ms=4, color="tab:blue", alpha=0.6, label="a trial's design")
    best, so_far = [], None
    for v in y:
        so_far = v if so_far is None else (max(so_far, v) if o.direction == "max" else min(so_far, v))
        best.append(so_far)
    ax.step(ok, best, where="post", color="tab:red", lw=2, label=f"best so far ({o.direction})")
    for status, marker, colour in (("infeasible", "x", "0.4"), ("error", "v", "tab:orange")):
        ks = [k for k in trials if rows[k]["status"] == status]
        if ks:
            lo = ax.get_ylim()[0] if len(y) else 0.0
            ax.plot(ks, [lo] * len(ks), marker, color=colour, ls="none",
                    label=f"{'cannot be built or walked' if status == 'infeasible' else 'run failed'} ({len(ks)})")
    for b in range(1, math.ceil(opt.budget / opt.batch)):
        ax.axvline(b * opt.batch - 0.5, color="0.7", lw=0.8, ls=":", zorder=0)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel(f"trial (batches of {opt.batch}, dotted lines)")
    ax.set_ylabel(label)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    worst = f", each design's worst of {opt.robust_n} samples" if robust else ""
    ax.set_title(f"{label} by trial ({opt.command}{worst}): {opt.sampler} sampler, seed {opt.seed}, "
                 f"{len(trials)} trials", fontsize=10)
    fig.savefig(path, dpi=120)


def pareto_figure(opt, rows, front, path):
    """The first two objectives of every complete trial, the non-dominated ones joined (the Pareto front)."""
    a, b = opt.objectives[:2]
    fig = _figure(figsize=(7, 5.5))
    ax = fig.add_subplot(1, 1, 1)
    ok = [r for r in rows.values() if r["status"] == "ok"]
    x, xlabel = shown(a.name, [r[a.name] for r in ok])
    y, ylabel = shown(b.name, [r[b.name] for r in ok])
    ax.plot(x, y, "o", ms=4, color="0.6", label="a trial's design")
    fx, _ = shown(a.name, [r[a.name] for r in front])
    fy, _ = shown(b.name, [r[b.name] for r in front])
    order = np.argsort(fx)
    ax.plot(np.asarray(fx)[order], np.asarray(fy)[order], "o-", ms=6, color="tab:red",
            label=f"non-dominated ({len(front)})")
    ax.set_xlabel(f"{xlabel}, {a.direction}")
    ax.set_ylabel(f"{ylabel}, {b.direction}")
    ax.grid(True, alpha=0.3)
    pick = search.best(opt, rows)  # the design best.json calls best: the front's best by the first objective
    if pick is not None:
        px, _ = shown(a.name, [pick[a.name]])
        py, _ = shown(b.name, [pick[b.name]])
        ax.plot(px, py, "*", ms=14, color="tab:blue", label=f"best by {a.name} (trial {pick['trial']})")
    ax.legend(fontsize=8)
    ax.set_title(f"{opt.command}: the designs of {len(rows)} trials and their Pareto front", fontsize=10)
    fig.savefig(path, dpi=120)
