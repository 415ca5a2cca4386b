"""Figures of the gain design (:mod:`cosim.design.gain`): the sampled loop's Bode plot and the target step."""

from __future__ import annotations

import math
import os

import numpy as np

from cosim.figures.common import new_figure


def bode_figure(design, path):
    """Bode plot of the designed loop K L_ii(e^{j w h}) per foot axis, with its margins.

    Parameters
    ----------
    design : cosim.design.gain.Design
    path : str or binary file
        Output; the format follows the extension (a file object: PNG).
    """
    h = design.step
    f = np.logspace(-2, math.log10(0.5 / h), 600)
    H = np.asarray(design.loop_unit(np.exp(2j * math.pi * f * h))) * design.gain
    fig = new_figure(figsize=(8, 7), constrained_layout=True)
    am, ap = fig.subplots(2, 1, sharex=True)
    # Line styles as well as colours: the axes' loops nearly coincide, and the page may be printed in grey.
    for i, color, ls in zip(range(3), ("tab:blue", "tab:orange", "tab:green"), ("-", "--", ":")):
        Hi = H[i, i]
        am.semilogx(f, 20 * np.log10(np.abs(Hi)), color=color, ls=ls, lw=1.6, label=f"{'xyz'[i]} axis")
        ap.semilogx(f, np.rad2deg(np.unwrap(np.angle(Hi))), color=color, ls=ls, lw=1.6, label=f"{'xyz'[i]} axis")
    am.axhline(0, color="k", lw=0.8)
    ap.axhline(-180, color="k", lw=0.8)
    for i in range(3):
        am.axvline(design.crossover_hz[i], color="grey", ls=":", lw=0.8)
    i = int(np.argmin(design.phase_margin_deg))
    ap.annotate(f"phase margin {design.phase_margin_deg[i]:.1f} deg\nat {design.crossover_hz[i]:.2f} Hz",
                xy=(design.crossover_hz[i], design.phase_margin_deg[i] - 180), xytext=(0.05, 0.2),
                textcoords="axes fraction", arrowprops={"arrowstyle": "->"}, fontsize=9)
    gm = design.gain_margin_db
    am.set_ylabel(r"$|K\,L(e^{j\omega h})|$ [dB]")
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel("frequency [Hz] (up to the Nyquist frequency 1/(2h))")
    am.set_title("loop gain, broken at the foot-position error")
    am.grid(True, which="both", alpha=0.3)
    ap.grid(True, which="both", alpha=0.3)
    am.legend(fontsize=8)
    ap.legend(fontsize=8)
    fig.suptitle(f"Bode plot of the sampled loop: {os.path.basename(design.fmu)} linearised at q0, "
                 f"ZOH at h = {1e3 * h:g} ms, K = {design.gain:.2f} 1/s\n"
                 f"crossover {design.crossover_hz.max():.2f} Hz, "
                 f"phase margin >= {design.phase_margin_deg.min():.1f} deg, "
                 f"gain margin >= {np.min(gm):.1f} dB", fontsize=10)
    fig.savefig(path, dpi=150)


def step_figure(design, comparison, path):
    """Predicted vs co-simulated foot response to a step of its target.

    Parameters
    ----------
    design : cosim.design.gain.Design
    comparison : dict
        From :func:`cosim.design.gain.compare_step` (with its arrays ``t``, ``y_predicted``, ``y_cosimulated``, m).
    path : str or binary file
        Output; the format follows the extension (a file object: PNG).
    """
    c = comparison
    fig = new_figure(figsize=(8, 4.8), constrained_layout=True)
    ax = fig.add_subplot()
    amp = 1e3 * c["amplitude_m"]
    ax.plot(c["t"], np.full_like(c["t"], amp), "k:", lw=1, label="target")
    ax.plot(c["t"], 1e3 * c["y_predicted"], "-", color="tab:blue", lw=2.5, alpha=0.6,
            label="predicted (linear sampled loop)")
    ax.plot(c["t"], 1e3 * c["y_cosimulated"], "--", color="tab:red", lw=1.2, label="co-simulated (FMU)")
    p, s = c["predicted"], c["cosimulated"]
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"foot displacement along {c['axis']} [mm]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"Step of the foot target by {amp:g} mm along {c['axis']}: rise time (10-90 %) "
                 f"{1e3 * p['rise_time_s']:.1f} ms predicted, {1e3 * s['rise_time_s']:.1f} ms co-simulated;\n"
                 f"overshoot {p['overshoot_percent']:.2f} % predicted, {s['overshoot_percent']:.2f} % co-simulated "
                 f"({os.path.basename(design.fmu)}, h = {1e3 * design.step:g} ms, K = {design.gain:.2f} 1/s)",
                 fontsize=9)
    fig.savefig(path, dpi=150)
