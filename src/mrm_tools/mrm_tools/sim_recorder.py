"""Records an in-process lockstep run (``mrm sim``) as the contract bag.

It writes the same topics, types, stamps and QoS as the node graph's recorder,
through the one bag writer (:class:`mrm_common.bag.BagWriter`), so a sim bag
and a graph bag are read, replayed and reported the same way.
"""

from __future__ import annotations

from functools import partial
import dataclasses
from typing import Any
from pathlib import Path

import numpy as np

from mrm_common import messages as msg
from mrm_common import topics as T
from mrm_common.bag import BagWriter, TopicSpec
from mrm_common.bag.cdr_template import CdrTemplate
from mrm_common.scenario import Scenario
from mrm_common.signals import ControlOutput, EffortCommand, IntentionSample, JointStateSample, PlayerState, WrenchSample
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
        self._templates: dict | None = None
        self._critic_templates: dict = {}
        write = self.writer.write
        w = write if ns == T.NAMESPACE else (lambda name, *a: write(T.qualified_name(name, ns), *a))
        w(T.RUN_INFO.name, 0, msg.encode_string(self.run_info))
        w(T.ROBOT_DESCRIPTION.name, 0, msg.encode_string(robot.to_urdf()))
        w(T.ESTOP.name, 0, msg.encode_bool(False))
        w(T.ENABLE.name, 0, msg.encode_bool(True))

    def on_cycle(self, k: int, js: JointStateSample, wr: WrenchSample, intent: IntentionSample,
                 outs: list[ControlOutput], truth) -> None:
        t = js.stamp_ns
        tp = self._templates or self._make_templates(js, intent, outs)
        batch = [
            (T.CLOCK.name, tp["clock"].encode(t)),
            (T.JOINT_STATES.name, tp["js"].encode(t, js.position.tolist() + js.velocity.tolist() + js.effort.tolist())),
            (T.WRENCH.name, tp["wrench"].encode(wr.stamp_ns, list(wr.force))),
            (T.HUMAN_INTENTION_TRUE.name, tp["point"].encode(t, list(truth.z_hd))),
            (T.HUMAN_FORCE_TRUE.name, tp["wrench"].encode(t, list(truth.f))),
            (T.INTENTION.name, tp["intention"].encode(
                intent.stamp_ns, intent.position.tolist() + intent.velocity.tolist() + intent.acceleration.tolist())),
            (T.INTENTION_CARTESIAN.name, tp["point"].encode(intent.stamp_ns, list(intent.cartesian))),
        ]
        for (ps_topic, cmd_topic, critic_topic), o, (t_ps, t_cmd) in zip(self._per_joint, outs, tp["joints"]):
            ps = o.player_state
            batch.append((ps_topic, t_ps.encode(ps.stamp_ns, (ps.position, ps.velocity, ps.acceleration, ps.u2))))
            batch.append((cmd_topic, t_cmd.encode(o.command.stamp_ns, (o.command.effort,))))
            if o.critic is not None:
                batch.append((critic_topic, self._critic_cdr(o.critic)))
        if k % self._diag_every == 0:
            batch.append((T.DIAGNOSTICS.name, msg.encode_diagnostic_array(t, self._diagnostics(outs))))
        if self.ns != T.NAMESPACE:
            batch = [(T.qualified_name(name, self.ns), data) for name, data in batch]
        self.writer.write_many(t, batch)

    def _make_templates(self, js: JointStateSample, intent: IntentionSample, outs: list[ControlOutput]) -> dict:
        """CDR templates of this run's message shapes (byte-identical to the encoders, much cheaper)."""
        n, names = self.n, self.names
        if not (len(js.position) == len(js.velocity) == len(js.effort) == n == len(intent.position)
                == len(intent.velocity) == len(intent.acceleration)):
            raise ValueError(f"sim recorder: sample shapes differ from the {n} joints of the run")
        tp: dict[str, Any] = {  # CdrTemplates by topic kind; 'joints': per joint (player_state, effort_command)
            "clock": CdrTemplate(lambda t, v: msg.encode_clock(t), 0),
            "js": CdrTemplate(lambda t, v: msg.encode_joint_state(t, names, v[:n], v[n:2 * n], v[2 * n:]), 3 * n),
            "wrench": CdrTemplate(lambda t, v: msg.encode_wrench_stamped(t, v), 3),
            "point": CdrTemplate(lambda t, v: msg.encode_point_stamped(t, v), 3),
            "intention": CdrTemplate(lambda t, v: msg.encode_joint_trajectory(t, names, v[:n], v[n:2 * n], v[2 * n:]),
                                     3 * n),
        }
        tp["joints"] = [(CdrTemplate(partial(_player_state_cdr, o.command.joint_index), 4),
                         CdrTemplate(partial(_effort_command_cdr, o.command.joint_index), 1)) for o in outs]
        self._templates = tp
        return tp

    def _critic_cdr(self, critic) -> bytes:
        """``critic`` by template per (joint, weight count, labels); same bytes as ``messages.critic_to_cdr``."""
        weights = np.asarray(critic.weights, dtype=float).reshape(-1)
        key = (critic.joint_index, weights.size, critic.labels)
        tpl = self._critic_templates.get(key)
        if tpl is None:
            p = weights.size

            def build(t, v, c=critic, p=p):
                return msg.critic_to_cdr(dataclasses.replace(c, stamp_ns=t, weights=np.array(v[:p]), cost=v[p],
                                                             residual=v[p + 1]))

            tpl = self._critic_templates[key] = CdrTemplate(build, p + 2, stamped=False)
        return tpl.encode(critic.stamp_ns, weights.tolist() + [float(critic.cost), float(critic.residual)])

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


def _player_state_cdr(joint_index: int, stamp_ns: int, values) -> bytes:
    """CDR of joint ``joint_index``'s player_state (values: the state's four numbers)."""
    return msg.player_state_to_cdr(PlayerState(stamp_ns, joint_index, *values))


def _effort_command_cdr(joint_index: int, stamp_ns: int, values) -> bytes:
    """CDR of joint ``joint_index``'s effort_command (values: the effort [N·m])."""
    return msg.effort_command_to_cdr(EffortCommand(stamp_ns, joint_index, values[0]))
