"""Running our FMUs and SSP files in Ecos, an independent C++ co-simulation engine (PyPI ``ecospy``).

Ecos is a second FMI importer and a second master: it loads the FMUs with
its own FMI 3 and FMI 2 code (not fmpy's) and steps them with its own fixed-step
algorithm. How it lines inputs up with steps (read from its sources,
``src/ecos/simulation.cpp`` and ``algorithm/fixed_step_algorithm.cpp``, and
confirmed by the tests):

* A value given with ``set_real`` between two calls of ``step()`` is written
  to the FMU at the start of the next step, so it is held over
  ``[t_k, t_k + h]``: the same zero-order hold as our master and fmpy.
* Connections between FMUs are a Jacobi scheme: every FMU steps from t_k
  with the inputs it was given at t_k, then each connection copies the
  source's output *as read right after the source's step*. A stateless
  block in a loop (the controller) therefore hands the leg, over
  ``[t_k, t_k+1]``, the command it computed from the leg's angles at
  ``t_k-1``: a delay of one communication step. At t = 0 Ecos iterates its
  initialisation so the first command is computed from the initial angles;
  the commands applied are u_0, u_0, u_1, u_2, ... where our master applies
  u_0, u_1, u_2, ... (:class:`OneStepDelay` reproduces Ecos's sequence in our
  master, so the two can be compared exactly).
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile

import numpy as np

from cosim.control import Controller
from cosim.errors import CosimError, FMUError


class EcosError(CosimError):
    """Ecos is not usable here, or refused a model, a variable or a step."""


def ecospy():
    """Import ecospy, or raise EcosError with the fix (ecospy needs Debian's libtbb12)."""
    try:
        with quiet_stdio():
            import ecospy as module
    except ImportError:
        raise EcosError("ecospy is not installed in this Python; run 'make setup'") from None
    except OSError as exc:
        raise EcosError(f"ecospy cannot load its engine ({_first_line(exc)}); "
                        "it needs Debian's libtbb12: run 'make setup' (as root) or apt-get install libtbb12") from exc
    module.EcosLib.set_log_level("warn")
    return module


@contextlib.contextmanager
def quiet_stdio():
    """Send what C code prints on file descriptors 1 and 2 to a temporary file while the block runs.

    Ecos's FMI loader prints chatter such as "Loading FMI version 3..." on
    the process's stdout, which would mix into our one-line messages and
    CSV output. Yields a function returning what was printed, for error
    messages.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)

        def printed():
            sink.flush()
            sink.seek(0)
            return sink.read().decode(errors="replace")

        try:
            yield printed
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)


class OneStepDelay(Controller):
    """Wrap a master controller so it applies the command of the previous communication point.

    Our master applies, over ``[t_k, t_k+1]``, the command computed from the
    measurements at ``t_k``. Ecos's Jacobi scheme applies the command
    computed at ``t_k-1`` (and at the first step the one computed at t = 0):
    wrapping the controller in this class makes our master apply exactly
    Ecos's sequence u_0, u_0, u_1, ..., so the two runs can be compared
    number for number.

    Parameters
    ----------
    controller : Controller
        Any master controller; its hooks (reset, report, signals, step,
        joint limits) are the wrapper's.
    """

    def __init__(self, controller):
        self.controller = controller
        self.name = f"{controller.name}, one-step delay"
        self.step = controller.step
        self.joint_limits = controller.joint_limits
        self._previous = None

    def reset(self, n_calls=None):
        """Reset the wrapped controller and forget the held command."""
        self.controller.reset(n_calls)
        self._previous = None

    def report(self, error=None, applied=None):
        """The wrapped controller's report."""
        return self.controller.report(error, applied)

    def signals(self):
        """The wrapped controller's signals."""
        return self.controller.signals()

    def __call__(self, t, q, x, x_d, xdot_d):
        """The command computed at the previous call (the first call's at the first two)."""
        current = np.array(self.controller(t, q, x, x_d, xdot_d), dtype=float)
        applied = current if self._previous is None else self._previous
        self._previous = current
        return applied


class EcosRun:
    """Results of one Ecos run: ``time`` (s, shape (n+1,)) and ``values[identifier]`` (shape (n+1,)).

    Identifiers are Ecos's ``instance::variable``.
    """

    def __init__(self, time, values):
        self.time = time
        self.values = values

    def __getitem__(self, identifier):
        return self.values[identifier]

    def stack(self, identifiers):
        """The named series side by side: shape (n+1, len(identifiers))."""
        return np.column_stack([self.values[i] for i in identifiers])


def _record(identifiers, getters):
    return [getters[i](i) for i in identifiers]


def _getters(sim, identifiers):
    """Map identifier -> bound getter; Ecos has one per type, and booleans read as 0/1."""
    getters = {}
    for ident in identifiers:
        for get in (sim.get_real, sim.get_integer, sim.get_bool):
            try:
                get(ident)
            except Exception:
                continue
            getters[ident] = get
            break
        else:
            raise EcosError(f"Ecos has no variable {ident!r}; identifiers are 'instance::variable' as in the SSP")
    return getters


def run_fmu(fmu_path, inputs, outputs, step, n_steps, start_values=None, instance="model"):
    """Step one FMU in Ecos with inputs set between steps (held over each step).

    Parameters
    ----------
    fmu_path : str
    inputs : dict of str to 1D array of shape (n_steps,)
        Input name -> value over step k, ``[k h, (k+1) h]``.
    outputs : sequence of str
        Variable names to record at every communication point.
    step : float
        Communication step h, in s.
    n_steps : int
    start_values : dict of str to float, optional
        Applied by Ecos in Initialization Mode (its only way to set them).
    instance : str
        Ecos instance name.

    Returns
    -------
    EcosRun
        ``values`` keyed by the plain variable names.
    """
    mod = ecospy()
    fmu_path = os.fspath(fmu_path)
    if not os.path.isfile(fmu_path):
        raise FMUError(f"FMU not found: {fmu_path} (build it with 'make fmu')")
    with quiet_stdio() as printed:
        structure = mod.EcosSimulationStructure()
        try:
            structure.add_model(instance, os.path.abspath(fmu_path))
            if start_values:
                structure.add_parameter_set("start", {f"{instance}::{k}": float(v) for k, v in start_values.items()})
            sim = mod.EcosSimulation(structure=structure, step_size=float(step))
        except Exception as exc:
            raise EcosError(f"Ecos cannot load {fmu_path}: {_first_line(exc) or _first_line(printed())}") from exc
    try:
        with quiet_stdio():
            ok = sim.init(0.0, "start" if start_values else None)
        if not ok:
            raise EcosError(f"Ecos could not initialise {fmu_path}: {mod.EcosLib.get_last_error()}")
        names = [f"{instance}::{n}" for n in outputs]
        getters = _getters(sim, names)
        setters = [(f"{instance}::{n}".encode(), np.asarray(v, dtype=float)) for n, v in inputs.items()]
        for ident, series in setters:
            if series.shape != (n_steps,):
                raise EcosError(f"input {ident.decode()} needs {n_steps} values, got shape {series.shape}")
        set_real = sim._set_real
        Y = np.empty((n_steps + 1, len(names)))
        Y[0] = _record(names, getters)
        for k in range(n_steps):
            for ident, series in setters:
                if not set_real(sim.sim, ident, float(series[k])):
                    raise EcosError(f"Ecos cannot set {ident.decode()}: {mod.EcosLib.get_last_error()}")
            sim.step()
            Y[k + 1] = _record(names, getters)
        time = np.arange(n_steps + 1) * float(step)
        sim.terminate()
    finally:
        sim.free()
        structure.free()
    return EcosRun(time, {n: Y[:, i] for i, n in enumerate(outputs)})


def run_ssp(ssp_path, identifiers=None, stop=None):
    """Run an SSP file in Ecos, from the file alone: step size, stop time and parameters from its SSD.

    Parameters
    ----------
    ssp_path : str
    identifiers : sequence of str, optional
        ``instance::variable`` names to record at every communication
        point; default: every output connector of the SSD.
    stop : float, optional
        Stop time in s; default the SSD's DefaultExperiment stopTime.

    Returns
    -------
    EcosRun
    """
    from cosim.exchange import ssp

    structure = ssp.read_ssp(ssp_path)  # one-line SSPError for anything unusable
    mod = ecospy()
    if identifiers is None:
        identifiers = structure.outputs()
    T, n = structure.steps(stop, ssp_path)
    with quiet_stdio() as printed:
        try:
            sim = mod.EcosSimulation(step_size=structure.step, ssp_path=os.path.abspath(ssp_path))
        except Exception as exc:
            raise EcosError(f"Ecos cannot load {ssp_path}: {_first_line(exc) or _first_line(printed())}") from exc
    try:
        # Ecos applies the SSD's parameter bindings only when init() names their set.
        with quiet_stdio():
            ok = sim.init(structure.start, structure.parameter_set)
        if not ok:
            raise EcosError(f"Ecos could not initialise {ssp_path}: {mod.EcosLib.get_last_error()}")
        getters = _getters(sim, identifiers)
        Y = np.empty((n + 1, len(identifiers)))
        Y[0] = _record(identifiers, getters)
        for k in range(n):
            sim.step()
            Y[k + 1] = _record(identifiers, getters)
            if not np.all(np.isfinite(Y[k + 1])):
                raise EcosError(f"{ssp_path}: non-finite values at t = {structure.start + (k + 1) * structure.step:.6g} s "
                                "(a singular configuration?)")
        sim.terminate()
    finally:
        sim.free()
    time = structure.start + np.arange(n + 1) * structure.step
    return EcosRun(time, {ident: Y[:, i] for i, ident in enumerate(identifiers)})


def _first_line(exc):
    text = str(exc).strip()
    return text.splitlines()[0] if text else ""
