"""Repairs of rumoca 0.9.20's FMI 2.0 output, each restoring one rule of FMI 2.0.4, and their check.

rumoca's ``fmi2`` target writes a modelDescription.xml that breaks the
standard in five ways (issue 20); FMI Library, which libcosim loads FMUs with,
refuses it ("Cannot continue") and fmpy's validation reports hundreds of
problems. :func:`repair_model_description` restores each rule, named in
:data:`REPAIRS` (the list docs/exchange.md quotes); :func:`check_model_description`
checks the repaired text against the same rules, so a rumoca upgrade that
changes its output fails the build with one line instead of shipping a
broken FMU. :func:`replace_do_step` is not a standard rule: it gives the FMI 2
Co-Simulation step the integrator of rumoca's FMI 3 step, and
:func:`settle_algebraics` the evaluation order of its FMI 3 code, so both
versions return the same numbers.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

#: (name, FMI 2.0.4 rule restored) of each repair, in the order applied.
REPAIRS = (
    ("derivative", "2.2.8 ModelStructure/Derivatives: each listed state derivative is a Real variable with the "
                   "attribute derivative = the index of its state"),
    ("no-start-on-calculated", "2.2.7 ScalarVariable: a variable with initial=\"calculated\" has no start value"),
    ("unit-definitions", "2.2.2 UnitDefinitions: every unit a variable uses is defined in <UnitDefinitions>"),
    ("initial-unknowns", "2.2.8 ModelStructure/InitialUnknowns: lists every output, state derivative and state "
                         "with initial=\"approx\" or \"calculated\", ascending by index"),
    ("no-empty-lists", "2.2.8 schema fmi2ModelDescription.xsd: <Derivatives> and <InitialUnknowns> hold at least "
                       "one <Unknown>, else are left out"),
)

#: The children of fmiModelDescription in the order the FMI 2.0 schema requires (2.2.1).
_ORDER = ("ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions", "LogCategories",
          "DefaultExperiment", "VendorAnnotations", "ModelVariables", "ModelStructure")


class RepairError(ValueError):
    """The FMI 2 model description cannot be repaired, or still breaks a rule after the repairs."""


def _variables(root):
    mv = root.find("ModelVariables")
    if mv is None:
        raise RepairError("no <ModelVariables>")
    return list(mv.findall("ScalarVariable"))


def _initial(var):
    """The variable's initial attribute, with FMI 2.0.4's defaults (table in 2.2.7)."""
    if var.get("initial"):
        return var.get("initial")
    causality, variability = var.get("causality", "local"), var.get("variability", "continuous")
    if causality in ("input", "independent"):
        return None
    if variability == "constant" or causality in ("parameter", "calculatedParameter") and variability != "continuous":
        return "exact" if causality != "calculatedParameter" else "calculated"
    return "calculated" if causality in ("output", "local") else None


def _state_of(name):
    m = re.fullmatch(r"der\((.+)\)", name)
    return m.group(1) if m else None


def repair_model_description(text):
    """The FMI 2.0 modelDescription.xml ``text`` with rumoca's five breaches repaired.

    Returns
    -------
    str
        The repaired XML.
    """
    root = ET.fromstring(text)
    variables = _variables(root)
    index = {v.get("name"): i + 1 for i, v in enumerate(variables)}  # FMI 2 indices are 1-based
    structure = root.find("ModelStructure")
    if structure is None:
        raise RepairError("no <ModelStructure>")

    # derivative (2.2.8): each state derivative names its state's index
    derivatives = structure.find("Derivatives")
    der_indices = []
    if derivatives is not None:
        for unknown in derivatives.findall("Unknown"):
            i = int(unknown.get("index"))
            var = variables[i - 1]
            state = _state_of(var.get("name"))
            if state not in index:
                raise RepairError(f"the derivative {var.get('name')!r} names no state variable")
            var.find("Real").set("derivative", str(index[state]))
            der_indices.append(i)

    # no-start-on-calculated (2.2.7): a calculated variable gets its value from the model, not a start
    for var in variables:
        if _initial(var) == "calculated":
            for typed in var:
                typed.attrib.pop("start", None)

    # unit-definitions (2.2.2): every unit used is defined
    units = sorted({t.get("unit") for v in variables for t in v if t.get("unit")})
    old = root.find("UnitDefinitions")
    if old is not None:
        root.remove(old)
    if units:
        defs = ET.Element("UnitDefinitions")
        for u in units:
            ET.SubElement(defs, "Unit", name=u)
        root.append(defs)

    # initial-unknowns (2.2.8): outputs, derivatives and states with initial approx/calculated, ascending
    states = {index[_state_of(variables[i - 1].get("name"))] for i in der_indices}
    wanted = set()
    for i, var in enumerate(variables, start=1):
        if _initial(var) in ("approx", "calculated") and (
                var.get("causality") == "output" or i in der_indices or i in states):
            wanted.add(i)
    initial = structure.find("InitialUnknowns")
    if initial is not None:
        structure.remove(initial)
    # no-empty-lists (2.2.8, the schema): an empty list is left out
    if derivatives is not None and not der_indices:
        structure.remove(derivatives)
    outputs = structure.find("Outputs")
    if outputs is not None and not outputs.findall("Unknown"):
        structure.remove(outputs)
    if wanted:
        initial = ET.SubElement(structure, "InitialUnknowns")
        for i in sorted(wanted):
            ET.SubElement(initial, "Unknown", index=str(i))

    children = sorted(root, key=lambda e: _ORDER.index(e.tag) if e.tag in _ORDER else len(_ORDER))
    root[:] = children
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def check_model_description(text):
    """The rules of :data:`REPAIRS` that the modelDescription.xml ``text`` breaks, one line each.

    Returns
    -------
    list of str
        Empty when the file keeps every rule.
    """
    root = ET.fromstring(text)
    problems = []
    if root.get("fmiVersion") != "2.0":
        return [f"fmiVersion is {root.get('fmiVersion')!r}, not '2.0'"]
    variables = _variables(root)
    index = {v.get("name"): i + 1 for i, v in enumerate(variables)}
    structure = root.find("ModelStructure")
    for tag in ("Outputs", "Derivatives", "InitialUnknowns"):
        el = structure.find(tag)
        if el is not None and not el.findall("Unknown"):
            problems.append(f"no-empty-lists: <{tag}> is empty")
    der = [int(u.get("index")) for u in structure.findall("Derivatives/Unknown")]
    for i in der:
        real = variables[i - 1].find("Real")
        state = _state_of(variables[i - 1].get("name"))
        if real is None or real.get("derivative") != str(index.get(state)):
            problems.append(f"derivative: {variables[i - 1].get('name')} lacks derivative=\"{index.get(state)}\"")
    for v in variables:
        if _initial(v) == "calculated" and any("start" in t.attrib for t in v):
            problems.append(f"no-start-on-calculated: {v.get('name')} has a start value")
    defined = {u.get("name") for u in root.findall("UnitDefinitions/Unit")}
    for u in sorted({t.get("unit") for v in variables for t in v if t.get("unit")} - defined):
        problems.append(f"unit-definitions: unit {u!r} is not defined")
    listed = [int(u.get("index")) for u in structure.findall("InitialUnknowns/Unknown")]
    if listed != sorted(listed):
        problems.append("initial-unknowns: not ascending by index")
    states = {index.get(_state_of(variables[i - 1].get("name"))) for i in der}
    for i, v in enumerate(variables, start=1):
        if _initial(v) in ("approx", "calculated") and (v.get("causality") == "output" or i in der or i in states) \
                and i not in listed:
            problems.append(f"initial-unknowns: {v.get('name')} is not listed")
    return problems


_ALGEBRAICS = "static void compute_algebraics(ModelInstance* m) {\n"
_DERIVATIVES = "static void compute_derivatives(ModelInstance* m) {\n"
_SETTLE = """/* fmus/fmi2_repair.py: rumoca's FMI 2 compute_algebraics evaluates the outputs before the algebraic
 * variables, each in one pass: a chain output -> algebraic -> output reads values of the previous
 * evaluation. Repeated until nothing changes (bit for bit), the passes give the values in dependency
 * order, as rumoca's FMI 3 code computes them; an acyclic chain settles in as many passes as it is long. */
static void compute_algebraics(ModelInstance* m) {
#if N_ALGEBRAICS + N_OUTPUTS > 0
    fmi2Real y0[N_ALGEBRAICS > 0 ? N_ALGEBRAICS : 1];
    fmi2Real w0[N_OUTPUTS > 0 ? N_OUTPUTS : 1];
    for (int pass = 0; pass <= N_ALGEBRAICS + N_OUTPUTS; pass++) {
        memcpy(y0, m->y, sizeof y0);
        memcpy(w0, m->w, sizeof w0);
        compute_algebraics_once(m);
        if (memcmp(y0, m->y, sizeof y0) == 0 && memcmp(w0, m->w, sizeof w0) == 0) break;
    }
#else
    compute_algebraics_once(m);
#endif
}

"""


def settle_algebraics(fmi2_source):
    """The FMI 2 C source with ``compute_algebraics`` repeated until its values stop changing.

    rumoca's FMI 2 ``compute_algebraics`` assigns every output first, then
    every algebraic variable, in one pass each; an output that depends on an
    algebraic variable that depends on another output (the closed
    controller's speed scale: outputs sigma_min, damping -> algebraics u_i,
    peak -> outputs speed_scale, qdot_cmd_i) reads the previous evaluation's
    values. The FMI 3 target sorts the equations; repeating the pass until
    no value changes gives the same numbers.
    """
    if fmi2_source.count(_ALGEBRAICS) != 1 or fmi2_source.count(_DERIVATIVES) != 1:
        raise RepairError("rumoca's FMI 2 source has no compute_algebraics / compute_derivatives where expected")
    text = fmi2_source.replace(_ALGEBRAICS, "static void compute_algebraics_once(ModelInstance* m) {\n")
    return text.replace(_DERIVATIVES, _SETTLE + _DERIVATIVES)


_DO_STEP = re.compile(r"(FMI2_EXPORT fmi2Status fmi2DoStep\(.*?\n\{\n)(.*?)(\n\}\n)", re.S)
_FMI3_INTEGRATOR = re.compile(r"static fmi3Status rk45_eval\(ModelInstance\* m, double t, const fmi3Float64 x\[\], "
                              r"fmi3Float64 dxdt\[\]\);\n(.*?)\nFMI3_Export fmi3Status fmi3GetOutputDerivatives", re.S)
_REL_TOL = re.compile(r"m->relative_tolerance = ([0-9.eE+-]+);")


def replace_do_step(fmi2_source, fmi3_source):
    """The FMI 2 C source with its forward-Euler ``fmi2DoStep`` replaced by the FMI 3 source's RK45.

    rumoca's FMI 2 Co-Simulation step is forward Euler over ten sub-steps, its
    FMI 3 step an adaptive Dormand-Prince (RK45) integrator: the same model
    would return different numbers in the two versions. The integrator's C
    code is taken from rumoca's own FMI 3 source of the same model, with the
    FMI 3 types renamed and the relative tolerance fixed at the FMI 3 default
    (an FMI 3 instance keeps it unless the importer sets one, and ours do not).
    """
    m3 = _FMI3_INTEGRATOR.search(fmi3_source)
    tol = _REL_TOL.search(fmi3_source)
    if not m3 or not tol:
        raise RepairError("rumoca's FMI 3 source has no RK45 integrator where expected")
    body = "static fmi3Status rk45_eval(ModelInstance* m, double t, const fmi3Float64 x[], fmi3Float64 dxdt[]);\n" \
        + m3.group(1)
    body = re.sub(r"\n\s*if \(m->evaluation_error\)[^\n]*", "", body)  # FMI 2's instance has no such flag
    body = body.replace("m->relative_tolerance", "RUMOCA_FMI2_RK45_REL_TOL")
    for a, b in (("fmi3Status", "fmi2Status"), ("fmi3Float64", "fmi2Real"), ("fmi3OK", "fmi2OK"),
                 ("fmi3Error", "fmi2Error")):
        body = body.replace(a, b)
    if "fmi3" in body or "evaluation_error" in body:
        raise RepairError("rumoca's FMI 3 integrator uses names the FMI 2 source lacks")
    step = _DO_STEP.search(fmi2_source)
    if not step or "forward Euler" not in step.group(2):
        raise RepairError("rumoca's FMI 2 source has no forward-Euler fmi2DoStep where expected")
    new_step = ("    (void)noSetFMUStatePriorToCurrentPoint;\n"
                "    ModelInstance* m = (ModelInstance*)c;\n"
                "    /* The FMI 3 target's integrator (fmus/fmi2_repair.py): both versions give the same numbers. */\n"
                "    return rk45_integrate(m, currentCommunicationPoint, "
                "currentCommunicationPoint + communicationStepSize);")
    header = f"/* fmus/fmi2_repair.py: rumoca's FMI 3 Co-Simulation integrator */\n" \
             f"#define RUMOCA_FMI2_RK45_REL_TOL {tol.group(1)}\n"
    return (fmi2_source[:step.start()] + header + body + "\n\n" + step.group(1) + new_step + step.group(3)
            + fmi2_source[step.end():])
