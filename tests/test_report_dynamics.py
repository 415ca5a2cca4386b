"""The report section comparing the ideal and the dynamic leg (cosim.report.sections_dynamics)."""

import numpy as np
import pytest
from test_dynamics import DYN_FMU

from cosim.engine.results import Results
from cosim.report import sections_dynamics as sd

pytestmark = pytest.mark.fmu  # runs the built FMUs (through the command line or by path)


def synthetic(delay_steps, h=1e-3, n=2000):
    """A Results whose sensed speeds are the commands delayed by ``delay_steps`` (+1: held over a step)."""
    t = np.arange(n + 1) * h
    cmd = np.column_stack([np.sin(2 * np.pi * f * t) for f in (0.7, 1.3, 2.1)])
    qd = np.vstack([np.zeros((delay_steps + 1, 3)), cmd[: n + 1 - delay_steps - 1]])
    z = np.zeros((n + 1, 3))
    sat = np.zeros(n + 1)
    sat[100:150] = 1.0
    sat[400:401] = 1.0
    outputs = {f"qd_{j + 1}": qd[:, j] for j in range(3)}
    outputs.update({f"sat_{j + 1}": sat for j in range(3)})
    return Results(time=t, q=z, qdot_cmd=cmd, foot_des=z, foot=z, knee=z, ankle=z, det_Jv=t, outputs=outputs)


@pytest.mark.parametrize("delay", [0, 7, 31])
def test_servo_lag_recovers_a_known_delay(delay):
    np.testing.assert_allclose(sd.servo_lag(synthetic(delay)), [delay * 1e-3] * 3, atol=1e-12)


def test_saturation_intervals_are_the_flagged_runs():
    assert sd.saturation_intervals(synthetic(0), 0) == [(0.1, 0.15), (0.4, 0.401)]


@pytest.fixture(scope="module")
def pairs(leg_fmu):
    return sd.comparison_runs(leg_fmu, str(DYN_FMU))


def test_servos_started_holding_keep_the_leg_still(pairs):
    from cosim.fmi.fmu import CoSimulationFMU

    assert pairs[0][2].meta["servo_start"] == "holding g(q0)"
    held = sd.holding_start_values(str(DYN_FMU))
    assert abs(held["knee_servo.tau_i"]) > 0.01  # the knee carries the leg's weight

    def drift(start):
        with CoSimulationFMU(str(DYN_FMU), start_values=start) as fmu:
            q0 = fmu.get(["q_1", "q_2", "q_3"])
            step = fmu.stepper()
            for k in range(200):  # 0.2 s, commands 0
                step(k * 1e-3, 1e-3)
            return np.abs(fmu.get(["q_1", "q_2", "q_3"]) - q0).max()

    assert drift(held) < 1e-9
    assert drift({}) > 1e-4  # switched on unloaded, the leg sags before the loop holds it


def test_the_section_reports_what_the_runs_did(pairs):
    html_text = sd.ideal_vs_dynamic(pairs)
    assert html_text.count("<figure") == len(pairs) == 2
    assert html_text.count("<tr>") == 1 + 2 * len(pairs)
    name, ideal, dyn = pairs[1]
    s = dyn.summary()
    # The fast swing saturates: a servo's torque is limited to its stall torque, so the peak of a joint that
    # saturated is that joint's stall torque as the FMU declares it (read here with fmpy), and the section says where.
    from fmpy import read_model_description

    starts = {v.name: v.start for v in read_model_description(str(DYN_FMU)).modelVariables}
    j = int(np.argmax(s["time_at_torque_limit"]))
    assert s["time_at_torque_limit"][j] > 0
    assert s["peak_torque_N_m"][j] == pytest.approx(float(starts[f"tau_stall_{j + 1}"]), rel=1e-9)
    assert "the torque saturates at" in html_text
    assert f"{1e3 * dyn.error.max():.4f}" in html_text and f"{1e3 * ideal.error.max():.4f}" in html_text
    assert dyn.error.max() > 10 * ideal.error.max()
    name, ideal, dyn = pairs[0]
    assert "no servo reaches its stall torque" in html_text
    assert max(dyn.summary()["time_at_torque_limit"]) == 0.0
