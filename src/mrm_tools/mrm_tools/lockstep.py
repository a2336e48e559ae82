"""The in-process lockstep closed loop (``mrm sim``): the twin of the node graph.

One tick k, exactly as the graph runs it (contract: "The cycle")::

    js, wr = plant.measure(t_k)                       # bridge samples, stamps t_k
    intent_k = estimator.update(js, wr)               # intention_estimator answers
    out_i = player_i.update(own(js), intent_k,        # each player, own joint only, this tick's q̂
                            {j: state_j(k-1)})        #   (intent_{k-1} with control.intention_lag_ticks 1),
                                                      #   neighbours from k-1
    plant.step(supervisor(effort_1..n))               # bridge applies over [t_k, t_k+T)

so a lockstep graph run with the same scenario and seed records the same
commands. A :class:`CycleObserver` (e.g. the bag recorder) sees every tick.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from mrm_common.scenario import Scenario
from mrm_common.signals import ControlOutput, IntentionSample, JointMeasurement, JointStateSample, WrenchSample
from mrm_sim.scenario_plant import make_plant
from mrm_tools.series import RunSeries
from mrm_control.estimator_factory import make_estimator
from mrm_control.factory import make_players
from mrm_control.wrench_source import make_wrench_source
from mrm_description.model import RobotModel
from mrm_description.robot_spec import load_robot
from mrm_tools.metrics import compute_metrics


class CycleObserver(Protocol):
    """Receives every tick of a lockstep run (used by the bag recorder)."""

    def on_cycle(self, k: int, js: JointStateSample, wr: WrenchSample, intent: IntentionSample,
                 outs: list[ControlOutput], truth: object) -> None: ...


@dataclass
class LockstepRun:
    """What :func:`run_scenario` returns: the series, its metrics and the wall time."""

    series: RunSeries
    metrics: dict
    wall_s: float
    realtime_factor: float
    players: list
    estimator: object


def _progress(k: int, n: int, t0: float, every: int, tty: bool) -> None:
    """Progress on stderr: a live line on a terminal (every ``every`` cycles), a line per 10 % otherwise."""
    if k % (every if tty else max(1, n // 10)) == 0 or k == n:
        el = time.perf_counter() - t0
        line = f"  cycle {k}/{n} ({100 * k / n:5.1f} %), {el:6.1f} s wall"
        print(("\r" + line) if tty else line, end="" if tty else "\n", file=sys.stderr, flush=True)


class SourcedPlant:
    """The plant as the sim bridge shows it: ``measure`` returns the wrench source's ``wrench``
    (the sensor's reading, or f̂ with ``human.force_source: estimated``), everything else is the plant's."""

    def __init__(self, plant, source) -> None:
        self.plant, self.wrench_source = plant, source

    def measure(self, stamp_ns: int):
        js, wr = self.plant.measure(stamp_ns)
        # the effort the plant applied over the last period (clamped, as the bridge applies it)
        return js, self.wrench_source.update(js, wr, self.plant.truth.effort)

    def __getattr__(self, name: str):
        if name in ("plant", "wrench_source"):
            raise AttributeError(name)
        return getattr(self.plant, name)


def build(scenario: Scenario):
    """Robot spec, plant (behind its wrench source), players and estimator of a scenario."""
    robot = load_robot(scenario.robot_path)
    plant = make_plant(scenario)
    players = make_players(scenario, robot)
    model = RobotModel(robot)          # the controllers' model (the robot file), not the true plant's
    estimator = make_estimator(scenario, robot, model)
    source = make_wrench_source(scenario, robot, model)
    return robot, SourcedPlant(plant, source), players, estimator


def run_scenario(scenario: Scenario, *, observer: CycleObserver | None = None, progress: bool = False,
                 components=None, true_intention_ik=None) -> LockstepRun:
    """Run a scenario in lockstep in this process.

    Args:
        scenario: the validated scenario (duration, rate, seed, controller...).
        observer: called every tick (e.g. the bag recorder).
        progress: print progress to stderr.
        components: ``(robot, plant, players, estimator)`` to use instead of :func:`build`.
        true_intention_ik: ``f(z_hd, q_guess) -> q`` for the joint-space ground truth; default
            the estimator's inverse kinematics.
    """
    robot, plant, players, estimator = components or build(scenario)
    if true_intention_ik is None:
        true_intention_ik = getattr(estimator, "inverse_kinematics", None)
    n = len(players)
    K = scenario.n_cycles
    period_ns = int(round(1e9 / scenario.rate_hz))
    gear = np.array([m.gear_ratio for m in robot.modules], dtype=float)

    truths: list = []
    intents: list[IntentionSample] = []
    cmds: list[list[float]] = []
    motor: list[list[float]] = []
    fallback = np.zeros(K, dtype=int)
    weights: list[list] = [[] for _ in range(n)]

    prev_intent: IntentionSample | None = None
    prev_states: dict = {}
    wiring = [(p, p.joint_index - 1, tuple(p.neighbours)) for p in players]
    same_tick = scenario.intention_lag_ticks == 0   # the players use this tick's q̂ (D11) or the previous one's
    t0 = time.perf_counter()
    every = max(1, K // 50)
    tty = sys.stderr.isatty()  # once: a system call, ≈ 5 µs of a 190 µs cycle when asked every cycle
    for k in range(K):
        t_ns = k * period_ns
        js, wr = plant.measure(t_ns)
        intent = estimator.update(js, wr)
        pos, vel, eff = js.position.tolist(), js.velocity.tolist(), js.effort.tolist()
        outs = []
        for p, i, neighbours in wiring:
            nb = {j: prev_states[j] for j in neighbours if j in prev_states}
            outs.append(p.update(JointMeasurement(t_ns, pos[i], vel[i], eff[i]), intent if same_tick else prev_intent, nb))
        cmd = [o.command.effort for o in outs]
        truth = plant.truth
        if observer is not None:
            observer.on_cycle(k, js, wr, intent, outs, truth)
        truths.append(truth)
        intents.append(intent)
        cmds.append(cmd)
        motor.append([o.motor_torque for o in outs])
        for i, o in enumerate(outs):
            if o.status == "fallback":
                fallback[k] += 1
            if o.critic is not None:
                weights[i].append(o.critic.weights)
        plant.step(np.array(cmd))
        prev_intent = intent
        prev_states = {o.player_state.joint_index: o.player_state for o in outs}
        if progress:
            _progress(k + 1, K, t0, every, tty)
    wall = time.perf_counter() - t0
    if progress and tty:
        print(file=sys.stderr)
    q, dq = np.array([tr.q for tr in truths]), np.array([tr.dq for tr in truths])
    tau_s, force = np.array([tr.tau_s for tr in truths]), np.array([tr.f for tr in truths])
    z, z_true = np.array([tr.z for tr in truths]), np.array([tr.z_hd for tr in truths])
    q_hat, z_hat = np.array([it.position for it in intents]), np.array([it.cartesian for it in intents])
    effort, u = np.array(cmds), np.array(motor)
    q_true = np.full((K, n), np.nan)
    if true_intention_ik is not None:
        guess = q[0].copy()
        for k in range(K):
            guess = q_true[k] = true_intention_ik(z_true[k], guess)
    series = RunSeries(
        label=f"{scenario.name}/{scenario['controller']['name']}",
        t=np.arange(K) * period_ns * 1e-9, q=q, dq=dq, q_hat=q_hat, effort=effort, tau_s=tau_s, force=force,
        gear_ratio=gear, q_true=q_true if true_intention_ik is not None else None, u_motor=u, z=z, z_hat=z_hat,
        z_true=z_true, weights=[np.array(w, dtype=float) for w in weights if w], fallback=fallback,
        settle_s=scenario["settle_s"],
        meta={"scenario": scenario.name, "controller": scenario["controller"]["name"], "seed": scenario["seed"],
              "rate_hz": scenario.rate_hz},
    )
    sim_s = K * period_ns * 1e-9
    return LockstepRun(series, compute_metrics(series), wall, sim_s / wall if wall > 0 else float("inf"),
                       players, estimator)
