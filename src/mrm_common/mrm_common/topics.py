"""Contract topics (``docs/contract.md``): names, types and QoS in one place.

Every node, the recorder, replay and the tests read topic names from here.
QoS is described ROS-free (:class:`QosSpec`); ``mrm_common.ros`` turns it
into rclpy profiles.

Namespaces: the robot's topics are *relative* names (:attr:`TopicInfo.relative`,
e.g. ``joint_states``) that nodes create in their own namespace, by default
:data:`NAMESPACE` (``/mrm``; ``--ros-args -r __ns:=/arm2``, ``mrm launch --namespace``
or the launch argument ``namespace`` move a whole graph). ``/diagnostics`` and ``/clock``
stay global (ROS conventions: the diagnostic aggregator, the sim-time clock).
:attr:`TopicInfo.name` is the fully qualified name in the default namespace (what a bag
of a default run holds); :meth:`TopicInfo.in_namespace` qualifies it for another.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

from mrm_common.errors import ParameterError

NAMESPACE = "/mrm"
"""The default namespace of an mrm graph."""

_NS_TOKEN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def normalize_namespace(ns: str | None) -> str:
    """``ns`` as an absolute ROS namespace (``arm2`` → ``/arm2``; empty → :data:`NAMESPACE`).

    Raises:
        ParameterError: not a valid ROS name (tokens of letters, digits and ``_``, not starting
            with a digit).
    """
    if ns is None or ns.strip() in ("",):
        return NAMESPACE
    s = "/" + ns.strip().strip("/")
    if s == "/":
        return s
    if not all(_NS_TOKEN.match(tok) for tok in s[1:].split("/")):
        raise ParameterError("namespace", f"not a valid ROS namespace: {ns!r} (tokens of [A-Za-z0-9_], "
                                          "not starting with a digit, separated by '/')")
    return s


@dataclass(frozen=True)
class QosSpec:
    """A ROS 2 QoS profile, ROS-free.

    Attributes:
        reliability: ``reliable`` or ``best_effort``.
        durability: ``volatile`` or ``transient_local``.
        depth: keep-last history depth.
    """

    reliability: str = "reliable"
    durability: str = "volatile"
    depth: int = 10


DEFAULT_QOS = QosSpec()
LATCHED_QOS = QosSpec(durability="transient_local", depth=1)
"""estop / enable: transient-local, depth 1 on both ends (contract)."""


@dataclass(frozen=True)
class TopicInfo:
    """One contract topic.

    Attributes:
        name: fully qualified name.
        msgtype: ROS type name, ``pkg/msg/Type``.
        qos: the QoS both ends use.
        per_joint: True for ``joint_<i>/...`` topics (``name`` holds ``{i}``).
    """

    name: str
    msgtype: str
    qos: QosSpec = DEFAULT_QOS
    per_joint: bool = False

    def for_joint(self, i: int) -> "TopicInfo":
        """The concrete topic of joint ``i`` (1-based)."""
        return TopicInfo(self.name.format(i=i), self.msgtype, self.qos, False)

    @property
    def relative(self) -> str:
        """The name nodes create (relative to their namespace); global topics stay absolute."""
        prefix = NAMESPACE + "/"
        return self.name[len(prefix):] if self.name.startswith(prefix) else self.name

    def in_namespace(self, namespace: str | None) -> "TopicInfo":
        """This topic fully qualified in ``namespace`` (global topics unchanged)."""
        rel = self.relative
        if rel.startswith("/"):
            return self
        ns = normalize_namespace(namespace)
        return replace(self, name=f"{ns.rstrip('/')}/{rel}")


JOINT_STATES = TopicInfo(f"{NAMESPACE}/joint_states", "sensor_msgs/msg/JointState")
WRENCH = TopicInfo(f"{NAMESPACE}/wrench", "geometry_msgs/msg/WrenchStamped")
INTENTION = TopicInfo(f"{NAMESPACE}/intention", "trajectory_msgs/msg/JointTrajectory")
INTENTION_CARTESIAN = TopicInfo(f"{NAMESPACE}/intention_cartesian", "geometry_msgs/msg/PointStamped")
PLAYER_STATE = TopicInfo(NAMESPACE + "/joint_{i}/player_state", "trajectory_msgs/msg/JointTrajectory", per_joint=True)
EFFORT_COMMAND = TopicInfo(NAMESPACE + "/joint_{i}/effort_command", "sensor_msgs/msg/JointState", per_joint=True)
CRITIC = TopicInfo(NAMESPACE + "/joint_{i}/critic", "std_msgs/msg/Float64MultiArray", per_joint=True)
ESTOP = TopicInfo(f"{NAMESPACE}/estop", "std_msgs/msg/Bool", LATCHED_QOS)
ENABLE = TopicInfo(f"{NAMESPACE}/enable", "std_msgs/msg/Bool", LATCHED_QOS)
ROBOT_DESCRIPTION = TopicInfo(f"{NAMESPACE}/robot_description", "std_msgs/msg/String", QosSpec(durability="transient_local", depth=1))
RUN_INFO = TopicInfo(f"{NAMESPACE}/run_info", "std_msgs/msg/String", QosSpec(durability="transient_local", depth=1))
DIAGNOSTICS = TopicInfo("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray")
CLOCK = TopicInfo("/clock", "rosgraph_msgs/msg/Clock")
HUMAN_INTENTION_TRUE = TopicInfo(f"{NAMESPACE}/human/intention_true", "geometry_msgs/msg/PointStamped")
HUMAN_FORCE_TRUE = TopicInfo(f"{NAMESPACE}/human/force_true", "geometry_msgs/msg/WrenchStamped")
"""Emulation only (beyond contract v2): the true human force, for evaluation; no controller reads it."""

GLOBAL_TOPICS = (
    JOINT_STATES, WRENCH, INTENTION, INTENTION_CARTESIAN, ESTOP, ENABLE,
    ROBOT_DESCRIPTION, RUN_INFO, DIAGNOSTICS, CLOCK, HUMAN_INTENTION_TRUE, HUMAN_FORCE_TRUE,
)
PER_JOINT_TOPICS = (PLAYER_STATE, EFFORT_COMMAND, CRITIC)

# Never replayed by default: they would act on a live robot (issue 6).
UNSAFE_TO_REPLAY = (ESTOP.name, ENABLE.name, CLOCK.name)
UNSAFE_TO_REPLAY_SUFFIX = ("/effort_command",)


def joint_name(i: int) -> str:
    """``joint_<i>``, 1-based (contract)."""
    return f"joint_{i}"


def contract_topics(n_joints: int, lockstep: bool = True, namespace: str | None = None) -> list[TopicInfo]:
    """Every contract topic of an ``n_joints`` robot (``/clock`` only in lockstep), qualified in
    ``namespace`` (default :data:`NAMESPACE`)."""
    topics = [t for t in GLOBAL_TOPICS if lockstep or t is not CLOCK]
    for i in range(1, n_joints + 1):
        topics += [t.for_joint(i) for t in PER_JOINT_TOPICS]
    return [t.in_namespace(namespace) for t in topics]


def default_name(name: str, namespace: str | None) -> str:
    """A topic name of a graph in ``namespace`` as the same topic's name in the default namespace
    (``/arm2/joint_states`` → ``/mrm/joint_states``); names outside ``namespace`` unchanged."""
    ns = normalize_namespace(namespace).rstrip("/") + "/"
    return NAMESPACE + "/" + name[len(ns):] if name.startswith(ns) else name


def qualified_name(name: str, namespace: str | None) -> str:
    """A default-namespace topic name moved into ``namespace`` (``/mrm/joint_states`` → ``/arm2/joint_states``)."""
    prefix = NAMESPACE + "/"
    if not name.startswith(prefix):
        return name
    return normalize_namespace(namespace).rstrip("/") + "/" + name[len(prefix):]


def namespace_of(names) -> str:
    """The namespace of a graph from its topic names (where its ``joint_states`` is; default :data:`NAMESPACE`)."""
    tail = "/" + JOINT_STATES.relative
    found = sorted({n[: -len(tail)] or "/" for n in names if n.endswith(tail)})
    return found[0] if len(found) == 1 else NAMESPACE
