"""SSP 1.0 files (System Structure and Parameterization) of the closed loop: write them, read and check them.

An ``.ssp`` is a zip archive holding ``SystemStructure.ssd`` (the wiring of
the components, their parameter values and the default experiment) and the
FMUs under ``resources/``. Ours wires trajectory -> controller -> leg ->
controller::

    trajectory.foot_v{x,y,z}_des -> controller.foot_v{x,y,z}_des
    controller.qdot_cmd_{1,2,3}  -> leg.qdot_cmd_{1,2,3}
    leg.q_{1,2,3}                -> controller.q_{1,2,3}

The walking hexapod (:func:`hexapod_system`) is one gait generator, six
closed-loop controllers and six legs, wired per leg i::

    gait.leg{i}_foot_{x,y,z}_des, gait.leg{i}_foot_v{x,y,z}_des -> controller{i}.foot_{x,y,z}_des, .foot_v{x,y,z}_des
    leg{i}.q_{1,2,3}, leg{i}.foot_{x,y,z}                       -> controller{i}.q_{1,2,3}, .foot_{x,y,z}
    controller{i}.qdot_cmd_{1,2,3}                              -> leg{i}.qdot_cmd_{1,2,3}

SSP 1.0 has no element for the communication step size; the file carries
it the way Ecos and the Open Simulation Platform do, as the annotation
``<osp:FixedStepAlgorithm baseStepSize="..."/>`` of the DefaultExperiment.
All parameter bindings form one parameter set, because Ecos applies a set
only when it is named at initialisation.
"""

from __future__ import annotations

import math
import os
import tempfile
import zipfile
from dataclasses import dataclass, field
from xml.etree import ElementTree as ET

from cosim import tables
from cosim.errors import CosimError, FMUError
from cosim.leg.description import STUDY_LEG

SSD_NAME = "SystemStructure.ssd"
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
OSP_ANNOTATION = "com.opensimulationplatform"
FMU_TYPE = "application/x-fmu-sharedlibrary"

#: The closed loop's connections: (start element, start connector, end element, end connector).
CLOSED_LOOP_CONNECTIONS = tuple(
    [("trajectory", f"foot_v{a}_des", "controller", f"foot_v{a}_des") for a in "xyz"]
    + [("controller", f"qdot_cmd_{i}", "leg", f"qdot_cmd_{i}") for i in (1, 2, 3)]
    + [("leg", f"q_{i}", "controller", f"q_{i}") for i in (1, 2, 3)]
)


class SSPError(CosimError):
    """An SSP file is missing, malformed, or points at an FMU it does not hold."""


@dataclass
class Component:
    """One FMU of the system: instance ``name``, archive path ``source``, connectors name -> kind."""

    name: str
    source: str
    connectors: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)


@dataclass
class SystemStructure:
    """What an SSD says: components, connections, parameters (SI), default experiment (s)."""

    name: str
    components: list
    connections: tuple
    step: float
    start: float
    stop: float
    parameter_set: str | None = "parameters"
    description: str = ""

    def component(self, name):
        """The Component called ``name`` (KeyError if there is none)."""
        for c in self.components:
            if c.name == name:
                return c
        raise KeyError(name)

    def outputs(self):
        """Every output connector as ``component::connector``, in the SSD's order: what an engine records."""
        return [f"{c.name}::{n}" for c in self.components for n, kind in c.connectors.items() if kind == "output"]

    def steps(self, stop, where):
        """The run to ``stop`` (s; None: the SSD's stopTime) as (stop time, s; number of steps).

        Raises
        ------
        SSPError
            Naming ``where`` (the SSP file), for a stop time not after the start
            or a run that is not a whole number of steps.
        """
        from cosim.engine import limits

        T = self.stop if stop is None else float(stop)
        if not (math.isfinite(T) and T > self.start):
            raise SSPError(f"{where}: the stop time must be after the start time {self.start:g} s, got {T:g} s")
        limits.check_steps((T - self.start) / self.step, self.step, f"the system of {where}")
        # What an engine records: the time and every output connector at every communication point.
        limits.check_output(int((T - self.start) / self.step) + 1, 1 + len(self.outputs()), "ssp_results.csv")
        n = int(round((T - self.start) / self.step))
        if n < 1 or not math.isclose(self.start + n * self.step, T, rel_tol=1e-9, abs_tol=1e-12):
            raise SSPError(f"{where}: the run from {self.start:g} s to {T:g} s "
                           f"is not a whole number of {self.step:g} s steps")
        return T, n


def ssd_xml(structure):
    """The SystemStructure.ssd text (bytes, UTF-8) of ``structure``."""
    for prefix, uri in NS.items():
        ET.register_namespace(prefix, uri)
    q = {p: (lambda tag, uri=uri: f"{{{uri}}}{tag}") for p, uri in NS.items()}
    root = ET.Element(q["ssd"]("SystemStructureDescription"), {"name": structure.name, "version": "1.0"})
    system = ET.SubElement(root, q["ssd"]("System"), {"name": structure.name, "description": structure.description})
    elements = ET.SubElement(system, q["ssd"]("Elements"))
    for c in structure.components:
        comp = ET.SubElement(elements, q["ssd"]("Component"), {"name": c.name, "type": FMU_TYPE, "source": c.source})
        if c.connectors:
            conns = ET.SubElement(comp, q["ssd"]("Connectors"))
            for name, kind in c.connectors.items():
                conn = ET.SubElement(conns, q["ssd"]("Connector"), {"name": name, "kind": kind})
                ET.SubElement(conn, q["ssc"]("Real"))
        if c.parameters:
            bindings = ET.SubElement(comp, q["ssd"]("ParameterBindings"))
            binding = ET.SubElement(bindings, q["ssd"]("ParameterBinding"))
            values = ET.SubElement(binding, q["ssd"]("ParameterValues"))
            pset = ET.SubElement(values, q["ssv"]("ParameterSet"), {"version": "1.0", "name": structure.parameter_set})
            params = ET.SubElement(pset, q["ssv"]("Parameters"))
            for name, value in c.parameters.items():
                p = ET.SubElement(params, q["ssv"]("Parameter"), {"name": name})
                ET.SubElement(p, q["ssv"]("Real"), {"value": repr(float(value))})
    connections = ET.SubElement(system, q["ssd"]("Connections"))
    for a, ac, b, bc in structure.connections:
        ET.SubElement(connections, q["ssd"]("Connection"),
                      {"startElement": a, "startConnector": ac, "endElement": b, "endConnector": bc})
    experiment = ET.SubElement(root, q["ssd"]("DefaultExperiment"),
                               {"startTime": repr(float(structure.start)), "stopTime": repr(float(structure.stop))})
    annotations = ET.SubElement(experiment, q["ssd"]("Annotations"))
    annotation = ET.SubElement(annotations, q["ssc"]("Annotation"), {"type": OSP_ANNOTATION})
    algorithm = ET.SubElement(annotation, q["osp"]("Algorithm"))
    ET.SubElement(algorithm, q["osp"]("FixedStepAlgorithm"), {"baseStepSize": repr(float(structure.step))})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def write_ssp(path, structure, fmus):
    """Write ``structure`` and its FMUs into the .ssp archive ``path``, atomically.

    Parameters
    ----------
    path : str
    structure : SystemStructure
        Each component's ``source`` is its path inside the archive
        (``resources/NAME.fmu``).
    fmus : dict of str to str
        Component name -> the .fmu file to store for it.
    """
    from cosim.fmi.fmu import read_model_description

    # One-line FMUError for a missing or broken FMU, SSPError for a connection it cannot take.
    described = {}
    for c in structure.components:
        if fmus[c.name] not in described:
            described[fmus[c.name]] = read_model_description(fmus[c.name])
    check_connections(structure, {c.name: described[fmus[c.name]] for c in structure.components})
    out_dir = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise SSPError(f"--out {path} is a directory; pass the .ssp file to write")
    tmp = None
    try:
        os.makedirs(out_dir, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".partial-", suffix=".ssp", dir=out_dir)
        os.close(fd)
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(SSD_NAME, ssd_xml(structure))
            for source, fmu in _archive_members(structure, fmus).items():
                z.write(fmu, source)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as exc:
        raise SSPError(f"cannot write {path}: {exc.strerror} ({exc.filename}); pass another --out") from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.remove(tmp)


def _archive_members(structure, fmus):
    """Archive path -> FMU file, one entry per source: instances of one FMU share it (13 instances, 3 FMUs)."""
    members = {}
    for c in structure.components:
        fmu = os.path.abspath(fmus[c.name])
        if members.setdefault(c.source, fmu) != fmu:
            raise SSPError(f"components sharing {c.source} are given different FMU files ({members[c.source]} and {fmu})")
    return members


def check_connections(structure, model_descriptions):
    """Raise SSPError if a connection or parameter names a variable its FMU lacks or has the wrong causality."""
    variables = {name: {v.name: v for v in md.modelVariables} for name, md in model_descriptions.items()}
    for a, ac, b, bc in structure.connections:
        for element, connector, causality in ((a, ac, "output"), (b, bc, "input")):
            v = variables[element].get(connector)
            if v is None or v.causality != causality:
                found = "missing" if v is None else f"a {v.causality}"
                raise SSPError(f"connection {a}.{ac} -> {b}.{bc}: {element}.{connector} must be an {causality} "
                               f"of its FMU but is {found}")
            if v.type not in ("Float64", "Real") or v.dimensions:  # Real: FMI 2.0's name
                raise SSPError(f"{element}.{connector} is not a scalar Float64; keep FMU interfaces scalar")
    for c in structure.components:
        for name in c.parameters:
            v = variables[c.name].get(name)
            if v is None or v.initial not in ("exact", "approx", None) or v.causality not in ("parameter", "input", "local"):
                raise SSPError(f"parameter {c.name}.{name}: the FMU has no settable variable of that name")


def read_ssp(path):
    """Read and check an .ssp archive; every way it can be unusable is one SSPError line.

    Checks: the file exists and is a zip; it holds a SystemStructure.ssd that
    parses, is SSP version 1.0 and has a step size; every component's FMU is
    in the archive and is a readable FMI 3 or FMI 2 Co-Simulation FMU; every
    connection joins an output to an input that exist.

    Returns
    -------
    SystemStructure
    """
    from cosim.fmi.fmu import read_model_description

    path = os.fspath(path)
    if not os.path.isfile(path):
        raise SSPError(f"SSP file not found: {path} (build it with 'make ssp')")
    if not zipfile.is_zipfile(path):
        raise SSPError(f"not an SSP file (not a zip archive): {path} (rebuild it with 'make ssp')")
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        if SSD_NAME not in names:
            raise SSPError(f"{path} holds no {SSD_NAME}; it is not an SSP file (rebuild it with 'make ssp')")
        try:
            root = ET.fromstring(z.read(SSD_NAME))
        except (ET.ParseError, zipfile.BadZipFile, OSError) as exc:
            raise SSPError(f"cannot read {SSD_NAME} in {path}: {exc} (rebuild it with 'make ssp')") from None
        structure = _parse_ssd(root, path)
        descriptions = {}
        with tempfile.TemporaryDirectory(prefix="ssp-check-") as tmp:
            for c in structure.components:
                if c.source not in names:
                    raise SSPError(f"{path}: component {c.name!r} points at {c.source}, which the archive does not hold; "
                                   "rebuild it with 'make ssp'")
                local = os.path.join(tmp, os.path.basename(c.source))
                try:
                    with open(local, "wb") as f:
                        f.write(z.read(c.source))
                except (zipfile.BadZipFile, OSError, EOFError) as exc:
                    raise SSPError(f"{path}: cannot extract {c.source}: {exc} (rebuild it with 'make ssp')") from None
                try:
                    descriptions[c.name] = read_model_description(local)
                except FMUError as exc:
                    raise SSPError(f"{path}: component {c.name!r}: {exc}".replace(local, c.source)) from None
    check_connections(structure, descriptions)
    return structure


def _parse_ssd(root, path):
    def tag(prefix, name):
        return f"{{{NS[prefix]}}}{name}"

    if root.tag != tag("ssd", "SystemStructureDescription"):
        raise SSPError(f"{path}: {SSD_NAME} is not an SSP System Structure Description")
    if root.get("version") != "1.0":
        raise SSPError(f"{path}: SSP version {root.get('version')!r}; this tool (and Ecos) read SSP 1.0")
    system = root.find(tag("ssd", "System"))
    if system is None:
        raise SSPError(f"{path}: {SSD_NAME} has no System")
    components, set_names = [], set()
    for el in system.iterfind(f"{tag('ssd', 'Elements')}/{tag('ssd', 'Component')}"):
        c = Component(el.get("name", ""), el.get("source", ""))
        for conn in el.iterfind(f"{tag('ssd', 'Connectors')}/{tag('ssd', 'Connector')}"):
            c.connectors[conn.get("name")] = conn.get("kind")
        for pset in el.iter(tag("ssv", "ParameterSet")):
            set_names.add(pset.get("name"))
            for p in pset.iter(tag("ssv", "Parameter")):
                real = p.find(tag("ssv", "Real"))
                if real is not None:
                    c.parameters[p.get("name")] = float(real.get("value"))
        if el.find(f"{tag('ssd', 'ParameterBindings')}/{tag('ssd', 'ParameterBinding')}[@source]") is not None:
            raise SSPError(f"{path}: component {c.name!r} binds parameters from a separate file; "
                           "this tool reads only inline ParameterValues")
        components.append(c)
    if not components:
        raise SSPError(f"{path}: {SSD_NAME} has no components")
    if len(set_names) > 1:
        raise SSPError(f"{path}: parameter sets {sorted(set_names)}; Ecos applies one named set, so use one name")
    by_name = {c.name: c for c in components}
    connections = []
    for el in system.iterfind(f"{tag('ssd', 'Connections')}/{tag('ssd', 'Connection')}"):
        conn = (el.get("startElement"), el.get("startConnector"), el.get("endElement"), el.get("endConnector"))
        for element, connector in (conn[0:2], conn[2:4]):
            if element not in by_name:
                raise SSPError(f"{path}: a connection names the component {element!r}, which the SSD does not declare")
            if connector not in by_name[element].connectors:
                raise SSPError(f"{path}: a connection names {element}.{connector}, which is not a declared connector")
        connections.append(conn)
    experiment = root.find(tag("ssd", "DefaultExperiment"))
    step = None
    if experiment is not None:
        fixed = experiment.find(f".//{tag('osp', 'FixedStepAlgorithm')}")
        if fixed is not None:
            step = _float(fixed.get("baseStepSize"))
    if step is None:
        raise SSPError(f"{path}: no communication step size: the DefaultExperiment needs "
                       '<osp:FixedStepAlgorithm baseStepSize="..."/> (rebuild it with \'make ssp\')')
    if not (math.isfinite(step) and step > 0):
        raise SSPError(f"{path}: the communication step size baseStepSize = {step:g} s must be a positive "
                       "number (rebuild it with 'make ssp')")
    start = _float(experiment.get("startTime", "0"))
    stop = _float(experiment.get("stopTime"))
    if stop is None or start is None or not stop > start:
        raise SSPError(f"{path}: the DefaultExperiment needs startTime < stopTime (s)")
    return SystemStructure(root.get("name", ""), components, tuple(connections), step, start, stop,
                           next(iter(set_names)) if set_names else None, system.get("description", ""))


def _float(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def closed_loop(step=tables.STEP, duration=2.0, leg=STUDY_LEG, speed=tables.STROKE.speed, stroke=tables.STROKE.length,
                direction=(1.0, 0.0, 0.0), sources=None):
    """The stroke scenario's closed loop as a SystemStructure (SI units).

    The trajectory starts at the foot position of ``leg.q0`` (forward
    kinematics of :mod:`cosim.leg.kinematics`), as the Python master's
    :func:`cosim.leg.trajectory.stroke` starts at the foot position it reads.

    Parameters
    ----------
    step, duration : float
        Communication step and stop time, in s.
    leg : Leg
        Its L1, L2, L3 (m) go to both the controller and the leg, its initial
        angles (rad) to the leg; default the study's.
    speed, stroke : float
        Foot speed (m/s) and stroke length (m).
    direction : sequence of 3 floats
        Stroke direction, base frame.
    sources : dict of str to str, optional
        Component name -> archive path; default ``resources/<FMU name>``.
    """
    import numpy as np

    from cosim.fmi import leg_fmu
    from cosim.leg import kinematics

    q0 = np.asarray(leg.q0, dtype=float)
    p0 = kinematics.foot_position(q0, leg)
    sources = {**DEFAULT_SOURCES, **(sources or {})}
    L = dict(zip(leg_fmu.LENGTHS, leg.lengths))
    trajectory = Component("trajectory", sources["trajectory"],
                           {f"foot_v{a}_des": "output" for a in "xyz"},
                           {"speed": speed, "stroke": stroke,
                            "x_start": p0[0], "y_start": p0[1], "z_start": p0[2],
                            "dir_x": direction[0], "dir_y": direction[1], "dir_z": direction[2]})
    controller = Component("controller", sources["controller"],
                           {**{f"q_{i}": "input" for i in (1, 2, 3)},
                            **{f"foot_v{a}_des": "input" for a in "xyz"},
                            **{f"qdot_cmd_{i}": "output" for i in (1, 2, 3)}},
                           dict(L))
    plant = Component("leg", sources["leg"],
                      {**{f"qdot_cmd_{i}": "input" for i in (1, 2, 3)},
                       **{n: "output" for n in leg_fmu.JOINT_ANGLES + leg_fmu.FOOT}},
                      {**L, **dict(zip(leg_fmu.INITIAL_ANGLES, map(float, q0)))})
    return SystemStructure(
        "HexapodLegStroke", [trajectory, controller, plant], CLOSED_LOOP_CONNECTIONS, float(step), 0.0, float(duration),
        "stroke", "Hexapod leg, the study's forward stroke: trajectory -> inverse-Jacobian controller -> leg -> controller")


def _resource(name):
    """The archive path of the FMU ``name`` of cosim.tables.FMUS: resources/ and its file name."""
    return "resources/" + os.path.basename(tables.fmu(name).path)


DEFAULT_SOURCES = {
    "trajectory": _resource("HexapodLegStrokeTrajectory"),
    "controller": _resource("HexapodLegController"),
    "leg": _resource("HexapodLeg"),
}


#: Archive paths of the hexapod system's three FMUs.
HEXAPOD_SOURCES = {
    "gait": _resource("HexapodLegGait"),
    "controller": _resource("HexapodLegClosedController"),
    "leg": _resource("HexapodLeg"),
}

#: Parameters of the closed controller FMU beside the lengths, SI, as its defaults: the closed law's
#: (cosim.tables.CLOSED: gain K 1/s, sigma_0 and lambda_max m/rad, speed limit rad/s), by the FMU's names.
CLOSED_CONTROLLER_DEFAULTS = {fmu_name: float(getattr(tables.CLOSED, name))
                              for name, fmu_name in tables.CLOSED_FMU_PARAMETERS.items()}


def hexapod_connections(n_legs=6):
    """The hexapod system's connections, per leg (see the module docstring): 15 per leg."""
    out = []
    for i in range(1, n_legs + 1):
        gait, ctrl, leg = "gait", f"controller{i}", f"leg{i}"
        out += [(gait, f"leg{i}_foot_{a}_des", ctrl, f"foot_{a}_des") for a in "xyz"]
        out += [(gait, f"leg{i}_foot_v{a}_des", ctrl, f"foot_v{a}_des") for a in "xyz"]
        out += [(leg, f"q_{j}", ctrl, f"q_{j}") for j in (1, 2, 3)]
        out += [(leg, f"foot_{a}", ctrl, f"foot_{a}") for a in "xyz"]
        out += [(ctrl, f"qdot_cmd_{j}", leg, f"qdot_cmd_{j}") for j in (1, 2, 3)]
    return tuple(out)


def gait_parameters(robot, plan, step):
    """The gait FMU's parameters (SI) that make it output ``plan``'s foot targets.

    Parameters
    ----------
    robot : Robot
    plan : WalkPlan
        From :func:`cosim.hexapod.gait.plan_walk` (its gait and command).
    step : float
        The communication step, s: the FMU's chord velocity looks ``h`` ahead.

    Returns
    -------
    dict of str to float
    """
    g, c = plan.gait, plan.command
    # With cycles given, the FMU's walk time cycles T is the plan's to the bit.
    cycles = float(c.cycles) if c.distance is None else plan.walk_time / plan.cycle_time
    p = {"duty": g.duty, "cycle_time": plan.cycle_time, "cycles": cycles, "speed": c.speed, "heading": c.heading,
         "yaw_rate": c.yaw_rate, "step_height": c.step_height,
         "lift_fraction": c.lift_fraction, "body_height": plan.info["body_height_m"],
         "shift_x": c.shift[0], "shift_y": c.shift[1], "shift_z": c.shift[2],
         "roll": c.roll, "pitch": c.pitch, "yaw": c.yaw, "h": step}
    for i, (off, rl) in enumerate(zip(g.offsets, robot.legs), 1):
        m = rl.mount
        p.update({f"leg{i}_offset": off, f"leg{i}_mount_x": m.x, f"leg{i}_mount_y": m.y, f"leg{i}_mount_z": m.z,
                  f"leg{i}_mount_yaw": m.yaw, f"leg{i}_neutral_x": rl.neutral[0], f"leg{i}_neutral_y": rl.neutral[1]})
    return {k: float(v) for k, v in p.items()}


def hexapod_system(robot, g, command, step=tables.STEP, controller=None, sources=None, name="HexapodTripod"):
    """The walking hexapod as a SystemStructure: gait FMU, six closed controllers, six legs (SI units).

    The plan (:func:`cosim.hexapod.gait.plan_walk`) gives the gait's parameters,
    each leg's initial angles (its foot on the first target) and the stop
    time (the last swing landed, a whole number of steps).

    Parameters
    ----------
    robot : Robot
        Six legs: lengths (given to leg and controller), mounts and neutral feet (to the gait).
    g : Gait
    command : WalkCommand
    step : float
        Communication step, s.
    controller : dict of str to float, optional
        Closed controller parameters beside the lengths (:data:`CLOSED_CONTROLLER_DEFAULTS`).
    sources : dict of str to str, optional
        "gait", "controller", "leg" -> archive path; default :data:`HEXAPOD_SOURCES`.
    name : str

    Returns
    -------
    SystemStructure, WalkPlan
    """
    from cosim.fmi import leg_fmu
    from cosim.hexapod.gait import plan_walk

    if len(robot.legs) != 6:
        raise SSPError(f"the hexapod system needs six legs; {robot.source or robot.name} has {len(robot.legs)}")
    plan = plan_walk(robot, g, command, step)
    sources = {**HEXAPOD_SOURCES, **(sources or {})}
    ctrl_params = {**CLOSED_CONTROLLER_DEFAULTS, **(controller or {})}
    unknown = sorted(set(ctrl_params) - set(CLOSED_CONTROLLER_DEFAULTS))
    if unknown:
        raise SSPError(f"unknown closed controller parameter(s) {', '.join(unknown)}; "
                       f"choose from {', '.join(CLOSED_CONTROLLER_DEFAULTS)}")
    bad = [k for k, v in ctrl_params.items() if not (math.isfinite(float(v)) and float(v) >= 0)]
    if bad or not ctrl_params["lambda_max"] < ctrl_params["sigma_0"] or ctrl_params["speed_limit"] <= 0:
        raise SSPError(f"closed controller parameters {ctrl_params}: need finite values >= 0, "
                       "lambda_max < sigma_0 and speed_limit > 0")
    if ctrl_params["K"] * step >= 1.0:
        # A Jacobi engine (Ecos) applies each command one step late: e_k+1 = e_k - K h e_k-1, whose
        # roots z^2 - z + K h = 0 leave the unit circle at K h = 1 (without the delay it would be 2).
        raise SSPError(f"gain K = {ctrl_params['K']:g} 1/s with a {step:g} s step is unstable with the one-step "
                       f"delay of a Jacobi engine (K h >= 1); use a gain below {1.0 / step:g} 1/s or a smaller step")
    gait_outputs = {f"leg{i}_foot_{v}{a}_des": "output" for i in range(1, 7) for v in ("", "v") for a in "xyz"}
    components = [Component("gait", sources["gait"], gait_outputs, gait_parameters(robot, plan, step))]
    for i, rl in enumerate(robot.legs, 1):
        L = dict(zip(leg_fmu.LENGTHS, map(float, rl.leg.lengths)))
        components.append(Component(
            f"controller{i}", sources["controller"],
            {**{f"q_{j}": "input" for j in (1, 2, 3)}, **{f"foot_{a}": "input" for a in "xyz"},
             **{f"foot_{a}_des": "input" for a in "xyz"}, **{f"foot_v{a}_des": "input" for a in "xyz"},
             **{f"qdot_cmd_{j}": "output" for j in (1, 2, 3)}},
            {**L, **{k: float(v) for k, v in ctrl_params.items()}}))
        components.append(Component(
            f"leg{i}", sources["leg"],
            {**{f"qdot_cmd_{j}": "input" for j in (1, 2, 3)},
             **{n: "output" for n in leg_fmu.JOINT_ANGLES + leg_fmu.FOOT}},
            {**L, **dict(zip(leg_fmu.INITIAL_ANGLES, map(float, plan.q0[i - 1])))}))
    structure = SystemStructure(
        name, components, hexapod_connections(), float(step), 0.0, float(plan.time[-1]), "walk",
        f"The hexapod walking ({g.name} gait, {plan.walk_time / plan.cycle_time:g} cycles of {plan.cycle_time:.4g} s): "
        "gait -> six closed-loop controllers -> six legs -> controllers")
    return structure, plan


def hexapod_fmus(gait, controller, leg):
    """Component name -> FMU file for :func:`write_ssp` of a :func:`hexapod_system`."""
    return {"gait": gait, **{f"controller{i}": controller for i in range(1, 7)}, **{f"leg{i}": leg for i in range(1, 7)}}
