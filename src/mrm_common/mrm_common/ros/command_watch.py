"""The graph side of command authority: who publishes on each ``joint_<i>/effort_command``.

Polls ``Node.get_publishers_info_by_topic`` (node name, namespace, endpoint GID) and hands
the list to :meth:`mrm_common.command_authority.CommandAuthority.observe_publishers`; the
decision stays in the ROS-free authority. Off the cycle: a timer at ``period_s``.

The full query runs in the bridge's executor thread and costs ≈ 0.35 ms per topic here (0.7 ms
for 2 joints in a running graph: a late tick at 1 kHz, four times a second). Each poll therefore
reads only the publisher *counts* (≈ 20 µs per topic) and queries the identities of the topics
whose count changed; every ``REFRESH_EVERY`` polls one topic, in turn, is queried anyway (a
publisher replaced by another between two polls keeps the count).
"""

from __future__ import annotations

from mrm_common import topics as T
from mrm_common.command_authority import CommandAuthority, PublisherInfo, command_key_from_env

WATCH_PERIOD_S = 0.25
"""Graph poll period [s]: a new publisher is reported (graph-only mode: refused) within it."""

REFRESH_EVERY = 4
"""Polls between two full queries of one topic (round robin): a same-count replacement is seen
within ``REFRESH_EVERY · n · period_s`` (2 s for 2 joints)."""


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
    counts: dict[int, int] = {}
    turn = [0]

    def query(i: int) -> None:
        found = publishers_of(node, topics[i])
        counts[i] = len(found)
        authority.observe_publishers(i, found)

    def poll() -> None:
        turn[0] += 1
        for i, topic in topics.items():
            if node.count_publishers(topic) != counts.get(i):
                query(i)
        if turn[0] % REFRESH_EVERY == 0:
            query(1 + (turn[0] // REFRESH_EVERY) % authority.n)

    for i in topics:
        query(i)
    return getattr(node, "create_background_timer", node.create_timer)(period_s, node.guard(poll))
