"""The closed-loop default: resolved-rate control with feedback, damping and limits.

Three parts, so that a compiled loop can share the law (:mod:`cosim.engine.compiled`
runs the same arithmetic in C):

* :class:`ClosedParams` -- the parameters, checked once;
* :func:`closed_command` -- the pure command law
  ``(q, x, x_d, xdot_d, params) -> (qdot, diagnostics)``;
* :class:`ResolvedRateController` -- the :class:`~cosim.control.base.Controller`
  the master runs: the law plus its per-call log and its report.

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
joints move) would cross its angle limit is stopped exactly on it and the
remaining joints solve ``J_free qdot_free = v - J_blocked qdot_blocked`` in
the least-squares sense (a 3-joint leg has no spare freedom: the foot then
slides along what it can still reach instead of freezing). ``s_speed``
brings the largest joint speed down to the servo's limit, scaling the whole
vector, so the foot keeps its direction and only slows down. With a servo
that lags (the dynamic leg) the angle look-ahead is that of the command,
not of the joint.

Per call the work is scalar: J_v = R(theta_1) B with R orthogonal and B
block-diagonal (hip; knee and ankle, see
:func:`cosim.leg.kinematics.linear_jacobian_factors`), so sigma_min, the inverse
and the damped least squares are those of a scalar and of a 2x2 matrix, in
closed form, with the results of the 3x3 SVD to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from cosim import tables
from cosim.control.base import Controller
from cosim.control.signal_log import SignalLog, intervals
from cosim.errors import ConfigError
from cosim.leg import kinematics
from cosim.leg.description import STUDY_LEG, checked_leg, joint_limits, lengths_of

#: Joint speed limit of the servos (rad/s), the same for the three joints (:class:`cosim.tables.ClosedDefaults`).
DEFAULT_SPEED_LIMIT = tables.CLOSED.speed_limit

#: Task-space feedback gain K (1/s) of the default controller, designed by
#: :func:`cosim.design.gain.design_gain` for the default step (:class:`cosim.tables.ClosedDefaults`).
DEFAULT_GAIN = tables.CLOSED.gain

#: The law's diagnostics per call, in order (see :func:`closed_command`).
DIAGNOSTICS = tables.CLOSED_DIAGNOSTICS

#: The controller's per-call log: the time, then the diagnostics.
LOG_FIELDS = ("t",) + DIAGNOSTICS


@dataclass(frozen=True)
class ClosedParams:
    """Parameters of the closed controller, checked once when made.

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

    After construction every field is a float or a tuple of floats
    (``joint_limits`` a tuple of three (lower, upper) pairs); ``lower`` and
    ``upper`` give the limits per joint.

    Raises
    ------
    ConfigError
        On a malformed value, or a gain that makes the sampled loop unstable
        (K h >= 2).
    """

    lengths: tuple = STUDY_LEG.lengths
    gain: tuple = DEFAULT_GAIN
    step: float = tables.CLOSED.step
    speed_limit: tuple = DEFAULT_SPEED_LIMIT
    joint_limits: tuple = STUDY_LEG.qlim
    sigma_0: float = tables.CLOSED.sigma_0
    lambda_max: float = tables.CLOSED.lambda_max

    def __post_init__(self):
        set_ = object.__setattr__  # frozen: normalise once, here
        set_(self, "lengths", lengths_of(self.lengths))
        gain = _positive_vector(self.gain, "feedback gain K (1/s)", allow_zero=True)
        step = self.step
        if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
            raise ConfigError(f"step must be a positive number of seconds, got {step!r}")
        if float(gain.max()) * step >= 2.0:
            # The sampled error obeys e_k+1 = (1 - K h) e_k: it grows without bound for K h >= 2.
            raise ConfigError(f"the closed controller's gain K = {gain.max():g} 1/s with a {step:g} s step "
                              f"is unstable (K h = {gain.max() * step:.3g} >= 2); use a step below "
                              f"{2.0 / gain.max():.3g} s, or --controller open")
        set_(self, "gain", tuple(gain.tolist()))
        set_(self, "step", float(step))
        set_(self, "speed_limit", tuple(_positive_vector(self.speed_limit, "joint speed limit (rad/s)").tolist()))
        set_(self, "joint_limits", joint_limits(self.joint_limits))
        if not (0 < self.lambda_max < self.sigma_0):
            raise ConfigError(f"damping needs 0 < lambda_max < sigma_0 (m/rad), got {self.lambda_max!r}, "
                              f"{self.sigma_0!r}")
        set_(self, "sigma_0", float(self.sigma_0))
        set_(self, "lambda_max", float(self.lambda_max))
        set_(self, "lower", tuple(lo for lo, _ in self.joint_limits))
        set_(self, "upper", tuple(hi for _, hi in self.joint_limits))

    #: The compiled law (cosim.tables.LAWS).
    law: ClassVar[str] = "closed"

    def native_params(self):
        """The parameters as the compiled law reads them (:meth:`vector`)."""
        return self.vector()

    def vector(self):
        """The parameters as one float vector, in the order the compiled law reads them.

        Returns
        -------
        1D array, shape (18,)
            :data:`cosim.tables.CLOSED_LAYOUT`: L1, L2, L3, K_x, K_y, K_z, h, speed limits (3),
            lower (3), upper (3), sigma_0, lambda_max.
        """
        return np.array(tables.CLOSED_LAYOUT.pack(**{f.name: getattr(self, f.name)
                                                     for f in tables.CLOSED_LAYOUT.fields}))


def damping(sigma_min, params):
    """Damping lambda (m/rad) scheduled on the smallest singular value ``sigma_min`` (m/rad) of J_v."""
    if sigma_min >= params.sigma_0:
        return 0.0
    return params.lambda_max * math.sqrt(1.0 - (sigma_min / params.sigma_0) ** 2)


def closed_command(q, x, x_d, xdot_d, params):
    """The closed law for one communication point: joint speeds and diagnostics.

    A pure function: no state, no log. :class:`ResolvedRateController`
    logs its diagnostics; the compiled loop runs the same arithmetic.

    Parameters
    ----------
    q : 1D array_like, shape (3,)
        Sensed joint angles, rad.
    x : 1D array_like, shape (3,)
        Sensed foot position, m, base frame.
    x_d : 1D array_like, shape (3,)
        Desired foot position, m, base frame.
    xdot_d : 1D array_like, shape (3,)
        Desired foot velocity, m/s, base frame.
    params : ClosedParams

    Returns
    -------
    qdot : tuple of 3 floats
        Joint speed commands, rad/s.
    diagnostics : tuple of 5 floats
        ``sigma_min`` (m/rad), ``damping`` (lambda, m/rad), ``speed_scale``
        (the speed-limit factor s_speed), ``limit_blocked`` (joints stopped
        on an angle limit) and ``velocity_deficit`` (m/s), the norm of
        ``J_v qdot - v``: how much of the commanded foot velocity damping
        and the limits gave up.
    """
    # Everything below is Python float arithmetic on the factors of J_v = R B
    # (kinematics.linear_jacobian_factors): numpy's per-call overhead on 3x3 and
    # scalar operations (svd, solve, clip, norm) was most of a step's time (make bench).
    q0, q1, q2 = _floats3(q)
    L1, L2, L3 = params.lengths
    c1, s1, reach, ((a, b), (c, d)) = kinematics.jacobian_factors(q0, q1, q2, L1, L2, L3)
    px, py, pz = _floats3(x)
    dx, dy, dz = _floats3(x_d)
    vx, vy, vz = _floats3(xdot_d)
    g0, g1, g2 = params.gain
    vx, vy, vz = vx + g0 * (dx - px), vy + g1 * (dy - py), vz + g2 * (dz - pz)
    # The command in the leg's frame (e_t, e_r, e_z): J_v qdot = v  <=>  B qdot = R^T v.
    wt, wr, wz = c1 * vy - s1 * vx, c1 * vx + s1 * vy, vz

    # J_v's singular values are |reach| and those of A (R is orthogonal).
    det_a = a * d - b * c
    # The smallest singular value of A and the damping, written out here (this runs every step):
    # the arithmetic of _smallest_singular_value_2x2 and damping(), operation for operation.
    sigma_max_a = 0.5 * (math.hypot(a + d, c - b) + math.hypot(a - d, c + b))
    sigma_min = min(abs(reach), abs(det_a) / sigma_max_a if sigma_max_a > 0.0 else 0.0)
    sigma_0 = params.sigma_0
    lam = 0.0 if sigma_min >= sigma_0 else params.lambda_max * math.sqrt(1.0 - (sigma_min / sigma_0) ** 2)
    mu = lam * lam
    # Damped least squares B^T (B B^T + mu I)^-1 w, block by block: the exact inverse
    # B^-1 w when mu = 0. For A, with its adjugate adj A = [[d, -b], [-c, a]]:
    #   A^T (A A^T + mu I)^-1 = (det(A) adj(A) + mu A^T) / (det(A)^2 + mu |A|_F^2 + mu^2),
    # since A^T adj(A)^T = det(A) I. Unlike the normal equations this does not square
    # A's condition number; it equals V diag(sigma / (sigma^2 + lambda^2)) U^T w.
    qd0 = reach * wt / (reach * reach + mu)
    den = det_a * det_a + mu * (a * a + b * b + c * c + d * d) + mu * mu
    qd1 = (det_a * (d * wr - b * wz) + mu * (a * wr + c * wz)) / den
    qd2 = (det_a * (a * wz - c * wr) + mu * (b * wr + d * wz)) / den

    # Angle limits first: a joint whose step would cross its limit is stopped on
    # it, and the other joints re-solve the task without it (least squares, same
    # damping). Scaling the whole vector instead would freeze the leg whenever the
    # command leans on a limit, however little.
    h = params.step
    (lo0, lo1, lo2), (hi0, hi1, hi2) = params.lower, params.upper
    inside = (lo0 <= q0 + h * qd0 <= hi0) and (lo1 <= q1 + h * qd1 <= hi1) and (lo2 <= q2 + h * qd2 <= hi2)
    n_blocked = 0
    if not inside:
        qd = [qd0, qd1, qd2]
        columns = ((reach, 0.0, 0.0), (0.0, a, c), (0.0, b, d))  # of B, m/rad
        n_blocked = _stop_on_limits((q0, q1, q2), qd, (wt, wr, wz), columns, mu, params)
        qd0, qd1, qd2 = qd

    # Speed limit: scale the whole vector, so the foot keeps its direction. Scaling a
    # step that ends inside the angle limits keeps it inside.
    l0, l1, l2 = params.speed_limit
    peak = max(abs(qd0) / l0, abs(qd1) / l1, abs(qd2) / l2)
    s_speed = 1.0 if peak <= 1.0 else 1.0 / peak
    if s_speed != 1.0:
        qd0, qd1, qd2 = qd0 * s_speed, qd1 * s_speed, qd2 * s_speed

    # |J_v qdot - v| = |B qdot - w| (R is orthogonal); zero by construction when exact.
    exact = mu == 0.0 and inside and s_speed == 1.0
    deficit = 0.0 if exact else math.hypot(reach * qd0 - wt, a * qd1 + b * qd2 - wr, c * qd1 + d * qd2 - wz)
    return (qd0, qd1, qd2), (sigma_min, lam, s_speed, float(n_blocked), deficit)


def _stop_on_limits(q, qd, w, columns, mu, params):
    """Stop the joints whose next step would cross an angle limit on it; the others re-solve.

    Parameters
    ----------
    q : tuple of 3 floats
        Joint angles, rad.
    qd : list of 3 floats
        Joint speeds, rad/s; changed in place.
    w : tuple of 3 floats
        Foot velocity command in the leg's frame (e_t, e_r, e_z), m/s.
    columns : tuple of 3 tuples of 3 floats
        The columns of B (J_v = R B), m/rad.
    mu : float
        Damping lambda^2, (m/rad)^2.
    params : ClosedParams

    Returns
    -------
    int
        How many joints were stopped on a limit.
    """
    h = params.step
    lo, hi = params.lower, params.upper
    blocked = [False, False, False]
    # At most three rounds: each blocks at least one more joint or ends.
    for _ in range(3):
        crossing = [i for i in range(3) if not blocked[i] and (
            (q[i] + h * qd[i] > hi[i] and qd[i] > 0.0) or (q[i] + h * qd[i] < lo[i] and qd[i] < 0.0))]
        if not crossing:
            break
        for i in crossing:
            blocked[i] = True
        stopped = [i for i in range(3) if blocked[i]]
        for i in stopped:
            qd[i] = (min(max(q[i] + h * qd[i], lo[i]), hi[i]) - q[i]) / h  # lands on the limit
        free = [i for i in range(3) if not blocked[i]]
        if free:
            # What the free joints still have to deliver, and their damped least squares
            # (1e-30: a well-defined solve even undamped and rank-deficient).
            rest = [w[k] - sum(columns[i][k] * qd[i] for i in stopped) for k in range(3)]
            for i, value in zip(free, _regularised_least_squares([columns[i] for i in free], rest, mu + 1e-30)):
                qd[i] = value
    return sum(blocked)


class ResolvedRateController(Controller):
    """Closed-loop resolved-rate control, singularity-robust and limit-aware (the default).

    The law is :func:`closed_command` (see the module docstring); this
    class adds the per-call log and the report the master asks for.

    Parameters
    ----------
    leg : Leg
        Its link lengths (m; must be the FMU's) and joint limits (rad, never
        crossed) are the law's.
    gain, step, speed_limit, sigma_0, lambda_max
        As :class:`ClosedParams`.

    Attributes
    ----------
    leg : Leg
    params : ClosedParams
    log : dict of str to 1D float array, each of shape (calls,)
        Per call: ``t`` (s; NaN for ``t=None``) and the diagnostics of
        :func:`closed_command`. Views of one preallocated array
        (:class:`SignalLog`), not Python lists; cleared by :meth:`reset`.

    The parameters are read once, at construction: build a new controller to
    change them.
    """

    name = "closed"
    law = "closed"

    def __init__(self, leg=STUDY_LEG, gain=DEFAULT_GAIN, step=tables.CLOSED.step, speed_limit=DEFAULT_SPEED_LIMIT,
                 sigma_0=tables.CLOSED.sigma_0, lambda_max=tables.CLOSED.lambda_max):
        self.leg = checked_leg(leg)
        self.params = ClosedParams(leg.lengths, gain, step, speed_limit, leg.qlim, sigma_0, lambda_max)
        p = self.params
        self.gain = np.array(p.gain)
        self.step = p.step
        self.speed_limit = np.array(p.speed_limit)
        self.joint_limits = np.array(p.joint_limits)
        self.sigma_0 = p.sigma_0
        self.lambda_max = p.lambda_max
        self.reset()

    def native_params(self):
        """The compiled law's parameter vector (:meth:`ClosedParams.vector`)."""
        return self.params.vector()

    def reset(self, n_calls=None):
        """Forget the log of a previous run; ``n_calls`` (optional) is how many calls the next run makes.

        The master passes its number of communication points, so the log is
        allocated once at its final size; without it the log grows as needed.
        """
        self._log = SignalLog(LOG_FIELDS, n_calls)

    @property
    def log(self):
        """The per-call log: name -> 1D float array view, one entry per call (see the class docstring)."""
        return self._log.columns()

    def damping(self, sigma_min):
        """Damping lambda (m/rad) scheduled on the smallest singular value ``sigma_min`` (m/rad)."""
        return damping(sigma_min, self.params)

    def __call__(self, t, q, x, x_d, xdot_d):
        """Joint speeds (rad/s, shape (3,)) for the sensed state and the desired foot motion.

        Arguments as :meth:`Controller.__call__`; ``x`` (the foot position
        measured by the FMU, m) closes the loop.
        """
        qdot, diag = closed_command(q, x, x_d, xdot_d, self.params)
        log = self._log
        n = log._n
        if n < log._rows.shape[0]:
            # SignalLog.append, written out: this runs every step.
            log._rows[n] = (math.nan if t is None else float(t),) + diag
            log._n = n + 1
        else:
            log.append((math.nan if t is None else float(t),) + diag)
        return np.array(qdot)

    def record(self, t, diagnostics):
        """Log calls made elsewhere (the compiled loop): ``t`` shape (m,), ``diagnostics`` shape (m, 5)."""
        self._log.extend(np.column_stack([np.asarray(t, dtype=float), np.asarray(diagnostics, dtype=float)]))

    def signals(self):
        """The log as arrays, for results.csv: name -> 1D array, one entry per call.

        Contiguous copies, so the results do not hold on to (or change with) the log.
        """
        log = self.log
        return {
            "ctrl_sigma_min_Jv": log["sigma_min"].copy(),
            "ctrl_damping": log["damping"].copy(),
            "ctrl_speed_scale": log["speed_scale"].copy(),
            "ctrl_limit_blocked": log["limit_blocked"].copy(),
        }

    def report(self, error=None, applied=None):
        """Where damping and scaling were active and what they cost, SI units.

        Parameters
        ----------
        error : 1D array, shape (N,), optional
            Foot tracking error |x - x_d| (m) at the same points as the calls,
            to say how large it was while damping was active.
        applied : int, optional
            How many leading calls gave a command that was held over a step
            (the master: its number of steps; its call at the last point is
            never applied). Steps, intervals and the deficit count those
            only; default: every call, the deficit all but the last.

        Returns
        -------
        dict
        """
        log = self.log
        m = log["t"].size if applied is None else min(int(applied), log["t"].size)
        t = log["t"][:m]
        lam = log["damping"][:m]
        deficit = log["velocity_deficit"]
        held = deficit[:-1] if applied is None else deficit[:m]
        h = self.step
        damped = lam > 0
        rep = {
            "gain_1_s": self.gain.tolist(),
            "speed_limit_rad_s": self.speed_limit.tolist(),
            "joint_limits_rad": self.joint_limits.tolist(),
            "sigma_0_m_rad": self.sigma_0,
            "lambda_max_m_rad": self.lambda_max,
            "calls": int(log["t"].size),
            "damped_steps": int(damped.sum()),
            "damped_intervals_s": intervals(t, damped, h),
            "max_damping_m_rad": float(lam.max()) if lam.size else 0.0,
            "min_sigma_min_Jv_m_rad": float(np.min(log["sigma_min"])) if log["t"].size else None,
            "speed_limited_steps": int(np.sum(log["speed_scale"][:m] < 1.0)),
            "angle_limited_steps": int(np.sum(log["limit_blocked"][:m] > 0)),
            # Foot-velocity command given up to damping and scaling, integrated over the run:
            # the foot distance (m) the ideal pseudo-inverse would have covered and this did not.
            "velocity_deficit_integral_m": float(np.sum(held) * h),
            "max_velocity_deficit_m_s": float(deficit[:m].max()) if m else 0.0,
        }
        if error is not None:
            error = np.asarray(error, dtype=float)[:m]
            rep["max_error_while_damped_m"] = float(error[damped].max()) if damped.any() else 0.0
            rep["max_error_undamped_m"] = float(error[~damped].max()) if (~damped).any() else 0.0
        return rep



def _floats3(a):
    """The numbers of a 1D array_like of shape (3,) as a list of Python numbers.

    An array, as the master passes, goes straight through ``tolist`` (a fifth of
    the cost of ``np.asarray``); a wrong length fails where the caller unpacks it.
    """
    return a.tolist() if type(a) is np.ndarray else np.asarray(a, dtype=float).tolist()


def _smallest_singular_value_2x2(a, b, c, d, det):
    """Smallest singular value of ``[[a, b], [c, d]]`` whose determinant is ``det``.

    The singular values are ``Q + R`` and ``|Q - R|`` with ``Q = |(a + d, c - b)| / 2``
    and ``R = |(a - d, c + b)| / 2`` (Blinn, 1996); the small one is taken as
    ``|det| / (Q + R)``, which keeps its relative accuracy near a singular
    matrix, where ``Q - R`` cancels.
    """
    sigma_max = 0.5 * (math.hypot(a + d, c - b) + math.hypot(a - d, c + b))
    return abs(det) / sigma_max if sigma_max > 0.0 else 0.0


def _regularised_least_squares(columns, r, mu):
    """``x`` minimising ``|C x - r|^2 + mu |x|^2`` for a C of one or two columns.

    The normal equations ``(C^T C + mu I) x = C^T r``, solved in closed form.

    Parameters
    ----------
    columns : list of 1 or 2 tuples of 3 floats
        The columns of C.
    r : sequence of 3 floats
    mu : float
        > 0, or the columns independent.

    Returns
    -------
    list of 1 or 2 floats
    """
    def dot(u, w):
        return u[0] * w[0] + u[1] * w[1] + u[2] * w[2]

    if len(columns) == 1:
        (u,) = columns
        return [dot(u, r) / (dot(u, u) + mu)]
    u, w = columns
    guu, gww, guw = dot(u, u) + mu, dot(w, w) + mu, dot(u, w)
    bu, bw = dot(u, r), dot(w, r)
    det = guu * gww - guw * guw
    return [(gww * bu - guw * bw) / det, (guu * bw - guw * bu) / det]


def _positive_vector(value, what, allow_zero=False):
    v = np.broadcast_to(np.asarray(value, dtype=float), (3,)).copy() if np.ndim(value) == 0 else \
        np.asarray(value, dtype=float).reshape(-1)
    ok = v.shape == (3,) and np.all(np.isfinite(v)) and (np.all(v >= 0) if allow_zero else np.all(v > 0))
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ConfigError(f"{what} must be one or three finite numbers {bound}, got {value!r}")
    return v
