"""Time series of one run, the common input of metrics, figures and reports.

A :class:`RunSeries` comes either from the in-process lockstep runner
(:mod:`mrm_tools.lockstep`) or from a recorded bag (:mod:`mrm_tools.bag_series`),
so metrics and figures never care where a run came from.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class RunSeries:
    """Sampled signals of one run at the control rate (K samples, n joints).

    Attributes:
        label: run name shown in tables and legends (e.g. ``nominal/fuzzy_nzsg``).
        t: cycle times t_k [s], (K,).
        q: joint positions [rad], (K, n) (true positions where known, else measured).
        dq: joint velocities [rad/s], (K, n).
        q_hat: estimated intention q̂ [rad], (K, n).
        effort: commanded joint-output torque γ·u [N·m], (K, n).
        tau_s: joint torque sensor τ_s [N·m], (K, n).
        force: human force on the handle [N], (K, 3).
        gear_ratio: γ per joint, (n,).
        q_true: true intention in joint space ξ⁻¹(z_Hd) [rad], (K, n), or None.
        u_motor: motor torque u [N·m], (K, n), or None (then effort/γ).
        z, z_hat, z_true: handle position, ẑ_Hd, z_Hd [m], (K, 3) or None.
        weights: per joint, critic weights Ŵ_ic over time, (K, p_i); empty if no critic.
        fallback: per cycle, number of players in fallback, (K,) or None.
        settle_s: time excluded from metrics [s].
        meta: free-form facts (scenario name, controller, seed, rate).
        force_estimate: the published f̂ on ``wrench`` [N], (K, 3), when the run estimated the force
            (``human.force_source: estimated``; ``force`` is then the true force), else None.
    """

    label: str
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_hat: np.ndarray
    effort: np.ndarray
    tau_s: np.ndarray
    force: np.ndarray
    gear_ratio: np.ndarray
    q_true: np.ndarray | None = None
    u_motor: np.ndarray | None = None
    z: np.ndarray | None = None
    z_hat: np.ndarray | None = None
    z_true: np.ndarray | None = None
    weights: list[np.ndarray] = field(default_factory=list)
    fallback: np.ndarray | None = None
    settle_s: float = 0.0
    meta: dict = field(default_factory=dict)
    force_estimate: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.q.shape[1])

    @property
    def motor_torque(self) -> np.ndarray:
        """u [N·m]: recorded, or the command divided by the gear ratio."""
        return self.u_motor if self.u_motor is not None else self.effort / self.gear_ratio

    def window(self) -> np.ndarray:
        """Boolean mask of the samples after the settle time."""
        return self.t >= self.t[0] + self.settle_s
