"""Gain design on the FMUs linearised through Model Exchange, checked against closed forms,
python-control's own margin routine, and co-simulated steps of the foot target."""

import json
import math
import pathlib

import control
import numpy as np
import pytest

from conftest import run_cli
from cosim.control import DEFAULT_GAIN
from cosim.design import gain as design
from cosim.engine import master
from cosim.fmi import leg_fmu as leg_names
from cosim.fmi.leg_fmu import leg_from_fmu
from cosim.fmi.linearise import linearise
from cosim.leg import kinematics as kin
from cosim.leg import trajectory
from cosim.leg.description import Leg


@pytest.fixture(scope="module")
def kinematic_design(leg_fmu):
    return design.design_gain(leg_fmu, step=1e-3)


@pytest.fixture(scope="module")
def dynamic_design(dyn_fmu):
    return design.design_gain(dyn_fmu, step=1e-3)


def test_linearised_kinematic_leg_is_integrators_through_the_jacobian(leg_fmu):
    q0 = np.deg2rad([70.0, 30.0, 100.0])
    L = (0.05, 0.12, 0.09)
    start = {**dict(zip(leg_names.LENGTHS, L)), **dict(zip(leg_names.INITIAL_ANGLES, q0))}
    lin = linearise(leg_fmu, leg_names.COMMANDS, leg_names.FOOT, start_values=start)
    np.testing.assert_allclose(lin.x0, q0, atol=1e-15)
    np.testing.assert_allclose(lin.A, 0.0, atol=1e-12)
    np.testing.assert_allclose(lin.B, np.eye(3), atol=1e-9)
    np.testing.assert_allclose(lin.C, kin.linear_jacobian(q0, Leg(L)), atol=1e-9)  # the closed-form J_v
    np.testing.assert_allclose(lin.D, 0.0, atol=1e-12)


def test_trimmed_dynamic_leg_holds_still_in_the_cosimulation(dyn_fmu):
    plant, _, trimmed = design.linear_plant(dyn_fmu)
    assert set(trimmed) == set(design.TRIM[0])
    assert np.max(np.abs(plant.xdot0)) < 1e-9
    def hold(p):
        return trajectory.Trajectory([trajectory.Line(p, p, 0.0, 0.3, "hold")], "hold")

    still = master.simulate(dyn_fmu, hold, controller="open", start_values=trimmed)
    sagging = master.simulate(dyn_fmu, hold, controller="open")
    # trimmed on the FMU's own derivatives, the co-simulated leg does not move; untrimmed it sags
    assert np.max(np.abs(still.q - still.q[0])) < 1e-9
    assert np.max(np.abs(sagging.q - sagging.q[0])) > 1e-4
    # and the integrators hold the gravity torques the FMU reports
    grav = [still.outputs[f"tau_grav_{i}"][0] for i in (1, 2, 3)]
    np.testing.assert_allclose([trimmed[n] for n in design.TRIM[0]], grav, atol=1e-9)


def test_kinematic_design_matches_the_closed_form(kinematic_design):
    # Ideal joints: L(z) = K h / (z - 1) on each axis. |L| = 1 at w_c where K = 2 sin(w_c h / 2) / h,
    # phase margin 90 - w_c h / 2 (rad -> deg), and the phase reaches -180 deg at Nyquist, |L| = K h / 2.
    d, h = kinematic_design, 1e-3
    wc = 2 * math.pi * design.SPEC["crossover_hz"]
    assert d.gain == pytest.approx(2 * math.sin(wc * h / 2) / h, rel=1e-6)
    np.testing.assert_allclose(d.crossover_hz, design.SPEC["crossover_hz"], rtol=1e-6)
    np.testing.assert_allclose(d.phase_margin_deg, 90 - math.degrees(wc * h / 2), atol=1e-5)
    np.testing.assert_allclose(d.gain_margin_db, 20 * math.log10(2 / (d.gain * h)), atol=1e-5)
    assert d.coupling < 1e-9


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # python-control evaluates the pole at z = 1
def test_kinematic_margins_agree_with_python_control(kinematic_design):
    # python-control's stability_margins on the exact loop K h / (z - 1), written out.
    d, h = kinematic_design, 1e-3
    gm, pm, _, wpc, wgc, _ = control.stability_margins(control.tf([d.gain * h], [1, -1], h))
    np.testing.assert_allclose(d.phase_margin_deg, pm, atol=1e-4)
    np.testing.assert_allclose(d.crossover_hz, wgc / (2 * math.pi), rtol=1e-4)
    # python-control does not count the phase touching -180 deg exactly at the Nyquist frequency
    # (it reports gm = inf); the closed-loop pole 1 - g K h reaches -1 at g = 2 / (K h), which is
    # what the design reports (test_kinematic_design_matches_the_closed_form).
    assert gm == math.inf and np.all(np.isfinite(d.gain_margin_db))


def test_dynamic_margins_agree_with_an_independent_evaluation(dynamic_design):
    # The loop rebuilt without python-control: scipy's ZOH of the FMU's (A, B, C, D), then
    # C (zI - A_d)^-1 B_d J_v^-1 evaluated with numpy. (python-control's own stability_margins
    # is no reference here: on these non-minimal realisations it returns a 17 deg phase margin.)
    from scipy.signal import cont2discrete

    d, h = dynamic_design, 1e-3
    p = d.plant
    Ad, Bd, Cd, Dd, _ = cont2discrete((p.A, p.B, p.C, p.D), h, method="zoh")
    M = np.linalg.inv(kin.linear_jacobian(d.q0, d.leg))

    def loop(f_hz, i):
        z = np.exp(2j * math.pi * f_hz * h)
        return d.gain * ((Cd @ np.linalg.solve(z * np.eye(len(Ad)) - Ad, Bd) + Dd) @ M)[i, i]

    for i in range(3):
        Lc = loop(d.crossover_hz[i], i)
        assert abs(Lc) == pytest.approx(1.0, abs=1e-6)
        assert 180 + math.degrees(np.angle(Lc)) == pytest.approx(d.phase_margin_deg[i], abs=1e-4)
        Lp = loop(d.phase_crossover_hz[i], i)
        assert abs(math.degrees(np.angle(-Lp))) < 1e-4  # on the negative real axis
        assert -20 * math.log10(abs(Lp)) == pytest.approx(d.gain_margin_db[i], abs=1e-4)
        # one gain crossover: |L| > 1 below it and < 1 above it, on a grid of its own
        f = np.logspace(-2, math.log10(0.5 / h), 300)
        mags = np.array([abs(loop(fq, i)) for fq in f])
        assert np.all((mags > 1) == (f < d.crossover_hz[i]))


def test_dynamic_design_meets_the_spec_and_gives_the_default_gain(dynamic_design):
    d = dynamic_design
    assert np.all(d.phase_margin_deg >= design.SPEC["phase_margin_deg"])
    assert np.all(d.gain_margin_db >= design.SPEC["gain_margin_db"])
    assert d.crossover_hz.max() == pytest.approx(design.SPEC["crossover_hz"], rel=1e-6)
    assert d.gain == pytest.approx(DEFAULT_GAIN, rel=0.01)  # the controller's default is this design, rounded
    assert d.coupling < 0.05  # nearly diagonal: per-axis margins are meaningful
    for sv in d.servo:  # the servos of #4 are well damped and much faster than this loop
        assert sv["phase_margin_deg"] > 60 and sv["bandwidth_hz"] > 5 * d.crossover_hz.max()


@pytest.mark.parametrize("which", ["kinematic", "dynamic"])
def test_predicted_step_matches_the_cosimulated_one(which, kinematic_design, dynamic_design, capsys):
    d = kinematic_design if which == "kinematic" else dynamic_design
    c = design.compare_step(d, axis=0, amplitude=1e-3, duration=0.5)
    p, s = c["predicted"], c["cosimulated"]
    with capsys.disabled():
        print(f"\n  {which} leg, 1 mm step of the target along x: rise time {1e3 * p['rise_time_s']:.1f} ms predicted, "
              f"{1e3 * s['rise_time_s']:.1f} ms co-simulated; overshoot {p['overshoot_percent']:.3f} % / "
              f"{s['overshoot_percent']:.3f} %; largest difference {1e3 * c['max_difference_m']:.2e} mm")
    assert abs(c["rise_time_ratio"] - 1) <= 0.2
    # overshoot within 20 % of the predicted one, or both under 1 % of the step (here: no overshoot)
    assert abs(s["overshoot_percent"] - p["overshoot_percent"]) <= max(0.2 * p["overshoot_percent"], 1.0)
    assert c["max_difference_m"] < 0.01 * c["amplitude_m"]
    # the loop model can fail: with a wrongly assumed extra step of delay the prediction is off
    wrong = design.design_gain(d.fmu, step=d.step, delay_steps=1)
    wrong.gain = d.gain
    wrong.closed_loop = control.feedback(d.gain * wrong.loop_unit, np.eye(3))
    _, y_wrong = wrong.predicted_step(0, 1e-3, 0.5)
    assert np.max(np.abs(c["y_cosimulated"] - y_wrong)) > 20 * c["max_difference_m"]


@pytest.mark.ecos
def test_one_step_delay_of_a_jacobi_engine_is_modelled(dyn_fmu):
    # The loop as Ecos or the SSP run closes it: the command of t_k-1 applied over [t_k, t_k+1]
    # (cosim.exchange.ecos.OneStepDelay in our master). A 20 Hz crossover makes the delay show; a 0.05 mm
    # step keeps the joints below their speed limit (linear). Such an engine applies u_0 over the
    # first two steps where the z^-1 model applies 0 over the first, so the curves differ early
    # (by ~9 % of the step); rise time and overshoot agree.
    kw = dict(step=1e-3, crossover_hz=20.0, phase_margin_deg=30.0)
    d1 = design.design_gain(dyn_fmu, delay_steps=1, **kw)
    c1 = design.compare_step(d1, amplitude=5e-5, duration=0.2)
    p1, s1 = c1["predicted"], c1["cosimulated"]
    assert s1["overshoot_percent"] > 10.0  # the delay shows
    assert abs(c1["rise_time_ratio"] - 1) <= 0.2
    assert abs(s1["overshoot_percent"] - p1["overshoot_percent"]) <= 0.2 * p1["overshoot_percent"]
    # the undelayed model of the same gain misses that overshoot by more than 20 %
    d0 = design.design_gain(dyn_fmu, **kw)
    assert d0.gain == pytest.approx(d1.gain, rel=1e-9)  # same crossover: the delay only adds phase
    _, y0 = d0.predicted_step(0, 5e-5, 0.2)
    p0 = design.step_figures(y0, c1["t"], 5e-5)
    assert abs(s1["overshoot_percent"] - p0["overshoot_percent"]) > 0.2 * p0["overshoot_percent"]
    # and without the delay our master's run is the undelayed model, number for number
    c0 = design.compare_step(d0, amplitude=5e-5, duration=0.2)
    assert c0["max_difference_m"] < 1e-5 * c0["amplitude_m"]


def test_design_command_writes_figures_and_json(dyn_fmu, tmp_path):
    out = tmp_path / "design"
    proc = run_cli("design", "--fmu", dyn_fmu, "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert "K = " in proc.stdout and "rise time" in proc.stdout
    assert sorted(p.name for p in out.iterdir()) == [".cosim-outputs.json", "bode.png", "bode.svg", "design.json",
                                                     "step.png", "step.svg"]
    doc = json.loads((out / "design.json").read_text())
    assert doc["design"]["gain_1_s"] == pytest.approx(DEFAULT_GAIN, rel=0.01)
    assert abs(doc["step"]["rise_time_ratio"] - 1) <= 0.2


@pytest.mark.parametrize("args,fragment", [
    (["--crossover", "600"], "Nyquist"),
    (["--fmu", "nope.fmu"], "FMU not found"),
    (["--phase-margin", "95"], "no crossover up to"),
    (["--gain-margin", "100"], "does not reach 90 %"),  # was an IndexError traceback from step_info
    (["--step", "1e-9"], "more than --max-steps"),  # was a MemoryError traceback (33 GiB)
    (["--gain-margin", "-1"], "--gain-margin must be >= 0 dB"),
    (["--phase-margin", "180"], "--phase-margin must be between 0 and 180 deg"),
])
@pytest.mark.fmu
def test_design_command_bad_input(tmp_path, args, fragment):
    out = tmp_path / "out"
    proc = run_cli("design", "--out", out, *args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], proc.stderr
    assert not out.exists() or list(pathlib.Path(out).iterdir()) == []


def test_report_section_carries_the_designs_numbers(leg_fmu, dyn_fmu):
    from cosim.report import sections_controller

    html = sections_controller.controller_section(leg_fmu, dyn_fmu, step=2e-3, cycles=3)
    d = design.design_gain(dyn_fmu, step=2e-3)
    assert f"K = {d.gain:.2f} s<sup>−1</sup>" in html
    assert html.count("<figure") == 2 and "data:image/png;base64," in html
    for i in range(3):
        assert f"<td class=\"\">{d.phase_margin_deg[i]:.1f}</td>" in html
    assert "<td class=\"l\">open</td>" in html and "<td class=\"l\">closed</td>" in html


def test_design_at_lengths_whose_phase_crosses_at_the_nyquist_frequency(dyn_fmu):
    # L2 = 20 mm, L3 = 300 mm: the phase of every axis ends exactly on -180 deg at the Nyquist
    # frequency, and re-evaluating it there flipped its last bit against the grid: brentq raised
    # (make report L2=0.02 L3=0.3 ended in a traceback). The margins found are checked here against
    # the loop evaluated independently (scipy's ZOH, numpy's solve).
    from scipy.signal import cont2discrete

    h = 1e-3
    d = design.design_gain(dyn_fmu, step=h, leg=leg_from_fmu(dyn_fmu, lengths=(0.05, 0.02, 0.3)))
    assert np.all(d.phase_margin_deg >= design.SPEC["phase_margin_deg"])
    assert np.all(d.gain_margin_db >= design.SPEC["gain_margin_db"])
    p = d.plant
    Ad, Bd, Cd, Dd, _ = cont2discrete((p.A, p.B, p.C, p.D), h, method="zoh")
    M = np.linalg.inv(kin.linear_jacobian(d.q0, d.leg))
    for i in range(3):
        def loop(f_hz, i=i):
            z = np.exp(2j * math.pi * f_hz * h)
            return d.gain * ((Cd @ np.linalg.solve(z * np.eye(len(Ad)) - Ad, Bd) + Dd) @ M)[i, i]

        assert abs(loop(d.crossover_hz[i])) == pytest.approx(1.0, abs=1e-6)
        Lp = loop(d.phase_crossover_hz[i])
        assert abs(math.degrees(np.angle(-Lp))) < 1e-3
        assert -20 * math.log10(abs(Lp)) == pytest.approx(d.gain_margin_db[i], abs=1e-3)


def test_report_names_the_lengths_when_its_stretched_path_leaves_the_joint_limits(leg_fmu):
    # make report L2=0.02 L3=0.3: the section's own path needs the knee beyond its limit (120 deg);
    # the line used to end "move the waypoint or widen the limits", which a report user cannot do.
    from cosim.errors import UnreachableError
    from cosim.report import sections_controller

    with pytest.raises(UnreachableError) as exc:
        sections_controller.controller_runs(leg_fmu, cycles=1, leg=leg_from_fmu(leg_fmu, lengths=(0.05, 0.02, 0.3)))
    msg = str(exc.value)
    # The knee angle by hand: the path goes straight down from the foot at q0 = (90, 50, 90) deg until the leg is
    # stretched (theta_3 = 0), so the foot keeps its distance from the hip axis, L1 + L2 cos q2 + L3 cos(q2 + q3),
    # and reaches it with L1 + (L2 + L3) cos theta_2: cos theta_2 = (L2 cos 50 + L3 cos 140) / (L2 + L3), foot below.
    L2, L3 = 0.02, 0.3
    knee = math.degrees(math.acos((L2 * math.cos(math.radians(50)) + L3 * math.cos(math.radians(140))) / (L2 + L3)))
    assert "L1, L2, L3 = 50, 20, 300 mm" in msg and f"knee = {knee:.1f} deg" in msg and "choose other link lengths" in msg
    assert "waypoint" not in msg and "\n" not in msg
