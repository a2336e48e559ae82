"""Contracts of the control cores (ROS-free): a game player and the intention estimator.

Nodes and the lockstep runner only ever talk to these two ABCs, so the same
object runs unchanged in ``mrm sim`` (one process) and in a
``joint_<i>_controller`` node. The core never sees a ROS message type.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from pathlib import Path

from mrm_common.signals import (
    ControlOutput,
    IntentionSample,
    JointMeasurement,
    JointStateSample,
    PlayerState,
    WrenchSample,
)


class JointPlayer(ABC):
    """Player i of the nonzero-sum game: the control law of one joint module.

    Cycle (contract): at tick k the player gets its own joint's measurement at
    t_k, the intention from k−1 and its neighbours' player states from k−1,
    and returns u_i(k).

    Attributes:
        joint_index: i, 1-based.
        neighbours: indices of the players whose states it reads.
    """

    joint_index: int
    neighbours: tuple[int, ...]

    @abstractmethod
    def update(
        self,
        measurement: JointMeasurement,
        intention: IntentionSample | None,
        neighbour_states: Mapping[int, PlayerState],
    ) -> ControlOutput:
        """Compute this cycle's command. Never raises on bad numbers: it falls back to a safe policy.

        Args:
            measurement: own joint q_i, q̇_i, τ_s,i at t_k.
            intention: q̂, q̂̇, q̂̈ (all joints) from the previous cycle, or None before the first.
            neighbour_states: the neighbours' states from the previous cycle (missing = not yet heard).
        """

    @abstractmethod
    def reset(self) -> None:
        """Forget all state except learned weights."""

    def save_weights(self, path: Path) -> None:  # pragma: no cover - controllers without a critic
        """Store learned weights (controllers without weights store nothing)."""

    def load_weights(self, path: Path) -> None:  # pragma: no cover - controllers without a critic
        """Restore weights written by :meth:`save_weights`."""


class IntentionEstimatorBase(ABC):
    """Estimator of the human motion intention (eqs. 7-11): publishes q̂ from q, q̇, f."""

    @abstractmethod
    def update(self, joint_state: JointStateSample, wrench: WrenchSample | None) -> IntentionSample:
        """One estimator step at t_k; returns q̂(k), q̂̇(k), q̂̈(k) and ẑ_Hd(k), stamped t_k."""

    @abstractmethod
    def reset(self) -> None:
        """Start again from the current position."""
