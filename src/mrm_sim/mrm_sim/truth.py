"""The plant's ground truth record (evaluation only; controllers never read it)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class PlantTruth(NamedTuple):
    """Ground truth at time t (evaluation only; controllers never read it).

    Attributes:
        t: time [s]. q [rad], dq [rad/s], ddq [rad/s²]: joint state, (n,).
        tau_s: true link-side joint torque [N·m], (n,).
        u_motor: motor torque applied [N·m] (motor side), (n,).
        effort: γ·u applied (after clamping) [N·m], (n,).
        friction_motor: true friction torque [N·m] (motor side), (n,).
        f: force the human exerts on the handle [N], base_link, (3,).
        z, dz: handle position [m] and velocity [m/s], (3,).
        z_hd: the human's intended handle position (ground truth) [m], (3,); = z without a human.

    An immutable named tuple; its arrays are not changed afterwards (each period makes new
    ones), so keeping a truth is safe.
    """

    t: float
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau_s: np.ndarray
    u_motor: np.ndarray
    effort: np.ndarray
    friction_motor: np.ndarray
    f: np.ndarray
    z: np.ndarray
    dz: np.ndarray
    z_hd: np.ndarray
