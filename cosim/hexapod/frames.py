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


def body_transforms(poses):
    """:func:`body_transform` of every row of ``poses`` (shape (n, 6): x, y, z in m, roll, pitch, yaw in rad) at once.

    Returns
    -------
    3D array, shape (n, 4, 4)
        Equal to :func:`body_transform` row by row to rounding (the product written out).
    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 6)
    cr, sr = np.cos(poses[:, 3]), np.sin(poses[:, 3])
    cp, sp = np.cos(poses[:, 4]), np.sin(poses[:, 4])
    cy, sy = np.cos(poses[:, 5]), np.sin(poses[:, 5])
    T = np.zeros((len(poses), 4, 4))
    # Rot_z(yaw) Rot_y(pitch) Rot_x(roll), multiplied out.
    T[:, 0, 0], T[:, 0, 1], T[:, 0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    T[:, 1, 0], T[:, 1, 1], T[:, 1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    T[:, 2, 0], T[:, 2, 1], T[:, 2, 2] = -sp, cp * sr, cp * cr
    T[:, :3, 3] = poses[:, :3]
    T[:, 3, 3] = 1.0
    return T
