"""Command line: ``python -m cosim simulate ...``, ``python -m cosim design ...`` and ``python -m cosim kinematics ...``.

Errors the user can fix print one line, ``error: ...``, and exit with status
2; nothing half-written is left behind.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from cosim.errors import CosimError
from cosim.leg.description import lengths_of

DEFAULT_FMU = "fmus/HexapodLeg.fmu"
DEFAULT_OUT = "reports/simulate"


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        # One line, not argparse's usage block: the user asked for --help if they want it.
        self.exit(2, f"error: {message} (see '{self.prog} --help')\n")


def _finite(kind):
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{kind} must be a number, got {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{kind} must be finite, got {text!r}")
        return v

    return parse


#: Longest link length the command line takes, m: a larger number is almost surely in mm.
MAX_LENGTH_M = 10.0


def _length_m(text):
    v = _finite("length")(text)
    if v > MAX_LENGTH_M:
        raise argparse.ArgumentTypeError(f"link length {text} m is over {MAX_LENGTH_M:g} m: lengths are in m "
                                         "(the study's leg is 0.05 0.10 0.10)")
    return v


def _engine_option(parser):
    """The --engine option of the commands that run the co-simulation loop."""
    parser.add_argument("--engine", choices=("compiled", "python"), default="compiled",
                        help="compiled (default): the loop in C, calling the FMU's own functions; python: the "
                             "reference loop (the same laws; a one-line note says when compiled cannot run)")


def build_parser():
    """The ``python -m cosim`` parser: one subcommand per job, each option with its unit."""
    p = _Parser(prog="python -m cosim", description="Hexapod leg and robot FMU co-simulation workbench.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("simulate", help="co-simulate the leg FMU along a foot path",
                       description="Drive the leg FMU along a foot path with the closed-loop (default) or the "
                                   "study's open-loop controller; write results.csv, summary.json and "
                                   "foot_path.png/.svg to --out.")
    s.add_argument("--fmu", default=DEFAULT_FMU, help=f"FMI 3.0 Co-Simulation FMU (default {DEFAULT_FMU})")
    s.add_argument("--scenario", choices=("stroke", "step"), default="stroke",
                   help="stroke: the study's strictly forward stroke along x; step: stance stroke + swing arc")
    s.add_argument("--trajectory", metavar="FILE", help="waypoints in a TOML file (overrides --scenario)")
    s.add_argument("--step", type=_finite("step"), default=1e-3, help="communication step in s (default 0.001)")
    s.add_argument("--duration", type=_finite("duration"), help="simulated time in s (default: the path's own)")
    s.add_argument("--speed", type=_finite("speed"), default=20.0, help="foot speed on straight strokes, mm/s (default 20)")
    s.add_argument("--stroke", type=_finite("stroke"), default=40.0, help="stroke length, mm (default 40)")
    s.add_argument("--lift", type=_finite("lift"), default=20.0, help="swing lift height for 'step', mm (default 20)")
    s.add_argument("--swing-time", type=_finite("swing time"), default=1.0, help="swing duration for 'step', s (default 1)")
    s.add_argument("--cycles", type=int, default=1, help="number of step cycles for 'step' (default 1)")
    s.add_argument("--q0", type=_finite("q0"), nargs=3, metavar=("Q1", "Q2", "Q3"),
                   help="initial joint angles in degrees (default: the FMU's, 90 50 90)")
    s.add_argument("--lengths", type=_length_m, nargs=3, metavar=("L1", "L2", "L3"),
                   help="link lengths in m (default: the FMU's, 0.05 0.10 0.10)")
    s.add_argument("--controller", choices=("closed", "open"), default="closed",
                   help="closed (default): feedback on the measured foot, damped least squares near singular "
                        "configurations, joint speed and angle limits; open: the study's J_v^-1 xdot_d")
    s.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    s.add_argument("--no-plot", action="store_true", help="write the CSV and summary only")
    s.add_argument("--draw-leg", action="store_true",
                   help="also draw the leg itself: leg_stills.png (poses at several instants) and leg.gif "
                        "(the whole run animated); takes a few seconds")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    _engine_option(s)
    s.set_defaults(run=_simulate)

    d = sub.add_parser("design", help="design the closed-loop controller's gain K on the linearised FMU",
                       description="Linearise the leg FMU (Model Exchange, finite differences) at its initial "
                                   "configuration, sample the loop (ZOH, one-step delay), choose K for the crossover "
                                   "and margins asked, and compare the predicted step of the foot target with a "
                                   "co-simulated one; write design.json, bode.png/.svg and step.png/.svg to --out.")
    d.add_argument("--fmu", default="fmus/HexapodLegDynamic.fmu",
                   help="leg FMU with Model Exchange (default fmus/HexapodLegDynamic.fmu)")
    d.add_argument("--step", type=_finite("step"), default=1e-3, help="communication step in s (default 0.001)")
    d.add_argument("--crossover", type=_finite("crossover"), default=4.0, help="loop crossover in Hz (default 4)")
    d.add_argument("--phase-margin", type=_finite("phase margin"), default=60.0,
                   help="least phase margin in deg (default 60)")
    d.add_argument("--gain-margin", type=_finite("gain margin"), default=10.0,
                   help="least gain margin in dB (default 10)")
    d.add_argument("--delay-steps", type=int, choices=(0, 1), default=0,
                   help="extra steps of loop delay: 0 for this master, 1 for a Jacobi engine such as Ecos (default 0)")
    d.add_argument("--target-step", type=_finite("target step"), default=1.0,
                   help="step of the foot target along x for the check, mm (default 1)")
    d.add_argument("--out", default="reports/design", help="output directory (default reports/design)")
    d.add_argument("--no-plot", action="store_true", help="write design.json only")
    d.set_defaults(run=_design)

    k = sub.add_parser("kinematics", help="transforms, Jacobian, determinant and rank at a configuration",
                       description="Print the leg's kinematics at joint angles --q (lengths in m).")
    k.add_argument("--q", type=_finite("q"), nargs=3, required=True, metavar=("Q1", "Q2", "Q3"),
                   help="joint angles (rad, or degrees with --deg)")
    k.add_argument("--deg", action="store_true", help="--q is in degrees")
    k.add_argument("--lengths", type=_length_m, nargs=3, metavar=("L1", "L2", "L3"),
                   help="link lengths in m (default 0.05 0.10 0.10)")
    k.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    k.set_defaults(run=_kinematics)

    e = sub.add_parser("ssp", help="run an SSP file (the closed loop as FMUs) in the Ecos co-simulation engine",
                       description="Run an .ssp in Ecos from the file alone (step size, stop time and parameters "
                                   "from its SystemStructure.ssd); write every output connector to --out/ssp_results.csv.")
    e.add_argument("ssp", metavar="FILE", help="the .ssp archive (make ssp builds fmus/HexapodLegStroke.ssp)")
    e.add_argument("--stop", type=_finite("stop time"), help="stop time in s (default: the SSD's stopTime)")
    e.add_argument("--out", default="reports/ssp", help="output directory (default reports/ssp)")
    e.set_defaults(run=_ssp)

    i = sub.add_parser("interfaces", help="markdown interface tables generated from FMUs' modelDescription.xml",
                       description="Write one table per FMU (variable, causality, unit, start, description).")
    i.add_argument("fmus", nargs="+", metavar="FMU", help="the .fmu files, in the order of the tables")
    i.add_argument("--out", help="markdown file to write (default: print)")
    i.add_argument("--check", action="store_true", help="only compare with --out; exit 1 if it differs")
    i.set_defaults(run=_interfaces)

    # The options of a walk, shared by walk and payload (argparse parents: one definition, never two).
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--robot", metavar="FILE",
                        help="robot file (TOML; default: the shipped cosim/hexapod/robots/default.toml)")
    common.add_argument("--gait", default="tripod", help="tripod (default), ripple, amble, wave, or a gait of the robot file")
    common.add_argument("--lengths", type=_length_m, nargs=3, metavar=("L1", "L2", "L3"),
                        help="link lengths of all six legs in m (default: the robot file's)")
    common.add_argument("--speed", type=_finite("speed"), default=30.0, help="body speed, mm/s (default 30)")
    common.add_argument("--heading", type=_finite("heading"), default=0.0,
                        help="direction of travel in the body frame, deg (0 forward, 90 left; default 0)")
    common.add_argument("--yaw-rate", type=_finite("yaw rate"), default=0.0, help="turning rate, deg/s (default 0)")
    common.add_argument("--step-height", type=_finite("step height"), default=30.0, help="swing foot lift, mm (default 30)")
    common.add_argument("--stride", type=_finite("stride"),
                        help="foot travel relative to the body per stance, mm (default 40; sets the cycle time)")
    common.add_argument("--cycle-time", type=_finite("cycle time"), help="gait cycle, s (instead of --stride)")
    common.add_argument("--body-height", type=_finite("body height"),
                        help="body above the ground, mm (default: the robot's standing height)")
    common.add_argument("--roll", type=_finite("roll"), default=0.0, help="body roll held during the walk, deg")
    common.add_argument("--pitch", type=_finite("pitch"), default=0.0, help="body pitch held during the walk, deg")
    common.add_argument("--yaw", type=_finite("yaw"), default=0.0, help="body yaw offset held during the walk, deg")
    common.add_argument("--shift", type=_finite("shift"), nargs=3, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "Z"),
                        help="body shift held during the walk, mm (walking frame: x forward, y left, z up)")
    common.add_argument("--distance", type=_finite("distance"), help="distance to walk, mm (instead of --cycles)")
    common.add_argument("--step", type=_finite("step"), default=1e-3, help="communication step in s (default 0.001)")
    common.add_argument("--controller", choices=("closed", "open"), default="closed",
                        help="each leg's controller (default closed)")
    _engine_option(common)
    w = sub.add_parser("walk", parents=[common], help="co-simulate the hexapod walking: six instances of the leg FMU, one gait",
                       description="Walk the hexapod of a robot file in a standard gait: six instances of the leg "
                                   "FMU, each with its own closed-loop controller, stepped in lockstep; write "
                                   "results.csv, summary.json and the figures to --out.")
    w.add_argument("--fmu", default=DEFAULT_FMU, help=f"the leg FMU, one instance per leg (default {DEFAULT_FMU})")
    w.add_argument("--body-mass", type=_finite("body mass"),
                   help="body mass in kg, without the legs (default: the robot file's)")
    w.add_argument("--cycles", type=_finite("cycles"), help="gait cycles to walk (default 3)")
    w.add_argument("--out", default="reports/walk", help="output directory (default reports/walk)")
    w.add_argument("--no-plot", action="store_true", help="write the CSV and summary only")
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    w.set_defaults(run=_walk)

    pl = sub.add_parser("payload", parents=[common], help="the largest body mass the servos carry: bisection over dynamic walks",
                        description="Find, by bisection over co-simulated walks with the dynamic leg (each a whole "
                                    "six-leg run, one gait cycle by default), the largest body mass at which no "
                                    "servo saturates; bracket by doubling from the robot's body mass; write "
                                    "payload.json and payload.png to --out.")
    pl.add_argument("--fmu", default="fmus/HexapodLegDynamic.fmu",
                    help="the dynamic leg FMU, one instance per leg (default fmus/HexapodLegDynamic.fmu)")
    pl.add_argument("--body-mass", type=_finite("body mass"),
                    help="first body mass walked, kg, without the legs (default: the robot file's)")
    pl.add_argument("--cycles", type=_finite("cycles"),
                    help="gait cycles per walk (default 1: every phase of the gait, with the start and stop ramps)")
    pl.add_argument("--tolerance-kg", type=_finite("tolerance"), default=0.01,
                    help="stop when the bracket is this narrow, kg, or --tolerance-rel of the mass (default 0.01)")
    pl.add_argument("--tolerance-rel", type=_finite("tolerance"), default=0.01,
                    help="relative bracket width to stop at (default 0.01: 1 %%)")
    pl.add_argument("--out", default="reports/payload", help="output directory (default reports/payload)")
    pl.add_argument("--no-plot", action="store_true", help="write payload.json only")
    pl.add_argument("--quiet", action="store_true", help="no progress line per walk")
    pl.set_defaults(run=_payload)

    u = sub.add_parser("urdf", help="write the robot as a URDF file (ROS, MuJoCo, Pinocchio, ...)",
                       description="Write the hexapod of a robot file as URDF: links body, leg{i}_coxa, femur, "
                                   "tibia, foot; revolute joints leg{i}_hip/knee/ankle whose angles are the "
                                   "study's theta_1..theta_3, with limits; masses and inertias from the dynamic leg.")
    u.add_argument("--robot", metavar="FILE", help="robot file (TOML; default: the shipped one)")
    u.add_argument("--dynamic-fmu", default="fmus/HexapodLegDynamic.fmu",
                   help="the dynamic leg FMU whose body parameters give the links' masses and inertias "
                        "(default fmus/HexapodLegDynamic.fmu)")
    u.add_argument("--out", default="reports/hexapod.urdf", help="the URDF file to write (default reports/hexapod.urdf)")
    u.set_defaults(run=_urdf)

    r = sub.add_parser("report", help="regenerate the study: reports/report.html and report.pdf",
                       description="Derive, simulate and write the study as one self-contained HTML file "
                                   "and its PDF (printed by headless Chromium).")
    r.add_argument("--fmu", default=DEFAULT_FMU, help=f"the leg FMU to co-simulate (default {DEFAULT_FMU})")
    r.add_argument("--dynamic-fmu", default="fmus/HexapodLegDynamic.fmu",
                   help="the dynamic leg FMU of sections 9-10 (default fmus/HexapodLegDynamic.fmu)")
    r.add_argument("--lengths", type=_length_m, nargs=3, metavar=("L1", "L2", "L3"),
                   help="link lengths in m (default: the FMU's, 0.05 0.10 0.10)")
    r.add_argument("--out", default="reports", help="output directory (default reports)")
    r.set_defaults(run=_report)
    from cosim.sweep.cli import add_parser as add_sweep_parser

    add_sweep_parser(sub)
    return p


def _report(args):
    from cosim import report

    if args.lengths is not None:
        try:
            lengths_of(args.lengths)
        except ValueError as exc:
            raise CosimError(str(exc)) from None
    import os

    from cosim.engine.results import check_out_dir

    check_out_dir(args.out)  # before the sections, which take a while
    if not os.path.isfile(args.dynamic_fmu):
        # Checked first: sections 9-10 come after the study's eight, which take a while to compute.
        raise CosimError(f"dynamic leg FMU not found: {args.dynamic_fmu} (build it with 'make fmu' or pass "
                         "--dynamic-fmu PATH)")
    written, seconds = report.build(args.out, fmu=args.fmu, lengths=args.lengths, dynamic_fmu=args.dynamic_fmu)
    for path in written:
        print(f"  wrote {path}")
    print(f"report made in {seconds:.1f} s")
    return 0


def _ssp(args):
    import os

    from cosim.engine.results import atomic_outputs, check_out_dir
    from cosim.exchange import ecos

    check_out_dir(args.out)
    run = ecos.run_ssp(args.ssp, stop=args.stop)
    names = list(run.values)
    with atomic_outputs(args.out) as target:
        path = target("ssp_results.csv")
        np.savetxt(path, np.column_stack([run.time] + [run.values[n] for n in names]), delimiter=",",
                   header=",".join(["time"] + names), comments="", fmt="%.17g")
    print(f"ran {args.ssp} in Ecos: {len(run.time) - 1} steps to t = {run.time[-1]:g} s")
    print(f"  wrote {os.path.join(args.out, 'ssp_results.csv')}")
    return 0


def _interfaces(args):
    from cosim.engine.results import atomic_outputs
    from cosim.fmi import interfaces

    text = interfaces.document(args.fmus)
    if args.check:
        if not args.out:
            raise CosimError("--check needs --out FILE to compare with")
        try:
            with open(args.out) as f:
                current = f.read()
        except OSError as exc:
            raise CosimError(f"cannot read {args.out}: {exc.strerror}") from None
        if current != text:
            print(f"error: {args.out} differs from the FMUs' interfaces; regenerate it with 'make interfaces'",
                  file=sys.stderr)
            return 1
        return 0
    if not args.out:
        sys.stdout.write(text)
        return 0
    import os

    if os.path.isdir(args.out):
        raise CosimError(f"--out {args.out} is a directory; pass the markdown file to write, "
                         f"e.g. {os.path.join(args.out, 'INTERFACES.md')}")
    out_dir = os.path.dirname(os.path.abspath(args.out))
    with atomic_outputs(out_dir) as target:
        with open(target(os.path.basename(args.out)), "w") as f:
            f.write(text)
    print(f"wrote {args.out} ({len(args.fmus)} FMUs)")
    return 0


def main(argv=None):
    """Run ``python -m cosim`` with ``argv`` (default: the process's); returns the exit status."""
    args = build_parser().parse_args(argv)
    return guarded(args.run, args)


def guarded(run, *args, outputs="no results were written"):
    """``run(*args)`` with every error a user can cause turned into one line on stderr and an exit status.

    Returns the exit status: ``run``'s (0 if it returns None), 2 for a
    :class:`CosimError` or memory exhaustion, 130 for Ctrl-C. ``outputs``
    says, in the message, what was not left behind.
    """
    try:
        return run(*args) or 0
    except CosimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"error: interrupted; {outputs}", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of our output went away (e.g. `| head`): nothing left to say to it.
        sys.stdout = None
        return 0
    except MemoryError:
        print(f"error: out of memory; {outputs}: use a larger --step or a shorter --duration", file=sys.stderr)
        return 2


def _simulate(args):
    from cosim import figures
    from cosim.engine import results
    from cosim.jobs import runs

    results.check_out_dir(args.out)  # before the run, not after it
    res = runs.simulate_run(args, progress=None if args.quiet else _progress_bar)
    written = results.write_results(res, args.out, writers=figures.run_writers(
        plot=not args.no_plot, draw_leg=args.draw_leg and not args.no_plot))
    print(res.summary_text())
    for path in written:
        print(f"  wrote {path}")
    return 0

def _walk(args):
    from cosim.engine import results
    from cosim.jobs import runs

    results.check_out_dir(args.out)  # before the run, not after it
    res = runs.walk_run(args, progress=None if args.quiet else _progress_bar)
    written = results.write_results(res, args.out, writers=_walk_writers(args))
    print(res.summary_text())
    for path in written:
        print(f"  wrote {path}")
    return 0


def _payload(args):
    import os
    import time

    from cosim.engine import results
    from cosim.hexapod import payload

    results.check_out_dir(args.out)  # before the walks, not after them
    if args.cycles is None and args.distance is None:
        args.cycles = 1.0
    t0 = time.perf_counter()
    report = None if args.quiet else (lambda line: print(line, flush=True))
    found, meta = payload.payload_run(args, report=report)
    data = payload.payload_json(found, meta, time.perf_counter() - t0)
    names = ["payload.json"] + ([] if args.no_plot else ["payload.png"])
    with results.atomic_outputs(args.out) as target:
        with open(target("payload.json"), "w") as f:
            json.dump(data, f, indent=2, default=results.jsonable)
            f.write("\n")
        if not args.no_plot:
            from cosim.figures.payload import payload_figure

            payload_figure(data, target("payload.png"))
    print(payload.summary_text(found, meta))
    print(f"  {len(found.steps)} walks in {data['seconds']:.1f} s")
    for name in names:
        print(f"  wrote {os.path.join(args.out, name)}")
    return 0


def _walk_writers(args):
    """The figure writers of a walk (none with --no-plot)."""
    if args.no_plot:
        return ()
    from cosim.figures import hexapod

    return (hexapod.walk_writer,)


def _urdf(args):
    import os

    from cosim.engine.results import atomic_outputs
    from cosim.hexapod import robot, urdf

    r = robot.load_robot(args.robot)
    text = urdf.urdf_text(r, urdf.link_inertials(args.dynamic_fmu, r))
    if os.path.isdir(args.out):
        raise CosimError(f"--out {args.out} is a directory; pass the URDF file to write, "
                         f"e.g. {os.path.join(args.out, 'hexapod.urdf')}")
    with atomic_outputs(os.path.dirname(os.path.abspath(args.out))) as target:
        with open(target(os.path.basename(args.out)), "w") as f:
            f.write(text)
    print(f"wrote {args.out} ({len(r.legs)} legs, {3 * len(r.legs)} revolute joints)")
    return 0


def _design(args):
    from cosim.design import gain as design

    if not (args.step > 0):
        raise CosimError(f"step must be a positive number of seconds, got {args.step:g}")
    if not (args.target_step > 0):
        raise CosimError(f"target step must be a positive number of mm, got {args.target_step:g}")
    if not (0 <= args.phase_margin < 180):
        raise CosimError(f"--phase-margin must be between 0 and 180 deg, got {args.phase_margin:g}")
    if not (args.gain_margin >= 0):
        raise CosimError(f"--gain-margin must be >= 0 dB, got {args.gain_margin:g}")
    from cosim.engine.results import check_out_dir

    check_out_dir(args.out)
    result = design.run_design(args.fmu, args.out, step=args.step,
                               spec={"crossover_hz": args.crossover, "phase_margin_deg": args.phase_margin,
                                     "gain_margin_db": args.gain_margin},
                               amplitude=args.target_step * 1e-3, plot=not args.no_plot,
                               delay_steps=args.delay_steps)
    print(design.summary_text(result))
    for path in result["written"]:
        print(f"  wrote {path}")
    return 0


def _progress_bar(n_steps):
    """A tqdm bar over the steps, shown only if the run lasts longer than a second."""
    from tqdm import tqdm

    bar = tqdm(total=n_steps, unit="step", delay=1.0, file=sys.stderr, leave=False)

    class _Bar:
        def update(self, k):
            bar.update(k - bar.n)

        def close(self):
            bar.close()

    return _Bar()


def _kinematics(args):
    from cosim.leg import kinematics as kin

    q = np.deg2rad(args.q) if args.deg else np.asarray(args.q, dtype=float)
    lengths = kin.STUDY_LENGTHS if args.lengths is None else args.lengths
    try:
        lengths_of(lengths)
    except ValueError as exc:
        raise CosimError(str(exc)) from None
    J = kin.geometric_jacobian(q, lengths)
    Jv = J[:3]
    out = {
        "q_rad": q.tolist(),
        "lengths_m": list(map(float, lengths)),
        "T_links": [A.tolist() for A in kin.link_transforms(q, lengths)],
        "T_frames": [T.tolist() for T in kin.frame_transforms(q, lengths)],
        "T": kin.forward_kinematics(q, lengths).tolist(),
        "J": J.tolist(),
        "Jv": Jv.tolist(),
        "det_Jv": float(np.linalg.det(Jv)),
        "rank_Jv": kin.matrix_rank(Jv, lengths),
        "rank_J": kin.matrix_rank(J, lengths),
        "manipulability": kin.manipulability(q, lengths),
        "sigma_min_Jv": kin.smallest_singular_value(q, lengths),
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    np.set_printoptions(precision=4, suppress=True)
    deg = ", ".join(f"{x:.3f}" for x in np.rad2deg(q))
    print(f"q = ({deg}) deg, L1, L2, L3 = {', '.join(f'{1e3 * x:g}' for x in lengths)} mm")
    from cosim.units import mm_T

    names = ["T_1^0", "T_2^1", "T_3^2"]
    for name, A in zip(names, out["T_links"]):
        print(f"{name} (translation in mm):\n{mm_T(A)}")
    print(f"T_2^0 (mm):\n{mm_T(out['T_frames'][2])}")
    print(f"T_3^0 (mm):\n{mm_T(out['T'])}")
    Jmm = np.array(J)
    Jmm[:3] *= 1e3
    print(f"J (6x3; linear rows in mm/rad, angular rows dimensionless):\n{Jmm}")
    print(f"det J_v = {1e9 * out['det_Jv']:.4f} mm^3 ({out['det_Jv']:.6e} m^3)")
    print(f"rank J_v = {out['rank_Jv']}, rank J = {out['rank_J']}")
    print(f"manipulability = {1e9 * out['manipulability']:.4f} mm^3, smallest singular value of J_v = "
          f"{1e3 * out['sigma_min_Jv']:.4f} mm/rad")
    return 0

