"""Feedback gain K of the closed-loop controller, designed on the sampled loop with python-control.

The loop as the master runs it, at communication step h:

* the controller reads the foot position x_k at t_k and writes
  ``qdot_k = J_v^+ (xdot_d + K (x_d - x_k))``, held over [t_k, t_k+1]
  (zero-order hold);
* the leg FMU integrates over the step; the command written at t_k first
  shows in the outputs read at t_k+1 -- the one-step delay of
  co-simulation, which is the ``z^-1`` of the ZOH-sampled plant. A master
  that computed qdot_k from x_k-1 (a parallel, Jacobi-type one) would add
  one more step: ``delay_steps=1``.
* the plant is the FMU itself linearised around the initial configuration
  through its Model Exchange interface (:mod:`cosim.fmi.linearise`): for the
  kinematic leg the ideal joints (``qdot = qdot_cmd``, pure integrators,
  foot = J_v q); for the dynamic leg (``HexapodLeg.LegDynamic``) the joint
  servos, mass matrix, friction and gravity stiffness, trimmed so the servo
  integrators hold the leg still against gravity.

With the feedforward xdot_d aside (it does not change the loop), the loop
broken at the foot-position error is ``L(z) = K P(z) J_v^-1(q0)``, 3x3;
it is diagonal for ideal joints (``K h / (z - 1)`` on each axis) and nearly
so for the servos. K (one number, 1/s, for the three axes) is chosen so
that the fastest axis crosses over at the stated bandwidth; if the stated
phase or gain margin is not met there, the crossover is lowered until it
is. The design is checked against a co-simulated step of the foot target.

Spec of the default design (:data:`SPEC`), and why:

* crossover 4 Hz: twelve times the gait frequency (a 3 s step cycle, 1/3
  Hz), so whatever the feedforward leaves is reduced about tenfold, and
  about a tenth of the dynamic leg's joint servo bandwidths (35-48 Hz), so
  the servos cost only ~6 deg of phase; a 1 mm error asks for 25 mm/s,
  about the stroke speed, far from the joint speed limit;
* phase margin >= 60 deg, gain margin >= 10 dB: the usual robust pair,
  leaving room for the servos' load-dependent lag.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from cosim import tables
from cosim.errors import ConfigError
from cosim.leg import kinematics
from cosim.leg.description import Leg

#: The default design specification: loop crossover (Hz), least phase margin (deg), least gain margin (dB).
SPEC = {"crossover_hz": 4.0, "phase_margin_deg": 60.0, "gain_margin_db": 10.0}

#: States a dynamic leg FMU trims (servo integrators) to hold still (zero joint accelerations).
TRIM = (("hip_servo.tau_i", "knee_servo.tau_i", "ankle_servo.tau_i"), ("hip.w", "knee.w", "ankle.w"))

DEFAULT_DYNAMIC_FMU = tables.fmu("HexapodLegDynamic").path


@dataclass
class Design:
    """A gain design and the loop it was made on.

    Attributes
    ----------
    gain : float -- K, 1/s
    step : float -- communication step h, s
    delay_steps : int -- extra steps of delay beyond the ZOH's one
    spec : dict -- :data:`SPEC` as asked
    crossover_hz : 1D array, shape (3,) -- crossover of each axis's loop, Hz
    phase_margin_deg, gain_margin_db : 1D arrays, shape (3,) -- per axis (inf if no phase crossover)
    phase_crossover_hz : 1D array, shape (3,) -- where the gain margin is read, Hz
    coupling : float -- largest |L_ij| / |L_ii| (i != j) at the crossover: how far from diagonal the loop is
    servo : list of dict or None -- each joint servo's own speed loop (dynamic leg only)
    loop_unit : control.StateSpace -- P(z) J_v^-1(q0), discrete, 3x3 (the loop for K = 1)
    closed_loop : control.StateSpace -- ``(I + L)^-1 L`` for the chosen K, 3x3
    plant : cosim.fmi.linearise.LinearModel
    fmu : str
    leg : Leg -- the operating point's leg: its lengths (m) and initial angles (rad), also as ``lengths``, ``q0``
    start_values : dict -- the trimmed FMU start values (servo integrators) of the operating point
    """

    gain: float
    step: float
    delay_steps: int
    spec: dict
    crossover_hz: np.ndarray
    phase_margin_deg: np.ndarray
    gain_margin_db: np.ndarray
    phase_crossover_hz: np.ndarray
    coupling: float
    servo: list | None
    loop_unit: object
    closed_loop: object
    plant: object
    fmu: str
    leg: Leg
    start_values: dict = field(default_factory=dict)

    @property
    def q0(self):
        """Initial joint angles of the operating point, tuple of 3 floats, rad."""
        return self.leg.q0

    @property
    def lengths(self):
        """Link lengths of the operating point, tuple of 3 floats, m."""
        return self.leg.lengths

    def predicted_step(self, axis=0, amplitude=1e-3, duration=0.5):
        """Foot response (m) along ``axis`` to a step of its target by ``amplitude`` (m), predicted.

        Returns
        -------
        t : 1D array, shape (N,), s
        y : 1D array, shape (N,), m
        """
        import control

        n = int(round(duration / self.step))
        t = np.arange(n + 1) * self.step
        resp = control.step_response(self.closed_loop, T=t, input=axis, output=axis)
        return t, amplitude * np.asarray(resp.outputs).reshape(-1)

    def summary(self):
        """The design in numbers (SI, degrees, dB), JSON-ready."""
        return {
            "fmu": self.fmu,
            "gain_1_s": self.gain,
            "step_s": self.step,
            "delay_steps": self.delay_steps,
            "spec": self.spec,
            "crossover_hz": self.crossover_hz.tolist(),
            "phase_margin_deg": self.phase_margin_deg.tolist(),
            "gain_margin_db": [_finite_or_none(g) for g in self.gain_margin_db],
            "phase_crossover_hz": [_finite_or_none(w) for w in self.phase_crossover_hz],
            "coupling_at_crossover": self.coupling,
            "plant_states": list(self.plant.states),
            "q0_rad": list(self.q0),
            "servo": self.servo,
        }


def linear_plant(fmu_path, leg=None):
    """The leg FMU linearised at the initial configuration of ``leg``; trimmed if it has servo integrators.

    Parameters
    ----------
    fmu_path : str
    leg : Leg, optional
        Lengths (m) and initial angles (rad) set in the FMU; default the FMU's own.

    Returns
    -------
    plant : cosim.fmi.linearise.LinearModel
        Inputs the joint speed commands, outputs the foot position.
    leg : Leg
        The operating point's.
    start_values : dict of str to float
        The trimmed states (servo integrators, N m) by name, {} for the kinematic leg.
    """
    from cosim.fmi import leg_fmu
    from cosim.fmi.linearise import linearise

    leg = leg_fmu.leg_from_fmu(fmu_path) if leg is None else leg
    start = leg_fmu.start_values(leg)
    from cosim.fmi.fmu import read_model_description

    md = read_model_description(fmu_path)
    states = [d.variable.derivative.name for d in md.derivatives]
    trim = TRIM if all(s in states for s in TRIM[0] + TRIM[1]) else None
    plant = linearise(fmu_path, leg_fmu.COMMANDS, leg_fmu.FOOT, start_values=start, trim=trim)
    trimmed = {} if trim is None else {s: float(plant.x0[plant.states.index(s)]) for s in TRIM[0]}
    return plant, leg, trimmed


def unit_loop(plant, leg, step, delay_steps=0):
    """The sampled loop for K = 1: ``z^-d P_zoh(z) J_v^-1(q0)``, a discrete 3x3 StateSpace.

    Parameters
    ----------
    plant : cosim.fmi.linearise.LinearModel
    leg : Leg -- joint angles (rad) and link lengths (m) of the operating point
    step : float -- h, s
    delay_steps : int -- d >= 0
    """
    import control

    P = control.c2d(plant.state_space(), step, method="zoh")
    M = np.linalg.inv(kinematics.linear_jacobian(leg.q0, leg))
    L = P * control.ss([], [], [], M, dt=step)
    if delay_steps:
        # d unit delays per channel: a shift register in front of the plant.
        d = int(delay_steps)
        A = np.kron(np.eye(3), np.eye(d, k=-1))
        B = np.kron(np.eye(3), np.eye(d, 1))
        C = np.kron(np.eye(3), np.eye(1, d, d - 1))
        L = L * control.ss(A, B, C, np.zeros((3, 3)), dt=step)
    return L


def frequency_grid(L, n_grid=4000):
    """``L(e^{j 2 pi f h})`` on a logarithmic grid from 1e-3 Hz to the Nyquist frequency.

    Returns
    -------
    f : 1D array, shape (n_grid,), Hz
    H : 3D array, shape (3, 3, n_grid), complex
    """
    f = np.logspace(-3, math.log10(0.5 / L.dt), n_grid)
    return f, np.asarray(L(np.exp(2j * math.pi * f * L.dt)))


def margins(L, gain=1.0, grid=None):
    """Per-axis margins of the diagonal loops of ``gain * L`` (``L`` discrete, 3x3), read on the unit circle.

    ``L_ii(e^{j w h})`` is evaluated on a logarithmic grid from 1e-3 Hz to
    the Nyquist frequency; each crossing of |L| = 1 (gain crossover) and of
    the phase through -180 deg (mod 360) is refined by Brent's method. The
    phase margin is the least over the gain crossovers, the gain margin the
    least over the phase crossovers (inf if there is none).

    Parameters
    ----------
    L : control.StateSpace, discrete, 3x3
    gain : float
    grid : (f, H) from :func:`frequency_grid` of ``L``, optional (computed if not given)

    Returns
    -------
    crossover_hz, phase_margin_deg, gain_margin_db, phase_crossover_hz : 1D arrays, shape (3,)
        The crossover reported is the highest gain crossover; the phase
        crossover the one that sets the gain margin (nan if none).
    """
    from scipy.optimize import brentq

    h = L.dt
    f, Hgrid = grid if grid is not None else frequency_grid(L)
    out = np.empty((4, 3))
    for i in range(3):
        def H(fq, i=i):
            return gain * complex(np.asarray(L(np.exp(2j * math.pi * fq * h)))[i, i])

        vals = gain * Hgrid[i, i]
        logmag = np.log(np.abs(vals))
        phase = np.unwrap(np.angle(vals))
        # Phase distance to the nearest -180 deg + k 360 deg, as a continuous function for the root finder.
        k = np.round((phase + np.pi) / (2 * np.pi))
        gc = [brentq(lambda fq: math.log(abs(H(fq))), f[j], f[j + 1])
              for j in np.flatnonzero(np.sign(logmag[:-1]) * np.sign(logmag[1:]) < 0)]
        # Phase margin: 180 deg plus the phase at crossover, unwrapped from low frequency.
        pms = [math.degrees(_phase_offset(H, fc, np.interp(fc, f, phase), 0)) for fc in gc]
        rel = phase + np.pi - 2 * np.pi * k
        pc = []
        for j in np.flatnonzero((np.sign(rel[:-1]) * np.sign(rel[1:]) < 0) & (k[:-1] == k[1:])):
            def offset(fq, pn=phase[j], kk=k[j]):
                return _phase_offset(H, fq, pn, kk)

            if offset(f[j]) * offset(f[j + 1]) < 0:
                pc.append(brentq(offset, f[j], f[j + 1]))
            else:
                # The crossing sits on a grid point to rounding (at the Nyquist frequency L is real, its
                # phase -180 deg to the last bit) and re-evaluating flips the sign: brentq would raise.
                pc.append(float(f[j] + (f[j + 1] - f[j]) * rel[j] / (rel[j] - rel[j + 1])))
        if abs(rel[-1]) < 1e-6:
            pc.append(f[-1])  # the phase reaches -180 deg exactly at the Nyquist frequency (ideal integrator)
        gms = [-20 * math.log10(abs(H(fq))) for fq in pc]
        jg = int(np.argmin(gms)) if gms else None
        out[:, i] = (max(gc) if gc else math.nan, min(pms) if pms else math.inf,
                     gms[jg] if gms else math.inf, pc[jg] if gms else math.nan)
    return out[0], out[1], out[2], out[3]


def _phase_offset(H, fq, phase_near, k):
    """Unwrapped phase of H at ``fq`` (continued from ``phase_near``) minus (-pi + 2 pi k)."""
    ph = np.angle(H(fq))
    ph += 2 * np.pi * np.round((phase_near - ph) / (2 * np.pi))
    return ph + np.pi - 2 * np.pi * k


def _gain_at(L1, f_hz):
    """|L1_ii(e^{j w h})| per axis at frequency ``f_hz`` (Hz)."""
    w = 2 * math.pi * f_hz
    H = np.asarray(L1(np.exp(1j * w * L1.dt)))
    return np.abs(np.diag(H)), H


def design_gain(fmu_path=DEFAULT_DYNAMIC_FMU, step=tables.STEP, crossover_hz=SPEC["crossover_hz"],
                phase_margin_deg=SPEC["phase_margin_deg"], gain_margin_db=SPEC["gain_margin_db"],
                delay_steps=0, leg=None):
    """Choose K for a crossover of ``crossover_hz`` with the stated margins.

    Parameters
    ----------
    fmu_path : str
        The leg FMU whose linearisation is the plant (Model Exchange needed).
    step : float
        Communication step h, s.
    crossover_hz : float
        Asked loop crossover (bandwidth), Hz; it must be below the Nyquist
        frequency 1 / (2 h).
    phase_margin_deg, gain_margin_db : float
        Least margins; the crossover is lowered in 2 % steps until every
        axis meets them.
    delay_steps : int
        Steps of delay beyond the ZOH's (0 for this master).
    leg : Leg, optional
        The operating point (lengths, m, and initial angles, rad, set in the
        FMU); default the FMU's own.

    Returns
    -------
    Design
    """
    import control

    if not (math.isfinite(step) and step > 0):
        raise ConfigError(f"step must be a positive number of seconds, got {step!r}")
    if not (0 < crossover_hz < 0.5 / step):
        raise ConfigError(f"crossover must be between 0 and the Nyquist frequency {0.5 / step:g} Hz, "
                          f"got {crossover_hz!r} Hz")
    plant, leg, trimmed = linear_plant(fmu_path, leg)
    L1 = unit_loop(plant, leg, step, delay_steps)
    grid = frequency_grid(L1)
    f = float(crossover_hz)
    for _ in range(400):
        mag, _ = _gain_at(L1, f)
        K = float(1.0 / mag.max())  # the axis with the largest loop gain crosses at f, the others below
        wc, pm, gm, wpc = margins(L1, K, grid)
        if np.all(pm >= phase_margin_deg) and np.all(gm >= gain_margin_db):
            break
        f *= 0.98
    else:
        raise ConfigError(f"no crossover up to {crossover_hz:g} Hz meets {phase_margin_deg:g} deg and "
                          f"{gain_margin_db:g} dB on {fmu_path}")
    _, H = _gain_at(L1, wc.max())
    diag = np.abs(np.diag(H))
    off = np.abs(H - np.diag(np.diag(H)))
    coupling = float((off / diag[:, None]).max())
    T = control.feedback(K * L1, np.eye(3))
    return Design(gain=K, step=float(step), delay_steps=int(delay_steps),
                  spec={"crossover_hz": float(crossover_hz), "phase_margin_deg": float(phase_margin_deg),
                        "gain_margin_db": float(gain_margin_db)},
                  crossover_hz=wc, phase_margin_deg=pm, gain_margin_db=gm, phase_crossover_hz=wpc,
                  coupling=coupling, servo=servo_loops(fmu_path, plant) if trimmed else None,
                  loop_unit=L1, closed_loop=T, plant=plant, fmu=str(fmu_path), leg=leg,
                  start_values=trimmed)


def servo_loops(fmu_path, plant):
    """Each joint servo's own PI speed loop at the operating point: crossover, phase margin, bandwidth.

    The loop of joint i, broken at its speed error, is
    ``(K_p s + K_i) / s * 1 / (s / m_i + b_i)`` with ``m_i = [M^-1]_ii``
    read from the linearised FMU (d(der w_i)/d tau_i) and the servo gains
    K_p, K_i and friction b read from the FMU's parameters.

    Returns
    -------
    list of 3 dict (SI units, Hz, deg)
    """
    import control

    from cosim.fmi.fmu import read_model_description, variable

    md = read_model_description(fmu_path)
    out = []
    for i, joint in enumerate(("hip", "knee", "ankle"), start=1):
        Kp = float(variable(md, f"Kp_{i}").start)
        Ki = float(variable(md, f"Ki_{i}").start)
        b = float(variable(md, f"b_{i}").start)
        w = plant.states.index(f"{joint}.w")
        tau = plant.states.index(f"{joint}_servo.tau_i")
        m_inv = float(plant.A[w, tau])  # joint acceleration per unit torque, 1/(kg m^2)
        L = control.tf([Kp, Ki], [1, 0]) * control.tf([m_inv], [1, b * m_inv])
        gm, pm, _, _, wgc, _ = control.stability_margins(L)
        T = control.feedback(L, 1)
        out.append({"joint": joint, "K_p_N_m_s_rad": Kp, "K_i_N_m_rad": Ki, "b_N_m_s_rad": b,
                    "inertia_kg_m2": 1.0 / m_inv, "crossover_hz": float(wgc / (2 * math.pi)),
                    "phase_margin_deg": float(pm), "bandwidth_hz": float(control.bandwidth(T) / (2 * math.pi))})
    return out


def cosimulated_step(design, fmu_path=None, axis=0, amplitude=1e-3, duration=0.5):
    """Co-simulate a step of the foot target by ``amplitude`` (m) along ``axis`` with the designed K.

    The target sits at ``p0 + amplitude e_axis`` from t = 0 (the desired
    path is constant, so the feedforward is 0 and only the feedback acts);
    the FMU starts at the design's operating point (trimmed servos). For a
    design with ``delay_steps=1`` the controller is wrapped in
    :class:`cosim.exchange.ecos.OneStepDelay`, which applies the command of the
    previous communication point as a Jacobi-type engine (Ecos, the SSP
    run) does.

    Returns
    -------
    t : 1D array, s
    y : 1D array, m -- the foot's displacement along ``axis``
    results : cosim.engine.results.Results
    """
    from cosim.control import ResolvedRateController
    from cosim.engine import master
    from cosim.leg import trajectory

    fmu_path = design.fmu if fmu_path is None else fmu_path
    e = np.zeros(3)
    e[axis] = amplitude

    def make(p0):
        target = p0 + e
        return trajectory.Trajectory([trajectory.Line(target, target, 0.0, duration, "step")], "target step",
                                     [("step target", target)])

    ctrl = ResolvedRateController(design.leg, gain=design.gain, step=design.step)
    if design.delay_steps == 1:
        from cosim.exchange.ecos import OneStepDelay

        ctrl = OneStepDelay(ctrl)
    elif design.delay_steps:
        raise ConfigError(f"a co-simulated check exists for 0 or 1 steps of delay, not {design.delay_steps}")
    res = master.simulate(fmu_path, make, step=design.step, duration=duration, leg=design.leg,
                          controller=ctrl, start_values=design.start_values)
    return res.time, res.foot[:, axis] - res.foot[0, axis], res


def step_figures(y, t, amplitude):
    """Rise time (10-90 %, s) and overshoot (% of the step) of a step response ``y`` (m) at times ``t`` (s)."""
    import control

    info = control.step_info(np.asarray(y) / amplitude, T=np.asarray(t), yfinal=1.0)
    return {"rise_time_s": float(info["RiseTime"]), "overshoot_percent": float(info["Overshoot"]),
            "settling_time_s": float(info["SettlingTime"]), "peak": float(info["Peak"]) * amplitude}


def compare_step(design, axis=0, amplitude=1e-3, duration=0.5, fmu_path=None):
    """Predicted vs co-simulated step of the foot target: their rise times and overshoots.

    Returns
    -------
    dict
        ``predicted`` and ``cosimulated`` step figures, ``rise_time_ratio``
        (co-simulated / predicted), ``overshoot_difference_percent`` (points
        of the step), the arrays ``t``, ``y_predicted``, ``y_cosimulated``
        (m), and ``max_difference_m``.
    """
    from cosim.engine.master import check_step_count

    check_step_count(duration / design.step, design.step)
    t, y_pred = design.predicted_step(axis, amplitude, duration)
    t_sim, y_sim, _ = cosimulated_step(design, fmu_path, axis, amplitude, duration)
    for y in (y_pred, y_sim):
        if not np.max(y / amplitude) >= 0.9:
            # step_info needs the 90 % point; a loop this slow is no design to check.
            raise ConfigError(f"the designed loop (K = {design.gain:.3g} 1/s, crossover "
                              f"{np.nanmax(design.crossover_hz):.3g} Hz) does not reach 90 % of the target step "
                              f"within the {duration:g} s check; ask for smaller margins or a higher crossover")
    pred, sim = step_figures(y_pred, t, amplitude), step_figures(y_sim, t_sim, amplitude)
    return {
        "axis": "xyz"[axis], "amplitude_m": amplitude, "predicted": pred, "cosimulated": sim,
        "rise_time_ratio": sim["rise_time_s"] / pred["rise_time_s"],
        "overshoot_difference_percent": sim["overshoot_percent"] - pred["overshoot_percent"],
        "max_difference_m": float(np.max(np.abs(y_sim - y_pred))),
        "t": t, "y_predicted": y_pred, "y_cosimulated": y_sim,
    }


def run_design(fmu_path=DEFAULT_DYNAMIC_FMU, out_dir="reports/design", step=tables.STEP, spec=None, axis=0,
               amplitude=1e-3, duration=0.5, plot=True, delay_steps=0):
    """Design K, check it on a co-simulated step, and write figures and design.json to ``out_dir``.

    This is the entry point for the report: the returned dict has the
    design's numbers, the step comparison and the paths written.

    Returns
    -------
    dict
        ``design`` (:meth:`Design.summary`), ``step`` (from
        :func:`compare_step`, without the arrays), ``written`` (paths) and
        ``design_object`` (the :class:`Design`).
    """
    from cosim.engine.results import atomic_outputs, json_text

    spec = {**SPEC, **(spec or {})}
    d = design_gain(fmu_path, step, spec["crossover_hz"], spec["phase_margin_deg"], spec["gain_margin_db"],
                    delay_steps=delay_steps)
    c = compare_step(d, axis, amplitude, duration)
    step_summary = {k: v for k, v in c.items() if k not in ("t", "y_predicted", "y_cosimulated")}
    names = []
    with atomic_outputs(out_dir, run="design") as target:
        with open(target("design.json"), "w") as fh:
            fh.write(json_text({"design": d.summary(), "step": step_summary}))
        names.append("design.json")
        if plot:
            from cosim.figures.gain import bode_figure, step_figure

            for ext in ("png", "svg"):
                bode_figure(d, target(f"bode.{ext}"))
                step_figure(d, c, target(f"step.{ext}"))
                names += [f"bode.{ext}", f"step.{ext}"]
    return {"design": d.summary(), "step": step_summary, "design_object": d,
            "written": [os.path.join(out_dir, n) for n in names]}


def summary_text(result):
    """What :func:`run_design` found, as a person reads it."""
    d, s = result["design"], result["step"]
    lines = [
        f"gain design on {d['fmu']} (h = {1e3 * d['step_s']:g} ms, plant states: {', '.join(d['plant_states'])})",
        f"  spec: crossover {d['spec']['crossover_hz']:g} Hz, phase margin >= {d['spec']['phase_margin_deg']:g} deg, "
        f"gain margin >= {d['spec']['gain_margin_db']:g} dB",
        f"  K = {d['gain_1_s']:.4f} 1/s",
        "  per axis x, y, z: crossover " + ", ".join(f"{v:.3f}" for v in d["crossover_hz"]) + " Hz; phase margin "
        + ", ".join(f"{v:.1f}" for v in d["phase_margin_deg"]) + " deg; gain margin "
        + ", ".join("inf" if v is None else f"{v:.1f}" for v in d["gain_margin_db"]) + " dB",
        f"  off-diagonal coupling at crossover {100 * d['coupling_at_crossover']:.2f} %",
    ]
    for sv in d["servo"] or []:
        lines.append(f"  {sv['joint']} servo speed loop: crossover {sv['crossover_hz']:.1f} Hz, phase margin "
                     f"{sv['phase_margin_deg']:.1f} deg, closed-loop bandwidth {sv['bandwidth_hz']:.1f} Hz")
    p, c = s["predicted"], s["cosimulated"]
    lines += [
        f"  step of the target by {1e3 * s['amplitude_m']:g} mm along {s['axis']}:",
        f"    rise time  predicted {1e3 * p['rise_time_s']:.2f} ms, co-simulated {1e3 * c['rise_time_s']:.2f} ms "
        f"(ratio {s['rise_time_ratio']:.3f})",
        f"    overshoot  predicted {p['overshoot_percent']:.3f} %, co-simulated {c['overshoot_percent']:.3f} %",
        f"    largest difference {1e3 * s['max_difference_m']:.2e} mm",
    ]
    return "\n".join(lines)


def _finite_or_none(x):
    return float(x) if np.isfinite(x) else None


