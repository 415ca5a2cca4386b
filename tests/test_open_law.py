"""The open controller's Python law against the kinematics by finite differences (issue 36).

The command is ``J_v(q)^-1 xdot_d``: here ``J_v`` is built column by column from the foot position of
the DH transforms (`cosim.leg.kinematics.foot_position`) by central differences, and the command must
solve it; the normalised determinant is that matrix's determinant over L2 L3 (L1 + L2 + L3). The
controller stops (SingularityError) where that determinant is below its tolerance, NaN, or has changed
sign since the last call (the contract of `InverseJacobianController`). No FMU: the law is a pure function.
"""

import math

import numpy as np
import pytest

from cosim.control.open_loop import InverseJacobianController, OpenParams, open_command, singular_error
from cosim.errors import ConfigError, SingularityError
from cosim.leg import kinematics as kin
from cosim.leg.description import Leg

LEG = Leg((0.05, 0.10, 0.10))


def fd_jacobian(q, leg, h=1e-6):
    """d foot / d q by central differences of the forward kinematics, shape (3, 3)."""
    J = np.empty((3, 3))
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = h
        J[:, j] = (kin.foot_position(q + dq, leg) - kin.foot_position(q - dq, leg)) / (2 * h)
    return J


def test_the_command_solves_the_jacobian_of_the_forward_kinematics():
    rng = np.random.default_rng(36)
    for leg in (LEG, Leg((0.04, 0.12, 0.09))):
        params = OpenParams(leg.lengths)
        L1, L2, L3 = leg.lengths
        n = 0
        while n < 200:
            q = rng.uniform([-1.5, -1.2, 0.3], [1.5, 1.2, 2.8])
            J = fd_jacobian(q, leg)
            det = np.linalg.det(J)
            if abs(det) / (L2 * L3 * (L1 + L2 + L3)) < 0.05:
                continue  # well away from singular: the finite differences' error stays small
            v = rng.normal(scale=0.05, size=3)
            qdot, ndet = open_command(q, v, params)
            np.testing.assert_allclose(J @ np.array(qdot), v, rtol=0, atol=1e-8)
            assert ndet == pytest.approx(det / (L2 * L3 * (L1 + L2 + L3)), rel=1e-7)
            n += 1


def test_the_command_is_nan_exactly_at_the_hip_axis_and_the_stretched_leg():
    # theta_2 = 0, theta_3 = pi with L1 + L2 = L3: the foot on the hip axis (reach exactly 0).
    params = OpenParams((0.05, 0.05, 0.10))
    qdot, det = open_command(np.array([0.3, 0.0, math.pi]), np.array([0.01, 0.0, 0.0]), params)
    assert all(math.isnan(x) for x in qdot) and abs(det) < 1e-15
    # theta_2 = theta_3 = 0: stretched flat, det of the arm's 2 x 2 block exactly 0.
    qdot, det = open_command(np.array([0.3, 0.0, 0.0]), np.array([0.0, 0.0, 0.01]), OpenParams(LEG.lengths))
    assert all(math.isnan(x) for x in qdot) and det == 0.0


def test_the_parameters_are_checked_and_kept_as_floats():
    p = OpenParams([0.05, 0.1, 0.1], 1)
    assert p.lengths == (0.05, 0.1, 0.1) and type(p.lengths) is tuple
    assert p.singular_tol == 1.0 and type(p.singular_tol) is float
    with pytest.raises(ConfigError):
        OpenParams((0.05, -0.1, 0.1))


def q_with_det(sign):
    """Joint angles where the normalised det J_v is large and of the given sign."""
    return np.array([0.2, 0.4, 1.2 if sign > 0 else -1.2])


def test_the_controller_commands_the_law_and_stops_where_it_is_singular():
    ctrl = InverseJacobianController(LEG, singular_tol=1e-3)
    v = np.array([0.01, -0.02, 0.005])
    q = q_with_det(+1)
    qdot = ctrl(0.0, q, None, None, v)
    assert isinstance(qdot, np.ndarray)
    np.testing.assert_array_equal(qdot, open_command(q, v, ctrl.params)[0])
    # Nearly stretched: |det| below the tolerance.
    with pytest.raises(SingularityError, match=r"at t = 0\.125 s: q = \(11\.5, 22\.9, 0\.0\) deg"):
        ctrl(0.125, np.array([0.2, 0.4, 1e-4]), None, None, v)
    # A NaN angle.
    with pytest.raises(SingularityError):
        ctrl(0.0, np.array([0.2, 0.4, math.nan]), None, None, v)


def test_the_controller_stops_where_the_determinants_sign_changes():
    v = np.array([0.0, 0.0, 0.01])
    for first, second in ((+1, -1), (-1, +1)):
        ctrl = InverseJacobianController(LEG, singular_tol=1e-3)
        ctrl(0.0, q_with_det(first), None, None, v)
        ctrl(0.001, q_with_det(first), None, None, v)  # the same sign again: on it goes
        with pytest.raises(SingularityError, match="singular configuration at t = 0.002 s"):
            ctrl(0.002, q_with_det(second), None, None, v)
        # reset forgets the sign: a new run may start on either side.
        ctrl.reset()
        ctrl(0.0, q_with_det(second), None, None, v)


def test_a_path_on_one_side_of_the_singularity_runs_however_its_determinant_varies():
    # Many configurations, their dets all positive (then all negative) and all different: no stop.
    v = np.array([0.0, 0.0, 0.01])
    for sign in (+1, -1):
        ctrl = InverseJacobianController(LEG, singular_tol=1e-3)
        dets = set()
        for k, t3 in enumerate(np.linspace(0.3, 2.8, 26)):
            q = np.array([0.2, 0.4, sign * t3])
            ctrl(0.001 * k, q, None, None, v)
            dets.add(open_command(q, v, ctrl.params)[1])
        assert len(dets) == 26 and all(np.sign(d) == sign for d in dets)


def test_with_no_tolerance_stepping_onto_the_singularity_is_a_sign_change():
    # singular_tol 0: only the sign guards. det is exactly 0 (stretched flat) after a positive or a negative
    # one: stopped either way.
    for side in (+1, -1):
        ctrl = InverseJacobianController(LEG, singular_tol=0.0)
        ctrl(0.0, q_with_det(side), None, None, np.zeros(3))
        with pytest.raises(SingularityError):
            ctrl(0.001, np.array([0.2, 0.0, 0.0]), None, None, np.array([0.0, 0.0, 0.01]))


def test_a_determinant_exactly_at_the_tolerance_is_admitted():
    # The tolerance is the smallest admitted |det| (the class's contract): at it the law runs, below it not.
    q, v = np.array([0.2, 0.4, 0.05]), np.array([0.0, 0.0, 0.01])
    det = abs(open_command(q, v, OpenParams(LEG.lengths))[1])
    InverseJacobianController(LEG, singular_tol=det)(0.0, q, None, None, v)
    with pytest.raises(SingularityError):
        InverseJacobianController(LEG, singular_tol=np.nextafter(det, 1.0))(0.0, q, None, None, v)


def test_the_singular_error_names_time_angles_determinant_and_fix():
    e = singular_error(1.5, [math.pi / 2, 0.0, -math.pi / 4], -2.5e-4, 1e-3)
    assert isinstance(e, SingularityError)
    assert str(e) == ("the path runs into a singular configuration at t = 1.500 s: q = (90.0, 0.0, -45.0) deg, "
                      "normalised det J_v = -2.50e-04 (limit 0.001); keep the foot off the hip axis and the leg "
                      "from stretching or folding flat (theta_3 = 0 or 180 deg)")
    # Without a time (a check before the run): no time named.
    assert str(singular_error(None, [0, 0, 0], 0.0, 1e-3)).startswith(
        "the path runs into a singular configuration: q = (0.0, 0.0, 0.0) deg, normalised det J_v = 0.00e+00")
