"""Per-joint limits of the safety supervisor (joint output side) and how a robot description gives them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mrm_common.errors import ConfigError


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits, joint output side (n joints).

    Attributes:
        effort: torque limit [N·m], > 0.
        velocity: speed limit [rad/s], > 0.
        position_low, position_high: position range [rad].
        damping: safe-torque damping d [N·m·s/rad], >= 0.
    """

    effort: np.ndarray
    velocity: np.ndarray
    position_low: np.ndarray
    position_high: np.ndarray
    damping: np.ndarray

    def __post_init__(self) -> None:
        n = len(np.atleast_1d(self.effort))
        for name in ("effort", "velocity", "position_low", "position_high", "damping"):
            v = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if v.shape != (n,):
                raise ConfigError(f"safety.{name}", f"must have {n} elements, got {v.size}")
            if not np.all(np.isfinite(v)) and name not in ("position_low", "position_high"):
                raise ConfigError(f"safety.{name}", f"must be finite, got {v.tolist()}")
            object.__setattr__(self, name, v)
        if np.any(self.effort <= 0) or np.any(self.velocity <= 0):
            raise ConfigError("safety.effort", "effort and velocity limits must be > 0")
        if np.any(self.damping < 0):
            raise ConfigError("safety.damping", f"must be >= 0, got {self.damping.tolist()}")
        if np.any(self.position_low >= self.position_high):
            raise ConfigError("safety.position_low", "must be < position_high for every joint")

    @property
    def n(self) -> int:
        return int(self.effort.size)


def limits_from_robot(robot, damping: float | None = None, effort_scale: float = 1.0) -> JointLimits:
    """JointLimits from a :class:`mrm_description.robot_spec.RobotSpec` (duck-typed ``modules``).

    Uses each module's ``effort_limit`` [N·m] (× ``effort_scale``), ``velocity_limit`` [rad/s] and
    ``lower``/``upper`` [rad]. The safe-torque damping is ``damping`` [N·m·s/rad] when given, else
    the module's ``safe_damping`` if it has one, else 5 % of its effort limit per rad/s.
    """
    eff, vel, lo, hi, d = [], [], [], [], []
    for m in robot.modules:
        e = float(m.effort_limit) * effort_scale
        eff.append(e)
        vel.append(float(getattr(m, "velocity_limit", 10.0)))
        lo.append(float(getattr(m, "lower", -math.inf)))
        hi.append(float(getattr(m, "upper", math.inf)))
        d.append(float(damping) if damping is not None else float(getattr(m, "safe_damping", 0.05 * e)))
    return JointLimits(np.array(eff), np.array(vel), np.array(lo), np.array(hi), np.array(d))
