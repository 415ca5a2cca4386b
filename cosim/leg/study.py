"""The study's printed results, transcribed once, for the report to set beside the computed ones.

Source: ``shared/seed/000_e8cf4ef9b531ac6c.txt`` (G. Salamanca, "Modeling of
a hexabot leg", 2022). Expressions use the symbols of :mod:`cosim.leg.symbolic`;
numbers are as printed (mm for the Jacobian's linear rows).
"""

from __future__ import annotations

import sympy as sp

from cosim.leg.symbolic import THETA, L

_t1, _t2, _t3 = THETA
_L1, _L2, _L3 = L
_c, _s = sp.cos, sp.sin

#: T_2^0 as printed (sigma_1 = L1 + L2 cos theta_2).
T20 = sp.Matrix([
    [_c(_t1) * _c(_t2), -_c(_t1) * _s(_t2), -_s(_t1), _c(_t1) * (_L1 + _L2 * _c(_t2))],
    [_c(_t2) * _s(_t1), -_s(_t1) * _s(_t2), _c(_t1), _s(_t1) * (_L1 + _L2 * _c(_t2))],
    [-_s(_t2), -_c(_t2), 0, -_L2 * _s(_t2)],
    [0, 0, 0, 1],
])

_sigma_T30 = _L1 + _L3 * _c(_t2 + _t3) + _L2 * _c(_t2)
#: T_3^0 as printed.
T30 = sp.Matrix([
    [_c(_t2 + _t3) * _c(_t1), -_s(_t2 + _t3) * _c(_t1), -_s(_t1), _c(_t1) * _sigma_T30],
    [_c(_t2 + _t3) * _s(_t1), -_s(_t2 + _t3) * _s(_t1), _c(_t1), _s(_t1) * _sigma_T30],
    [-_s(_t2 + _t3), -_c(_t2 + _t3), 0, -_L3 * _s(_t2 + _t3) - _L2 * _s(_t2)],
    [0, 0, 0, 1],
])

#: z_1 = z_2 = z_3 as printed.
Z = sp.Matrix([-_s(_t1), _c(_t1), 0])

#: t_1, t_2, t_3 as printed.
T_ORIGINS = (
    sp.Matrix([_L1 * _c(_t1), _L1 * _s(_t1), 0]),
    sp.Matrix([_L1 * _c(_t1) + _L2 * _c(_t1) * _c(_t2), _L1 * _s(_t1) + _L2 * _c(_t2) * _s(_t1), -_L2 * _s(_t2)]),
    sp.Matrix([_c(_t1) * _sigma_T30, _s(_t1) * _sigma_T30, -_L3 * _s(_t2 + _t3) - _L2 * _s(_t2)]),
)

_s3 = _L3 * _c(_t2 + _t3)
_s1 = _L3 * _s(_t2 + _t3) + _L2 * _s(_t2)
_s2 = _L1 + _s3 + _L2 * _c(_t2)
#: The 6x3 Jacobian as printed (sigma_1, sigma_2, sigma_3 substituted).
J = sp.Matrix([
    [-_s(_t1) * _s2, -_c(_t1) * _s1, -_L3 * _s(_t2 + _t3) * _c(_t1)],
    [_c(_t1) * _s2, -_s(_t1) * _s1, -_L3 * _s(_t2 + _t3) * _s(_t1)],
    [0, -_s3 - _L2 * _c(_t2), -_s3],
    [0, -_s(_t1), -_s(_t1)],
    [0, _c(_t1), _c(_t1)],
    [1, 0, 0],
])

#: det(J) as printed (it is det of the 3x3 linear part J_v).
DET = _L2 * _L3 * (_L3 * _s(_t2) * _c(_t3) ** 2 + _L3 * _c(_t2) * _s(_t3) * _c(_t3) + _L1 * _s(_t3)
                   - _L3 * _s(_t2) + _L2 * _c(_t2) * _s(_t3))

#: The Jacobian at (90, 50, 90) deg as printed; linear rows in mm/rad (L in mm).
J_AT_Q0 = (
    (-37.67, 0, 0),
    (0, -140.88, -64.27),
    (0, 12.32, 76.60),
    (0, -1, -1),
    (0, 0, 0),
    (1, 0, 0),
)

#: The study's claim on the rank (section 4).
RANK_CLAIM = "the range of the Jacobian matrix for hexapod leg will be between 2 and 3"

#: The study's five statements on the Jacobian at (90, 50, 90) deg (Simscape part, question 3).
CLAIMS_AT_Q0 = (
    ("a", "The linear velocity in x depends only on joint 1."),
    ("b", "The linear velocity in y and z depends only on joint 2 and 3."),
    ("c", "The angular velocity in x can be controlled by the velocity of joint 2 and 3."),
    ("d", "The leg cannot apply a rotation in the y direction."),
    ("e", "The angular velocity in z can be controlled by the velocity of joint 1."),
)

#: Link lengths of the study's MATLAB function, in mm.
LENGTHS_MM = (50, 100, 100)
