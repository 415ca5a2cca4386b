"""Rigid-body frames of the robot: the body pose as a homogeneous transform.

Units: m and rad.
"""

from __future__ import annotations

import math

import numpy as np


def body_transform(x, y, z, roll, pitch, yaw):
    """The body frame in the world, ``Trans(x, y, z) Rot_z(yaw) Rot_y(pitch) Rot_x(roll)``, shape (4, 4)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    R = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]]) @ \
        np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]]) @ \
        np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = (x, y, z)
    return T
