"""The numbers and checks the report prints, computed once from the code (no typed-in results).

:func:`analyse` gathers the symbolic derivation, its comparison with the
study's printed expressions, the numeric kinematics at the initial
configuration and the singular families, for given link lengths.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.leg import kinematics, study, symbolic
from cosim.leg.description import STUDY_LEG, Leg


@dataclass
class EntryCheck:
    """One printed number of the study against the computed value.

    Attributes
    ----------
    row, col : int
    computed : float
        In the study's unit (mm/rad for linear rows).
    printed : float
    verdict : str
        "correctly rounded", "truncated (rounds to ...)" or "differs by ...".
    ok : bool
        True if correctly rounded.
    """

    row: int
    col: int
    computed: float
    printed: float
    verdict: str
    ok: bool


@dataclass
class Analysis:
    """Everything sections 1-5 print, for one set of link lengths.

    Attributes
    ----------
    leg : Leg
        The leg analysed: its lengths and initial angles are ``lengths`` and ``q0``.
    lengths : tuple of 3 floats, m
    q0 : 1D array (3,), rad
    derivation : cosim.leg.symbolic.Derivation
    singularities : cosim.leg.symbolic.Singularities
    families : list of cosim.leg.symbolic.SingularFamily
    study_checks : list of (str, bool, str)
        (what, equal to the study's expression?, remark).
    det_sign_vs_study : int
        +1 if the study's det equals det J_v, -1 if it is its negative, 0 otherwise.
    frames_q0 : tuple of 4 arrays (4, 4) -- T_0^0..T_3^0 at q0 (m)
    links_q0 : tuple of 3 arrays (4, 4) -- T_1^0, T_2^1, T_3^2 at q0 (m)
    J_q0 : array (6, 3) -- Jacobian at q0 (linear rows m/rad)
    entry_checks : list of EntryCheck
    same_geometry_as_study : bool
    """

    leg: Leg
    lengths: tuple
    q0: np.ndarray
    derivation: object
    singularities: object
    families: list
    study_checks: list
    det_sign_vs_study: int
    frames_q0: tuple
    links_q0: tuple
    J_q0: np.ndarray
    entry_checks: list
    same_geometry_as_study: bool


def analyse(leg=STUDY_LEG):
    """Compute every value of the report's sections 1-5.

    Parameters
    ----------
    leg : Leg
        Its link lengths (m) and initial angles q0 (rad).

    Returns
    -------
    Analysis
    """
    lengths = leg.lengths
    q0 = np.asarray(leg.q0, dtype=float)
    d = symbolic.derive()
    sing = symbolic.singularity_analysis()
    checks = [
        ("T_2^0", symbolic.is_zero(d.frames[2] - study.T20), "as printed, with σ1 = L1 + L2 c2"),
        ("T_3^0", symbolic.is_zero(d.frames[3] - study.T30), "as printed, with σ1 = L1 + L3 c23 + L2 c2"),
        ("z_1 = z_2 = z_3", all(symbolic.is_zero(d.z[i] - study.Z) for i in (1, 2, 3)), "all equal (−s1, c1, 0)"),
        ("t_1, t_2, t_3", all(symbolic.is_zero(d.t[i + 1] - study.T_ORIGINS[i]) for i in range(3)), "as printed"),
        ("J (6×3)", symbolic.is_zero(d.J - study.J), "as printed, with σ1, σ2, σ3 substituted"),
    ]
    if symbolic.is_zero(study.DET - d.det_Jv):
        sign = 1
    elif symbolic.is_zero(study.DET + d.det_Jv):
        sign = -1
    else:
        sign = 0
    checks.append(("det J", sign != 0, {1: "equals det J_v (same sign)", -1: "equals −det J_v (opposite sign)",
                                        0: "differs from ±det J_v"}[sign]))
    J = kinematics.geometric_jacobian(q0, leg)
    same = bool(np.allclose(lengths, np.array(study.LENGTHS_MM) * 1e-3, rtol=0, atol=1e-12)
                and np.allclose(q0, STUDY_LEG.q0, atol=1e-12))
    return Analysis(
        leg=leg, lengths=lengths, q0=q0, derivation=d, singularities=sing,
        families=symbolic.singular_families(leg), study_checks=checks, det_sign_vs_study=sign,
        frames_q0=kinematics.frame_transforms(q0, leg), links_q0=kinematics.link_transforms(q0, leg),
        J_q0=J, entry_checks=entry_checks(J) if same else [], same_geometry_as_study=same,
    )


def entry_checks(J):
    """Each entry of the study's printed Jacobian against ``J`` (6x3, SI) converted to mm/rad."""
    Jmm = np.array(J, dtype=float)
    Jmm[:3] *= 1e3
    out = []
    for i, row in enumerate(study.J_AT_Q0):
        for j, printed in enumerate(row):
            v = float(Jmm[i, j])
            n = _decimals(printed) if i < 3 else 0
            rounded = round(v, n) + 0.0
            trunc = math.trunc(v * 10**n) / 10**n + 0.0
            if abs(rounded - printed) < 1e-9:
                verdict, ok = "correctly rounded", True
            elif abs(trunc - printed) < 1e-9:
                verdict, ok = f"truncated, not rounded (rounds to {rounded:.{n}f})", False
            else:
                verdict, ok = f"differs by {v - printed:+.{n + 1}f}", False
            out.append(EntryCheck(i, j, v, float(printed), verdict, ok))
    return out


def _decimals(x):
    text = repr(float(x))
    return 0 if float(x).is_integer() else len(text.split(".")[1])


def forward_translation(J):
    """Joint speeds and foot rotation for a pure forward foot velocity (1 m/s along x_0).

    Parameters
    ----------
    J : array (6, 3), the Jacobian at the configuration

    Returns
    -------
    qdot : array (3,), rad/s per m/s
    omega : array (3,), rad/s per m/s -- the foot's angular velocity that comes with it
    """
    qdot = np.linalg.solve(J[:3], np.array([1.0, 0.0, 0.0]))
    return qdot, J[3:] @ qdot


def claims_at_q0(J, tol=1e-12):
    """The study's five statements (a)-(e) on J at q0, each checked on ``J`` (6x3).

    Returns
    -------
    list of (letter, statement, holds: bool, evidence: str)
    """
    nz = np.abs(np.asarray(J)) > tol * max(1.0, float(np.abs(J).max()))
    facts = {
        "a": (nz[0, 0] and not nz[0, 1] and not nz[0, 2], "row ẋ = (J11, J12, J13)"),
        "b": (not nz[1, 0] and not nz[2, 0] and (nz[1, 1:].any() and nz[2, 1:].any()), "J21 = J31 = 0"),
        "c": (not nz[3, 0] and nz[3, 1] and nz[3, 2], "row ω_x = (J41, J42, J43)"),
        "d": (not nz[4].any(), "row ω_y = (J51, J52, J53)"),
        "e": (nz[5, 0] and not nz[5, 1:].any(), "row ω_z = (J61, J62, J63)"),
    }
    out = []
    for letter, text in study.CLAIMS_AT_Q0:
        holds, where = facts[letter]
        row = {"a": 0, "b": (1, 2), "c": 3, "d": 4, "e": 5}[letter]
        rows = row if isinstance(row, tuple) else (row,)
        vals = "; ".join("(" + ", ".join(_fmt_entry(J[r, c], r) for c in range(3)) + ")" for r in rows)
        out.append((letter, text, bool(holds), f"{where}: {vals}"))
    return out


def _fmt_entry(x, row):
    v = 1e3 * x if row < 3 else x
    v = 0.0 if abs(v) < 5e-10 else v
    return f"{v:.3f}" if row < 3 else f"{v:.0f}" if float(v).is_integer() else f"{v:.3f}"
