"""A tiny independent plant for CAN tests: decoupled joints, I·q̈ = τ − b·q̇ (exact exponential step)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mrm_common.signals import JointStateSample, WrenchSample


@dataclass
class Truth:
    q: np.ndarray
    dq: np.ndarray
    tau_s: np.ndarray
    force: np.ndarray
    z: np.ndarray
    z_hd: np.ndarray


class FakePlant:
    """n decoupled inertias with viscous friction; the wrench is a spring on joint 1."""

    def __init__(self, n: int, dt: float, inertia: float = 0.05, damping: float = 0.2) -> None:
        self.n, self.dt, self.I, self.b = n, dt, inertia, damping
        self.steps = 0
        self.last_effort = np.zeros(n)
        self.reset()

    def reset(self) -> None:
        self.q = np.linspace(0.1, 0.3, self.n)
        self.dq = np.zeros(self.n)

    def step(self, effort: np.ndarray) -> None:
        tau = np.asarray(effort, dtype=float)
        assert tau.shape == (self.n,) and np.all(np.isfinite(tau))
        self.last_effort = tau.copy()
        a = self.b / self.I
        e = np.exp(-a * self.dt)
        v_inf = tau / self.b
        dq_new = v_inf + (self.dq - v_inf) * e
        self.q = self.q + v_inf * self.dt + (self.dq - v_inf) * (1 - e) / a
        self.dq = dq_new
        self.steps += 1

    def measure(self, stamp_ns: int) -> tuple[JointStateSample, WrenchSample]:
        tau_s = self.last_effort - self.b * self.dq
        f = np.array([-2.0 * self.q[0], 0.5, 0.0])
        return (JointStateSample(stamp_ns, self.q.copy(), self.dq.copy(), tau_s),
                WrenchSample(stamp_ns, f, False))

    @property
    def truth(self) -> Truth:
        return Truth(self.q.copy(), self.dq.copy(), self.last_effort.copy(), np.zeros(3), np.zeros(3),
                     np.array([0.4, 0.0, 0.0]))
