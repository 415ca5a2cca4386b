"""An SSP run's feet: each leg component's foot position against time, with its target where it follows one."""

from __future__ import annotations

import numpy as np

from cosim.exchange.summary import foot_components, foot_targets
from cosim.figures.common import new_figure, save
from cosim.figures.hexapod import LEG_COLOURS
from cosim.units import MM_PER_M

#: Line styles by leg: legs that move alike (a tripod's three) are drawn on top of each other, so each also
#: has a dash pattern of its own.
STYLES = ("-", (0, (5, 2)), (0, (1, 1.5)), "-.", (0, (8, 2, 1, 2)), (0, (3, 1, 1, 1, 1, 1)))
#: The least span of an axis, mm: a foot that barely moves along it is shown still, not its rounding magnified.
MIN_SPAN_MM = 5.0


def feet_figure(structure, run, path, summary):
    """Foot x, y, z (mm, each leg's base frame) of every leg component against time; grey dashed: its target.

    Parameters
    ----------
    structure : cosim.exchange.ssp.SystemStructure
    run : EcosRun
        ``time`` (s) and ``values`` by ``component::connector`` (SI).
    path : str
        Output file; the format follows its extension.
    summary : dict
        :func:`cosim.exchange.summary.ssp_summary` of the run (its caption).
    """
    fig = new_figure(figsize=(11, 7.5), constrained_layout=True)
    axes = fig.subplots(3, 1, sharex=True)
    t = np.asarray(run.time)
    legs = [c for c in foot_components(structure) if f"{c.name}::foot_x" in run.values]
    targeted = False
    for n, c in enumerate(legs):
        colour, style = LEG_COLOURS[n % len(LEG_COLOURS)], STYLES[n % len(STYLES)]
        target = foot_targets(structure, c.name)
        for k, a in enumerate("xyz"):
            if target is not None and target[k] in run.values:
                targeted = True
                axes[k].plot(t, MM_PER_M * np.asarray(run.values[target[k]]), color="0.6", lw=2.5, ls=(0, (2, 2)),
                             zorder=1, label="target" if k == 0 and n == 0 else None)
            axes[k].plot(t, MM_PER_M * np.asarray(run.values[f"{c.name}::foot_{a}"]), color=colour, ls=style, lw=1.2,
                         zorder=2, label=c.name if k == 0 else None)
    for k, a in enumerate("xyz"):
        ax = axes[k]
        ax.set_ylabel(f"foot {a} [mm]")
        ax.grid(True, alpha=0.3)
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
        lo, hi = ax.get_ylim()
        if hi - lo < MIN_SPAN_MM:
            mid = 0.5 * (lo + hi)
            ax.set_ylim(mid - MIN_SPAN_MM / 2, mid + MIN_SPAN_MM / 2)
    axes[-1].set_xlabel("time [s]")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside right upper", fontsize=9)
    walk = summary.get("walk")
    extra = (f"\nthe walk's advance: planned {MM_PER_M * walk['planned_distance_m']:.1f} mm, from the stance feet "
             f"{MM_PER_M * walk['stance_distance_m']:.1f} mm" if walk else "")
    what = "grey dashed: the target its controller follows" if targeted else "no target among the recorded outputs"
    fig.suptitle(f"{summary['system']} in {summary['engine']}: each foot in its leg's base frame ({what}){extra}",
                 fontsize=10)
    save(fig, path, dpi=120)
