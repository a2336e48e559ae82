"""ROS-free signal types exchanged in the control cycle (contract: "The cycle").

These are what the core classes see; nodes convert ROS messages to and from
them. Units are SI (REP 103). Joint indices are 1-based (``joint_1`` is the
base joint). Time stamps are integer nanoseconds of the cycle time t_k.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(slots=True)
class JointStateSample:
    """Bridge output at t_k (topic ``joint_states``).

    Attributes:
        stamp_ns: cycle time t_k [ns].
        position: q [rad], shape (n,).
        velocity: q̇ [rad/s], shape (n,).
        effort: measured link-side joint torque τ_s [N·m], shape (n,).
    """

    stamp_ns: int
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@dataclass(slots=True)
class WrenchSample:
    """Human force on the handle at t_k (topic ``wrench``), frame ``base_link``.

    Attributes:
        stamp_ns: cycle time t_k [ns].
        force: f [N], shape (3,).
        estimated: True if computed from τ_s instead of measured by a force sensor.
    """

    stamp_ns: int
    force: np.ndarray
    estimated: bool = False


@dataclass(slots=True)
class JointMeasurement:
    """What one player measures of its own joint at t_k.

    Attributes:
        stamp_ns: cycle time t_k [ns].
        position: q_i [rad].
        velocity: q̇_i [rad/s].
        effort: τ_s,i, link-side joint torque [N·m].
    """

    stamp_ns: int
    position: float
    velocity: float
    effort: float


@dataclass(slots=True)
class IntentionSample:
    """Estimated human motion intention (topics ``intention``, ``intention_cartesian``).

    Attributes:
        stamp_ns: cycle time [ns].
        position: q̂ [rad], shape (n,).
        velocity: q̂̇ [rad/s], shape (n,).
        acceleration: q̂̈ [rad/s²], shape (n,).
        cartesian: ẑ_Hd [m] in ``base_link``, shape (3,).
    """

    stamp_ns: int
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    cartesian: np.ndarray


@dataclass(slots=True)
class PlayerState:
    """What player i tells its neighbours (topic ``joint_<i>/player_state``).

    Attributes:
        stamp_ns: cycle time [ns].
        joint_index: i, 1-based.
        position: q_i [rad].
        velocity: q̇_i [rad/s].
        acceleration: q̈_i estimate [rad/s²].
        u2: the player's optimal term û_i2, motor side [N·m].
    """

    stamp_ns: int
    joint_index: int
    position: float
    velocity: float
    acceleration: float
    u2: float


@dataclass(slots=True)
class EffortCommand:
    """Player i's torque command (topic ``joint_<i>/effort_command``).

    Attributes:
        stamp_ns: cycle time t_k the command is for [ns].
        joint_index: i, 1-based.
        effort: γ_i·u_i, motor torque reflected to the joint output [N·m].
    """

    stamp_ns: int
    joint_index: int
    effort: float


@dataclass(slots=True)
class CriticState:
    """Player i's critic (topic ``joint_<i>/critic``).

    Attributes:
        stamp_ns: cycle time [ns].
        joint_index: i, 1-based.
        weights: Ŵ_ic, shape (p,).
        cost: Ĵ_i = Ŵ_icᵀ φ_ic.
        residual: Hamiltonian residual e_ic.
        labels: names of the blocks of ``weights`` with their sizes, e.g.
            ``(("own", 27), ("neighbours", 6))``.
    """

    stamp_ns: int
    joint_index: int
    weights: np.ndarray
    cost: float
    residual: float
    labels: tuple[tuple[str, int], ...] = ()


@dataclass(slots=True)
class ControlOutput:
    """Everything one player produces in one cycle.

    Attributes:
        command: the effort command (joint-output side).
        player_state: the state sent to the neighbours.
        critic: the critic state, or None for controllers without one.
        motor_torque: u_i, motor-shaft torque [N·m] (after saturation).
        status: ``"ok"``, ``"saturated"`` or ``"fallback"`` (divergence guard tripped).
    """

    command: EffortCommand
    player_state: PlayerState
    critic: CriticState | None
    motor_torque: float
    status: str = "ok"
    extras: dict[str, float] = field(default_factory=dict)
