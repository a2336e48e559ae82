"""The graph side of command authority: who publishes on each ``joint_<i>/effort_command``.

Polls ``Node.get_publishers_info_by_topic`` (node name, namespace, endpoint GID) and hands
the list to :meth:`mrm_common.command_authority.CommandAuthority.observe_publishers`; the
decision stays in the ROS-free authority. Off the cycle: a timer at ``period_s``.
"""

from __future__ import annotations

from mrm_common import topics as T
from mrm_common.command_authority import CommandAuthority, PublisherInfo, command_key_from_env

WATCH_PERIOD_S = 0.25
"""Graph poll period [s]: a new publisher is reported (graph-only mode: refused) within it."""


def make_command_authority(n: int, in_process: bool = False) -> CommandAuthority:
    """The authority of an n-joint bridge, keyed from the environment (``MRM_COMMAND_KEY``)."""
    return CommandAuthority(n, command_key_from_env(), in_process=in_process)


def publishers_of(node, topic: str) -> list[PublisherInfo]:
    """The publishers of ``topic`` the node's graph cache shows."""
    out = []
    for info in node.get_publishers_info_by_topic(topic):
        gid = "".join(f"{b:02x}" for b in list(info.endpoint_gid)[:16])
        out.append(PublisherInfo(info.node_name, info.node_namespace, gid))
    return out


def watch_command_publishers(node, authority: CommandAuthority, period_s: float = WATCH_PERIOD_S):
    """Start the poll on ``node`` (an :class:`~mrm_common.ros.node.MrmNode`); returns the timer."""
    topics = {i: T.EFFORT_COMMAND.for_joint(i).name for i in range(1, authority.n + 1)}

    def poll() -> None:
        for i, topic in topics.items():
            authority.observe_publishers(i, publishers_of(node, topic))

    poll()
    return node.create_timer(period_s, node.guard(poll))
