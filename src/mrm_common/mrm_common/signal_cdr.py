"""The cycle's signals (:mod:`mrm_common.signals`) as contract CDR, by template.

The messages of a cycle keep their shape from one cycle to the next (the same joint names, frame
id and array lengths): each encoder here writes by a :class:`~mrm_common.bag.cdr_template.CdrTemplate`
of that shape — the bytes of the plain encoders of :mod:`mrm_common.messages` (which tests hold
against rosbags and rclpy), ≈ 1-2 µs less per message — built on first use, or before the first
cycle by :func:`warm_encoders`. Any input a template cannot take (another length, a non-float, a
text of another length) goes to the plain encoder, which encodes it or raises as it always did.

Contract mapping (topic → type → signal):
  joint_states → sensor_msgs/JointState ← JointStateSample (names ``joint_1..n``)
  wrench, human/force_true → geometry_msgs/WrenchStamped ← WrenchSample / a force (torque = 0)
  intention → trajectory_msgs/JointTrajectory (one point) ← IntentionSample
  intention_cartesian, human/intention_true → geometry_msgs/PointStamped
  joint_<i>/player_state → JointTrajectory, one joint, one point, effort = [û_i2] ← PlayerState
  joint_<i>/effort_command → JointState, one joint, only ``effort``, frame_id = credential ← EffortCommand
  joint_<i>/critic → std_msgs/Float64MultiArray ← CriticState: data = [Ŵ_ic…, Ĵ_i, e_ic]; one
      dimension per weight block (label, size, stride = size), then ``cost`` and ``residual`` (size 1)
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from functools import lru_cache
from typing import Any

import numpy as np

from mrm_common.bag.cdr_template import CdrTemplate
from mrm_common.errors import ProtocolError
from mrm_common.messages import (encode_float64_multi_array, encode_joint_state, encode_joint_trajectory,
                                 encode_point_stamped, encode_wrench_stamped, joint_names)
from mrm_common.signals import CriticState, EffortCommand, IntentionSample, JointStateSample, PlayerState, WrenchSample

_EMPTY: tuple[float, ...] = ()

# The cycle's messages keep their shape from one cycle to the next: each signal encoder writes by a
# CdrTemplate of that shape (bag/cdr_template.py: the plain encoder's bytes, ≈ 1.5 µs less per message),
# built on first use; any input the template cannot take (another length, a non-float) goes to the
# plain encoder, which encodes it or raises as before.
_TEMPLATES: dict[tuple, CdrTemplate | None] = {}
_MAX_TEMPLATES = 1024
"""Shapes kept (a process sees a handful; a run that keeps inventing new ones starts the cache over)."""


def _template(key: tuple) -> CdrTemplate | None:
    try:
        return _TEMPLATES[key]
    except KeyError:
        pass
    if len(_TEMPLATES) >= _MAX_TEMPLATES:
        _TEMPLATES.clear()
    tpl: CdrTemplate | None
    try:
        tpl = _build_template(key)
    except ProtocolError:  # a shape whose values cannot be located: always the plain encoder
        tpl = None
    _TEMPLATES[key] = tpl
    return tpl


def _build_template(key: tuple) -> CdrTemplate:
    kind = key[0]
    if kind == "joint_state":
        _, names, a, b, c = key
        return CdrTemplate(lambda t, v: encode_joint_state(t, names, v[:a], v[a:a + b], v[a + b:]), a + b + c)
    if kind == "trajectory":   # three sequences (intention) or four (player_state: effort too)
        _, names, a, b, c, *rest = key
        d = rest[0] if rest else 0
        return CdrTemplate(lambda t, v: encode_joint_trajectory(t, names, v[:a], v[a:a + b], v[a + b:a + b + c],
                                                                v[a + b + c:]), a + b + c + d)
    if kind == "point":
        return CdrTemplate(lambda t, v: encode_point_stamped(t, v), 3)
    if kind == "wrench":
        return CdrTemplate(lambda t, v: encode_wrench_stamped(t, v), 3)
    if kind == "effort_command":
        _, names, text_length = key
        if text_length:
            return CdrTemplate(lambda t, v, text: encode_joint_state(t, names, _EMPTY, _EMPTY, v, text, False), 1,
                               text_length=text_length)
        return CdrTemplate(lambda t, v: encode_joint_state(t, names, _EMPTY, _EMPTY, v), 1)
    if kind == "critic":
        _, labels, count = key
        return CdrTemplate(lambda t, v: _critic_cdr(v[:count], v[count], v[count + 1], labels), count + 2,
                           stamped=False)
    raise ValueError(f"no CDR template kind {kind!r}")


def _values(x: Any) -> list:
    return x.tolist() if type(x) is np.ndarray else list(x)


def joint_state_to_cdr(sample: JointStateSample, names: Sequence[str] | None = None) -> bytes:
    """``joint_states``: q, q̇, τ_s of a JointStateSample."""
    return _three_sequences("joint_state", encode_joint_state, sample.stamp_ns, names,
                            sample.position, sample.velocity, sample.effort)


def _three_sequences(kind: str, plain: Callable[..., bytes], stamp_ns: int, names: Sequence[str] | None,
                     a: Any, b: Any, c: Any) -> bytes:
    """A message of joint names and three float64 sequences (joint_states, intention) by template, or by
    ``plain(stamp_ns, names, a, b, c)`` for what a template cannot take."""
    try:
        x, y, z = _values(a), _values(b), _values(c)
        tpl = _template((kind, tuple(names) if names else joint_names(len(x)), len(x), len(y), len(z)))
        if tpl is not None:
            return tpl.encode(stamp_ns, x + y + z)
    except (TypeError, struct.error):
        pass
    return plain(stamp_ns, names or joint_names(len(a)), a, b, c)


def force_to_cdr(stamp_ns: int, force: Any) -> bytes:
    """geometry_msgs/WrenchStamped of a force [N] in ``base_link`` (torque zero): ``wrench``, ``human/force_true``."""
    return _vector3("wrench", encode_wrench_stamped, stamp_ns, force)


def point_to_cdr(stamp_ns: int, point: Any) -> bytes:
    """geometry_msgs/PointStamped of a point [m] in ``base_link``: ``intention_cartesian``, ``human/intention_true``."""
    return _vector3("point", encode_point_stamped, stamp_ns, point)


def _vector3(kind: str, plain: Callable[[int, Any], bytes], stamp_ns: int, vector: Any) -> bytes:
    tpl = _template((kind,))
    try:
        if tpl is not None:
            return tpl.encode(stamp_ns, _values(vector))
    except (TypeError, struct.error):
        pass
    return plain(stamp_ns, vector)


def wrench_to_cdr(sample: WrenchSample) -> bytes:
    """``wrench``: the human force in ``base_link`` (torque zero)."""
    return force_to_cdr(sample.stamp_ns, sample.force)


def intention_to_cdr(sample: IntentionSample, names: Sequence[str] | None = None) -> bytes:
    """``intention``: q̂, q̂̇, q̂̈ as one trajectory point."""
    return _three_sequences("trajectory", encode_joint_trajectory, sample.stamp_ns, names,
                            sample.position, sample.velocity, sample.acceleration)


def intention_cartesian_to_cdr(sample: IntentionSample) -> bytes:
    """``intention_cartesian``: ẑ_Hd [m] in ``base_link``."""
    return point_to_cdr(sample.stamp_ns, sample.cartesian)


def player_state_to_cdr(state: PlayerState) -> bytes:
    """``joint_<i>/player_state``: q_i, q̇_i, q̈_i, effort = û_i2."""
    names = _command_names(state.joint_index)
    values = (state.position, state.velocity, state.acceleration, state.u2)
    tpl = _template(("trajectory", names, 1, 1, 1, 1))
    try:
        if tpl is not None:
            return tpl.encode(state.stamp_ns, values)
    except (TypeError, struct.error):
        pass
    return encode_joint_trajectory(state.stamp_ns, names, values[:1], values[1:2], values[2:3], values[3:])


def effort_command_to_cdr(command: EffortCommand, credential: str = "") -> bytes:
    """``joint_<i>/effort_command``: effort = γ_i·u_i, position and velocity empty; ``header.frame_id`` =
    the command's credential (:class:`mrm_common.command_authority.CommandSigner`, ``""`` unsigned)."""
    names = _command_names(command.joint_index)
    try:
        tpl = _template(("effort_command", names, len(credential))) if credential.isascii() else None
        if tpl is not None:
            return tpl.encode(command.stamp_ns, (command.effort,), credential)
    except (TypeError, struct.error):
        pass
    return encode_joint_state(command.stamp_ns, names, _EMPTY, _EMPTY, (command.effort,), credential,
                              frame_repeats=not credential)


def warm_encoders(n_joints: int, joint_index: int | None = None, credential_length: int = 0,
                  critic: tuple[tuple[tuple[str, int], ...], int] | None = None) -> None:
    """Build now the templates a node's cycle will encode by (a template costs ≈ 0.04-0.2 ms to build; built
    on first use they all fell into the run's first cycle, ≈ 1.3 ms for a planar graph, and slipped it):
    ``joint_states``, ``wrench`` and the points and forces for ``n_joints``; with ``joint_index`` that
    joint's ``player_state`` and ``effort_command`` (credential of ``credential_length`` characters); with
    ``critic`` = (labels, number of weights) its ``critic``."""
    z3 = (0.0, 0.0, 0.0)
    zn = np.zeros(n_joints)
    joint_state_to_cdr(JointStateSample(0, zn, zn, zn))
    intention_to_cdr(IntentionSample(0, zn, zn, zn, np.zeros(3)))
    force_to_cdr(0, z3)
    point_to_cdr(0, z3)
    if joint_index is not None:
        player_state_to_cdr(PlayerState(0, joint_index, 0.0, 0.0, 0.0, 0.0))
        effort_command_to_cdr(EffortCommand(0, joint_index, 0.0), "0" * credential_length)
        if critic is not None:
            labels, size = critic
            critic_to_cdr(CriticState(0, joint_index, np.zeros(size), 0.0, 0.0, labels))


@lru_cache(maxsize=64)
def _command_names(joint_index: int) -> tuple[str]:
    return (f"joint_{joint_index}",)


def critic_layout(critic: CriticState) -> tuple[tuple[str, int, int], ...]:
    """The (label, size, stride) dimensions naming the blocks of ``critic_to_cdr``'s data."""
    return _critic_layout(critic.labels, len(critic.weights))


def critic_to_cdr(critic: CriticState) -> bytes:
    """``joint_<i>/critic``: data = [Ŵ_ic…, Ĵ_i, e_ic] with labelled blocks."""
    try:
        w = _values(critic.weights)
        tpl = _template(("critic", critic.labels, len(w)))
        if tpl is not None:  # (labels that do not add up have no template: the plain encoder raises)
            return tpl.encode(0, w + [critic.cost, critic.residual])
    except (TypeError, struct.error):
        pass
    return _critic_cdr(critic.weights, critic.cost, critic.residual, critic.labels)


def _critic_layout(labels: tuple[tuple[str, int], ...], count: int) -> tuple[tuple[str, int, int], ...]:
    blocks = labels or (("weights", count),)
    return tuple((label, size, size) for label, size in blocks) + (("cost", 1, 1), ("residual", 1, 1))


def _critic_cdr(weights: Any, cost: float, residual: float, labels: tuple[tuple[str, int], ...]) -> bytes:
    """The plain encoder of ``critic_to_cdr``."""
    values = list(np.asarray(weights, dtype=float).reshape(-1)) + [float(cost), float(residual)]
    count = len(values) - 2
    if labels and sum(size for _, size in labels) != count:
        raise ProtocolError(f"critic labels {labels} do not add up to {count} weights")
    return encode_float64_multi_array(values, _critic_layout(labels, count))
