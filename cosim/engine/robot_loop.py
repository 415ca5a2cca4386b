"""The dynamic robot walk's stepping loop in C: one robot FMU, six legs' law, the posture loop.

:func:`cosim.hexapod.dynamic_walk.walk_dynamic` runs it for ``engine="compiled"`` on the robot FMU
(``cosim/engine/native/robot_loop.c``, in the library :mod:`cosim.engine.compiled` builds): per step the
FMU's outputs are read, the posture loop updated, the feet computed from the joint angles, the six legs'
law (any compiled law of :data:`cosim.tables.LAWS`) evaluated and the commands written before the FMU's step,
all with no Python per step. The Python
loop of ``walk_dynamic`` (``engine="python"``) is the reference it repeats operation for operation.

    walk = robot_loop.RobotWalk(fmu=fmu, out_names=READ, cmd_names=COMMANDS, ...)
    robot_loop.run(walk, update=bar_update)      # fills walk.Y, U, targets, corrections, D

Units are SI: m, rad, s.
"""

from __future__ import annotations

import ctypes
import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from cosim import tables
from cosim.engine import compiled

#: The legs of the robot (the loop's fixed size).
LEGS = tables.ROBOT_LEGS


def posture_params(kp, ki, on):
    """The posture loop's parameter vector, shape (3,), as :data:`cosim.tables.POSTURE_LAYOUT` orders it.

    Parameters
    ----------
    kp : float
        Proportional gain, 1.
    ki : float
        Integral gain, 1/s.
    on : bool
        Run the loop (else the targets are the plan's, unshifted).
    """
    return np.array(tables.POSTURE_LAYOUT.pack(kp=kp, ki=ki, on=1.0 if on else 0.0))


@dataclass
class RobotWalk:
    """A compiled dynamic walk: the open robot FMU, the plan's arrays and the (caller-allocated) results.

    Steps j = 0 .. ``n_settle`` - 1 stand on the plan's point 0 (nothing stored); step ``n_settle`` + k is
    the plan's point k = 0 .. n - 1 (n = ``len(Y)``); the FMU steps after every step but the last.

    Attributes
    ----------
    fmu : cosim.fmi.fmu.CoSimulationFMU
        Open (instantiated and initialised), FMI 3.0.
    out_names : sequence of str, length m
        The outputs read into Y each step.
    cmd_names : sequence of 18 str
        The joint speed commands (rad/s), leg-major.
    iq : array_like of int, shape (6, 3)
        Columns of Y of each leg's joint angles q_1..q_3 (rad).
    iz : array_like of int, shape (3,)
        Columns of Y of the body's z (m), roll and pitch (rad).
    law : str
        The legs' law, a name of :data:`cosim.engine.compiled.KINDS`.
    params : 2D array, shape (6, the law's vector)
        Each leg's law, :func:`cosim.engine.compiled.controller_spec` of its controller (its lengths the leg's).
    posture : 1D array, shape (3,)
        :func:`posture_params`.
    n_settle : int
    step : float
        Communication step, s.
    body_plan : 2D array, shape (n, >= 3)
        The planned body z (m), roll and pitch (rad) in its first three columns (``plan.body[:, 2:5]``).
    feet_body, foot_plan, foot_velocity : 3D arrays, shape (6, n, 3)
        The planned feet in the body frame (m), in the legs' frames (m), their velocities (m/s).
    Y : 2D array, shape (n, m), written
    U : 3D array, shape (6, n, 3), written
        Commands computed at point k, rad/s (the last point's computed, never applied).
    targets : 3D array, shape (6, n, 3), written
        The foot targets the laws tracked (the plan's, shifted by the posture loop), m.
    corrections : 2D array, shape (n, 3), written
        The posture loop's corrections: height m, roll and pitch rad.
    D : 3D array, shape (n, 6, 5), written
        The laws' diagnostics (the law's, :data:`cosim.tables.LAWS`).
    stopped : callable (leg, k, value) -> Exception, optional
        The error of a run a leg's law stopped at point k (k < 0: while settling; ``value`` its diag[0]);
        default a SingularityError.
    """

    fmu: object
    out_names: Sequence[str]
    cmd_names: Sequence[str]
    iq: object
    iz: object
    params: np.ndarray
    posture: np.ndarray
    n_settle: int
    step: float
    body_plan: np.ndarray
    feet_body: np.ndarray
    foot_plan: np.ndarray
    foot_velocity: np.ndarray
    Y: np.ndarray
    U: np.ndarray
    targets: np.ndarray
    corrections: np.ndarray
    D: np.ndarray
    law: str = "closed"
    stopped: Callable | None = None


def unsupported(fmu):
    """Why the compiled loop cannot run the open robot ``fmu`` (one line), or None."""
    ok, reason = compiled.available()
    if not ok:
        return reason
    return compiled.not_fmi3_instance(fmu)


@functools.cache
def _function(lib):
    fn = lib.cosim_robot_run
    fn.argtypes = [ctypes.POINTER(compiled.CRobot), ctypes.c_int64, ctypes.c_int64, ctypes.POINTER(compiled.CStatus)]
    fn.restype = ctypes.c_int64
    return fn


def _array(a, shape, what, writable=False):
    """``a`` checked to be a C-contiguous float64 array of ``shape``."""
    if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous and a.shape == shape):
        raise compiled.NativeError(f"{what} must be a C-contiguous float64 array of shape {shape}")
    if writable and not a.flags.writeable:
        raise compiled.NativeError(f"{what} must be writable")
    return a


def run(walk: RobotWalk, update: Callable[[int], None] | None = None, chunk=1000):
    """Run a :class:`RobotWalk` in the compiled loop; its result arrays are filled in place.

    Parameters
    ----------
    walk : RobotWalk
    update : callable (steps done) -> None, optional
        Called after every ``chunk`` steps with the number of FMU steps done so far (a progress display;
        Ctrl-C is handled there too, between chunks).
    chunk : int
        Steps per call into C.

    Raises
    ------
    FMICallError, FMUError
        An FMI call failed, the FMU asked to terminate, or it returned non-finite outputs: the messages of
        the Python loop (:mod:`cosim.fmi.fmu`), with the FMU's time.
    NativeError
        Arrays of the wrong shape, or no compiled engine.
    """
    from cosim.fmi.fmu import value_references

    fn = _function(compiled.load())
    fmu = walk.fmu
    md = fmu.model_description
    n, m = len(walk.Y), len(walk.out_names)
    if n < 1 or len(walk.cmd_names) != 3 * LEGS or walk.n_settle < 0:
        raise compiled.NativeError(f"a compiled robot walk needs points, {3 * LEGS} commands and n_settle >= 0")
    out_refs = (ctypes.c_uint32 * m)(*value_references(md, walk.out_names))
    cmd_refs = (ctypes.c_uint32 * (3 * LEGS))(*value_references(md, walk.cmd_names))
    iq = np.ascontiguousarray(walk.iq, dtype=np.int64).reshape(3 * LEGS)
    iz = np.ascontiguousarray(walk.iz, dtype=np.int64).reshape(3)
    if iq.min() < 0 or iq.max() >= m or iz.min() < 0 or iz.max() >= m:
        raise compiled.NativeError("iq and iz must be columns of Y")
    if walk.law not in compiled.KINDS:
        raise compiled.NativeError(f"law must be one of {', '.join(compiled.KINDS)}, got {walk.law!r}")
    params = _array(np.ascontiguousarray(walk.params, dtype=float), (LEGS, tables.law(walk.law).layout.size),
                    "params")
    posture = _array(np.ascontiguousarray(walk.posture, dtype=float), (tables.POSTURE_LAYOUT.size,), "posture")
    body = np.asarray(walk.body_plan, dtype=float)
    if body.ndim != 2 or len(body) != n or body.shape[1] < 3 or body.strides[1] != 8 or body.strides[0] % 8:
        raise compiled.NativeError(f"body_plan must be float64 rows of at least 3 columns, {n} rows")
    plan = [_array(np.ascontiguousarray(a, dtype=float), (LEGS, n, 3), what)
            for a, what in ((walk.feet_body, "feet_body"), (walk.foot_plan, "foot_plan"),
                            (walk.foot_velocity, "foot_velocity"))]
    outs = [_array(walk.Y, (n, m), "Y", True), _array(walk.U, (LEGS, n, 3), "U", True),
            _array(walk.targets, (LEGS, n, 3), "targets", True),
            _array(walk.corrections, (n, 3), "corrections", True),
            _array(walk.D, (n, LEGS, compiled.N_DIAG), "D", True)]
    scratch = np.zeros(m)
    c = compiled.CRobot()
    c.kind = compiled.KINDS[walk.law]
    c.instance = ctypes.cast(fmu.slave.component, ctypes.c_void_p).value
    c.get, c.set, c.do_step = (compiled._function(fmu.slave, f)
                               for f in ("fmi3GetFloat64", "fmi3SetFloat64", "fmi3DoStep"))
    c.out_refs, c.cmd_refs, c.n_out = out_refs, cmd_refs, m
    c.iq, c.iz = (a.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)) for a in (iq, iz))
    c.params, c.posture = compiled._ptr(params), compiled._ptr(posture)
    c.n_settle, c.n_points, c.h = int(walk.n_settle), n, float(walk.step)
    c.body_plan, c.body_stride = compiled._ptr(body), body.strides[0] // 8
    c.feet_body, c.foot_plan, c.foot_velocity = (compiled._ptr(a) for a in plan)
    c.Y, c.U, c.targets, c.corrections, c.D = (compiled._ptr(a) for a in outs)
    c.scratch = compiled._ptr(scratch)
    c.t = 0.0
    status = compiled.CStatus()
    total = walk.n_settle + n
    j = 0
    while j < total:
        end = min(j + int(chunk), total)
        if fn(ctypes.byref(c), j, end, ctypes.byref(status)) != compiled.OK:
            raise _error(status, fmu, walk, scratch, c.t)
        j = end
        if update is not None:
            update(min(j, total - 1))


def _error(status, fmu, walk, scratch, t):
    """The exception of a failed step, with the Python loop's message (cosim.fmi.fmu, or the law's)."""
    code, k = int(status.code), int(status.k) - walk.n_settle
    if code == compiled.SINGULAR:
        leg, value = int(status.instance), float(status.value)
        if walk.stopped is not None:
            return walk.stopped(leg, k, value)
        from cosim.errors import SingularityError

        return SingularityError(f"leg {leg + 1}'s {walk.law} law stopped the walk at step {int(status.k)} "
                                f"(diagnostic {value:.3g})")
    name = compiled.STATUS_NAMES[code] if 0 <= code < len(compiled.STATUS_NAMES) else str(code)
    f = int(status.function)
    function = compiled.FUNCTIONS[f] if 0 <= f < len(compiled.FUNCTIONS) else str(f)
    error = compiled.status_error(name, fmu, walk.out_names, walk.Y[k] if k >= 0 else scratch, t, function,
                                  int(status.fmi_status), float(status.value))
    return error if error is not None else compiled.NativeError(f"the compiled robot loop rejected the walk ({name})")
