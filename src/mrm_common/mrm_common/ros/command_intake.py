"""Intake of ``joint_<i>/effort_command`` by a bridge (sim_bridge, can_bridge): gate, offer, count drops."""

from __future__ import annotations

from collections.abc import Callable

from mrm_common import topics as T
from mrm_common.command_authority import CommandAuthority
from mrm_common.ros.diagnostics import DropCounter
from mrm_common.signals import EffortCommand

#: Refusals of the supervisor/bridge core that count as one ``stale`` drop reason.
STALE_REASONS = frozenset(("off_grid", "future", "stale", "old"))


def intake_command(drops: DropCounter, joint_index: int, decoded: tuple[EffortCommand | None, str],
                   started: bool, offer: Callable[[EffortCommand], str | None],
                   authority: CommandAuthority | None = None, credential: object = "") -> EffortCommand | None:
    """Pass one decoded effort command of joint ``joint_index`` (1-based) on to ``offer``.

    The seam of command authority: a command ``authority`` refuses (not from joint i's
    controller, :mod:`mrm_common.command_authority`) never reaches ``offer``; the composed
    process passes ``credential=IN_PROCESS`` for its own controllers' commands.

    Args:
        drops: the node's drop counter (topic ``joint_<i>/effort_command``).
        decoded: (command, reason) from the decoder; command None = malformed, reason names why.
        started: False before the run starts: the command is dropped as ``not_started``.
        offer: hands the command to the bridge core; returns None if taken, else why not.
        authority: who may command the joint (None = anyone, as before).
        credential: the command's ``header.frame_id``, or ``IN_PROCESS``.

    Returns:
        The command if ``offer`` took it, else None (one drop counted with its reason).
    """
    topic = T.EFFORT_COMMAND.name.format(i=joint_index)
    cmd, reason = decoded
    if cmd is None:
        drops.drop(topic, reason)
        return None
    if authority is not None:
        refused = authority.check(cmd, credential)
        if refused is not None:
            drops.drop(topic, refused)
            return None
    if not started:
        drops.drop(topic, "not_started")
        return None
    refused = offer(cmd)
    if refused is not None:
        drops.drop(topic, "stale" if refused in STALE_REASONS else refused)
        return None
    return cmd
