"""Regression of a recorded run: fresh cores, the bag's inputs, the same commands? (ROS-free)

``regress_bag(path)`` rebuilds the intention estimator and the joint players from the
bag's ``run_info`` (scenario with its parameters, seed, initial critic weights), feeds
them the recorded ``joint_states`` and ``wrench`` of every cycle, open loop, exactly in
the order of the cycle (contract: "The cycle")::

    intent_k = estimator.update(js_k, wrench_k)
    u_i(k)   = player_i.update(js_k[i], intent_k, {j: state_j(k-1)})   # intent_{k-1}: intention_lag_ticks 1

and compares every ``γ_i·u_i(k)`` with the recorded ``joint_<i>/effort_command`` at
t_k (and q̂(k) with the recorded ``intention``). A lockstep bag (``mrm sim``, or
``mrm launch --lockstep``) must reproduce to round-off, and so does an emulated real-time
run whose emulator waited for every answer (docs/graph.md); a hardware bag need not (a late
message there changes what a player saw).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from mrm_common import messages as msg

from mrm_common import message_decoding as MD
from mrm_common import topics as T
from mrm_common.bag import iter_raw
from mrm_common.errors import BagError, ConfigError
from mrm_common.scenario import Scenario, scenario_from_dict
from mrm_common.signals import JointMeasurement, JointStateSample, WrenchSample
from mrm_control.actor_critic import ActorCriticPlayer
from mrm_control.base import JointPlayer
from mrm_control.estimator_factory import make_estimator
from mrm_control.factory import CONTROLLER_CLASSES, joint_estimates, make_player, scenario_controller_params
from mrm_control.player import FuzzyNzsgPlayer
from mrm_description.robot_spec import load_robot

DEFAULT_TOLERANCE = 1e-9
"""Largest |Δ effort| [N·m] accepted as 'the same command'."""


@dataclass
class JointResult:
    """Comparison of one joint's recorded and recomputed commands."""

    joint: int
    compared: int
    max_abs_diff_nm: float
    worst_stamp_ns: int | None
    missing_in_bag: int = 0


@dataclass
class RegressionReport:
    """What :func:`regress_bag` found.

    Attributes:
        bag: the bag path; controller: the run's controller name; cycles: joint_states cycles fed.
        joints: per-joint command comparison; intention_max_abs_diff_rad: max |Δq̂| (NaN if
            the bag has no intention); tolerance: the bound [N·m]; notes: caveats found;
        variant: ``in-process`` (cores) or ``graph`` (the real nodes); t0_ns: first cycle's stamp
            (times in the summary are relative to it).
    """

    bag: str
    controller: str
    mode: str | None
    cycles: int
    joints: list[JointResult]
    intention_max_abs_diff_rad: float
    tolerance: float
    used_initial_weights: bool
    notes: list[str] = field(default_factory=list)
    variant: str = "in-process"
    t0_ns: int = 0

    @property
    def max_abs_diff_nm(self) -> float:
        return max((j.max_abs_diff_nm for j in self.joints), default=float("nan"))

    @property
    def passed(self) -> bool:
        """Every joint compared at least once and within tolerance."""
        return bool(self.joints) and all(j.compared > 0 and j.max_abs_diff_nm <= self.tolerance for j in self.joints)

    def summary(self) -> str:
        """One line per joint plus the verdict."""
        lines = [f"{self.variant} regression of {self.bag} ({self.controller}, mode {self.mode}, {self.cycles} cycles, "
                 f"tolerance {self.tolerance:g} N·m)"]
        for j in self.joints:
            lines.append(f"  joint {j.joint}: {j.compared} commands, max |Δ| = {j.max_abs_diff_nm:.3g} N·m"
                         + (f" (worst at t = {(j.worst_stamp_ns - self.t0_ns) * 1e-9:.3f} s)" if j.worst_stamp_ns is not None else "")
                         + (f", {j.missing_in_bag} cycles without a recorded command" if j.missing_in_bag else ""))
        lines.append(f"  intention: max |Δq̂| = {self.intention_max_abs_diff_rad:.3g} rad")
        lines += [f"  note: {n}" for n in self.notes]
        lines.append("  PASS" if self.passed else "  FAIL")
        return "\n".join(lines)


@dataclass
class RecordedRun:
    """The inputs and outputs of a bag needed for regression, keyed by stamp t_k [ns]."""

    run_info: dict
    joint_states: list[JointStateSample]
    wrench: dict[int, WrenchSample]
    commands: dict[int, dict[int, float]]          # joint → stamp → effort [N·m]
    intention: dict[int, np.ndarray]


def read_recorded_run(path: Path | str) -> RecordedRun:
    """Decode run_info, joint_states, wrench, intention and every effort_command of a bag."""
    info: dict = {}
    js: dict[int, JointStateSample] = {}
    wrench: dict[int, WrenchSample] = {}
    commands: dict[int, dict[int, float]] = {}
    intention: dict[int, np.ndarray] = {}
    for raw in iter_raw(path):
        topic = raw.topic
        if topic == T.JOINT_STATES.name:
            s = MD.joint_state_from_cdr(raw.data)
            js.setdefault(s.stamp_ns, s)
        elif topic == T.WRENCH.name:
            w = MD.wrench_from_cdr(raw.data)
            wrench.setdefault(w.stamp_ns, w)
        elif topic.endswith(T.UNSAFE_TO_REPLAY_SUFFIX) and topic.startswith(T.NAMESPACE + "/joint_"):
            c = MD.effort_command_from_cdr(raw.data)
            commands.setdefault(c.joint_index, {}).setdefault(c.stamp_ns, c.effort)
        elif topic == T.INTENTION.name:
            i = MD.intention_from_cdr(raw.data)
            intention.setdefault(i.stamp_ns, i.position)
        elif topic == T.RUN_INFO.name:
            info = yaml.safe_load(MD.decode(msg.STRING, raw.data).data) or {}
    if not js:
        raise BagError(f"{path}: no {T.JOINT_STATES.name} messages; nothing to regress")
    if not info.get("scenario"):
        raise BagError(f"{path}: no {T.RUN_INFO.name} with a scenario; the run cannot be rebuilt")
    info["scenario"] = _with_recorded_cycle_order(info["scenario"])  # every rebuild (open loop, graph) runs its order
    return RecordedRun(info, [js[k] for k in sorted(js)], wrench, commands, intention)


def make_cores(scenario: Scenario, initial_weights: dict | None, lockstep: bool = True):
    """Fresh (estimator, players) of a scenario; ``initial_weights`` (run_info form) override the defaults;
    ``lockstep``: the recorded run's mode (the players' defaults depend on it)."""
    robot = load_robot(scenario.robot_path)
    ests = joint_estimates(scenario, robot)
    ctrl = scenario["controller"]
    players: list[JointPlayer] = []
    for i, est in enumerate(ests, start=1):
        w = (initial_weights or {}).get(f"joint_{i}")
        if w is not None:
            cls = CONTROLLER_CLASSES[ctrl["name"]]
            if not (isinstance(cls, type) and issubclass(cls, (FuzzyNzsgPlayer, ActorCriticPlayer))):
                raise ConfigError("initial_weights", f"controller {ctrl['name']!r} has no critic weights to set")
            players.append(cls(est, scenario_controller_params(scenario, lockstep), scenario.period_s,
                               weights=[float(x) for x in w]))
        else:
            players.append(make_player(scenario, robot, i, est, lockstep))
    return make_estimator(scenario, robot, lockstep=lockstep), players


def _latest_before(table: dict[int, WrenchSample], stamps: list[int], t: int) -> WrenchSample | None:
    import bisect

    k = bisect.bisect_right(stamps, t) - 1
    return table[stamps[k]] if k >= 0 else None


def _with_recorded_cycle_order(raw: dict) -> dict:
    """The recorded scenario, with ``control.intention_lag_ticks: 1`` if it predates that key: a bag
    recorded before it was added (docs/algorithm.md D11) ran with the players on q̂(k−1)."""
    control = raw.get("control") if isinstance(raw, dict) else None
    if isinstance(control, dict) and "intention_lag_ticks" not in control:
        return {**raw, "control": {**control, "intention_lag_ticks": 1}}
    return raw


def regress_bag(path: Path | str, tolerance: float = DEFAULT_TOLERANCE) -> RegressionReport:
    """Recompute a recorded run's commands open loop from its joint_states and wrench.

    Raises:
        BagError: the bag has no joint_states or no run_info scenario.
    """
    rec = read_recorded_run(path)
    info = rec.run_info
    scenario = scenario_from_dict(info["scenario"])
    weights = info.get("initial_weights") or None
    notes: list[str] = []
    if not weights and scenario["controller"].get("weights_file"):
        notes.append("run_info has no initial weights but the scenario names a weights_file: "
                     "the fresh players may start from other weights")
    estimator, players = make_cores(scenario, weights, not _recorded_in_real_time(info))
    w_stamps = sorted(rec.wrench)
    fresh: dict[int, dict[int, float]] = {p.joint_index: {} for p in players}
    intent_diff = float("nan")
    same_tick = scenario.intention_lag_ticks == 0
    prev_intent = None
    prev_states: dict = {}
    for js in rec.joint_states:
        t = js.stamp_ns
        wr = rec.wrench.get(t) or _latest_before(rec.wrench, w_stamps, t)
        intent = estimator.update(js, wr)
        recorded_q_hat = rec.intention.get(t)
        if recorded_q_hat is not None:
            d = float(np.max(np.abs(np.asarray(intent.position) - recorded_q_hat))) if len(recorded_q_hat) else 0.0
            intent_diff = d if math.isnan(intent_diff) else max(intent_diff, d)
        outs = []
        for p in players:
            i = p.joint_index - 1
            meas = JointMeasurement(t, float(js.position[i]), float(js.velocity[i]), float(js.effort[i]))
            out = p.update(meas, intent if same_tick else prev_intent,
                           {j: prev_states[j] for j in p.neighbours if j in prev_states})
            outs.append(out)
            fresh[p.joint_index][t] = float(out.command.effort)
        prev_intent = intent
        prev_states = {o.player_state.joint_index: o.player_state for o in outs}
    joints, notes2 = compare_commands(rec, fresh)
    notes += notes2 + mode_notes(info)
    return RegressionReport(str(path), scenario["controller"]["name"], info.get("mode"), len(rec.joint_states),
                            joints, intent_diff, tolerance, bool(weights), notes, t0_ns=rec.joint_states[0].stamp_ns)


def _recorded_in_real_time(info: dict) -> bool:
    """run_info's mode names a real-time run (``graph-realtime``, ``can-bench-realtime``)."""
    return "realtime" in str(info.get("mode", ""))


def mode_notes(info: dict) -> list[str]:
    """Caveats that follow from how the bag was recorded."""
    if _recorded_in_real_time(info):
        return ["real-time graph bag: an emulated run (sim_bridge waiting for late answers) keeps the cycle "
                "order and reproduces unless a node paused longer than command_wait_s (then held cycles: see "
                "the run's stats); on hardware (can_bridge) a late or missing message changes what a player "
                "saw, so differences are expected there"]
    return []


def compare_commands(rec: RecordedRun, fresh: dict[int, dict[int, float]]) -> tuple[list[JointResult], list[str]]:
    """Per joint of ``fresh`` (joint → stamp → effort): max |recomputed − recorded| over the joint_states cycles.

    A cycle the bag has no command for counts as ``missing_in_bag``; one with a recorded
    command but no recomputed one counts as an infinite difference. NaN equals NaN.
    """
    joints = []
    for joint in sorted(fresh):
        recorded = rec.commands.get(joint, {})
        compared, worst, worst_t, missing = 0, 0.0, None, 0
        for js in rec.joint_states:
            t = js.stamp_ns
            r = recorded.get(t)
            if r is None:
                missing += 1
                continue
            f = fresh[joint].get(t)
            if f is None:
                d = math.inf
            elif math.isnan(f) and math.isnan(r):
                d = 0.0
            else:
                d = abs(f - r)
                d = math.inf if math.isnan(d) else d
            compared += 1
            if worst_t is None or d > worst:
                worst, worst_t = d, t
        joints.append(JointResult(joint, compared, worst if compared else float("nan"),
                                  worst_t if compared and worst > 0 else None, missing))
    notes = []
    extra = sorted(set(rec.commands) - set(fresh))
    if extra:
        notes.append(f"the bag has commands of joints {extra} the scenario's robot does not have")
    return joints, notes
