"""The compiled co-simulation step: the controllers and the stepping loop in C, loaded with ctypes.

The C sources are in ``cosim/engine/native/``: ``controllers.c`` repeats the
command functions of :mod:`cosim.control` (the tested Python reference)
operation for operation, ``loop.c`` is the master's per-step sequence for
any number of FMU instances, calling each FMU binary's own
``fmi3GetFloat64`` / ``fmi3SetFloat64`` / ``fmi3DoStep`` with no Python per
step. They are compiled on first use with ``cc -O2 -shared -fPIC`` into a
cache directory, under a name made of the SHA-256 of the sources, the FMI
headers and the flags, so a changed source compiles once and an unchanged
one never again:

* ``$COSIM_NATIVE_CACHE`` if set;
* else ``<venv>/cosim-native/`` when Python runs in a virtual environment
  (the project's ``.venv``);
* else ``~/.cache/hexapod-cosim/``.

Two levels of use; the FMUs are loaded, instantiated and initialised
through fmpy as usual, the loop only gets, sets and steps them:

* :func:`run_channels` -- what :func:`cosim.engine.master.run_loop` calls for
  ``engine="compiled"``: the master's channels in, their Y and U filled and
  the closed controllers' logs recorded, or False (and one line on stderr
  saying why) when the compiled loop cannot run them;
* :func:`run_loop` on a :class:`Plan` of :class:`Instance` s -- the loop
  itself, on arrays the caller allocates::

    ok, reason = compiled.available()          # (False, "no C compiler ...") when it cannot build
    kind, params = compiled.controller_spec(controller)
    inst = compiled.Instance(slave=fmu.slave, out_refs=..., cmd_refs=..., kind=kind, params=params,
                             p_des=P, v_des=V, Y=Y, U=U, D=D)
    outcome = compiled.run_loop(compiled.Plan(n_steps=n, step=h, instances=[inst]))
    if not outcome.ok:
        raise outcome.error(h)

:func:`closed_command` and :func:`open_command` call the C laws once, for tests.

Units are SI: angles rad, lengths m, speeds rad/s and m/s, times s.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from cosim import tables
from cosim.errors import CosimError, FMICallError, FMUError, SingularityError
from cosim.leg.trajectory import PathKernels

#: The C sources, in cosim/engine/native/, in the order they are compiled (the headers first: hashed, not compiled).
NATIVE_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "native")
#: cosim_layout.h and cosim_layout.c are generated from cosim.tables by `make generate` (the laws, the codes,
#: the structs and their layout check).
HEADERS = ("cosim_native.h", "cosim_layout.h", "robot_loop.h")
SOURCES = ("controllers.c", "cosim_layout.c", "loop.c", "kinematics.c", "robot_loop.c")
#: Compiler flags. -ffp-contract=off: no fused multiply-add, so the C arithmetic is Python's.
CFLAGS = ("-O2", "-shared", "-fPIC", "-ffp-contract=off", "-std=c99", "-Wall")
#: Must equal COSIM_ABI_VERSION in cosim_native.h (the functions' signatures; the structs are checked member by
#: member at load).
ABI_VERSION = 2

#: Names of the closed controller's diagnostics, the columns of D (SI; limit_blocked is a count).
CLOSED_DIAGNOSTICS = tables.CLOSED_DIAGNOSTICS
#: The open controller's diagnostics: D[:, 0] is the normalised det J_v, the rest (0, 1, 0, 0).
OPEN_DIAGNOSTICS = tables.OPEN_DIAGNOSTICS
#: Number of diagnostics per command (the columns of :attr:`Instance.D`).
N_DIAG = tables.N_DIAG
#: Length of the parameter vectors (cosim.tables.CLOSED_LAYOUT, OPEN_LAYOUT).
N_CLOSED_PARAMS = tables.CLOSED_LAYOUT.size
N_OPEN_PARAMS = tables.OPEN_LAYOUT.size
#: The compiled laws' C kinds, by name: their index in :data:`cosim.tables.LAWS`.
KINDS = {entry.name: k for k, entry in enumerate(tables.LAWS)}

# Loop status codes and FMI functions by code (cosim.tables.LOOP_STATUSES, LOOP_FUNCTIONS; cosim_layout.h).
STATUS_NAMES = tuple(name for name, _ in tables.LOOP_STATUSES)
OK, FMI_ERROR, TERMINATE, NON_FINITE, SINGULAR, BAD_PLAN = (STATUS_NAMES.index(n) for n in (
    "ok", "fmi_error", "terminate", "non_finite", "singular", "bad_plan"))
FUNCTIONS = tables.LOOP_FUNCTIONS
FMI_STATUS = ("fmi3OK", "fmi3Warning", "fmi3Discard", "fmi3Error", "fmi3Fatal")

#: The ctypes of each member type of cosim.tables.MEMBER_TYPES (pointers to functions and instances as void *).
_CTYPES = {"instance": ctypes.c_void_p, "get": ctypes.c_void_p, "set": ctypes.c_void_p, "do_step": ctypes.c_void_p,
           "refs": ctypes.POINTER(ctypes.c_uint32), "int": ctypes.c_int64, "real": ctypes.c_double,
           "reals_in": ctypes.POINTER(ctypes.c_double), "reals": ctypes.POINTER(ctypes.c_double),
           "ints_in": ctypes.POINTER(ctypes.c_int64)}


def c_structure(name):
    """The ctypes.Structure of the struct ``name`` of :data:`cosim.tables.STRUCTS` (its C twin: cosim_layout.h)."""
    struct = next(s for s in tables.STRUCTS if s.name == name)
    fields = [(m.name, _CTYPES[m.ctype] * m.count if m.count else _CTYPES[m.ctype]) for m in struct.members]
    return type(name, (ctypes.Structure,), {"_fields_": fields, "__doc__": f"Mirror of {name} ({struct.description})."})


#: The structs the loops share with Python (checked against the library's own layout at load).
CStatus = c_structure("cosim_status")
CInstance = c_structure("cosim_instance")
CRobot = c_structure("cosim_robot")
_STRUCTURES = (CStatus, CInstance, CRobot)


class NativeError(CosimError):
    """The compiled path cannot be used here (no compiler, a failed build) or was given an unusable plan."""


# -- building and loading ------------------------------------------------------------------

def cache_dir():
    """Directory of the compiled libraries (see the module docstring); not created here."""
    env = os.environ.get("COSIM_NATIVE_CACHE")
    if env:
        return env
    if sys.prefix != sys.base_prefix:
        return os.path.join(sys.prefix, "cosim-native")
    return os.path.join(os.path.expanduser("~"), ".cache", "hexapod-cosim")


@functools.cache
def fmi_include_dir():
    """The directory of fmpy's copy of the FMI 3.0 C headers (fmi3FunctionTypes.h), which loop.c includes.

    Located once per process (finding it costs more than the rest of a run's set-up).
    """
    import importlib.util

    # Located, not imported: importing fmpy costs ~50 ms, and the master may not have needed it yet.
    spec = importlib.util.find_spec("fmpy")
    if spec is None or spec.origin is None:
        raise NativeError("fmpy is not installed in this Python (its FMI 3 headers are needed); run 'make setup'")
    return os.path.join(os.path.dirname(spec.origin), "c-code")


_build_keys = {}


def build_key():
    """SHA-256 (hex) of the C sources, the FMI headers, the flags and the machine: the cache key.

    Hashed once per process while the files' sizes and mtimes stay the same
    (every compiled run asks for it; an edited source is hashed again).
    """
    inc = fmi_include_dir()
    files = [os.path.join(NATIVE_DIR, f) for f in HEADERS + SOURCES]
    files += [os.path.join(inc, f) for f in ("fmi3FunctionTypes.h", "fmi3PlatformTypes.h")]
    try:
        stamp = (repr(CFLAGS),) + tuple((path, st.st_ino, st.st_size, st.st_mtime_ns) for path, st in
                                        ((path, os.stat(path)) for path in files))
    except OSError:
        stamp = None  # a missing file: hashing it below raises the error the caller expects
    if stamp is not None and stamp in _build_keys:
        return _build_keys[stamp]
    digest = hashlib.sha256()
    digest.update(repr((CFLAGS, platform.machine(), sys.platform)).encode())
    for path in files:
        with open(path, "rb") as fh:
            digest.update(os.path.basename(path).encode() + b"\0" + fh.read() + b"\0")
    if stamp is not None:
        _build_keys.clear()
        _build_keys[stamp] = digest.hexdigest()
    return digest.hexdigest()


def library_path():
    """Where the library for the current sources is (or will be) cached."""
    return os.path.join(cache_dir(), f"cosim-native-{build_key()[:20]}.so")


def compile_library(out_path):
    """Compile cosim/engine/native/ into the shared library ``out_path``, atomically (temporary name, then rename).

    Raises
    ------
    NativeError
        No C compiler, or the compiler failed (its first error line).
    """
    cc = shutil.which(os.environ.get("CC", "cc"))
    if cc is None:
        raise NativeError("no C compiler (cc) on PATH for the compiled engine; "
                          "install one (apt-get install gcc) or use --engine python")
    directory = os.path.dirname(out_path)
    try:
        os.makedirs(directory, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".build-", suffix=".so", dir=directory)
        os.close(fd)
    except OSError as exc:
        raise NativeError(f"cannot write the compiled engine to {directory} ({exc.strerror}); "
                          "set COSIM_NATIVE_CACHE to a writable directory or use --engine python") from exc
    cmd = [cc, *CFLAGS, "-I", NATIVE_DIR, "-I", fmi_include_dir(), "-o", tmp,
           *(os.path.join(NATIVE_DIR, s) for s in SOURCES), "-lm"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        if proc.returncode != 0:
            lines = [ln for ln in proc.stderr.splitlines() if "error" in ln] or proc.stderr.splitlines() or [""]
            raise NativeError(f"compiling the compiled engine failed: {lines[0].strip()} "
                              "(fix cosim/engine/native/ or use --engine python)")
        os.replace(tmp, out_path)
        _prune(directory, keep=out_path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _prune(directory, keep):
    """Remove the libraries of older sources from the cache (best effort; a loaded one stays mapped)."""
    for name in os.listdir(directory):
        path = os.path.join(directory, name)
        if name.startswith("cosim-native-") and name.endswith(".so") and path != keep:
            try:
                os.unlink(path)
            except OSError:
                pass


@functools.cache
def _load(path):
    if not os.path.isfile(path):
        compile_library(path)
    try:
        lib = ctypes.CDLL(path)
    except OSError as exc:
        raise NativeError(f"cannot load the compiled engine {path}: {exc} (delete it to rebuild)") from exc
    if lib.cosim_abi_version() != ABI_VERSION:
        raise NativeError(f"the compiled engine {path} has ABI {lib.cosim_abi_version()}, not {ABI_VERSION}; "
                          "delete it to rebuild")
    check_layout(lib, path)
    d3 = ctypes.POINTER(ctypes.c_double)
    lib.cosim_closed_command.argtypes = [d3, d3, d3, d3, d3, d3, d3]
    lib.cosim_closed_command.restype = None
    lib.cosim_open_command.argtypes = [d3, d3, d3, d3, d3, d3]
    lib.cosim_open_command.restype = ctypes.c_int
    lib.cosim_law.argtypes = [ctypes.c_int64, d3, d3, d3, d3, d3, d3, d3, d3]
    lib.cosim_law.restype = ctypes.c_int
    lib.cosim_run.argtypes = [ctypes.c_int64, ctypes.c_int64, ctypes.c_int64, ctypes.c_double,
                              ctypes.POINTER(CInstance), ctypes.c_int64, ctypes.POINTER(CStatus)]
    lib.cosim_run.restype = ctypes.c_int64
    i64 = ctypes.c_int64
    lib.cosim_ik_branches.argtypes = [d3, i64, i64, d3, i64, d3]
    lib.cosim_ik_branches.restype = None
    lib.cosim_branch_path.argtypes = [d3, i64, d3, d3, d3]
    lib.cosim_branch_path.restype = None
    lib.cosim_leg_mass_moment.argtypes = [d3, i64, i64, d3, d3, d3, d3, d3]
    lib.cosim_leg_mass_moment.restype = None
    return lib


def check_layout(lib, path="the compiled engine"):
    """NativeError unless the library's structs (``cosim_struct_layout``) are the ctypes ones, member by member."""
    lib.cosim_struct_layout.argtypes = [ctypes.c_int64, ctypes.POINTER(ctypes.c_int64)]
    lib.cosim_struct_layout.restype = ctypes.c_int64
    for which, (struct, mirror) in enumerate(zip(tables.STRUCTS, _STRUCTURES)):
        offsets = (ctypes.c_int64 * len(struct.members))()
        size = lib.cosim_struct_layout(which, offsets)
        ours = [getattr(mirror, m.name).offset for m in struct.members]
        if size != ctypes.sizeof(mirror) or list(offsets) != ours:
            raise NativeError(f"{path}: the struct {struct.name} is laid out otherwise than cosim.tables.STRUCTS says "
                              "(make generate, then delete the library to rebuild)")


_last = []  # the library load() returned last


def load():
    """The compiled library (ctypes.CDLL), compiling it first if the cache has none for these sources.

    Raises
    ------
    NativeError
        With a one-line reason (no compiler, build failure, unloadable library).
    """
    lib = _load(library_path())
    _last[:] = [lib]
    return lib


def _loaded():
    """The library :func:`load` gave last (a run checks :func:`available` first), else :func:`load`.

    For the kinematics functions called many times in one run: the sources' stamps are checked once per
    run, not once per call.
    """
    return _last[0] if _last else load()


def available():
    """Whether the compiled engine can be used here.

    Returns
    -------
    ok : bool
    reason : str
        Empty if ``ok``; else one line saying why not and what to do.
    """
    try:
        load()
    except NativeError as exc:
        return False, str(exc)
    except (ImportError, OSError) as exc:
        return False, f"the compiled engine cannot be built: {exc} (use --engine python)"
    return True, ""


# -- the command functions ------------------------------------------------------------------

def closed_params(lengths, gain, step, speed_limit, joint_limits, sigma_0, lambda_max):
    """The closed controller's parameter vector, shape (18,), as :data:`cosim.tables.CLOSED_LAYOUT` orders it.

    Parameters
    ----------
    lengths : sequence of 3 floats
        L1, L2, L3 in m.
    gain : float or sequence of 3 floats
        Feedback gain K per foot axis, 1/s.
    step : float
        Look-ahead step h of the angle limits, s.
    speed_limit : float or sequence of 3 floats
        Joint speed limits, rad/s.
    joint_limits : 2D array_like, shape (3, 2)
        (lower, upper) joint angles, rad.
    sigma_0, lambda_max : float
        Damping threshold and maximum damping, m/rad.
    """
    limits = np.asarray(joint_limits, dtype=float).reshape(3, 2)
    return np.array(tables.CLOSED_LAYOUT.pack(
        lengths=np.asarray(lengths, dtype=float).reshape(3), gain=np.broadcast_to(np.asarray(gain, float), 3),
        step=step, speed_limit=np.broadcast_to(np.asarray(speed_limit, float), 3), lower=limits[:, 0],
        upper=limits[:, 1], sigma_0=sigma_0, lambda_max=lambda_max))


def open_params(lengths, singular_tol):
    """The open controller's parameter vector, shape (4,): L1, L2, L3 (m), singular_tol (:data:`cosim.tables.OPEN_LAYOUT`)."""
    return np.array(tables.OPEN_LAYOUT.pack(lengths=np.asarray(lengths, dtype=float).reshape(3),
                                            singular_tol=singular_tol))


def controller_spec(controller):
    """(law, params vector) of a controller the compiled loops can run, or NativeError.

    Parameters
    ----------
    controller : Controller or its parameters
        An object whose own class (not a base class) names a compiled law, ``law`` (a name of
        :data:`cosim.tables.LAWS`), and gives its vector, ``native_params()``: ResolvedRateController,
        InverseJacobianController, ClosedParams, OpenParams, or a law added by the recipe. A subclass that
        does not name its law again may change it, so it runs on the Python path.

    Returns
    -------
    law : str
        A name of :data:`KINDS`.
    params : 1D array
        Its parameter vector (:func:`closed_params`, :func:`open_params`, ...), of the law's layout's size.
    """
    law = vars(type(controller)).get("law")
    if law is None or law not in KINDS:
        name = getattr(controller, "name", type(controller).__name__)
        raise NativeError(f"the controller {name!r} has no compiled version; it runs on the Python path")
    return law, _vec(controller.native_params(), tables.law(law).layout.size, f"{law} params")


def _vec(a, n, what):
    v = np.ascontiguousarray(a, dtype=np.float64)
    if v.shape != (n,):
        raise NativeError(f"{what} must have shape ({n},), got {v.shape}")
    return v


def _ptr(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def closed_command(q, x, x_d, xdot_d, params):
    """The compiled closed controller's command at one point (a thin wrapper, for tests).

    Parameters
    ----------
    q : 1D array_like, shape (3,)
        Joint angles, rad.
    x, x_d : 1D array_like, shape (3,)
        Measured and desired foot positions, m.
    xdot_d : 1D array_like, shape (3,)
        Desired foot velocity, m/s.
    params : 1D array_like, shape (18,)
        :func:`closed_params`.

    Returns
    -------
    qdot : 1D array, shape (3,)
        Joint speeds, rad/s.
    diag : 1D array, shape (5,)
        :data:`CLOSED_DIAGNOSTICS`.
    """
    lib = load()
    args = [_vec(q, 3, "q"), _vec(x, 3, "x"), _vec(x_d, 3, "x_d"), _vec(xdot_d, 3, "xdot_d"),
            _vec(params, N_CLOSED_PARAMS, "closed params")]
    qdot, diag = np.empty(3), np.empty(N_DIAG)
    lib.cosim_closed_command(*map(_ptr, args), _ptr(qdot), _ptr(diag))
    return qdot, diag


def open_command(q, xdot_d, params, det_sign=0.0):
    """The compiled open controller's command ``J_v(q)^-1 xdot_d`` (a thin wrapper, for tests).

    Parameters
    ----------
    q : 1D array_like, shape (3,)
        Joint angles, rad.
    xdot_d : 1D array_like, shape (3,)
        Desired foot velocity, m/s.
    params : 1D array_like, shape (4,)
        :func:`open_params`.
    det_sign : float
        Sign of the previous call's det J_v (0: no previous call).

    Returns
    -------
    qdot : 1D array, shape (3,)
        rad/s (computed even when singular).
    diag : 1D array, shape (5,)
        :data:`OPEN_DIAGNOSTICS`; ``diag[0]`` is det J_v / (L2 L3 (L1 + L2 + L3)).
    singular : bool
        At or across a singular configuration (|normalised det| < singular_tol, a sign
        change against ``det_sign``, or not finite).
    det_sign : float
        The sign to pass to the next call (unchanged when singular).
    """
    lib = load()
    qdot, diag = np.empty(3), np.empty(N_DIAG)
    sign = ctypes.c_double(det_sign)
    singular = lib.cosim_open_command(_ptr(_vec(q, 3, "q")), _ptr(_vec(xdot_d, 3, "xdot_d")),
                                      _ptr(_vec(params, N_OPEN_PARAMS, "open params")), ctypes.byref(sign),
                                      _ptr(qdot), _ptr(diag))
    return qdot, diag, bool(singular), sign.value


# -- the kinematics around a run ------------------------------------------------------------

def _rows_in(a, width, what):
    """``a`` as a 2D float64 array of rows of ``width`` with contiguous rows (a copy only if needed) and its row stride."""
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != width:
        raise NativeError(f"{what} must have shape (n, {width}), got {a.shape}")
    if a.strides[1] != 8 or a.strides[0] % 8 or a.strides[0] <= 0:
        a = np.ascontiguousarray(a)
    return a, a.strides[0] // 8


def _ik(P, lengths, branch):
    lib = _loaded()
    P, stride = _rows_in(np.reshape(P, (-1, 3)) if np.ndim(P) != 2 else P, 3, "foot positions")
    out = np.empty((len(P), 3 if branch >= 0 else 12))
    if len(P):
        lib.cosim_ik_branches(_ptr(P), len(P), stride, _ptr(np.array(lengths, dtype=float)), branch, _ptr(out))
    return out


def inverse_kinematics_all(P, leg):
    """:func:`cosim.leg.kinematics.inverse_kinematics_all` in C (the same values to rounding): shape (n, 4, 3), rad.

    Parameters
    ----------
    P : 2D array_like, shape (n, 3)
        Foot positions, m, the leg's base frame.
    leg : Leg
    """
    return _ik(P, leg.lengths, -1).reshape(-1, 4, 3)


def inverse_kinematics_branch(P, leg, branch):
    """:func:`cosim.leg.kinematics.inverse_kinematics_branch` in C: branch 0..3 at foot positions ``P``, shape (n, 3), rad."""
    if branch not in range(4):
        raise NativeError(f"branch must be 0..3, got {branch!r}")
    return _ik(P, leg.lengths, int(branch))


def nearest_branch_path(q0, Q):
    """:func:`cosim.leg.trajectory.nearest_branch_path` in C (its own loop): the configurations followed, shape (n, 3), rad.

    Parameters
    ----------
    q0 : 1D array_like, shape (3,), rad
    Q : 3D array_like, shape (n, 4, 3), rad
        Branches (NaN where absent), as :func:`inverse_kinematics_all` gives them.
    """
    lib = _loaded()
    Q = np.ascontiguousarray(Q, dtype=np.float64)
    if Q.ndim != 3 or Q.shape[1:] != (4, 3):
        raise NativeError(f"branches must have shape (n, 4, 3), got {Q.shape}")
    path, reached = np.empty((len(Q), 3)), np.empty(len(Q))
    if len(Q):
        lib.cosim_branch_path(_ptr(Q), len(Q), _ptr(_vec(q0, 3, "q0")), _ptr(path), _ptr(reached))
    return path


#: What :meth:`cosim.leg.trajectory.Trajectory.check_limits` runs on every path sample, here in C.
PATH_KERNELS = PathKernels(inverse_kinematics_all, nearest_branch_path)


def leg_mass_moment(Q, leg, rc, masses, mount, acc):
    """Add a leg's ``sum_i m_i c_i`` at every configuration, carried into the body by its mount, to ``acc``.

    :func:`cosim.leg.kinematics.link_mass_moment` then the mount's transform, in C, in the order
    :func:`cosim.hexapod.walk.robot_com` does them with numpy (the same values to rounding).

    Parameters
    ----------
    Q : 2D array, shape (n, 3)
        Joint angles, rad.
    leg : Leg
        Its DH table (:func:`cosim.leg.kinematics.dh_table`).
    rc : 2D array_like, shape (3, 3)
        Each link's centre of mass in its joint frame, m.
    masses : sequence of 3 floats
        kg.
    mount : 2D array_like, shape (3, 4) or (4, 4)
        The leg base frame in the body: rotation, then origin (m).
    acc : 2D array, shape (n, 3), float64, C-contiguous
        Mass-weighted positions in the body frame, kg m; added to in place.
    """
    from cosim.leg.kinematics import dh_table

    lib = _loaded()
    Q, stride = _rows_in(Q, 3, "joint angles")
    if not (isinstance(acc, np.ndarray) and acc.dtype == np.float64 and acc.shape == (len(Q), 3)
            and acc.flags.c_contiguous and acc.flags.writeable):
        raise NativeError(f"acc must be a writable C-contiguous float64 array of shape ({len(Q)}, 3)")
    dh = np.array([(r.a, r.alpha, r.d, r.theta_offset) for r in dh_table(leg)], dtype=float).reshape(12)
    rc = _vec(np.asarray(rc, dtype=float).reshape(-1), 9, "link centres of mass")
    m = _vec(masses, 3, "link masses")
    M = _vec(np.asarray(mount, dtype=float)[:3, :4].reshape(-1), 12, "mount")
    if len(Q):
        lib.cosim_leg_mass_moment(_ptr(Q), len(Q), stride, _ptr(dh), _ptr(rc), _ptr(m), _ptr(M), _ptr(acc))


# -- the loop -------------------------------------------------------------------------------

@dataclass
class Instance:
    """One FMU instance of a compiled run, with its controller and its (caller-allocated) arrays.

    Row k of every array belongs to communication point t_k = k h, k = 0..n.
    Arrays are float64 with contiguous rows; a row stride is free, so
    ``Y3[:, i, :]`` of a caller's ``Y3`` of shape (n+1, instances, m) is a
    valid ``Y``.

    Attributes
    ----------
    slave : fmpy.fmi3.FMU3Slave
        Instantiated and initialised (the loop only gets, sets and steps).
    out_refs : sequence of int, length m >= 6
        Value references of the outputs read into Y; 0..2 must be the joint
        angles q (rad), 3..5 the foot position x (m).
    cmd_refs : sequence of 3 int
        Value references of the joint speed commands (rad/s).
    kind : str
        The law, a name of :data:`KINDS` (``"closed"``, ``"open"``, ...).
    params : 1D array_like
        The law's parameter vector (:func:`controller_spec`; its layout in :data:`cosim.tables.LAWS`).
    p_des, v_des : 2D array, shape (n+1, 3)
        Desired foot position (m) and velocity (m/s) at t_k.
    Y : 2D array, shape (n+1, m), written
        Outputs read at t_k (before the step from t_k).
    U : 2D array, shape (n+1, 3), written
        Commands computed at t_k, applied over [t_k, t_k+1] (row n is computed, never applied).
    D : 2D array, shape (n+1, 5), written
        Diagnostics of each command, :data:`CLOSED_DIAGNOSTICS` or :data:`OPEN_DIAGNOSTICS`.
    sched_refs : sequence of int, length s (may be 0)
        Value references of further inputs set with the commands (e.g. foot forces).
    S : 2D array, shape (n, s) or (n+1, s), optional
        Their values over step k (row k is written before the step from t_k).
    state : sequence of float
        The law's state at the first call (:data:`cosim.tables.LAW_STATE` floats; the open law's the sign of
        det J_v at the previous call, 0 for none); updated by the run.
    """

    slave: object
    out_refs: Sequence[int]
    cmd_refs: Sequence[int]
    kind: str
    params: object
    p_des: np.ndarray
    v_des: np.ndarray
    Y: np.ndarray
    U: np.ndarray
    D: np.ndarray
    sched_refs: Sequence[int] = ()
    S: np.ndarray | None = None
    state: Sequence[float] = (0.0,) * tables.LAW_STATE


@dataclass
class Plan:
    """A compiled run: ``n_steps`` steps of ``step`` s (t_k = k step) of every instance, in lock step.

    Per communication point k = 0..n: every instance's outputs are read
    (into Y[k]; from k = 1 on checked finite), then every instance's command
    is computed (U[k], D[k]); for k < n the commands and scheduled inputs
    are written and every instance steps from t_k by ``step``, in list order.
    """

    n_steps: int
    step: float
    instances: list = field(default_factory=list)


@dataclass(frozen=True)
class Outcome:
    """How a compiled run ended.

    Attributes
    ----------
    status : str
        ``"ok"``, ``"fmi_error"``, ``"terminate"`` (fmi3DoStep asked to),
        ``"non_finite"`` (an output read at point k), ``"singular"`` (the open
        controller at point k; U[k], D[k] hold the rejected command).
    instance : int
        Index in Plan.instances of the instance concerned (-1 if none).
    k : int
        Communication point index concerned: for FMI errors and terminate, the
        step from t_k; for ``ok``, n + 1 (every point done).
    function : str or None
        The FMI function that failed.
    fmi_status : int
        The status it returned (0..4: OK, Warning, Discard, Error, Fatal).
    value : float
        ``singular``: the normalised det J_v; ``non_finite``: the value read;
        ``terminate``: the FMU's last successful time (s).
    """

    status: str
    instance: int
    k: int
    function: str | None
    fmi_status: int
    value: float

    @property
    def ok(self):
        """Whether every communication point was done."""
        return self.status == "ok"

    def error(self, step):
        """The exception a master raises for this outcome (None if ok); ``step`` in s gives the times."""
        if self.ok:
            return None
        t = self.k * step
        who = f"instance {self.instance}" if self.instance >= 0 else "the run"
        if self.status == "fmi_error":
            name = FMI_STATUS[self.fmi_status] if 0 <= self.fmi_status < len(FMI_STATUS) else str(self.fmi_status)
            return FMICallError(f"FMI call {self.function} of {who} failed with status {name} at t = {t:.6g} s; "
                                "the FMU may be broken or given values it rejects",
                                function=self.function, status=self.fmi_status)
        if self.status == "terminate":
            return FMICallError(f"the FMU ({who}) asked to terminate at t = {self.value:.6g} s",
                                function="fmi3DoStep", status="terminate")
        if self.status == "non_finite":
            return FMUError(f"the FMU ({who}) returned non-finite outputs at t = {t:.6g} s")
        if self.status == "singular":
            return SingularityError(f"the path of {who} runs into a singular configuration at t = {t:.3f} s: "
                                    f"normalised det J_v = {self.value:.2e}; keep the foot off the hip axis and "
                                    "the leg from stretching or folding flat (theta_3 = 0 or 180 deg)")
        return NativeError(f"the compiled loop rejected the plan of {who} ({self.status})")


def _rows(a, n_rows, width, what, writable=False):
    """Check a 2D float64 array with contiguous rows; return (pointer, row stride in doubles)."""
    if not isinstance(a, np.ndarray) or a.dtype != np.float64 or a.ndim != 2:
        raise NativeError(f"{what} must be a 2D float64 array")
    if a.shape[0] < n_rows or a.shape[1] != width:
        raise NativeError(f"{what} must have shape ({n_rows}, {width}), got {a.shape}")
    if width > 1 and a.strides[1] != 8 or a.strides[0] % 8 or a.strides[0] < 0:
        raise NativeError(f"{what} must have contiguous rows (a view such as Y[:, i, :] is fine)")
    if writable and not a.flags.writeable:
        raise NativeError(f"{what} must be writable")
    return _ptr(a), a.strides[0] // 8


def _function(slave, name):
    try:
        return ctypes.cast(getattr(slave.dll, name), ctypes.c_void_p).value
    except AttributeError:
        raise NativeError(f"the FMU binary has no {name}; the compiled engine needs FMI 3.0 Co-Simulation "
                          "(use --engine python)") from None


def _c_instance(inst, n, keep):
    """The C struct of one Instance; ``keep`` collects what must stay alive during the run."""
    kind = KINDS.get(inst.kind)
    if kind is None:
        raise NativeError(f"controller kind must be one of {', '.join(KINDS)}, got {inst.kind!r}")
    params = _vec(inst.params, tables.LAWS[kind].layout.size, f"{inst.kind} params")
    out_refs = (ctypes.c_uint32 * len(inst.out_refs))(*inst.out_refs)
    if len(inst.cmd_refs) != 3:
        raise NativeError(f"cmd_refs must be 3 value references, got {len(inst.cmd_refs)}")
    sched = list(inst.sched_refs)
    in_refs = (ctypes.c_uint32 * (3 + len(sched)))(*inst.cmd_refs, *sched)
    buffer = (ctypes.c_double * (3 + len(sched)))()
    m = len(inst.out_refs)
    if m < 6:
        raise NativeError(f"out_refs must list at least 6 outputs (q, then the foot), got {m}")
    c = CInstance()
    c.instance = ctypes.cast(inst.slave.component, ctypes.c_void_p).value
    c.get, c.set, c.do_step = (_function(inst.slave, f) for f in ("fmi3GetFloat64", "fmi3SetFloat64", "fmi3DoStep"))
    c.out_refs, c.in_refs, c.in_buffer = out_refs, in_refs, buffer
    c.n_out, c.n_sched, c.kind = m, len(sched), kind
    c.params = _ptr(params)
    c.p_des, c.p_stride = _rows(inst.p_des, n + 1, 3, "p_des")
    c.v_des, c.v_stride = _rows(inst.v_des, n + 1, 3, "v_des")
    c.Y, c.y_stride = _rows(inst.Y, n + 1, m, "Y", writable=True)
    c.U, c.u_stride = _rows(inst.U, n + 1, 3, "U", writable=True)
    c.D, c.d_stride = _rows(inst.D, n + 1, N_DIAG, "D", writable=True)
    if sched:
        if inst.S is None:
            raise NativeError("sched_refs given without S")
        c.S, c.s_stride = _rows(inst.S, n, len(sched), "S")
    state = _vec(inst.state, tables.LAW_STATE, "state")
    c.state[:] = state.tolist()
    keep.extend([params, out_refs, in_refs, buffer, inst])
    return c


def run_loop(plan, update: Callable[[int], None] | None = None, chunk=65536):
    """Run a :class:`Plan` in the compiled loop; the arrays of its instances are filled in place.

    Parameters
    ----------
    plan : Plan
    update : callable (k) -> None, optional
        Called after every ``chunk`` communication points with the next k
        (a progress display; Ctrl-C is handled there too, between chunks).
    chunk : int
        Communication points per call into C.

    Returns
    -------
    Outcome
        ``ok`` or where and why the run stopped; rows after that point are unset.

    Raises
    ------
    NativeError
        For a plan the loop cannot run (shapes, kinds, an FMU that is not FMI 3), or no engine.
    """
    lib = load()
    n = int(plan.n_steps)
    h = float(plan.step)
    if n < 1 or not (h > 0.0 and np.isfinite(h)):
        raise NativeError(f"a compiled run needs n_steps >= 1 and a positive step, got {n}, {h!r}")
    keep = []
    structs = (CInstance * len(plan.instances))(*(_c_instance(i, n, keep) for i in plan.instances))
    status = CStatus()
    k = 0
    while k <= n:
        end = min(k + int(chunk), n + 1)
        code = lib.cosim_run(k, end, n, h, structs, len(structs), ctypes.byref(status))
        if code != OK:
            break
        k = end
        if update is not None:
            update(k)
    for inst, c in zip(plan.instances, structs):
        inst.state = tuple(c.state)
    function = FUNCTIONS[status.function] if 0 <= status.function < len(FUNCTIONS) else None
    return Outcome(STATUS_NAMES[status.code], int(status.instance), int(status.k), function,
                   int(status.fmi_status), float(status.value))


# -- the master's channels ------------------------------------------------------------------

_noted = set()


def note_once(reason):
    """Say on stderr, once per reason and process, that the Python loop runs instead."""
    if reason not in _noted:
        _noted.add(reason)
        print(f"note: {reason}; running the Python loop", file=sys.stderr)


def not_fmi3_instance(fmu):
    """Why the open ``fmu`` cannot be stepped from C (one line), or None: a running FMI 3.0 instance can."""
    slave = getattr(fmu, "slave", None)
    if getattr(fmu, "fmi", 3) != 3 or slave is None or not hasattr(getattr(slave, "dll", None), "fmi3DoStep"):
        return f"the FMU {getattr(fmu, 'path', '?')} is not a running FMI 3.0 instance for the compiled engine"
    return None


def status_error(status, fmu, outputs, y, t, function=None, fmi_status=None, value=None):
    """The exception of a step the C loop stopped at ``status``, with the Python loop's message (cosim.fmi.fmu).

    ``outputs``/``y`` the names and values read when the outputs were not finite; ``t`` the FMU's time, s;
    ``value`` the last successful time of a terminate. None for a status of the loop's own (the caller's).
    """
    from cosim.fmi.fmu import call_error, non_finite_error, terminate_error

    if status == "non_finite":
        return non_finite_error(fmu, outputs, y, t)
    if status == "terminate":
        return terminate_error(fmu.path, fmu.instance_name, value)
    if status == "fmi_error":
        return call_error(fmu.path, fmu.instance_name, function, fmi_status, t)
    return None


def unsupported(channels):
    """Why the compiled loop cannot run these :class:`cosim.engine.master.Channel` s (one line), or None."""
    ok, reason = available()
    if not ok:
        return reason
    for ch in channels:
        try:
            controller_spec(ch.controller)
        except NativeError as exc:
            return str(exc)
        reason = not_fmi3_instance(ch.fmu)
        if reason:
            return reason
    return None


def run_channels(time, step, channels, progress=None, note=note_once):
    """The master's loop (:func:`cosim.engine.master.run_loop`) over ``channels``, compiled.

    Fills each channel's preallocated ``Y`` and ``U`` in place and logs the
    closed controllers' diagnostics with their ``record``, as the Python
    loop's calls would.

    Parameters
    ----------
    time : 1D array, shape (n+1,)
        Communication points k h, s.
    step : float
        h, s.
    channels : sequence of cosim.engine.master.Channel
        After the master's reset of their controllers and allocation of Y, U.
    progress : callable (n_steps) -> object with update(k) and close(), optional
    note : callable (reason) -> None
        Told why, when the compiled loop cannot run (default: one line on stderr, once).

    Returns
    -------
    bool
        False (nothing run) if the compiled loop cannot run these channels: the caller runs the Python loop.

    Raises
    ------
    FMUError, FMICallError, SingularityError
        As the Python loop would, with its messages.
    """
    from cosim.fmi.fmu import value_references
    from cosim.fmi.leg_fmu import COMMANDS

    reason = unsupported(channels)
    if reason is not None:
        if note is not None:
            note(reason)
        return False
    n = len(time) - 1
    instances = []
    for ch in channels:
        md = ch.fmu.model_description
        kind, params = controller_spec(ch.controller)
        sched = tuple(ch.schedule or ())
        instances.append(Instance(
            slave=ch.fmu.slave, out_refs=value_references(md, ch.outputs), cmd_refs=value_references(md, COMMANDS),
            kind=kind, params=params, p_des=np.ascontiguousarray(ch.p_des, dtype=float),
            v_des=np.ascontiguousarray(ch.v_des, dtype=float), Y=ch.Y, U=ch.U, D=np.empty((n + 1, N_DIAG)),
            sched_refs=value_references(md, sched) if sched else (),
            S=np.ascontiguousarray(ch.schedule_values, dtype=float) if sched else None))
    bar = progress(n) if progress else None
    try:
        outcome = run_loop(Plan(n_steps=n, step=float(step), instances=instances),
                           update=(lambda k: bar.update(min(k, n))) if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    # Calls completed for every instance: all points on success, those before point k otherwise.
    done = n + 1 if outcome.ok else outcome.k
    for ch, inst in zip(channels, instances):
        ch.controller.record(time[:done], inst.D[:done])
    if not outcome.ok:
        raise _channel_error(outcome, time, channels, instances)
    return True


def _channel_error(outcome, time, channels, instances):
    """The exception of a failed compiled run, with the Python loop's message where it has one."""
    ch, inst = channels[outcome.instance], instances[outcome.instance]
    name = ch.fmu.instance_name
    k = outcome.k
    if outcome.status == "singular":
        return ch.controller.stopped_error(float(time[k]), inst.Y[k, 0:3], outcome.value)
    error = status_error(outcome.status, ch.fmu, ch.outputs, inst.Y[k], float(time[k]), outcome.function,
                         outcome.fmi_status, outcome.value)
    if error is not None:
        return error
    return NativeError(f"the compiled loop rejected the plan of instance {name!r} ({outcome.status})")


class NativeLaws:
    """The legs' law in C (the same arithmetic as the Python law), for a loop in Python (the dynamic walk's).

    One ctypes call per leg on preallocated rows, with no per-call conversion: the Python law's scalar
    arithmetic was most of the dynamic walk's loop. Built by :meth:`of`, which says None when the
    controllers are not all one compiled law or no C compiler is at hand (the loop then calls them).

    Attributes
    ----------
    law : str
        The legs' law (a name of :data:`KINDS`).
    params : 2D array, shape (legs, the law's vector)
    diag : 2D array, shape (legs, N_DIAG)
        The last call's diagnostics.
    state : 2D array, shape (legs, :data:`cosim.tables.LAW_STATE`)
        The law's state, carried from call to call.
    """

    def __init__(self, law, params):
        lib = load()
        self.law = law
        self.params = np.ascontiguousarray(params, dtype=float)
        n = len(self.params)
        self.q, self.x, self.x_d, self.v_d, self.qdot = (np.zeros((n, 3)) for _ in range(5))
        self.diag = np.zeros((n, N_DIAG))
        self.state = np.zeros((n, tables.LAW_STATE))
        self.stopped = np.zeros(n, dtype=np.int64)
        arrays = (self.q, self.x, self.x_d, self.v_d, self.params, self.state, self.qdot, self.diag)
        pointers = [[ctypes.cast(a.ctypes.data + i * a.strides[0], ctypes.POINTER(ctypes.c_double))
                     for a in arrays] for i in range(n)]
        self._calls = [functools.partial(lib.cosim_law, KINDS[law], *row) for row in pointers]

    @classmethod
    def of(cls, controllers):
        """The compiled law of ``controllers`` (all one law), or None when they must run in Python."""
        try:
            specs = [controller_spec(c) for c in controllers]
            if len({law for law, _ in specs}) != 1:
                return None
            return cls(specs[0][0], [p for _, p in specs])
        except NativeError:
            return None

    def __call__(self, q, x, x_d, v_d):
        """Joint speeds (n, 3) for the legs' angles, feet, targets and target velocities (n, 3 each).

        The diagnostics are left in :attr:`diag` (n, 5), the law's per leg (:data:`cosim.tables.LAWS`); a leg
        whose law stops the run (the open law at a singular configuration) is marked in :attr:`stopped`.
        """
        self.q[:], self.x[:], self.x_d[:], self.v_d[:] = q, x, x_d, v_d
        for i, call in enumerate(self._calls):
            self.stopped[i] = call()
        return self.qdot.copy()
