"""The ground of the dynamic robot: friction, stiffness and slope, and a walk plan turned onto an inclined plane.

Units: SI (m, rad, N/m).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from cosim import tables


@dataclass(frozen=True)
class Ground:
    """The ground and contact of a dynamic walk (see HexapodLeg.RobotDynamic).

    Attributes
    ----------
    mu : float
        Coulomb friction coefficient.
    slope : tuple of 2 floats
        Inclination about the world x and y axes, rad (normal ``Rot_y(slope_y) Rot_x(slope_x) e_z``).
    stiffness : float
        Normal stiffness per foot, N/m.
    """

    mu: float = tables.CONTACT.mu
    slope: tuple = (0.0, 0.0)
    stiffness: float = tables.CONTACT.stiffness

    def start_values(self):
        """The FMU parameters, by name."""
        return {"mu": self.mu, "slope_x": self.slope[0], "slope_y": self.slope[1], "k_contact": self.stiffness}


def quaternion(roll, pitch, yaw):
    """The unit quaternion (w, x, y, z) of ``Rot_z(yaw) Rot_y(pitch) Rot_x(roll)``."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def ground_rotation(slope):
    """The ground's rotation ``Rot_y(slope_y) Rot_x(slope_x)`` (its third column is the ground normal), shape (3, 3)."""
    cx, sx = math.cos(slope[0]), math.sin(slope[0])
    cy, sy = math.cos(slope[1]), math.sin(slope[1])
    return np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]]) @ np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx],
                                                                                  [0.0, sx, cx]])


def on_ground(plan, slope):
    """The plan walked on a ground plane inclined by ``slope`` (rad, about x and y): the flat plan turned onto it.

    The plan is made for flat ground through the world origin; the ground plane passes through the origin
    too (``z_ground`` = 0), so turning the whole plan (body and feet) by :func:`ground_rotation` puts every
    planned stance foot on the inclined plane and the body parallel to it at its planned height above it:
    the robot walks up, down or across the slope as it would walk on the flat, with gravity tilted against
    it. The feet in the legs' frames (what the leg controllers track) do not change; the planned body pose
    (what the posture loop holds and the results compare with) and the world feet do.

    Parameters
    ----------
    plan : WalkPlan
    slope : tuple of 2 floats, rad

    Returns
    -------
    WalkPlan
        ``plan`` itself on flat ground, else a copy with ``body``, ``body_T`` and ``foot_world`` turned.
    """
    if not any(slope):
        return plan
    R = ground_rotation(slope)
    T = np.einsum("ij,kjl->kil", R, plan.body_T[:, :3, :])
    body_T = plan.body_T.copy()
    body_T[:, :3, :] = T
    Rb = body_T[:, :3, :3]
    # Roll, pitch, yaw of Rot_z(yaw) Rot_y(pitch) Rot_x(roll) (|pitch| < 90 deg on any slope the spec allows).
    body = np.column_stack([body_T[:, :3, 3], np.arctan2(Rb[:, 2, 1], Rb[:, 2, 2]),
                            np.arcsin(np.clip(-Rb[:, 2, 0], -1.0, 1.0)), np.arctan2(Rb[:, 1, 0], Rb[:, 0, 0])])
    # Keep the yaw continuous where the flat plan's is (a turning walk goes past +-180 deg).
    body[:, 5] = plan.body[:, 5] + np.angle(np.exp(1j * (body[:, 5] - plan.body[:, 5])))
    foot_world = np.einsum("ij,lkj->lki", R, plan.foot_world)
    return dataclasses.replace(plan, body=body, body_T=body_T, foot_world=foot_world,
                               info={**plan.info, "slope_rad": [float(slope[0]), float(slope[1])]})

