"""The mrm node graph, described once and ROS-free: which nodes, executables, names, parameters,
which of them share the composed control process, and which topics the recorder must hold.

Every way of starting the graph builds from :func:`describe_graph`: ``mrm launch`` (one process
per node or composed), ``mrm can-bench`` (``bridge="can"``: can_bridge + module_emulator), the
composed process ``control_graph`` (the nodes of :attr:`GraphDescription.composed_nodes`), the
graph regression (:meth:`GraphDescription.only` with the estimator and the controllers) and the
Jazzy launch files.

Nodes publish and subscribe the contract topics of :mod:`mrm_common.topics`; each
:class:`NodeSpec` lists them, so the description also knows, per topic, who inside a composed
process takes it from the in-process hand-over and who outside needs it over DDS
(:meth:`GraphDescription.dds_subscribers`, the launcher's readiness gate).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from mrm_common import topics as T

BRIDGES = ("sim", "can")
COMPOSED_PROCESS = "control_graph"
"""Process (and log) name of the composed control process; executable ``mrm_bringup control_graph``."""

ROLE_BRIDGE, ROLE_EMULATOR, ROLE_CONTROLLER, ROLE_ESTIMATOR, ROLE_RECORDER = (
    "bridge", "emulator", "controller", "estimator", "recorder")


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph.

    Attributes:
        name: node name (``-r __node:=name``), e.g. ``joint_2_controller``.
        package, executable: ``ros2 run package executable``.
        module: the Python module with ``main()`` (``python -m module``, where no executable is found).
        factory: ``module:Class`` the composed process instantiates (a no-argument MrmNode class).
        role: bridge | emulator | controller | estimator | recorder.
        params: node-specific parameters (the params-file section of this node), e.g. ``joint_index``.
        publishes, subscribes: contract topic names (concrete, no ``{i}``).
        in_cycle: part of the control cycle (SCHED_FIFO; the composed group).
        composable: may run in the composed control process.
    """

    name: str
    package: str
    executable: str
    module: str
    factory: str
    role: str
    params: dict = field(default_factory=dict)
    publishes: tuple[str, ...] = ()
    subscribes: tuple[str, ...] = ()
    in_cycle: bool = True
    composable: bool = True


@dataclass(frozen=True)
class GraphDescription:
    """The graph of one run: nodes in start order (recorder first, so it misses nothing).

    Attributes:
        n_joints: modules of the robot; bridge: ``sim`` or ``can``; lockstep: mode.
        composed: the composable cycle nodes share one process (:data:`COMPOSED_PROCESS`).
        nodes: every node.
        recorded_topics: what the recorder subscribes and must hold (contract topics of the run).
        record_channel: the cycle topics reach the recorder over the recording channel
            (:mod:`mrm_common.record_channel`), not DDS.
    """

    n_joints: int
    bridge: str
    lockstep: bool
    composed: bool
    nodes: tuple[NodeSpec, ...]
    recorded_topics: tuple[T.TopicInfo, ...]
    record_channel: bool = False

    @property
    def channel_topics(self) -> tuple[str, ...]:
        """Topics the recorder takes over the recording channel (none unless ``record_channel``)."""
        if not self.record_channel or not any(nd.role == ROLE_RECORDER for nd in self.nodes):
            return ()
        return self.cycle_topics()

    # ------------------------------------------------------------ nodes and processes
    def node(self, name: str) -> NodeSpec:
        for nd in self.nodes:
            if nd.name == name:
                return nd
        raise KeyError(f"no node {name!r} in the graph (have {[n.name for n in self.nodes]})")

    @property
    def names(self) -> list[str]:
        return [nd.name for nd in self.nodes]

    @property
    def bridge_node(self) -> NodeSpec:
        return next(nd for nd in self.nodes if nd.role == ROLE_BRIDGE)

    @property
    def composed_nodes(self) -> tuple[NodeSpec, ...]:
        """The nodes of the composed control process (empty unless ``composed``)."""
        return tuple(nd for nd in self.nodes if nd.in_cycle and nd.composable) if self.composed else ()

    def processes(self) -> dict[str, tuple[NodeSpec, ...]]:
        """Process name → its nodes, in start order (one node per process unless composed)."""
        group = self.composed_nodes
        out: dict[str, tuple[NodeSpec, ...]] = {}
        for nd in self.nodes:
            if nd in group:
                out.setdefault(COMPOSED_PROCESS, group)
            else:
                out[nd.name] = (nd,)
        return out

    def process_of(self, node: str) -> str:
        return next(p for p, nodes in self.processes().items() if any(n.name == node for n in nodes))

    def only(self, roles: tuple[str, ...]) -> "GraphDescription":
        """The same graph restricted to nodes of these roles (e.g. the regression's estimator + controllers)."""
        return replace(self, nodes=tuple(nd for nd in self.nodes if nd.role in roles))

    def params_sections(self) -> dict[str, dict]:
        """The node-specific sections of the run's parameter file (``{name: {"ros__parameters": …}}``)."""
        return {nd.name: {"ros__parameters": dict(nd.params)} for nd in self.nodes}

    # ------------------------------------------------------------ topics
    def intra_process_topics(self) -> set[str]:
        """Topics both published and subscribed inside the composed process (handed over in-process)."""
        group = self.composed_nodes
        pubs = {t for nd in group for t in nd.publishes}
        return {t for nd in group for t in nd.subscribes if t in pubs}

    def dds_subscribers(self) -> dict[str, int]:
        """Per topic, how many subscriptions exist on DDS (composed: an in-process subscriber of a
        topic published in the same process has none, and the composed nodes that read a topic from
        outside share one: :class:`mrm_common.ros.intra_process.SharedTake` — every graph node reads raw)."""
        intra = self.intra_process_topics()
        group = {nd.name for nd in self.composed_nodes}
        channel = set(self.channel_topics)
        out: dict[str, int] = {}
        shared: set[str] = set()
        for nd in self.nodes:
            for t in nd.subscribes:
                if t in intra and nd.name in group:
                    continue
                if t in channel and nd.role == ROLE_RECORDER:
                    continue
                if nd.name in group:
                    if t in shared:
                        continue
                    shared.add(t)
                out[t] = out.get(t, 0) + 1
        return out

    def publishers(self) -> dict[str, int]:
        """Per topic, how many nodes publish it."""
        out: dict[str, int] = {}
        for nd in self.nodes:
            for t in nd.publishes:
                out[t] = out.get(t, 0) + 1
        return out

    def cycle_topics(self) -> tuple[str, ...]:
        """Topics published once per cycle (or per tick in lockstep): the recorder must hold every message."""
        skip = {T.DIAGNOSTICS.name, T.ROBOT_DESCRIPTION.name, T.RUN_INFO.name, T.ENABLE.name, T.ESTOP.name}
        return tuple(t.name for t in self.recorded_topics if t.name not in skip and t.name in self.publishers())


GROUND_TRUTH = (T.HUMAN_INTENTION_TRUE.name, T.HUMAN_FORCE_TRUE.name)
"""Evaluation-only topics: the sim bridge publishes them, on the CAN bench the module emulator (the plant)."""


def _bridge_io(n: int, lockstep: bool, truth: bool) -> tuple[tuple[str, ...], tuple[str, ...]]:
    pubs = [T.JOINT_STATES.name, T.WRENCH.name, *(GROUND_TRUTH if truth else ()),
            T.ROBOT_DESCRIPTION.name, T.DIAGNOSTICS.name] + ([T.CLOCK.name] if lockstep else [])
    subs = [T.EFFORT_COMMAND.for_joint(i).name for i in range(1, n + 1)] + [T.ENABLE.name, T.ESTOP.name]
    return tuple(pubs), tuple(subs)


def controller_node(i: int, neighbours: tuple[int, ...]) -> NodeSpec:
    """``joint_<i>_controller`` reading its neighbours' player states."""
    return NodeSpec(
        f"joint_{i}_controller", "mrm_control", "joint_controller", "mrm_control.nodes.joint_controller",
        "mrm_control.nodes.joint_controller:JointController", ROLE_CONTROLLER, {"joint_index": i},
        publishes=(T.EFFORT_COMMAND.for_joint(i).name, T.PLAYER_STATE.for_joint(i).name, T.CRITIC.for_joint(i).name,
                   T.DIAGNOSTICS.name),
        subscribes=(T.JOINT_STATES.name, T.INTENTION.name, *(T.PLAYER_STATE.for_joint(j).name for j in neighbours)))


def describe_graph(n_joints: int, *, bridge: str = "sim", lockstep: bool = False, record: bool = True,
                   composed: bool = False, neighbours: dict[int, tuple[int, ...]] | None = None,
                   record_channel: bool = False) -> GraphDescription:
    """The graph of a run.

    Args:
        n_joints: modules of the robot (one ``joint_<i>_controller`` each).
        bridge: ``sim`` (sim_bridge) or ``can`` (can_bridge + module_emulator on the loopback bus).
        lockstep: the bridge waits for every command (and publishes ``/clock``).
        record: start the recorder.
        composed: bridge, controllers and estimator in one process (the emulator, standing in for the
            hardware, and the recorder keep their own; below).
        neighbours: joint → the joints whose player_state it reads (default: the chain neighbours
            i−1, i+1, as fuzzy_nzsg; take it from the players where the controller differs).
        record_channel: the recorder takes the cycle topics over the recording channel (``mrm launch``
            does: rclpy's per-message cost made recording over DDS the largest cost of the cycle).

    The bridge is composed in real time too: its tick, the in-process hand-over to the estimator and
    the players and their commands back run as one flat sequence in one thread, with no DDS hop on the
    cycle's path (DDS carries only what observers outside read). Sessions 3-10 ran it in a process of
    its own (so that plant and controllers could use both cores; can_bridge to keep the bus's time);
    with today's cycle that costs more than it gives (session 11, docs/graph.md "Composed deployment"):
    `mrm launch nominal` 15 s at 1 kHz with a CPU hog and an observer, 3 runs each, alternating: graph
    CPU 204-219 % → 112-134 % of a core, the observer 551-637 → 869-997 Hz; `mrm can-bench rate500
    --realtime --duration 15`, 3 runs each: held cycles 370-3413 and one compliant stop (6.0 N) →
    0 held, force RMS 0.066-0.068 N, CPU 26-27 → 19-20 s.
    """
    if bridge not in BRIDGES:
        raise ValueError(f"bridge must be one of {BRIDGES}, got {bridge!r}")
    if n_joints < 1:
        raise ValueError(f"n_joints must be >= 1, got {n_joints}")
    if neighbours is None:
        neighbours = {i: tuple(j for j in (i - 1, i + 1) if 1 <= j <= n_joints) for i in range(1, n_joints + 1)}
    topics = tuple(T.contract_topics(n_joints, lockstep=lockstep))
    nodes: list[NodeSpec] = []
    if record:
        nodes.append(NodeSpec("recorder", "mrm_control", "recorder", "mrm_control.nodes.recorder",
                              "mrm_control.nodes.recorder:Recorder", ROLE_RECORDER,
                              publishes=(T.DIAGNOSTICS.name,), subscribes=tuple(t.name for t in topics),
                              in_cycle=False, composable=False))
    pubs, subs = _bridge_io(n_joints, lockstep, truth=bridge == "sim")
    if bridge == "sim":
        nodes.append(NodeSpec("sim_bridge", "mrm_sim", "sim_bridge", "mrm_sim.nodes.sim_bridge",
                              "mrm_sim.nodes.sim_bridge:SimBridge", ROLE_BRIDGE, publishes=pubs, subscribes=subs))
    else:
        nodes.append(NodeSpec("module_emulator", "mrm_sim", "module_emulator",
                              "mrm_sim.nodes.module_emulator",
                              "mrm_sim.nodes.module_emulator:ModuleEmulatorNode", ROLE_EMULATOR,
                              publishes=(*GROUND_TRUTH, T.DIAGNOSTICS.name), in_cycle=False, composable=False))
        nodes.append(NodeSpec("can_bridge", "mrm_hw_bridge", "can_bridge", "mrm_hw_bridge.nodes.can_bridge",
                              "mrm_hw_bridge.nodes.can_bridge:CanBridgeNode", ROLE_BRIDGE,
                              publishes=pubs, subscribes=subs))
    for i in range(1, n_joints + 1):
        nodes.append(controller_node(i, tuple(neighbours.get(i, ()))))
    nodes.append(NodeSpec("intention_estimator", "mrm_control", "intention_estimator",
                          "mrm_control.nodes.intention_estimator",
                          "mrm_control.nodes.intention_estimator:IntentionEstimatorNode", ROLE_ESTIMATOR,
                          publishes=(T.INTENTION.name, T.INTENTION_CARTESIAN.name, T.DIAGNOSTICS.name),
                          subscribes=(T.JOINT_STATES.name, T.WRENCH.name)))
    return GraphDescription(n_joints, bridge, lockstep, composed, tuple(nodes), topics, record_channel)
