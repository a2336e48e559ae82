"""Independent references for the mrm_description tests (own kinematics, robot variants)."""

from __future__ import annotations

import copy

import numpy as np
import yaml

from mrm_common.scenario import config_dir


def robot_dict(name: str) -> dict:
    """The raw mapping of config/robots/<name>.yaml (a fresh copy)."""
    return copy.deepcopy(yaml.safe_load((config_dir() / "robots" / f"{name}.yaml").read_text()))


def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r), written out independently."""
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.asarray(axis, dtype=float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def own_fk(spec, q):
    """Forward kinematics from the YAML alone: per joint (origin p_i, world axis v_li,
    world rotor axis v_mi, link rotation R_i), and the tool0 position."""
    R, p = np.eye(3), np.zeros(3)
    out = []
    for m, qi in zip(spec.modules, q):
        p = p + R @ m.origin_xyz
        Rf = R @ rpy_matrix(*m.origin_rpy)          # joint frame before the joint turns
        v_l, v_m = Rf @ m.axis, Rf @ m.rotor_axis
        R = Rf @ rodrigues(m.axis, qi)
        out.append((p.copy(), v_l, v_m, R.copy()))
    tool = p + R @ spec.handle_xyz
    return out, tool


def own_D_Theta(spec, q):
    """Eq. (4) from the world axes: D[i, j] = v_mi·v_lj, Θ[i, k, j] = v_mi·(v_lk × v_lj)."""
    fk, _ = own_fk(spec, q)
    n = spec.n
    D, T = np.zeros((n, n)), np.zeros((n, n, n))
    for i in range(n):
        for j in range(i):
            D[i, j] = fk[i][2] @ fk[j][1]
            for k in range(j):
                T[i, k, j] = fk[i][2] @ np.cross(fk[k][1], fk[j][1])
    return D, T
