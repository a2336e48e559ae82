"""A message handed over inside one process: its CDR bytes *and* the sample they encode (ROS-free).

rclcpp's intra-process communication hands a subscriber the publisher's message object itself,
never its serialised form. mrm's composed process (:mod:`mrm_common.ros.intra_process`) does the
same for the graph's per-cycle messages: the publisher passes the sample it encoded beside the
bytes, and a subscriber of the same process reads the sample instead of decoding the bytes
(:mod:`mrm_common.ros.wire`, which applies the same input hygiene to it: lengths, joint, finite
values). DDS, the recorder and the bag see the plain bytes; a subscriber that wants bytes gets
bytes (:class:`InProcessMessage` *is* ``bytes``).

What it saves (planar2, one 1 kHz cycle): the decoding of ``joint_states``, ``wrench``, two
``intention``, two ``player_state`` and two ``effort_command`` messages and the verification of the
two commands' credentials (a command handed over in-process comes from a node of the process:
:data:`~mrm_common.command_authority.IN_PROCESS`) — ≈ 43 µs of the cycle decoded, ≈ 14 µs handed
(``mrm bench --only bag``, rows "read …").
"""

from __future__ import annotations

from collections.abc import Callable
from operator import attrgetter
from typing import Any

import numpy as np

from mrm_common.signals import IntentionSample, JointStateSample, WrenchSample


def _force(s: WrenchSample) -> tuple[Any]:
    return (s.force,)


SAMPLE_ARRAYS: dict[type, Callable[[Any], tuple]] = {
    JointStateSample: attrgetter("position", "velocity", "effort"),
    WrenchSample: _force,
    IntentionSample: attrgetter("position", "velocity", "acceleration"),
}
"""The array fields of each sample type that travels with its bytes, in field order (the others carry only
scalars): what :func:`in_process_message` makes read-only and :mod:`mrm_common.ros.wire` checks."""


class InProcessMessage(bytes):
    """CDR bytes with the sample they encode (:attr:`sample`), for a subscriber of the same process.

    The sample is the publisher's own object, not a copy (a copy of a joint state costs as much as
    decoding it): its arrays are made read-only when it is published, so neither the publisher (which
    makes a new sample every cycle) nor one of the readers (which share it) can change what another
    reader sees — numpy raises instead."""

    sample: Any
    """A :mod:`mrm_common.signals` sample (which one, the readers check)."""


def in_process_message(data: bytes, sample: object) -> InProcessMessage:
    """``data`` (the CDR bytes of ``sample``, as the contract's encoders make them) with ``sample``,
    whose arrays become read-only."""
    arrays = SAMPLE_ARRAYS.get(type(sample))
    for a in arrays(sample) if arrays is not None else ():
        if type(a) is np.ndarray:
            a.flags.writeable = False
    out = InProcessMessage(data)
    out.sample = sample
    return out
