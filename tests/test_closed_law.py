"""The closed controller's parameters and the edges of its law (issue 36).

`tests/test_controller.py` holds the law to an SVD formulation written with numpy and `tests/test_compiled.py`
to the C law at random states; these check what those leave open: the parameters' checks and their
normal form (the sampled error e_k+1 = (1 - K h) e_k is stable for K h < 2; the damping lambda_max lies
between 0 and its threshold sigma_0), the 2 x 2
smallest singular value against numpy's SVD, and a joint sensed beyond its limit with nothing commanded.
"""

import math

import numpy as np
import pytest

from cosim.control.resolved_rate import ClosedParams, _smallest_singular_value_2x2, closed_command
from cosim.errors import ConfigError
from cosim.leg import kinematics as kin
from cosim.leg.description import STUDY_LEG


def test_the_parameters_are_kept_as_floats_and_tuples():
    p = ClosedParams(lengths=[0.05, 0.1, 0.1], gain=[0.1, 0.2, 1], step=1, speed_limit=2, sigma_0=2, lambda_max=1,
                     joint_limits=[[-1, 1], [-2, 2], [-3, 3]])
    assert p.lengths == (0.05, 0.1, 0.1) and type(p.lengths) is tuple
    assert p.gain == (0.1, 0.2, 1.0) and type(p.gain) is tuple
    assert p.step == 1.0 and type(p.step) is float
    assert p.speed_limit == (2.0, 2.0, 2.0)
    assert p.joint_limits == ((-1.0, 1.0), (-2.0, 2.0), (-3.0, 3.0)) and type(p.joint_limits) is tuple
    assert p.lower == (-1.0, -2.0, -3.0) and p.upper == (1.0, 2.0, 3.0)
    assert (p.sigma_0, p.lambda_max) == (2.0, 1.0) and type(p.sigma_0) is float and type(p.lambda_max) is float
    # A gain of 0 is the open-loop law (allowed); the parameter vector holds them in the layout's order.
    assert ClosedParams(gain=0.0).gain == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("kwargs, message", [
    ({"step": 0.0}, r"^step must be a positive number of seconds, got 0\.0$"),
    ({"step": -1e-3}, r"^step must be a positive number of seconds, got -0\.001$"),
    ({"step": math.inf}, r"^step must be a positive number of seconds, got inf$"),
    ({"step": "1e-3"}, r"^step must be a positive number of seconds, got '1e-3'$"),
    ({"gain": -1.0}, r"^feedback gain K \(1/s\) must be one or three finite numbers >= 0, got -1\.0$"),
    ({"speed_limit": 0.0}, r"^joint speed limit \(rad/s\) must be one or three finite numbers > 0, got 0\.0$"),
    ({"lambda_max": 0.0}, r"^damping needs 0 < lambda_max < sigma_0 \(m/rad\), got 0\.0, "),
    ({"lambda_max": 0.02, "sigma_0": 0.02}, r"^damping needs 0 < lambda_max < sigma_0 \(m/rad\), got 0\.02, 0\.02$"),
    ({"lengths": (0.05, 0.0, 0.1)}, "link lengths must be three positive finite numbers"),
    ({"joint_limits": ((0, 1), (1, 0), (0, 1))}, "joint limits")])
def test_bad_parameters_are_refused_in_one_line(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        ClosedParams(**kwargs)


def test_a_gain_that_makes_the_sampled_loop_unstable_is_refused():
    # e_k+1 = (1 - K h) e_k: |1 - K h| < 1 needs K h < 2. K h = 2 exactly is refused, just under it is not.
    ClosedParams(gain=1999.0, step=1e-3)
    for gain, kh, below in ((2000.0, "2", "0.001"), (2500.0, "2.5", "0.0008")):
        with pytest.raises(ConfigError) as e:
            ClosedParams(gain=(10.0, gain, 10.0), step=1e-3)
        assert str(e.value) == (f"the closed controller's gain K = {gain:g} 1/s with a 0.001 s step is unstable "
                                f"(K h = {kh} >= 2); use a step below {below} s, or --controller open")


def test_the_smallest_singular_value_of_a_2x2_is_numpys():
    rng = np.random.default_rng(36)
    for _ in range(500):
        A = rng.normal(size=(2, 2)) * rng.choice([1e-3, 1.0, 1e3])
        if rng.random() < 0.2:
            A[1] = A[0] * rng.normal()  # singular
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
        sigma = np.linalg.svd(A, compute_uv=False)
        assert _smallest_singular_value_2x2(A[0, 0], A[0, 1], A[1, 0], A[1, 1], det) == pytest.approx(
            sigma[-1], rel=1e-9, abs=1e-12 * sigma[0])
    assert _smallest_singular_value_2x2(0.0, 0.0, 0.0, 0.0, 0.0) == 0.0


@pytest.mark.parametrize("joint, side", [(1, "upper"), (2, "lower"), (0, "upper")])
def test_a_joint_beyond_its_limit_with_nothing_commanded_is_not_moved(joint, side):
    # The foot where it is wanted, standing still: the command is zero, whichever joint the sensors put
    # 0.01 rad beyond its limit (a servo's overshoot). The law stops joints that would cross a limit; it
    # does not drive one back.
    p = ClosedParams()
    q = np.array(STUDY_LEG.q0, dtype=float)
    q[joint] = (p.upper if side == "upper" else p.lower)[joint] + (0.01 if side == "upper" else -0.01)
    x = kin.foot_position(q, STUDY_LEG)
    qdot, diag = closed_command(q, x, x, np.zeros(3), p)
    assert qdot == (0.0, 0.0, 0.0)
    assert diag[3] == 0.0  # no joint stopped
