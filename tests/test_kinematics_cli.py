"""`python -m cosim kinematics` against an independent implementation of the same chain:
the product of exponentials (screw axes at the zero configuration, rotations by scipy), and
its Jacobian by a 5-point finite-difference stencil, not the DH code or the direct method."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import run_cli
from cosim.app import cli

RNG = np.random.default_rng(1)
Q = RNG.uniform(-np.pi, np.pi, size=(40, 3))
LEN = RNG.uniform(0.02, 0.2, size=(40, 3))


def poe(q, lengths):
    """Foot pose by the product of exponentials: T = e^[S1]q1 e^[S2]q2 e^[S3]q3 M."""
    L1, L2, L3 = lengths
    # Zero configuration: the leg stretched along x0; hip axis z0 through the origin, knee and
    # ankle axes along y0 (DH alpha_1 = -90 deg turns z1 onto +y0) through the knee and ankle.
    axes = [(np.array([0.0, 0, 1]), np.zeros(3)),
            (np.array([0.0, 1, 0]), np.array([L1, 0, 0])),
            (np.array([0.0, 1, 0]), np.array([L1 + L2, 0, 0]))]
    M = np.eye(4)
    M[:3, :3] = Rotation.from_euler("x", -90, degrees=True).as_matrix()
    M[:3, 3] = (L1 + L2 + L3, 0, 0)
    T = np.eye(4)
    for (w, p), th in zip(axes, q):
        E = np.eye(4)
        R = Rotation.from_rotvec(w * th).as_matrix()
        E[:3, :3] = R
        E[:3, 3] = p - R @ p  # rotation about the line through p
        T = T @ E
    return T @ M


def fd_jacobian(q, lengths, h=1e-3):
    """6x3 Jacobian of ``poe`` by the 5-point stencil (error ~h^4): linear rows from the foot
    position, angular rows from dR/dq R^T."""
    J = np.empty((6, 3))
    R = poe(q, lengths)[:3, :3]
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        Ts = [poe(q + k * e, lengths) for k in (-2, -1, 1, 2)]
        dT = (Ts[0] - 8 * Ts[1] + 8 * Ts[2] - Ts[3]) / (12 * h)
        J[:3, i] = dT[:3, 3]
        W = dT[:3, :3] @ R.T
        J[3:, i] = (W[2, 1], W[0, 2], W[1, 0])
    return J


def kinematics_json(capsys, *args):
    assert cli.main(["kinematics", *map(str, args), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("i", range(len(Q)))
def test_kinematics_command_agrees_with_product_of_exponentials(capsys, i):
    q, L = Q[i], LEN[i]
    out = kinematics_json(capsys, "--q", *q, "--lengths", *L)
    T_ref = poe(q, L)
    np.testing.assert_allclose(np.array(out["T"])[:3, 3], T_ref[:3, 3], atol=1e-12)  # metres
    np.testing.assert_allclose(np.array(out["T"]), T_ref, atol=1e-12)
    J_ref = fd_jacobian(q, L)
    np.testing.assert_allclose(np.array(out["J"])[:3], J_ref[:3], atol=1e-12)  # m/rad
    np.testing.assert_allclose(np.array(out["J"])[3:], J_ref[3:], atol=1e-10)
    np.testing.assert_allclose(out["Jv"], out["J"][:3], atol=0)
    assert out["det_Jv"] == pytest.approx(np.linalg.det(J_ref[:3]), abs=1e-14)
    assert out["rank_J"] == 3 and out["rank_Jv"] == 3
    assert out["manipulability"] == pytest.approx(abs(out["det_Jv"]), rel=1e-9, abs=1e-18)


def test_ranks_at_the_singular_families(capsys):
    L1, L2, L3 = 0.05, 0.10, 0.10
    t2 = np.rad2deg(np.arccos(-L1 / (L2 + L3)))
    for q, rank_v in (((10, 30, 0), 2), ((10, 30, 180), 2), ((0, 90, 30), 2), ((25, t2, 0), 1), ((90, 50, 90), 3)):
        out = kinematics_json(capsys, "--q", *q, "--deg")
        assert out["rank_Jv"] == rank_v, q
        assert out["rank_J"] == 3, q
        T_ref = poe(np.deg2rad(q), (L1, L2, L3))
        np.testing.assert_allclose(np.array(out["T"]), T_ref, atol=1e-12)


def test_kinematics_command_as_a_user_runs_it():
    proc = run_cli("kinematics", "--q", 90, 50, 90, "--deg", "--lengths", 0.05, 0.12, 0.10, "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    np.testing.assert_allclose(out["T"], poe(np.deg2rad([90, 50, 90]), (0.05, 0.12, 0.10)), atol=1e-12)
    for key in ("T", "J", "Jv", "det_Jv", "rank_Jv", "rank_J", "manipulability"):
        assert key in out
    proc = run_cli("kinematics", "--q", 90, 50, 90, "--deg", "--lengths", 0.05, -0.1, 0.10)
    assert proc.returncode == 2 and proc.stderr.startswith("error: ") and "Traceback" not in proc.stderr
