"""Records an in-process lockstep run (``mrm sim``) as the contract bag.

It writes the same topics, types, stamps and QoS as the node graph's recorder,
through the one bag writer (:class:`mrm_common.bag.BagWriter`), so a sim bag
and a graph bag are read, replayed and reported the same way.
"""

from __future__ import annotations

from pathlib import Path

from mrm_common import messages as msg
from mrm_common import signal_cdr
from mrm_common import topics as T
from mrm_common.bag import BagWriter, TopicSpec
from mrm_common.scenario import Scenario
from mrm_common.signals import ControlOutput, IntentionSample, JointStateSample, WrenchSample
from mrm_tools.run_info import make_run_info, run_info_yaml
from mrm_common.scenario import load_scenario
from mrm_tools.lockstep import build, run_scenario

DIAGNOSTICS_PERIOD_S = 1.0
"""/diagnostics is written once per simulated second (the nodes publish at 1 Hz)."""


def topic_spec(info: T.TopicInfo) -> TopicSpec:
    """BagWriter topic of a contract topic, with the contract QoS."""
    qos = "transient_local" if info.qos.durability == "transient_local" else "default"
    return TopicSpec(info.name, info.msgtype, qos, info.qos.depth)


class SimRecorder:
    """Cycle observer of :func:`mrm_tools.lockstep.run_scenario` writing every contract topic.

    Args:
        path: bag directory to create (must not exist).
        scenario: the run's scenario (goes into ``run_info``).
        components: ``(robot, plant, players, estimator)`` of the run.
        mode: run_info mode string.
        namespace: the topics' namespace (as a graph under ``--namespace`` would record them).
    """

    def __init__(self, path: Path, scenario: Scenario, components, mode: str = "sim",
                 namespace: str = T.NAMESPACE) -> None:
        robot, _plant, players, _est = components
        self.n = len(players)
        self.names = msg.joint_names(self.n)
        info = make_run_info(scenario, players, mode)
        self.run_info = run_info_yaml(info)
        self.ns = ns = T.normalize_namespace(namespace)
        self.writer = BagWriter(path, [topic_spec(t) for t in T.contract_topics(self.n, lockstep=True, namespace=ns)],
                                run_info=self.run_info)
        self._diag_every = max(1, int(round(DIAGNOSTICS_PERIOD_S * scenario.rate_hz)))
        self._per_joint = [
            (T.PLAYER_STATE.for_joint(i).name, T.EFFORT_COMMAND.for_joint(i).name, T.CRITIC.for_joint(i).name)
            for i in range(1, self.n + 1)
        ]
        write = self.writer.write
        w = write if ns == T.NAMESPACE else (lambda name, *a: write(T.qualified_name(name, ns), *a))
        w(T.RUN_INFO.name, 0, msg.encode_string(self.run_info))
        w(T.ROBOT_DESCRIPTION.name, 0, msg.encode_string(robot.to_urdf()))
        w(T.ESTOP.name, 0, msg.encode_bool(False))
        w(T.ENABLE.name, 0, msg.encode_bool(True))

    def on_cycle(self, k: int, js: JointStateSample, wr: WrenchSample, intent: IntentionSample,
                 outs: list[ControlOutput], truth) -> None:
        t = js.stamp_ns
        batch = [
            (T.CLOCK.name, msg.encode_clock(t)),
            (T.JOINT_STATES.name, signal_cdr.joint_state_to_cdr(js, self.names)),
            (T.WRENCH.name, signal_cdr.wrench_to_cdr(wr)),
            (T.HUMAN_INTENTION_TRUE.name, signal_cdr.point_to_cdr(t, truth.z_hd)),
            (T.HUMAN_FORCE_TRUE.name, signal_cdr.force_to_cdr(t, truth.f)),
            (T.INTENTION.name, signal_cdr.intention_to_cdr(intent, self.names)),
            (T.INTENTION_CARTESIAN.name, signal_cdr.intention_cartesian_to_cdr(intent)),
        ]
        for (ps_topic, cmd_topic, critic_topic), o in zip(self._per_joint, outs):
            batch.append((ps_topic, signal_cdr.player_state_to_cdr(o.player_state)))
            batch.append((cmd_topic, signal_cdr.effort_command_to_cdr(o.command)))
            if o.critic is not None:
                batch.append((critic_topic, signal_cdr.critic_to_cdr(o.critic)))
        if k % self._diag_every == 0:
            batch.append((T.DIAGNOSTICS.name, msg.encode_diagnostic_array(t, self._diagnostics(outs))))
        if self.ns != T.NAMESPACE:
            batch = [(T.qualified_name(name, self.ns), data) for name, data in batch]
        self.writer.write_many(t, batch)

    def _diagnostics(self, outs: list[ControlOutput]) -> list[msg.DiagnosticStatusEntry]:
        entries = []
        for o in outs:
            i = o.command.joint_index
            level = 1 if o.status == "fallback" else 0
            entries.append(msg.DiagnosticStatusEntry(
                level, f"joint_{i}_controller", o.status, f"joint_{i}",
                {"motor_torque_nm": f"{o.motor_torque:.6g}", "effort_nm": f"{o.command.effort:.6g}"}))
        return entries

    def close(self) -> None:
        """Finalise the bag (metadata.yaml + MCAP summary)."""
        self.writer.close()


def record_lockstep_bag(path: Path, scenario: str = "nominal", duration_s: float = 1.0, controller: str | None = None,
                        prepare=None, overrides: dict | None = None) -> Path:
    """Run ``scenario`` in lockstep for ``duration_s`` [s] (settle = duration/4) and record its bag at ``path``.

    ``controller`` overrides the scenario's controller; ``prepare(components)`` may change the
    players before the run (e.g. their initial weights); ``overrides`` are further scenario overrides
    (dotted keys). The true intention is kept in joint space (no IK). Returns ``path``.
    """
    over: dict = {"duration_s": duration_s, "settle_s": duration_s / 4}
    if controller:
        over["controller.name"] = controller
    over.update(overrides or {})
    sc = load_scenario(scenario, overrides=over)
    comps = build(sc)
    if prepare is not None:
        prepare(comps)
    rec = SimRecorder(path, sc, comps)
    try:
        run_scenario(sc, observer=rec, components=comps, true_intention_ik=lambda z, q: q)
    finally:
        rec.close()
    return path
