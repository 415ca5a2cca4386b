"""The body-posture loop of the dynamic robot: hold the planned body height, roll and pitch.

Each leg's closed-loop controller tracks its foot in the body frame, so the
legs' geometry is held; what moves the body off its plan is the ground (the
contact's compression, slopes, a payload off-centre). The posture loop
measures the body's height, roll and pitch against the plan and shifts every
foot target along the body's z axis by

    dz_i = -(c_z + c_roll y_i - c_pitch x_i)

(``x_i, y_i`` the foot's planned position in the body frame), where each
correction ``c`` is a PI law of its error (planned minus sensed): the stance
feet push the body back, the swing feet carry the same shift so that they
land where the corrected body expects the ground. One law per axis: the
three axes are decoupled for feet spread about the body's centre.

Gain design (:func:`design_posture_gains`, python-control): the plant of
each axis is the leg's closed loop, a first-order lag ``K / (s + K)`` with
the leg's task-space gain ``K`` (1/s), sampled with a zero-order hold at the
communication step and a one-step measurement delay; the PI's zero sits a
quarter of the crossover below it, its gain puts the crossover at
``crossover_hz``, and the sampled loop is checked for at least
``phase_margin_deg`` of phase margin.

Units: m, rad, s.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import math
import os
import threading
from dataclasses import dataclass

import numpy as np

from cosim.errors import ConfigError


@dataclass(frozen=True)
class PostureGains:
    """The PI gains of the posture loop (the same on height, roll and pitch; dimensionless ratios of corrections).

    Attributes
    ----------
    kp : float
        Proportional gain, 1 (correction per error).
    ki : float
        Integral gain, 1/s.
    crossover_hz, phase_margin_deg : float
        The design's targets.
    achieved_crossover_hz, achieved_phase_margin_deg, gain_margin_db : float
        Measured on the sampled loop (python-control's ``margin``).
    """

    kp: float
    ki: float
    crossover_hz: float
    phase_margin_deg: float
    achieved_crossover_hz: float
    achieved_phase_margin_deg: float
    gain_margin_db: float

    def as_dict(self):
        """For summary.json."""
        return dict(self.__dict__)


def _design_file():
    from cosim.engine.compiled import cache_dir

    return os.path.join(cache_dir(), "posture_gains.json")


def _design_key(*args):
    # The design's inputs and this module's source: a change to the design makes a new entry.
    with open(__file__, "rb") as fh:
        source = hashlib.sha256(fh.read()).hexdigest()[:16]
    return json.dumps([source, *map(repr, args)])


@functools.lru_cache(maxsize=64)
def design_posture_gains(leg_gain, step, crossover_hz=1.0, phase_margin_deg=60.0):
    """PI gains of the posture loop: crossover and phase margin on the sampled loop (python-control).

    Cached per process on its (hashable) arguments, and on disk beside the compiled library
    (``posture_gains.json``, keyed by the arguments and this module's source): importing python-control
    costs seconds, and every dynamic walk asks for the same design.

    Parameters
    ----------
    leg_gain : float
        The leg controller's task-space gain K, 1/s (the foot follows its target as K / (s + K)).
    step : float
        Communication step, s.
    crossover_hz : float
        Loop crossover, Hz: well below the leg loop's (K / 2 pi = 4 Hz at the default K).
    phase_margin_deg : float
        The least phase margin accepted, deg.

    Returns
    -------
    PostureGains

    Raises
    ------
    ConfigError
        If the sampled loop has less phase margin (a crossover too close to the leg's).
    """
    key, path = _design_key(leg_gain, step, crossover_hz, phase_margin_deg), _design_file()
    try:
        with open(path, encoding="utf-8") as fh:
            known = json.load(fh)
        return PostureGains(**known[key])
    except (OSError, ValueError, KeyError, TypeError):
        pass
    gains = _design(leg_gain, step, crossover_hz, phase_margin_deg)
    try:
        known = {}
        with contextlib.suppress(OSError, ValueError):
            with open(path, encoding="utf-8") as fh:
                known = dict(json.load(fh))
        known[key] = gains.as_dict()
        os.makedirs(os.path.dirname(path), exist_ok=True)
        partial = f"{path}.{os.getpid()}-{threading.get_ident()}.partial"  # per process and thread
        with open(partial, "w", encoding="utf-8") as fh:
            json.dump(known, fh)
        os.replace(partial, path)  # atomic: a concurrent reader sees the old file or the new one
    except OSError:
        pass  # a read-only cache only costs the design again
    return gains


def _design(leg_gain, step, crossover_hz, phase_margin_deg):
    """:func:`design_posture_gains` without the caches."""
    import control

    wc = 2 * math.pi * crossover_hz
    # The PI's zero a quarter of the crossover below it (the classical placement: the integral removes the
    # steady sag, and costs 14 deg of phase at the crossover); the magnitude puts the crossover at wc.
    wi = wc / 4
    magnitude = math.hypot(wc, leg_gain) / leg_gain / math.hypot(1.0, wi / wc)
    kp, ki = magnitude, magnitude * wi
    # Checked on the sampled loop: leg lag held over the step, one step of measurement delay, PI (forward Euler).
    z = control.tf([1, 0], [1], step)
    plant = control.c2d(control.tf([leg_gain], [1, leg_gain]), step, "zoh") / z
    pi = kp + ki * step / (z - 1)
    gm, pm, _, wpc = control.margin(pi * plant)
    if not np.isfinite(pm) or pm < phase_margin_deg:
        raise ConfigError(f"posture loop: the sampled loop has {pm:.1f} deg of phase margin, less than "
                          f"{phase_margin_deg:g}; lower the crossover")
    return PostureGains(kp=float(kp), ki=float(ki), crossover_hz=crossover_hz, phase_margin_deg=phase_margin_deg,
                        achieved_crossover_hz=float(wpc / (2 * math.pi)), achieved_phase_margin_deg=float(pm),
                        gain_margin_db=float(20 * np.log10(gm)) if np.isfinite(gm) else float("inf"))


class PostureLoop:
    """The posture loop's state: three PI corrections (height m, roll rad, pitch rad)."""

    def __init__(self, gains, step):
        self.gains, self.step = gains, step
        self.integral = np.zeros(3)
        self.correction = np.zeros(3)

    def update(self, planned, sensed):
        """One step: ``planned`` and ``sensed`` are (z m, roll rad, pitch rad); returns the corrections (3,)."""
        error = np.asarray(planned, dtype=float) - np.asarray(sensed, dtype=float)
        self.integral += self.gains.ki * self.step * error
        self.correction = self.gains.kp * error + self.integral
        return self.correction

    def foot_shift(self, feet_body):
        """The shift of each foot target along the body's z, m, for feet at ``feet_body`` (shape (..., 3), body frame)."""
        c_z, c_roll, c_pitch = self.correction
        feet_body = np.asarray(feet_body, dtype=float)
        return -(c_z + c_roll * feet_body[..., 1] - c_pitch * feet_body[..., 0])
