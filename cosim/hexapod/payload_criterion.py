"""When the dynamic robot carries its load: the rule a dynamic payload search judges each walk by.

Units: SI (s, m, rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.hexapod.dynamic_results import longest_run
from cosim.hexapod.robot_plant import JOINTS


@dataclass(frozen=True)
class PayloadCriterion:
    """When the dynamic robot carries its load: judged on the steady cycles (:meth:`DynamicWalkResults.steady_rows`).

    The robot carries when, over the steady cycles, no servo stays saturated longer than
    ``max_saturated_s`` at a stretch, the body stays within ``max_sag_m`` of its planned height and
    within ``max_tilt_rad`` of its planned roll and pitch (it does not tip), and no stance foot slips
    more than ``max_slip_m`` (over the whole walk). The start-up transient (the first cycle) and the
    stop are not judged: a payload is what the robot carries walking, not what it survives starting.
    """

    max_saturated_s: float = 0.02
    max_sag_m: float = 0.01
    max_tilt_rad: float = math.radians(10.0)
    max_slip_m: float = 0.005

    def rows(self, res):
        """The rows judged: the steady cycles."""
        return res.steady_rows()

    def __call__(self, res):
        """(carries, the (leg, joint) pairs saturated too long) of a :class:`DynamicWalkResults`."""
        rows = self.rows(res)
        h = res.meta["step"]
        saturated = []
        for i, name in enumerate(res.meta["leg_names"]):
            for j, joint in enumerate(JOINTS):
                if longest_run(res.outputs[i][f"sat_{j + 1}"][rows] > 0.5) * h > self.max_saturated_s:
                    saturated.append((name, joint))
        sag = np.abs(res.body[rows, 2] - res.body_actual[rows, 2]).max()
        tilt = np.abs(res.body[rows][:, [3, 4]] - res.body_actual[rows][:, [3, 4]]).max()
        carries = (not saturated and sag <= self.max_sag_m and tilt <= self.max_tilt_rad
                   and res.stance_slip().max() <= self.max_slip_m)
        return carries, saturated

    def as_dict(self):
        """For payload.json."""
        return dict(self.__dict__)
