"""Foot-velocity controllers: the study's open-loop one and the closed-loop default.

Every controller is a callable ``controller(t, q, x, x_d, xdot_d) -> qdot``
with a ``name`` and a ``reset()``:

* :class:`InverseJacobianController` (``"open"``) reproduces the study;
* :class:`ResolvedRateController` (``"closed"``) is the default: feedback on
  the measured foot position, damped least squares near singular
  configurations, joint speed and angle limits.

Per communication step the open controller takes the sensed joint angles ``q``
(rad, shape (3,)) and the desired foot velocity ``xdot_d`` (m/s, base frame,
shape (3,)) and returns joint speed commands ``qdot`` (rad/s, shape (3,))
that solve ``J_v(q) qdot = xdot_d``. This is the study's MATLAB function
``inv_jacobian``; the linear system is solved by LU factorisation with
partial pivoting (the algorithm of ``numpy.linalg.solve``, written out for
3x3 in :func:`solve3`: numpy's per-call overhead was most of a step's time)
rather than by forming ``inv(J)``.
"""

from __future__ import annotations

import math

import numpy as np

from cosim import kinematics
from cosim.errors import ConfigError, SingularityError


class InverseJacobianController:
    """Open-loop resolved-rate control: ``qdot = J_v(q)^-1 xdot_d``.

    Parameters
    ----------
    lengths : sequence of 3 floats
        Link lengths (L1, L2, L3) in m; must be the FMU's.
    singular_tol : float
        Smallest admitted value of the normalised determinant
        ``|det J_v| / (L2 L3 (L1 + L2 + L3))`` = ``|sin theta_3| * reach / (L1+L2+L3)``.
        Below it, or when det J_v changes sign between two calls (the path
        crossed a singular configuration between samples), the controller
        raises :class:`SingularityError` rather than command runaway speeds.
    """

    name = "open"

    def __init__(self, lengths=kinematics.STUDY_LENGTHS, singular_tol=1e-3):
        self.lengths = kinematics._lengths(lengths)
        L1, L2, L3 = self.lengths
        self._det_scale = L2 * L3 * (L1 + L2 + L3)
        self.singular_tol = float(singular_tol)
        self._last_det_sign = 0.0

    def reset(self):
        self._last_det_sign = 0.0

    def normalised_det(self, q):
        """det J_v / (L2 L3 (L1 + L2 + L3)), dimensionless, at joint angles ``q`` (rad)."""
        return kinematics.det_linear_jacobian(q, self.lengths) / self._det_scale

    def __call__(self, t, q, x, x_d, xdot_d):
        """Joint speeds (rad/s, shape (3,)) that move the foot at ``xdot_d`` (m/s).

        The signature is every controller's: time ``t`` (s), sensed joint
        angles ``q`` (rad), measured and desired foot positions ``x``, ``x_d``
        (m) and desired foot velocity ``xdot_d`` (m/s), all shape (3,). This
        open-loop controller uses only ``q`` and ``xdot_d``.

        Raises
        ------
        SingularityError
            At or across a singular configuration.
        """
        Jv = kinematics.linear_jacobian(q, self.lengths)
        qdot, det = solve3(Jv.tolist(), np.asarray(xdot_d, dtype=float).tolist())
        det = det / self._det_scale
        sign = 1.0 if det > 0.0 else (-1.0 if det < 0.0 else det)  # np.sign: NaN stays NaN
        crossed = self._last_det_sign != 0.0 and sign != self._last_det_sign
        if abs(det) < self.singular_tol or crossed or not math.isfinite(det):
            when = "" if t is None else f" at t = {t:.3f} s"
            deg = ", ".join(f"{x:.1f}" for x in np.rad2deg(q))
            raise SingularityError(
                f"the path runs into a singular configuration{when}: q = ({deg}) deg, "
                f"normalised det J_v = {det:.2e} (limit {self.singular_tol:g}); "
                "keep the foot off the hip axis and the leg from stretching or folding flat (theta_3 = 0 or 180 deg)"
            )
        self._last_det_sign = sign
        return np.array(qdot)


def solve3(A, b):
    """Solve ``A x = b`` for 3x3 ``A`` by LU factorisation with partial pivoting.

    The algorithm of LAPACK's dgesv (numpy.linalg.solve), unrolled, on Python
    floats: about 1 us instead of numpy's 5-10 us per call on a 3x3 system.

    Parameters
    ----------
    A : sequence of 3 rows of 3 floats
    b : sequence of 3 floats

    Returns
    -------
    x : list of 3 floats, or None if a pivot is exactly zero (A singular)
    det : float
        det A, the product of the pivots with the sign of the row swaps.
    """
    r0, r1, r2 = A
    b0, b1, b2 = b
    det = 1.0
    # Column 0: the row with the largest |a_i0| (the first of equals) becomes the pivot row.
    if abs(r1[0]) > abs(r0[0]):
        if abs(r2[0]) > abs(r1[0]):
            r0, r2, b0, b2, det = r2, r0, b2, b0, -det
        else:
            r0, r1, b0, b1, det = r1, r0, b1, b0, -det
    elif abs(r2[0]) > abs(r0[0]):
        r0, r2, b0, b2, det = r2, r0, b2, b0, -det
    p0 = r0[0]
    if p0 == 0.0:
        return None, 0.0
    f1, f2 = r1[0] / p0, r2[0] / p0
    a11, a12, b1 = r1[1] - f1 * r0[1], r1[2] - f1 * r0[2], b1 - f1 * b0
    a21, a22, b2 = r2[1] - f2 * r0[1], r2[2] - f2 * r0[2], b2 - f2 * b0
    # Column 1 of the remaining 2x2.
    if abs(a21) > abs(a11):
        a11, a12, a21, a22, b1, b2, det = a21, a22, a11, a12, b2, b1, -det
    if a11 == 0.0:
        return None, 0.0
    f = a21 / a11
    a22, b2 = a22 - f * a12, b2 - f * b1
    det = det * p0 * a11 * a22
    if a22 == 0.0:
        return None, det
    x2 = b2 / a22
    x1 = (b1 - a12 * x2) / a11
    x0 = (b0 - r0[1] * x1 - r0[2] * x2) / p0
    return [x0, x1, x2], det


#: Joint angle limits of the default controller (rad), one (lower, upper) row per joint:
#: hip 0..180 deg (the leg swings +-90 deg about its sideways rest direction),
#: knee -90..120 deg, ankle 0..160 deg (it bends one way only; 0 is the leg stretched).
DEFAULT_JOINT_LIMITS = tuple(tuple(np.deg2rad(row)) for row in ((0.0, 180.0), (-90.0, 120.0), (0.0, 160.0)))

#: Joint speed limit of the servos (rad/s), the same for the three joints: 5 rad/s = 286 deg/s,
#: a hobby servo's no-load speed (0.2 s per 60 deg) with a margin.
DEFAULT_SPEED_LIMIT = 5.0

#: Task-space feedback gain K (1/s) of the default controller, designed by
#: :func:`cosim.design.design_gain` for the default 1 ms step (a test checks
#: that the design reproduces it): loop crossover 4 Hz, phase margin >= 60 deg.
DEFAULT_GAIN = 25.0


class ResolvedRateController:
    """Closed-loop resolved-rate control, singularity-robust and limit-aware.

    Per communication step::

        v     = xdot_d + K (x_d - x)                  task-space command, m/s
        qdot  = J_v^+ v                                damped least squares, rad/s
        joints that would cross an angle limit stop on it; the others re-solve v
        qdot *= s_speed                                whole-vector scaling, 0 < s <= 1

    ``J_v^+ = V diag(sigma_i / (sigma_i^2 + lambda^2)) U^T`` with the damping
    scheduled on the smallest singular value sigma_min of J_v::

        lambda^2 = 0                                        if sigma_min >= sigma_0
        lambda^2 = lambda_max^2 (1 - (sigma_min / sigma_0)^2) otherwise

    so ``J_v^+ = J_v^-1`` exactly away from singular configurations, and the
    gain from task to joint speed stays below ``1 / (2 lambda_max
    sqrt(1 - lambda_max^2 / sigma_0^2))`` near them (Nakamura and Hanafusa,
    1986; Chiaverini, 1997). A joint whose next step (``h qdot``, as ideal
    joints move) would cross its angle limit is stopped exactly on it and
    the remaining joints solve ``J_free qdot_free = v - J_blocked
    qdot_blocked`` in the least-squares sense (a 3-joint leg has no spare
    freedom: the foot then slides along what it can still reach instead of
    freezing). ``s_speed`` brings the largest joint speed down to the
    servo's limit, scaling the whole vector, so the foot keeps its
    direction and only slows down. With a servo that lags (the dynamic
    leg) the angle look-ahead is that of the command, not of the joint.

    Parameters
    ----------
    lengths : sequence of 3 floats
        Link lengths (L1, L2, L3) in m; must be the FMU's.
    gain : float or 1D array_like of shape (3,)
        Feedback gain K in 1/s, per foot axis (x, y, z of the base frame).
    step : float
        Communication step h in s, for the angle-limit look-ahead.
    speed_limit : float or 1D array_like of shape (3,)
        Largest joint speed magnitude in rad/s, per joint.
    joint_limits : 2D array_like, shape (3, 2)
        (lower, upper) joint angles in rad, never crossed.
    sigma_0 : float
        Smallest singular value of J_v (m/rad) below which damping starts.
    lambda_max : float
        Damping at a singular configuration (m/rad); must be < sigma_0.

    Attributes
    ----------
    log : dict of str to list
        Per call: ``t`` (s), ``sigma_min`` (m/rad), ``damping`` (lambda, m/rad),
        ``speed_scale`` (the speed-limit factor s_speed), ``limit_blocked``
        (how many joints were stopped on an angle limit) and
        ``velocity_deficit`` (m/s), the norm of ``J_v qdot - v``: how much of
        the commanded foot velocity damping and the limits gave up. Cleared
        by :meth:`reset`.
    """

    name = "closed"

    def __init__(self, lengths=kinematics.STUDY_LENGTHS, gain=DEFAULT_GAIN, step=1e-3,
                 speed_limit=DEFAULT_SPEED_LIMIT, joint_limits=DEFAULT_JOINT_LIMITS,
                 sigma_0=0.01, lambda_max=0.005):
        self.lengths = kinematics._lengths(lengths)
        self.gain = _positive_vector(gain, "feedback gain K (1/s)", allow_zero=True)
        if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
            raise ConfigError(f"step must be a positive number of seconds, got {step!r}")
        self.step = float(step)
        self.speed_limit = _positive_vector(speed_limit, "joint speed limit (rad/s)")
        limits = np.asarray(joint_limits, dtype=float)
        if limits.shape != (3, 2) or not np.all(np.isfinite(limits)) or np.any(limits[:, 0] >= limits[:, 1]):
            raise ConfigError("joint limits must be three (lower, upper) pairs of finite angles in rad, "
                              f"lower < upper; got {np.asarray(joint_limits).tolist()}")
        self.joint_limits = limits
        if not (0 < lambda_max < sigma_0):
            raise ConfigError(f"damping needs 0 < lambda_max < sigma_0 (m/rad), got {lambda_max!r}, {sigma_0!r}")
        self.sigma_0 = float(sigma_0)
        self.lambda_max = float(lambda_max)
        self.reset()

    def reset(self):
        """Forget the log of a previous run."""
        self.log = {key: [] for key in ("t", "sigma_min", "damping", "speed_scale", "limit_blocked",
                                        "velocity_deficit")}

    def damping(self, sigma_min):
        """Damping lambda (m/rad) scheduled on the smallest singular value ``sigma_min`` (m/rad)."""
        if sigma_min >= self.sigma_0:
            return 0.0
        return self.lambda_max * math.sqrt(1.0 - (sigma_min / self.sigma_0) ** 2)

    def __call__(self, t, q, x, x_d, xdot_d):
        """Joint speeds (rad/s, shape (3,)) for the sensed state and the desired foot motion.

        Arguments as :meth:`InverseJacobianController.__call__`; ``x`` (the
        foot position measured by the FMU, m) closes the loop.
        """
        q = np.asarray(q, dtype=float)
        v = np.asarray(xdot_d, dtype=float) + self.gain * (np.asarray(x_d, dtype=float) - np.asarray(x, dtype=float))
        Jv = kinematics.linear_jacobian(q, self.lengths)
        sigma_min = float(np.linalg.svd(Jv, compute_uv=False)[-1])
        lam = self.damping(sigma_min)
        if lam == 0.0:
            qdot = np.linalg.solve(Jv, v)  # the exact inverse: cheaper than through the SVD
        else:
            U, S, Vt = np.linalg.svd(Jv)
            qdot = Vt.T @ ((S / (S * S + lam * lam)) * (U.T @ v))

        # Angle limits first: a joint whose step would cross its limit is stopped on
        # it, and the other joints re-solve the task without it (least squares, same
        # damping). Scaling the whole vector instead would freeze the leg whenever the
        # command leans on a limit, however little.
        h = self.step
        lo, hi = self.joint_limits[:, 0], self.joint_limits[:, 1]
        blocked = np.zeros(3, dtype=bool)
        after = q + h * qdot
        inside = bool(np.all((after <= hi) & (after >= lo)))
        for _ in range(0 if inside else 3):
            after = q + h * qdot
            crossing = ~blocked & (((after > hi) & (qdot > 0)) | ((after < lo) & (qdot < 0)))
            if not crossing.any():
                break
            blocked |= crossing
            qdot[blocked] = (np.clip(q[blocked] + h * qdot[blocked], lo[blocked], hi[blocked]) - q[blocked]) / h
            free = ~blocked
            if free.any():
                Jf = Jv[:, free]
                r = v - Jv[:, blocked] @ qdot[blocked]
                qdot[free] = np.linalg.solve(Jf.T @ Jf + (lam * lam + 1e-30) * np.eye(int(free.sum())), Jf.T @ r)

        # Speed limit: scale the whole vector, so the foot keeps its direction. Scaling a
        # step that ends inside the angle limits keeps it inside.
        peak = np.max(np.abs(qdot) / self.speed_limit)
        s_speed = 1.0 if peak <= 1.0 else 1.0 / peak
        qdot = qdot * s_speed

        log = self.log
        log["t"].append(float(t) if t is not None else math.nan)
        log["sigma_min"].append(sigma_min)
        log["damping"].append(lam)
        log["speed_scale"].append(s_speed)
        log["limit_blocked"].append(int(blocked.sum()))
        exact = lam == 0.0 and inside and s_speed == 1.0
        log["velocity_deficit"].append(0.0 if exact else float(np.linalg.norm(Jv @ qdot - v)))
        return qdot

    def signals(self):
        """The log as arrays, for results.csv: name -> 1D array, one entry per call."""
        return {
            "ctrl_sigma_min_Jv": np.asarray(self.log["sigma_min"]),
            "ctrl_damping": np.asarray(self.log["damping"]),
            "ctrl_speed_scale": np.asarray(self.log["speed_scale"]),
            "ctrl_limit_blocked": np.asarray(self.log["limit_blocked"], dtype=float),
        }

    def report(self, error=None):
        """Where damping and scaling were active and what they cost, SI units.

        Parameters
        ----------
        error : 1D array, shape (N,), optional
            Foot tracking error |x - x_d| (m) at the same points as the calls,
            to say how large it was while damping was active.

        Returns
        -------
        dict
        """
        t = np.asarray(self.log["t"])
        lam = np.asarray(self.log["damping"])
        deficit = np.asarray(self.log["velocity_deficit"])
        h = self.step
        damped = lam > 0
        rep = {
            "gain_1_s": self.gain.tolist(),
            "speed_limit_rad_s": self.speed_limit.tolist(),
            "joint_limits_rad": self.joint_limits.tolist(),
            "sigma_0_m_rad": self.sigma_0,
            "lambda_max_m_rad": self.lambda_max,
            "calls": int(t.size),
            "damped_steps": int(damped.sum()),
            "damped_intervals_s": _intervals(t, damped, h),
            "max_damping_m_rad": float(lam.max()) if lam.size else 0.0,
            "min_sigma_min_Jv_m_rad": float(np.min(self.log["sigma_min"])) if lam.size else None,
            "speed_limited_steps": int(np.sum(np.asarray(self.log["speed_scale"]) < 1.0)),
            "angle_limited_steps": int(np.sum(np.asarray(self.log["limit_blocked"]) > 0)),
            # Foot-velocity command given up to damping and scaling, integrated over the run:
            # the foot distance (m) the ideal pseudo-inverse would have covered and this did not.
            "velocity_deficit_integral_m": float(np.sum(deficit[:-1]) * h) if deficit.size > 1 else 0.0,
            "max_velocity_deficit_m_s": float(deficit.max()) if deficit.size else 0.0,
        }
        if error is not None:
            error = np.asarray(error, dtype=float)
            rep["max_error_while_damped_m"] = float(error[damped].max()) if damped.any() else 0.0
            rep["max_error_undamped_m"] = float(error[~damped].max()) if (~damped).any() else 0.0
        return rep


def _intervals(t, active, h):
    """[start, end] times (s) of the runs of ``active`` samples, each run ending one step after its last sample."""
    out = []
    idx = np.flatnonzero(active)
    if idx.size == 0:
        return out
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    for a, b in zip(starts, ends):
        out.append([float(t[a]), float(t[b] + h)])
    return out


def _positive_vector(value, what, allow_zero=False):
    v = np.broadcast_to(np.asarray(value, dtype=float), (3,)).copy() if np.ndim(value) == 0 else \
        np.asarray(value, dtype=float).reshape(-1)
    ok = v.shape == (3,) and np.all(np.isfinite(v)) and (np.all(v >= 0) if allow_zero else np.all(v > 0))
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ConfigError(f"{what} must be one or three finite numbers {bound}, got {value!r}")
    return v
