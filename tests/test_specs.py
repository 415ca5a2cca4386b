"""Run specs (cosim.jobs.specs): checks when made, the typed units, and one spec from every road to it.

The command line, a sweep file and Python build the same spec for the same
options; a gait, controller or scenario added to its registry is a choice
everywhere without another file edited.
"""

import hashlib
import math
import pickle

import pytest

from cosim.app import cli
from cosim.app import options as app_options
from cosim.jobs import specs
from cosim.jobs.specs import PayloadSpec, SimulateSpec, SpecError, WalkSpec


def _error(cls, **fields):
    with pytest.raises(SpecError) as info:
        cls(**fields)
    return info.value


# -- checks ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("cls, fields, message", [
    (SimulateSpec, {"speed": -1e-3}, "speed must be a positive number of mm/s, got -1"),
    (SimulateSpec, {"stroke": 0.0}, "stroke must be a positive number of mm, got 0"),
    (SimulateSpec, {"lift": -0.005}, "lift must be >= 0 mm, got -5"),
    (SimulateSpec, {"step": 0.0}, "step must be a positive number of s, got 0"),
    (SimulateSpec, {"step": math.nan}, "step must be finite, got nan"),
    (SimulateSpec, {"cycles": 2.5}, "cycles must be a whole number, got 2.5"),
    (SimulateSpec, {"cycles": 0}, "cycles must be a whole number >= 1, got 0"),
    (SimulateSpec, {"speed": "fast"}, "speed must be a number, got 'fast'"),
    (SimulateSpec, {"controller": "fast"}, "controller: invalid choice: 'fast' (choose from 'closed', 'open')"),
    (SimulateSpec, {"scenario": "walk"}, "scenario: invalid choice: 'walk'"),
    (SimulateSpec, {"lengths": (0.05, 0.1)}, "lengths takes 3 values (L1 L2 L3)"),
    (SimulateSpec, {"lengths": (50.0, 100.0, 100.0)}, "lengths: link length 50 m is over 10 m: lengths are in m"),
    (SimulateSpec, {"lengths": (0.0, 0.1, 0.1)}, "lengths: link lengths must be three positive"),
    (WalkSpec, {"stride": 0.04, "cycle_time": 2.0}, "give stride or cycle_time, not both"),
    (WalkSpec, {"cycles": 2.0, "distance": 0.1}, "give cycles or distance, not both"),
    (WalkSpec, {"gait": "gallop"}, "gait: unknown gait 'gallop'; choose one of tripod, ripple, amble, wave"),
    (WalkSpec, {"body_mass": -1.0}, "body_mass must be >= 0 kg, got -1"),
    (PayloadSpec, {"tolerance_rel": 0.0}, "tolerance_rel must be a positive number"),
    (specs.DesignSpec, {"phase_margin": 180.0}, "phase_margin must be between 0 and 180 deg, got 180"),
    (specs.DesignSpec, {"delay_steps": 2}, "delay_steps: invalid choice: 2 (choose from 0, 1)"),
])
def test_a_bad_field_is_refused_when_the_spec_is_made_naming_it(cls, fields, message):
    assert message in str(_error(cls, **fields))


def test_the_command_line_names_the_flag_instead_of_the_field():
    e = _error(WalkSpec, stride=0.04, cycle_time=2.0)
    assert e.named(specs.flag) == "give --stride or --cycle-time, not both"
    assert _error(SimulateSpec, swing_time=-1.0).named(specs.flag) == \
        "--swing-time must be a positive number of s, got -1"


def test_a_spec_is_frozen_normalised_and_picklable():
    s = SimulateSpec(lengths=[0.05, 0.12, 0.1], cycles=2, step=1)
    assert s.lengths == (0.05, 0.12, 0.1) and isinstance(s.step, float)
    with pytest.raises(AttributeError):
        s.speed = 1.0
    assert pickle.loads(pickle.dumps(s)) == s
    assert s.replace(speed=0.03).speed == 0.03
    with pytest.raises(SpecError, match="speed must be a positive"):
        s.replace(speed=-0.03)


# -- the typed units -----------------------------------------------------------------------------------

def test_typed_units_become_si_by_hand_values():
    s = specs.from_user(SimulateSpec, {"speed": 20, "stroke": 35.0, "lift": 12.5, "q0": [90, 45, 180],
                                       "swing_time": 0.5})
    assert s.speed == pytest.approx(0.020, rel=1e-15)
    assert s.stroke == pytest.approx(0.035, rel=1e-15) and s.lift == pytest.approx(0.0125, rel=1e-15)
    assert s.q0 == pytest.approx((math.pi / 2, math.pi / 4, math.pi), rel=1e-15)
    assert s.swing_time == 0.5  # s: no conversion
    w = specs.from_user(WalkSpec, {"heading": 90, "yaw_rate": -30, "shift": [10, -5, 0], "roll": 60,
                                   "body_height": 80})
    assert w.heading == pytest.approx(math.pi / 2, rel=1e-15)
    assert w.yaw_rate == pytest.approx(-math.pi / 6, rel=1e-15) and w.roll == pytest.approx(math.pi / 3, rel=1e-15)
    assert w.shift == pytest.approx((0.010, -0.005, 0.0), rel=1e-15)
    assert w.body_height == pytest.approx(0.080, rel=1e-15)
    assert specs.from_user(specs.DesignSpec, {"target_step": 2}).target_step == pytest.approx(0.002, rel=1e-15)
    # and back, as --help and error messages show them
    assert specs.to_user(w)["heading"] == pytest.approx(90.0, rel=1e-15)


def test_defaults_are_si_and_the_help_shows_them_typed(capsys):
    s = SimulateSpec()
    assert (s.speed, s.stroke, s.lift, s.step) == pytest.approx((0.020, 0.040, 0.020, 0.001), rel=1e-15)
    with pytest.raises(SystemExit):
        cli.main(["simulate", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "foot speed on straight strokes, mm/s (default 20)" in out
    assert "stroke length, mm (default 40)" in out and "communication step in s (default 0.001)" in out


def test_the_walk_and_payload_defaults_of_cycles_and_stride():
    # 40 mm of stride; 3 cycles of walking, 1 per walk of the payload search (every phase of the gait once).
    assert WalkSpec().walk_command().stride == pytest.approx(0.040, rel=1e-15)
    assert WalkSpec().walk_command().cycles == 3.0 and PayloadSpec().walk_command().cycles == 1.0
    assert WalkSpec(cycle_time=2.0).walk_command().stride is None
    from cosim.hexapod.gait import WalkCommand  # the plan's own default of the lift fraction, as the option's
    assert WalkSpec().walk_command().lift_fraction == WalkCommand().lift_fraction
    c = PayloadSpec(distance=0.2).walk_command()
    assert c.cycles is None and c.distance == 0.2


def test_output_options_are_no_part_of_a_spec():
    for cls in specs.SPECS.values():
        names = {f.name for f, _ in specs.options(cls)}
        assert not names & {"out", "no_plot", "draw_leg", "quiet", "json", "deg"}, cls


# -- one spec from every road -----------------------------------------------------------------------------

SIMULATE_TYPED = {"scenario": "step", "speed": 50.0, "stroke": 30.0, "cycles": 2, "q0": [80.0, 40.0, 90.0],
                  "lengths": [0.05, 0.12, 0.10], "controller": "open", "engine": "python"}


def _python_simulate(fmu):
    return SimulateSpec(fmu=fmu, scenario="step", speed=0.05, stroke=0.03, cycles=2,
                        q0=(80 * math.pi / 180, 40 * math.pi / 180, math.pi / 2), lengths=(0.05, 0.12, 0.10),
                        controller="open", engine="python")


def test_the_command_line_and_python_make_the_same_spec():
    argv = ["simulate", "--fmu", "x.fmu", "--scenario", "step", "--speed", "50", "--stroke", "30", "--cycles", "2",
            "--q0", "80", "40", "90", "--lengths", "0.05", "0.12", "0.10", "--controller", "open",
            "--engine", "python", "--quiet", "--no-plot"]
    spec, args = cli.parse(argv)
    assert spec == _python_simulate("x.fmu")
    assert args.quiet and args.no_plot
    # The command line a sweep point shows is the same spec again.
    typed = {"fmu": "x.fmu", **SIMULATE_TYPED}
    assert cli.parse(specs.command_line(SimulateSpec, typed))[0] == spec


def test_kinematics_deg_converts_the_typed_angles():
    spec, _ = cli.parse(["kinematics", "--q", "90", "45", "180", "--deg"])
    assert spec.q == pytest.approx((math.pi / 2, math.pi / 4, math.pi), rel=1e-15)
    assert cli.parse(["kinematics", "--q", "1", "2", "3"])[0].q == (1.0, 2.0, 3.0)


@pytest.mark.fmu
def test_a_sweep_file_makes_the_same_spec(leg_fmu):
    from cosim.sweep import spec as sweep_spec

    options = {k: v for k, v in SIMULATE_TYPED.items() if k != "speed"}
    sweep = sweep_spec.from_dict({"command": "simulate", "options": {"fmu": leg_fmu, **options},
                                  "grid": {"speed": [50.0], "L2": [0.12]}})
    (point,) = sweep.points
    assert point.spec == _python_simulate(leg_fmu)
    assert cli.parse(point.argv)[0] == point.spec


def test_the_resume_key_reads_input_files_by_content(tmp_path):
    a, b, c = tmp_path / "a.fmu", tmp_path / "b.fmu", tmp_path / "c.fmu"
    a.write_bytes(b"same bytes")
    b.write_bytes(b"same bytes")
    c.write_bytes(b"other bytes")
    sha = {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in (a, b, c)}

    def key(path, **fields):
        return specs.spec_key(SimulateSpec(fmu=str(path), **fields), sha)

    assert key(a) == key(b) != key(c)
    assert key(a) != key(a, speed=0.03)
    assert specs.spec_key(SimulateSpec(fmu=str(a)), sha, {"Kp_2": 1.0}) != key(a)


def test_a_walk_names_the_robot_fmu_only_when_its_body_is_the_dynamic_one(tmp_path):
    leg, robot, other = tmp_path / "leg.fmu", tmp_path / "robot.fmu", tmp_path / "other.fmu"
    for p, data in ((leg, b"leg"), (robot, b"robot"), (other, b"other")):
        p.write_bytes(data)
    sha = {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in (leg, robot, other)}
    for cls in (WalkSpec, PayloadSpec):
        planned = cls(fmu=str(leg), robot_fmu=str(robot))
        assert planned.files() == {"fmu": str(leg)}
        # An FMU the run never opens is neither checked nor part of its key.
        assert specs.spec_key(planned, sha) == specs.spec_key(cls(fmu=str(leg), robot_fmu=str(other)), sha)
        dynamic = cls(fmu=str(leg), robot_fmu=str(robot), body="dynamic")
        assert dynamic.files() == {"fmu": str(leg), "robot_fmu": str(robot)}
        assert specs.spec_key(dynamic, sha) != specs.spec_key(cls(fmu=str(leg), robot_fmu=str(other),
                                                                   body="dynamic"), sha)


# -- choices from their registries -----------------------------------------------------------------------------

CRAWL_OFFSETS = (0.0, 1.0 / 6.0, 2.0 / 6.0, 3.0 / 6.0, 4.0 / 6.0, 5.0 / 6.0)


@pytest.fixture
def crawl(monkeypatch):
    """A gait added to cosim.hexapod.gait.GAITS at run time (a wave under another name), and nowhere else."""
    from cosim.hexapod import gait

    monkeypatch.setitem(gait.GAITS, "crawl", gait.Gait("crawl", 5.0 / 6.0, CRAWL_OFFSETS))
    return "crawl"


def test_a_gait_added_at_run_time_is_in_walk_help_and_a_spec(capsys, crawl):
    with pytest.raises(SystemExit):
        cli.main(["walk", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "tripod (default), ripple, amble, wave, crawl, or a gait of the robot file" in out
    assert cli.parse(["walk", "--gait", "crawl"])[0].gait == "crawl"


def test_without_it_the_gait_is_unknown():
    assert "unknown gait 'crawl'" in str(_error(WalkSpec, gait="crawl"))


@pytest.mark.fmu
def test_a_gait_added_at_run_time_is_swept_and_walked(leg_fmu, crawl):
    from cosim.jobs import runs
    from cosim.sweep import spec as sweep_spec

    sweep = sweep_spec.from_dict({"command": "walk", "options": {"fmu": leg_fmu, "cycles": 1.0},
                                  "grid": {"gait": ["crawl", "wave"]}})
    assert [p.spec.gait for p in sweep.points] == ["crawl", "wave"]
    crawl_run, wave_run = (runs.walk_run(p.spec) for p in sweep.points)
    assert crawl_run.meta["gait"]["name"] == "crawl"
    # The same offsets and duty as the wave: the very same walk.
    assert crawl_run.summary()["max_tracking_error_mm"] == wave_run.summary()["max_tracking_error_mm"]


def test_a_controller_added_at_run_time_is_a_choice_and_made_by_the_master(capsys, monkeypatch):
    import numpy as np

    from cosim import control
    from cosim.engine import master
    from cosim.leg.description import Leg

    def still(t, q, x, x_d, xdot_d):
        return np.zeros(3)

    monkeypatch.setitem(control.CONTROLLERS, "still", control.Law(lambda leg, step: control.CallableController(still),
                                                                  "holds every joint still"))
    with pytest.raises(SystemExit):
        cli.main(["simulate", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "{closed,open,still}" in out and "still: holds every joint still" in out
    assert cli.parse(["simulate", "--controller", "still"])[0].controller == "still"
    made = master.make_controller("still", Leg(), 1e-3)
    assert isinstance(made, control.CallableController)


def test_walk_and_payload_share_the_walk_options(capsys):
    # One definition (the walk options of both specs): the same flags with the same help, in the same order.
    def help_of(command):
        with pytest.raises(SystemExit):
            cli.main([command, "--help"])
        return " ".join(capsys.readouterr().out.split())

    walk, payload = help_of("walk"), help_of("payload")
    shared = [f.name for f, _ in specs.options(specs._WalkOptions)]
    assert shared[:3] == ["robot", "gait", "lengths"] and "step_height" in shared
    for f, o in specs.options(specs._WalkOptions):
        text = " ".join(specs.help_text(f, o).split())
        assert text in walk and text in payload, f.name
    assert [f.name for f, _ in specs.options(WalkSpec)][:len(shared)] == shared
    assert [f.name for f, _ in specs.options(PayloadSpec)][:len(shared)] == shared


def test_a_gait_added_at_run_time_is_in_the_report(crawl, tmp_path):
    from cosim.hexapod.robot import load_robot
    from cosim.report import sections_hexapod

    robot = load_robot()
    shares = sections_hexapod.inertial_share(robot)
    assert list(shares) == ["tripod", "ripple", "amble", "wave", "crawl"]
    # The crawl is the wave under another name: the same planned walk, the same accelerations.
    assert shares["crawl"] == shares["wave"]
    assert "crawl" in sections_hexapod.read_payloads(__file__, directory=str(tmp_path))


def test_the_issues_flag_names_set_the_same_fields():
    # --slope-deg is --slope; --no-posture is --posture off (issue 19's names beside the field's own).
    parser = cli.build_parser()

    def spec(*argv):
        ns = parser.parse_args(["walk", "--body", "dynamic", *argv])
        return specs.from_user(WalkSpec, app_options.given(WalkSpec, ns))

    assert spec("--slope-deg", "3", "-10") == spec("--slope", "3", "-10")
    assert spec("--slope-deg", "3", "-10").slope == pytest.approx((3 * math.pi / 180, -10 * math.pi / 180),
                                                                   rel=1e-15)
    assert spec("--no-posture").posture == "off" and spec().posture == "on"
    assert spec("--no-posture") == spec("--posture", "off")


@pytest.mark.fmu
def test_a_sweep_names_one_value_of_options_that_share_its_name(leg_fmu):
    # Walk's shift, slope and payload_at all have an X: a sweep writes slope.Y (a TOML dotted key).
    import tomllib

    from conftest import FMU_PATHS, built
    from cosim.sweep import spec as sweep_spec

    grid = tomllib.loads("slope.Y = [0.0, -10.0]\npayload_at.X = [20.0]")
    options = {"body": "dynamic", "fmu": leg_fmu, "robot_fmu": built(FMU_PATHS["HexapodRobotDynamic"])}
    sweep = sweep_spec.from_dict({"command": "walk", "options": options, "grid": grid})
    assert [p.spec.slope for p in sweep.points] == [(0.0, 0.0), (0.0, pytest.approx(-10 * math.pi / 180, rel=1e-15))]
    assert all(p.spec.payload_at == (pytest.approx(0.020, rel=1e-15), 0.0, 0.0) and p.spec.shift == (0.0, 0.0, 0.0)
               for p in sweep.points)
    assert cli.parse(sweep.points[1].argv)[0] == sweep.points[1].spec
