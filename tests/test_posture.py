"""The dynamic robot's posture loop (issue 36): its PI law stepped by hand, its foot shift, its design.

The design (:func:`cosim.hexapod.posture._design`, called without the caches so that every call designs)
is held to what it is defined as (cosim/hexapod/posture.py's docstring): the PI's zero a quarter of the
crossover below it, and a continuous-time loop gain ``|PI(j wc)| K / |j wc + K| = 1`` at the crossover
asked for, worked out here with complex numbers; the sampled loop's crossover and margins, which
python-control computes, within a few per cent of the continuous design.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from cosim.errors import ConfigError
from cosim.hexapod import posture


@pytest.mark.parametrize("leg_gain, step, crossover_hz", [(40.0, 1e-3, 1.0), (25.0, 2e-3, 0.5), (60.0, 1e-3, 2.0)])
def test_the_design_crosses_over_where_asked(leg_gain, step, crossover_hz):
    g = posture._design(leg_gain, step, crossover_hz, 60.0)
    wc = 2 * math.pi * crossover_hz
    assert g.ki / g.kp == pytest.approx(wc / 4, rel=1e-12)
    loop = (g.kp + g.ki / (1j * wc)) * leg_gain / (1j * wc + leg_gain)
    assert abs(loop) == pytest.approx(1.0, rel=1e-12)
    # Continuous phase margin: 180 deg less the PI's lag atan(1/4) and the leg's atan(wc/K); the sampled
    # loop loses the hold and the one-step delay on top, 1.5 steps of wc: a little less.
    pm = 180 - math.degrees(math.atan(0.25)) - math.degrees(math.atan(wc / leg_gain)) - 90
    delay = math.degrees(1.5 * wc * step)
    assert g.achieved_phase_margin_deg == pytest.approx(pm + 90 - delay, abs=1.5)
    assert g.achieved_crossover_hz == pytest.approx(crossover_hz, rel=0.05)
    assert g.crossover_hz == crossover_hz and g.phase_margin_deg == 60.0
    assert g.gain_margin_db > 10.0
    assert set(g.as_dict()) == {"kp", "ki", "crossover_hz", "phase_margin_deg", "achieved_crossover_hz",
                                "achieved_phase_margin_deg", "gain_margin_db"}


def sampled_loop(g, leg_gain, step, w):
    """The sampled loop's gain at w (rad/s), by hand: the leg's lag K / (s + K) held over the step, one step
    of measurement delay, the PI by forward Euler: L(z) = (kp + ki h / (z - 1)) (1 - a) / ((z - a) z)."""
    z = np.exp(1j * w * step)
    a = math.exp(-leg_gain * step)
    return (g.kp + g.ki * step / (z - 1)) * (1 - a) / ((z - a) * z)


@pytest.mark.parametrize("leg_gain, step, crossover_hz", [(40.0, 1e-3, 1.0), (25.0, 2e-3, 0.5)])
def test_the_sampled_loops_crossover_and_margins_are_those_worked_out_by_hand(leg_gain, step, crossover_hz):
    g = posture._design(leg_gain, step, crossover_hz, 60.0)
    w = np.linspace(0.01, math.pi / step, 20_001)
    L = sampled_loop(g, leg_gain, step, w)
    k = np.flatnonzero(np.abs(L) < 1)[0]  # the gain crossover: |L| falls through 1 between w[k-1] and w[k]
    wc = brentq(lambda x: abs(sampled_loop(g, leg_gain, step, x)) - 1, w[k - 1], w[k], xtol=1e-12)
    assert g.achieved_crossover_hz == pytest.approx(wc / (2 * math.pi), rel=1e-6)
    assert g.achieved_phase_margin_deg == pytest.approx(180 + math.degrees(np.angle(sampled_loop(g, leg_gain, step, wc))),
                                                        abs=1e-4)
    phase = np.unwrap(np.angle(L))
    p = np.flatnonzero(phase < -math.pi)[0]  # the phase crossover: the loop turns real and negative
    wp = brentq(lambda x: sampled_loop(g, leg_gain, step, x).imag, w[p - 1], w[p], xtol=1e-12)
    assert g.gain_margin_db == pytest.approx(-20 * math.log10(abs(sampled_loop(g, leg_gain, step, wp))), abs=1e-4)


def test_a_margin_the_loop_cannot_have_is_refused():
    # About 150 deg is what the loop has at 1 Hz (above): 170 is refused, naming what it has.
    with pytest.raises(ConfigError, match=r"posture loop: the sampled loop has 1[45]\d\.\d deg of phase margin, "
                                          r"less than 170; lower the crossover"):
        posture._design(40.0, 1e-3, 1.0, 170.0)


def test_the_pi_law_stepped_by_hand():
    gains = posture.PostureGains(kp=2.0, ki=8.0, crossover_hz=1.0, phase_margin_deg=60.0, achieved_crossover_hz=1.0,
                                 achieved_phase_margin_deg=60.0, gain_margin_db=20.0)
    loop = posture.PostureLoop(gains, 0.01)
    assert np.array_equal(loop.correction, np.zeros(3)) and np.array_equal(loop.integral, np.zeros(3))
    planned = (0.10, 0.0, 0.02)
    # Step 1: error (0.01, -0.05, 0.02): integral 8 * 0.01 * error, correction 2 * error + integral.
    c1 = loop.update(planned, (0.09, 0.05, 0.0))
    np.testing.assert_allclose(c1, [2 * 0.01 + 0.0008, 2 * -0.05 - 0.004, 2 * 0.02 + 0.0016], rtol=1e-12)
    # Step 2: error (0.02, 0, 0): the integral adds up.
    c2 = loop.update(planned, (0.08, 0.0, 0.02))
    np.testing.assert_allclose(c2, [2 * 0.02 + 0.0008 + 0.0016, -0.004, 0.0016], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(loop.integral, [0.0024, -0.004, 0.0016], rtol=1e-12)
    assert loop.step == 0.01 and loop.gains is gains


def test_the_feet_shift_so_the_body_rises_and_turns_back():
    gains = posture.PostureGains(1, 1, 1, 60, 1, 60, 20)
    loop = posture.PostureLoop(gains, 1e-3)
    # dz_i = -(c_z + c_roll y_i - c_pitch x_i): 5 mm up, 0.1 rad roll, 0.2 rad pitch.
    loop.correction = np.array([0.005, 0.1, 0.2])
    feet = np.array([[0.1, 0.05, -0.08], [-0.1, -0.05, -0.08], [0.0, 0.0, -0.1]])
    np.testing.assert_allclose(loop.foot_shift(feet), [-(0.005 + 0.005 - 0.02), -(0.005 - 0.005 + 0.02), -0.005],
                               rtol=1e-12)
    # Any leading shape: (legs, points, 3).
    assert loop.foot_shift(np.zeros((6, 4, 3))).shape == (6, 4)
