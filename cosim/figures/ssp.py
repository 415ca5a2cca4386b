"""An SSP run's feet: each leg component's foot position against time, with its target where it follows one."""

from __future__ import annotations

import numpy as np

from cosim.exchange.summary import foot_components, foot_targets
from cosim.figures.common import new_figure, save
from cosim.figures.hexapod import LEG_COLOURS
from cosim.units import MM_PER_M


def feet_figure(structure, run, path, summary):
    """Foot x, y, z (mm, each leg's base frame) of every leg component against time; dashed: its target.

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
    for n, c in enumerate(legs):
        colour = LEG_COLOURS[n % len(LEG_COLOURS)]
        target = foot_targets(structure, c.name)
        for k, a in enumerate("xyz"):
            axes[k].plot(t, MM_PER_M * np.asarray(run.values[f"{c.name}::foot_{a}"]), color=colour, lw=1.1,
                         label=c.name if k == 0 else None)
            if target is not None and target[k] in run.values:
                axes[k].plot(t, MM_PER_M * np.asarray(run.values[target[k]]), "--", color=colour, lw=0.8, alpha=0.7,
                             label=f"{c.name} target" if k == 0 and n == 0 else None)
    for k, a in enumerate("xyz"):
        axes[k].set_ylabel(f"foot {a} [mm]")
        axes[k].grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(fontsize=7, ncol=min(len(legs) + 1, 7), loc="upper left")
    walk = summary.get("walk")
    extra = (f"; advance planned {MM_PER_M * walk['planned_distance_m']:.1f} mm, from the stance feet "
             f"{MM_PER_M * walk['stance_distance_m']:.1f} mm" if walk else "")
    fig.suptitle(f"{summary['system']} in {summary['engine']}: each foot in its leg's base frame "
                 f"(dashed: the target its controller follows){extra}", fontsize=9)
    save(fig, path, dpi=120)
