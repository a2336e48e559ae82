"""The contract messages the nodes read every cycle, with their input hygiene (ROS-free).

Nodes subscribe with ``raw=True`` and read here: ≈5× cheaper than rclpy's message
conversion (see ``mrm bench``, section ``graph``). Encoding uses
:mod:`mrm_common.messages` (published as bytes). Each ``*_in`` function applies the
input hygiene and returns ``(sample, "")`` or ``(None, reason)`` with reason one of
``not_finite``, ``wrong_length``, ``wrong_joint`` (or wrong frame), ``malformed`` (bytes that
are not a well-formed message); the node counts the reason and drops the message.

A message handed over in the same process (:class:`~mrm_common.ros.in_process_message.InProcessMessage`)
carries its sample: it is checked like the bytes would be (lengths, joint, finite) and given to the
reader as the decoder would give it (same values; fields the message does not carry left out; its
arrays read-only, shared by the readers of the message), without decoding; a sample of an unexpected
form falls back to the bytes.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from mrm_common.command_authority import IN_PROCESS
from mrm_common.messages import BASE_FRAME, joint_names
from mrm_common.signal_cdr import intention_to_cdr, joint_state_to_cdr, player_state_to_cdr
from mrm_common.ros.cdr_layout import FixedLayout
from mrm_common.bag.cdr_reader import CdrReader, Malformed, decode_joint_state, decode_joint_trajectory, \
    decode_wrench_stamped
from mrm_common.ros.in_process_message import SAMPLE_ARRAYS, InProcessMessage
from mrm_common.signals import EffortCommand, IntentionSample, JointStateSample, PlayerState, WrenchSample

__all__ = ["MALFORMED", "NOT_FINITE", "WRONG_JOINT", "WRONG_LENGTH", "command_credential", "effort_command_in",
           "intention_in", "joint_state_in", "player_state_in", "wrench_in"]

MALFORMED, NOT_FINITE, WRONG_LENGTH, WRONG_JOINT = "malformed", "not_finite", "wrong_length", "wrong_joint"
_isfinite = math.isfinite
_F64 = np.dtype(np.float64)
_NAN3 = np.full(3, np.nan)
_NAN3.flags.writeable = False


def _finite(*seqs: Sequence[float]) -> bool:
    for seq in seqs:
        for x in seq:
            if not _isfinite(x):
                return False
    return True


def _own_arrays(n: int, *arrays: object) -> tuple[np.ndarray, ...] | None:
    """A handed sample's arrays (read-only, shared by its readers), or None unless each is
    float64 of shape (n,) (anything else is read from the bytes, whose decoder names what is wrong)."""
    for a in arrays:
        if type(a) is not np.ndarray or a.dtype != _F64 or a.shape != (n,):
            return None
    return arrays  # type: ignore[return-value]


def _handed(data: bytes, kind: type, n: int) -> tuple[Any, tuple[np.ndarray, ...]] | None:
    """The sample handed over with ``data`` and its arrays (:data:`SAMPLE_ARRAYS`), when it is a ``kind`` of
    the expected form (:func:`_own_arrays`); None: read the bytes."""
    if type(data) is not InProcessMessage or type(data.sample) is not kind:
        return None
    s = data.sample
    own = _own_arrays(n, *SAMPLE_ARRAYS[kind](s))
    return None if own is None else (s, own)


def _finite_arrays(*arrays: np.ndarray) -> bool:
    return _finite(*(a.tolist() for a in arrays))


_last_joint_state: list = [None, 0, (None, MALFORMED)]


def joint_state_in(data: bytes, n: int) -> tuple[JointStateSample | None, str]:
    """``joint_states`` of an n-joint robot (names ``joint_1..n`` in order, n values each, finite).

    As the bridges publish it (contract names, empty frame_id): read through a
    :class:`~mrm_common.ros.cdr_layout.FixedLayout`; anything else through the full decoder. The
    same ``bytes`` object read again (the readers of one composed process share one take or one
    hand-over) returns the same sample; its arrays are read-only for that reason."""
    last = _last_joint_state
    if data is last[0] and n == last[1]:
        return last[2]
    out = _joint_state_in(data, n)
    if out[0] is not None and out[0].position.flags.writeable:  # a handed sample's are already
        for a in (out[0].position, out[0].velocity, out[0].effort):
            a.flags.writeable = False
    last[0], last[1], last[2] = data, n, out
    return out


def _joint_state_in(data: bytes, n: int) -> tuple[JointStateSample | None, str]:
    handed = _handed(data, JointStateSample, n)
    if handed is not None:
        s, (pos, vel, eff) = handed
        return (JointStateSample(s.stamp_ns, pos, vel, eff), "") if _finite_arrays(pos, vel, eff) else (None, NOT_FINITE)
    x = _joint_state_layout(n).doubles(data)
    if x is not None:
        q, v, e = x[:n], x[n:2 * n], x[2 * n:]
        stamp = FixedLayout.stamp_ns(data)
    else:
        try:
            stamp, _f, names, q, v, e = decode_joint_state(data)
        except Malformed:
            return None, MALFORMED
        if names != joint_names(n):
            return None, WRONG_LENGTH if len(names) != n else WRONG_JOINT
    if not (len(q) == len(v) == len(e) == n):
        return None, WRONG_LENGTH
    if not _finite(q, v, e):
        return None, NOT_FINITE
    return JointStateSample(stamp, np.array(q), np.array(v), np.array(e)), ""


def wrench_in(data: bytes) -> tuple[WrenchSample | None, str]:
    """``wrench`` in base_link (another frame: ``wrong_joint``), finite force (``estimated`` is not on the wire)."""
    handed = _handed(data, WrenchSample, 3)  # the bridges' wrench_to_cdr: always base_link
    if handed is not None:
        s, (handed_force,) = handed
        return (WrenchSample(s.stamp_ns, handed_force), "") if _finite_arrays(handed_force) else (None, NOT_FINITE)
    try:
        stamp, frame, force, _torque = decode_wrench_stamped(data)
    except Malformed:
        return None, MALFORMED
    if frame != BASE_FRAME:
        return None, WRONG_JOINT
    if not _finite(force):
        return None, NOT_FINITE
    return WrenchSample(stamp, np.array(force)), ""


@functools.cache
def _joint_state_layout(n: int) -> FixedLayout:
    def encode(x):
        return joint_state_to_cdr(JointStateSample(0, np.array(x[:n]), np.array(x[n:2 * n]), np.array(x[2 * n:])))
    return FixedLayout(encode, 3 * n)


@functools.cache
def _intention_layout(n: int) -> FixedLayout:
    def encode(x):
        return intention_to_cdr(IntentionSample(0, np.array(x[:n]), np.array(x[n:2 * n]), np.array(x[2 * n:]),
                                                np.zeros(3)))
    return FixedLayout(encode, 3 * n)


@functools.cache
def _player_state_layout(j: int) -> FixedLayout:
    return FixedLayout(lambda x: player_state_to_cdr(PlayerState(0, j, *x)), 4)


def intention_in(data: bytes, n: int) -> tuple[IntentionSample | None, str]:
    """``intention``: one point, n positions/velocities/accelerations, finite.

    As the estimator publishes it (contract names, empty frame_id): read through a
    :class:`~mrm_common.ros.cdr_layout.FixedLayout`; anything else through the full decoder.
    ``cartesian`` is not on the wire (``intention_cartesian``): NaN."""
    handed = _handed(data, IntentionSample, n)
    if handed is not None:
        s, (pos, vel, acc) = handed
        return (IntentionSample(s.stamp_ns, pos, vel, acc, _NAN3), "") if _finite_arrays(pos, vel, acc) \
            else (None, NOT_FINITE)
    x = _intention_layout(n).doubles(data)
    if x is not None:
        if not _finite(x):
            return None, NOT_FINITE
        return IntentionSample(FixedLayout.stamp_ns(data), np.array(x[:n]), np.array(x[n:2 * n]),
                               np.array(x[2 * n:]), np.full(3, np.nan)), ""
    return _intention_decoded(data, n)


def _intention_decoded(data: bytes, n: int) -> tuple[IntentionSample | None, str]:
    try:
        stamp, names, points = decode_joint_trajectory(data)
    except Malformed:
        return None, MALFORMED
    if names != joint_names(n):
        return None, WRONG_LENGTH if len(names) != n else WRONG_JOINT
    if len(points) != 1:
        return None, MALFORMED
    q, v, a, _e = points[0]
    if not (len(q) == len(v) == len(a) == n):
        return None, WRONG_LENGTH
    if not _finite(q, v, a):
        return None, NOT_FINITE
    return IntentionSample(stamp, np.array(q), np.array(v), np.array(a), np.full(3, np.nan)), ""


def player_state_in(data: bytes, joint_index: int) -> tuple[PlayerState | None, str]:
    """``joint_<j>/player_state``: joint j only, one point, one finite value per field (the
    players' own encoding through a :class:`~mrm_common.ros.cdr_layout.FixedLayout`)."""
    if type(data) is InProcessMessage and type(data.sample) is PlayerState and data.sample.joint_index == joint_index:
        s = data.sample
        vals = (float(s.position), float(s.velocity), float(s.acceleration), float(s.u2))
        return (PlayerState(s.stamp_ns, joint_index, *vals), "") if _finite(vals) else (None, NOT_FINITE)
    x = _player_state_layout(joint_index).doubles(data)
    if x is not None:
        if not _finite(x):
            return None, NOT_FINITE
        return PlayerState(FixedLayout.stamp_ns(data), joint_index, *x), ""
    return _player_state_decoded(data, joint_index)


def _player_state_decoded(data: bytes, joint_index: int) -> tuple[PlayerState | None, str]:
    try:
        stamp, names, points = decode_joint_trajectory(data)
    except Malformed:
        return None, MALFORMED
    if names != (f"joint_{joint_index}",):
        return None, WRONG_LENGTH if len(names) != 1 else WRONG_JOINT
    if len(points) != 1:
        return None, MALFORMED
    fields = points[0]
    if any(len(f) != 1 for f in fields):
        return None, WRONG_LENGTH
    vals = [float(f[0]) for f in fields]
    if not _finite(vals):
        return None, NOT_FINITE
    return PlayerState(stamp, joint_index, *vals), ""


def command_credential(data: bytes) -> object:
    """The ``header.frame_id`` of an ``effort_command`` (its credential, :mod:`mrm_common.command_authority`);
    ``""`` when the bytes do not decode; :data:`~mrm_common.command_authority.IN_PROCESS` for a command
    handed over in the process (a node of the process sent it: DDS delivers only plain bytes)."""
    if type(data) is InProcessMessage:
        return IN_PROCESS
    try:
        r = CdrReader(data)
        r.time_ns()
        return r.string()
    except Malformed:
        return ""


def effort_command_in(data: bytes, joint_index: int) -> tuple[EffortCommand | None, str]:
    """``joint_<i>/effort_command``: joint i only, one finite effort."""
    if type(data) is InProcessMessage and type(data.sample) is EffortCommand and data.sample.joint_index == joint_index:
        x = float(data.sample.effort)
        return (EffortCommand(data.sample.stamp_ns, joint_index, x), "") if _isfinite(x) else (None, NOT_FINITE)
    try:
        stamp, _f, names, _q, _v, e = decode_joint_state(data)
    except Malformed:
        return None, MALFORMED
    if names != (f"joint_{joint_index}",):
        return None, WRONG_LENGTH if len(names) != 1 else WRONG_JOINT
    if len(e) != 1:
        return None, WRONG_LENGTH
    x = e[0]
    if not _isfinite(x):
        return None, NOT_FINITE
    return EffortCommand(stamp, joint_index, x), ""
