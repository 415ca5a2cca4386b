"""A leg FMU that fails on purpose: a few lines of C against the FMI 3 headers fmpy ships.

It has the leg FMU's interface (the variable names of fmus/HexapodLeg.fmu:
q_1..q_3, the foot, knee and ankle, the joint speed commands, L1..L3 and the
initial angles), integrates q' = qdot_cmd with explicit Euler over each step
and computes the DH frame origins of the study's leg, so ``simulate``,
``walk`` and a sweep accept it. Its parameter ``fault`` picks a failure of
fmi3DoStep once the step starts at or after ``fault_time`` (s):

0 none, 1 abort(), 2 a segmentation fault, 3 never returns, 4 returns
fmi3Discard, 5 returns fmi3Error, 6 NaN outputs.
"""

import os
import re
import subprocess
import zipfile

NONE, ABORT, SEGFAULT, HANG, DISCARD, ERROR, NAN = range(7)
TOKEN = "{cosim-fault-leg}"
IDENTIFIER = "FaultLeg"

# Value references, in this order: the outputs, the inputs, the parameters, the states.
OUTPUTS = ("q_1", "q_2", "q_3", "foot_x", "foot_y", "foot_z", "knee_x", "knee_y", "knee_z",
           "ankle_x", "ankle_y", "ankle_z")
INPUTS = ("qdot_cmd_1", "qdot_cmd_2", "qdot_cmd_3")
PARAMETERS = (("L1", 0.05), ("L2", 0.10), ("L3", 0.10), ("fault", 0.0), ("fault_time", 0.0))
STATES = (("hip.phi", 1.5707963267948966), ("knee.phi", 0.8726646259971648), ("ankle.phi", 1.5707963267948966))

SOURCE = r"""
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "fmi3Functions.h"

enum { NY = 12, NU = 3 };
typedef struct { double y[NY], u[NU], L[3], fault, fault_time, q[3]; } Leg;
static const double START[9] = { 0.05, 0.10, 0.10, FAULT, FAULT_TIME, 1.5707963267948966, 0.8726646259971648,
                                 1.5707963267948966 };

static void outputs(Leg *m) {
    double c1 = cos(m->q[0]), s1 = sin(m->q[0]), c2 = cos(m->q[1]), s2 = sin(m->q[1]);
    double c23 = cos(m->q[1] + m->q[2]), s23 = sin(m->q[1] + m->q[2]);
    double r_knee = m->L[0], r_ankle = m->L[0] + m->L[1] * c2, r_foot = r_ankle + m->L[2] * c23;
    double y[NY] = { m->q[0], m->q[1], m->q[2], r_foot * c1, r_foot * s1, -(m->L[1] * s2 + m->L[2] * s23),
                     r_knee * c1, r_knee * s1, 0.0, r_ankle * c1, r_ankle * s1, -m->L[1] * s2 };
    memcpy(m->y, y, sizeof y);
}

static void start(Leg *m) {
    memset(m, 0, sizeof *m);
    memcpy(m->L, START, 3 * sizeof(double));
    m->fault = START[3]; m->fault_time = START[4];
    memcpy(m->q, START + 5, 3 * sizeof(double));
    outputs(m);
}

static double *slot(Leg *m, fmi3ValueReference vr) {
    if (vr < NY) return &m->y[vr];
    if (vr < NY + NU) return &m->u[vr - NY];
    switch (vr - NY - NU) {
    case 0: case 1: case 2: return &m->L[vr - NY - NU];
    case 3: return &m->fault;
    case 4: return &m->fault_time;
    case 5: case 6: case 7: return &m->q[vr - NY - NU - 5];
    }
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
        fmi3Boolean visible, fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
        const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
        fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback update) {
    if (strcmp(token, "@TOKEN@") != 0) return NULL;
    Leg *m = malloc(sizeof *m);
    if (m) start(m);
    return m;
}
void fmi3FreeInstance(fmi3Instance i) { free(i); }
fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean tolDefined, fmi3Float64 tol,
        fmi3Float64 t0, fmi3Boolean stopDefined, fmi3Float64 stop) { return fmi3OK; }
fmi3Status fmi3ExitInitializationMode(fmi3Instance i) { outputs(i); return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance i) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance i) { start(i); return fmi3OK; }
fmi3Status fmi3GetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[], size_t nv) {
    for (size_t k = 0; k < n; k++) { double *p = slot(i, vr[k]); if (!p) return fmi3Error; v[k] = *p; }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[],
        size_t nv) {
    for (size_t k = 0; k < n; k++) { double *p = slot(i, vr[k]); if (!p) return fmi3Error; *p = v[k]; }
    return fmi3OK;
}
fmi3Status fmi3DoStep(fmi3Instance i, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
        fmi3Boolean *event, fmi3Boolean *terminate, fmi3Boolean *early, fmi3Float64 *last) {
    Leg *m = i;
    *event = fmi3False; *terminate = fmi3False; *early = fmi3False; *last = t + h;
    int fault = t >= m->fault_time - 1e-12 ? (int)m->fault : 0;
    switch (fault) {
    case 1: abort();
    case 2: raise(SIGSEGV); break;
    case 3: for (;;) pause();
    case 4: return fmi3Discard;
    case 5: return fmi3Error;
    }
    for (int k = 0; k < 3; k++) m->q[k] += h * m->u[k];
    outputs(m);
    if (fault == 6) m->y[4] = NAN;
    return fmi3OK;
}
"""


def _functions(header):
    """Every fmi3 function the header declares (fmpy binds them all when it loads a binary)."""
    with open(header) as f:
        return sorted(set(re.findall(r"\bFMI3_Export\s+(fmi3\w+)TYPE\s+fmi3\w+;", f.read())))


def model_description(token=TOKEN, version="3.0", fault=NONE, fault_time=0.0):
    """The modelDescription.xml text of the fault leg."""
    starts = {"fault": float(fault), "fault_time": float(fault_time)}
    rows = []
    vr = 0
    for name in OUTPUTS:
        rows.append(f'<Float64 name="{name}" valueReference="{vr}" causality="output" variability="continuous"/>')
        vr += 1
    for name in INPUTS:
        rows.append(f'<Float64 name="{name}" valueReference="{vr}" causality="input" variability="continuous" '
                    'start="0"/>')
        vr += 1
    for name, value in PARAMETERS:
        rows.append(f'<Float64 name="{name}" valueReference="{vr}" causality="parameter" variability="fixed" '
                    f'start="{starts.get(name, value)!r}"/>')
        vr += 1
    for name, value in STATES:
        rows.append(f'<Float64 name="{name}" valueReference="{vr}" causality="local" variability="continuous" '
                    f'initial="exact" start="{value!r}"/>')
        vr += 1
    outputs = "".join(f'<Output valueReference="{i}"/>' for i in range(len(OUTPUTS)))
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="{version}" '
            f'modelName="{IDENTIFIER}" instantiationToken="{token}">\n'
            f'<CoSimulation modelIdentifier="{IDENTIFIER}"/>\n<ModelVariables>\n' + "\n".join(rows)
            + f"\n</ModelVariables>\n<ModelStructure>{outputs}</ModelStructure>\n</fmiModelDescription>\n")


def build(directory, name="FaultLeg.fmu", fault=NONE, fault_time=0.0, token=TOKEN, platform="x86_64-linux"):
    """Compile the fault leg and zip it into ``directory/name``; returns its path.

    ``fault`` and ``fault_time`` are the binary's own start values (the
    command line sets no FMU parameter; a sweep sets them as start values).
    ``token`` goes into the modelDescription only (the binary keeps
    :data:`TOKEN`), ``platform`` names the binaries/ folder.
    """
    import fmpy

    include = os.path.join(os.path.dirname(fmpy.__file__), "c-code")
    os.makedirs(directory, exist_ok=True)
    so = os.path.join(directory, f"{IDENTIFIER}-{fault}-{fault_time!r}.so")
    if not os.path.isfile(so):
        src = os.path.join(directory, "fault_leg.c")
        with open(src, "w") as f:
            f.write(SOURCE.replace("@TOKEN@", TOKEN))
        implemented = set(re.findall(r"^\S.*?\b(fmi3\w+)\(", SOURCE, re.M))
        # The functions the fault leg does without: present (fmpy looks every one up), each failing if called.
        stubs = os.path.join(directory, "stubs.c")
        with open(stubs, "w") as f:
            f.write("".join(f"int {name}(void) {{ return 3; }}\n"
                            for name in _functions(os.path.join(include, "fmi3Functions.h"))
                            if name not in implemented))
        subprocess.run(["cc", "-shared", "-fPIC", "-O1", f"-I{include}", f"-DFAULT={fault}", f"-DFAULT_TIME={fault_time!r}",
                        "-o", so, src, stubs, "-lm"],
                       check=True, capture_output=True)
    path = os.path.join(directory, name)
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", model_description(token, fault=fault, fault_time=fault_time))
        z.write(so, f"binaries/{platform}/{IDENTIFIER}.so")
    return path
