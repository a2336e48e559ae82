"""command_watch: the graph poll reads counts each time and identities only on a change or in turn."""

from __future__ import annotations

from types import SimpleNamespace

from mrm_common.ros.command_watch import REFRESH_EVERY, watch_command_publishers


class FakeNode:
    """The graph calls of an rclpy node the watch uses, over a dict topic → [(name, gid bytes)]."""

    def __init__(self, graph: dict) -> None:
        self.graph = graph
        self.info_queries: list[str] = []
        self.timer = None

    def count_publishers(self, topic: str) -> int:
        return len(self.graph.get(topic, []))

    def get_publishers_info_by_topic(self, topic: str):
        self.info_queries.append(topic)
        return [SimpleNamespace(node_name=n, node_namespace="/mrm", endpoint_gid=list(g))
                for n, g in self.graph.get(topic, [])]

    def guard(self, fn):
        return fn

    def create_timer(self, period_s, cb):
        self.timer = cb
        return cb


class FakeAuthority:
    n = 2

    def __init__(self) -> None:
        self.seen: dict[int, list] = {}

    def observe_publishers(self, i, infos) -> None:
        self.seen[i] = [(p.node, p.gid) for p in infos]


J1, J2 = "/mrm/joint_1/effort_command", "/mrm/joint_2/effort_command"


def test_identities_queried_on_count_change_and_in_turn():
    graph = {J1: [("joint_1_controller", bytes(range(16)))], J2: [("joint_2_controller", bytes(16))]}
    node, auth = FakeNode(graph), FakeAuthority()
    watch_command_publishers(node, auth)
    assert sorted(node.info_queries) == [J1, J2] and auth.seen[1][0][0] == "joint_1_controller"
    assert auth.seen[1][0][1] == bytes(range(16)).hex()
    node.info_queries.clear()
    for _ in range(REFRESH_EVERY - 1):
        node.timer()
    assert node.info_queries == []  # counts unchanged: no identity query
    graph[J2] = graph[J2] + [("rogue", b"\xff" * 16)]
    node.timer()  # a second publisher on joint 2: queried at once (and one topic in turn)
    assert J2 in node.info_queries and [n for n, _ in auth.seen[2]] == ["joint_2_controller", "rogue"]
    # a same-count replacement on joint 1 is seen when its turn comes
    graph[J1] = [("impostor", b"\xee" * 16)]
    for _ in range(2 * REFRESH_EVERY):
        node.timer()
    assert auth.seen[1] == [("impostor", (b"\xee" * 16).hex())]
