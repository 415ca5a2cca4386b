"""The study's open-loop controller: ``qdot = J_v(q)^-1 xdot_d``.

The study's MATLAB function ``inv_jacobian``, solved in closed form on the
factors ``J_v = R(theta_1) B`` of :func:`cosim.leg.kinematics.linear_jacobian_factors`
(one division for the hip, a 2x2 Cramer solve for knee and ankle): the same
algorithm as the Controller FMU (``modelica/HexapodLeg/Controller.mo``),
rather than a general 3x3 solver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from cosim import tables
from cosim.control.base import Controller
from cosim.errors import SingularityError
from cosim.leg import kinematics
from cosim.leg.description import STUDY_LEG, checked_leg, lengths_of


@dataclass(frozen=True)
class OpenParams:
    """Parameters of the open controller, checked once.

    Attributes
    ----------
    lengths : tuple of 3 floats
        Link lengths (L1, L2, L3), m; must be the FMU's.
    singular_tol : float
        Smallest admitted normalised determinant
        ``|det J_v| / (L2 L3 (L1 + L2 + L3))`` (dimensionless).
    """

    lengths: tuple = STUDY_LEG.lengths
    singular_tol: float = tables.OPEN.singular_tol

    #: The compiled law (cosim.tables.LAWS).
    law: ClassVar[str] = "open"

    def __post_init__(self):
        object.__setattr__(self, "lengths", lengths_of(self.lengths))
        object.__setattr__(self, "singular_tol", float(self.singular_tol))

    def native_params(self):
        """The parameters as the compiled law reads them: shape (4,), :data:`cosim.tables.OPEN_LAYOUT`."""
        return np.array(tables.OPEN_LAYOUT.pack(lengths=self.lengths, singular_tol=self.singular_tol))

    @property
    def det_scale(self):
        """L2 L3 (L1 + L2 + L3), m^3: det J_v of a fully favourable configuration."""
        L1, L2, L3 = self.lengths
        return L2 * L3 * (L1 + L2 + L3)


def open_command(q, xdot_d, params):
    """The study's command ``J_v(q)^-1 xdot_d`` and the normalised det J_v.

    A pure function (no state): the compiled loop (:mod:`cosim.engine.compiled`)
    runs the same arithmetic.

    Parameters
    ----------
    q : 1D array_like, shape (3,)
        Sensed joint angles, rad.
    xdot_d : 1D array_like, shape (3,)
        Desired foot velocity, m/s, base frame.
    params : OpenParams

    Returns
    -------
    qdot : tuple of 3 floats
        Joint speeds, rad/s; NaN where J_v is exactly singular.
    det : float
        det J_v / (L2 L3 (L1 + L2 + L3)), dimensionless, signed.
    """
    t1, t2, t3 = _floats3(q)
    L1, L2, L3 = params.lengths
    c1, s1, reach, ((a, b), (c, d)) = kinematics.jacobian_factors(t1, t2, t3, L1, L2, L3)
    vx, vy, vz = _floats3(xdot_d)
    # The velocity in the leg's frame (e_t, e_r, e_z): J_v qdot = v  <=>  B qdot = R^T v.
    wt, wr, wz = c1 * vy - s1 * vx, c1 * vx + s1 * vy, vz
    det_a = a * d - b * c
    # det J_v = det R det B = -reach det A (det R = -1 for the columns e_t, e_r, e_z).
    det = -reach * det_a / params.det_scale
    if reach == 0.0 or det_a == 0.0:
        return (math.nan, math.nan, math.nan), det
    return (wt / reach, (d * wr - b * wz) / det_a, (a * wz - c * wr) / det_a), det


class InverseJacobianController(Controller):
    """Open-loop resolved-rate control: ``qdot = J_v(q)^-1 xdot_d`` (the study's).

    Parameters
    ----------
    leg : Leg
        Its link lengths (L1, L2, L3, m) are the ones the law uses; they must be the FMU's.
    singular_tol : float
        Smallest admitted value of the normalised determinant
        ``|det J_v| / (L2 L3 (L1 + L2 + L3))`` = ``|sin theta_3| * reach / (L1+L2+L3)``.
        Below it, or when det J_v changes sign between two calls (the path
        crossed a singular configuration between samples), the controller
        raises :class:`SingularityError` rather than command runaway speeds.
    """

    name = "open"
    law = "open"

    def __init__(self, leg=STUDY_LEG, singular_tol=tables.OPEN.singular_tol):
        self.leg = checked_leg(leg)
        self.params = OpenParams(leg.lengths, singular_tol)
        self.singular_tol = self.params.singular_tol
        self._last_det_sign = 0.0

    def reset(self, n_calls=None):
        """Forget the previous run's determinant sign (``n_calls`` is unused: nothing is logged)."""
        self._last_det_sign = 0.0

    def native_params(self):
        """The compiled law's parameter vector (:meth:`OpenParams.native_params`)."""
        return self.params.native_params()

    def stopped_error(self, t, q, value):
        """The :class:`SingularityError` the Python law raises at a singular configuration (``value``: the
        normalised det J_v).
        """
        return singular_error(t, q, value, self.singular_tol)

    def normalised_det(self, q):
        """Det J_v / (L2 L3 (L1 + L2 + L3)), dimensionless, at joint angles ``q`` (rad)."""
        return kinematics.det_linear_jacobian(q, self.leg) / self.params.det_scale

    def __call__(self, t, q, x, x_d, xdot_d):
        """Joint speeds (rad/s, shape (3,)) that move the foot at ``xdot_d`` (m/s).

        Arguments as :meth:`Controller.__call__`; this open-loop controller
        uses only ``q`` and ``xdot_d``.

        Raises
        ------
        SingularityError
            At or across a singular configuration.
        """
        qdot, det = open_command(q, xdot_d, self.params)
        sign = 1.0 if det > 0.0 else (-1.0 if det < 0.0 else det)  # np.sign: NaN stays NaN
        crossed = self._last_det_sign != 0.0 and sign != self._last_det_sign
        if abs(det) < self.singular_tol or crossed or not math.isfinite(det):
            raise singular_error(t, q, det, self.singular_tol)
        self._last_det_sign = sign
        return np.array(qdot)


def singular_error(t, q, det, tol):
    """The :class:`SingularityError` of the open controller at time ``t`` (s), angles ``q`` (rad)."""
    when = "" if t is None else f" at t = {t:.3f} s"
    deg = ", ".join(f"{x:.1f}" for x in np.rad2deg(np.asarray(q, dtype=float)))
    return SingularityError(
        f"the path runs into a singular configuration{when}: q = ({deg}) deg, "
        f"normalised det J_v = {det:.2e} (limit {tol:g}); "
        "keep the foot off the hip axis and the leg from stretching or folding flat (theta_3 = 0 or 180 deg)"
    )


def _floats3(a):
    """The numbers of a 1D array_like of shape (3,) as a list of Python floats (``tolist`` for arrays: cheapest)."""
    return a.tolist() if type(a) is np.ndarray else np.asarray(a, dtype=float).tolist()
