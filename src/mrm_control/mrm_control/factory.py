"""Build the joint players of a scenario: ``make_players(scenario, robot)``.

Per joint the factory derives what the player may know (:class:`JointEstimate`):

* γ, I_m from the module spec; the friction *estimate* = the module's ``friction_estimate``
  × (1 + ``plant.friction_estimate_error``);
* the motor-side torque limit = output-side ``joint.limits.effort`` / γ ×
  ``control.effort_limit_scale``;
* the coupling estimates D̂^i_j, Θ̂^i_kj of eq. (4) from the joint and rotor axes at the
  initial posture (constants: the player does not know the other joints' posture; exact
  for parallel axes, an alignment error D̃, Θ̃ otherwise, as the paper's eq. 4 allows);
* g_m of every joint (neighbour control costs).

``controller.model: true`` (an evaluation oracle) builds the estimates from the TRUE plant instead:
the friction the plant has (``plant.friction_scale`` and ``plant.mismatch`` applied, the estimate
error ignored), the true rotor inertia and the torque sensors' gain and offset
(:mod:`mrm_description.mismatch`). It is the reference a mismatch's cost is measured against.

Controller name and parameters come from ``scenario["controller"]``; the control period
from the scenario; ``controller.weights_file`` (if set) is loaded into every learning player
(one ``.npz`` holding all joints, as ``save_weights`` writes it).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Protocol

import numpy as np

from mrm_common.errors import ScenarioError
from mrm_common.scenario import Scenario
from mrm_common.schema import Field
from mrm_control.actor_critic import ActorCriticPlayer
from mrm_control.base import JointPlayer
from mrm_control.compensator import JointEstimate
from mrm_control.pd import PdCompPlayer, PdPlayer
from mrm_control.player import FuzzyNzsgPlayer
from mrm_description.mismatch import torque_sensor_calibration, true_friction, true_spec

#: controller name → player class (each has ``PARAMS``: dict of mrm_common.schema.Field).
class PlayerClass(Protocol):
    """What the factory needs of a controller class: its parameter schema and its constructor."""

    PARAMS: dict[str, Field]

    def __call__(self, est: JointEstimate, params: Mapping | None, period_s: float) -> JointPlayer: ...


CONTROLLER_CLASSES: dict[str, PlayerClass] = {
    "fuzzy_nzsg": FuzzyNzsgPlayer,
    "actor_critic": ActorCriticPlayer,
    "pd": PdPlayer,
    "pd_comp": PdCompPlayer,
}


def controller_class(name: str) -> PlayerClass:
    """The class of controller ``name`` (ScenarioError naming the known ones)."""
    try:
        return CONTROLLER_CLASSES[name]
    except KeyError:
        raise ScenarioError("controller.name", f"unknown controller {name!r}; known: {', '.join(CONTROLLER_CLASSES)}") from None


def controller_params_schema(name: str) -> dict:
    """The flat parameter schema (name → Field) of controller ``name``."""
    return controller_class(name).PARAMS


def controller_params(name: str, params: dict | None) -> dict:
    """The parameters of ``params`` meant for controller ``name``.

    A scenario's ``controller.params`` may hold keys of several controllers (so
    ``--controller pd`` works on a ``fuzzy_nzsg`` scenario): keys another controller knows
    but ``name`` does not are dropped; keys no controller knows are kept so that the
    controller's validation rejects them with their name.
    """
    own = controller_params_schema(name)
    known = set().union(*(c.PARAMS for c in CONTROLLER_CLASSES.values()))
    return {k: v for k, v in (params or {}).items() if k in own or k not in known}


def scenario_controller_params(scenario: Scenario, lockstep: bool = True) -> dict:
    """The scenario's controller parameters (:func:`controller_params`) with the run-dependent defaults.

    ``intention_extrapolation`` (docs/algorithm.md D10), unless the scenario gives it, is on only in
    lockstep with the handle sensor:
      * in real time (``lockstep`` false; the emulator's default and hardware apply a command one period
        after its sample) the lead grows the force loop's 71 Hz ring: nominal, one period of command delay,
        force RMS 0.086 → 0.102 N with it (tracking 0.41 → 0.07 mrad);
      * with ``human.force_source: estimated`` it feeds f̂'s noise into q_d (q̂̇ carries α_A·f̂, E5):
        nominal 0.149 → 0.19 N.
    """
    ctrl = scenario["controller"]
    params = controller_params(ctrl["name"], ctrl["params"])
    if not lockstep or scenario["human"]["force_source"] == "estimated":
        params.setdefault("intention_extrapolation", False)
    return params


def coupling_estimates(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """D (n×n) and Θ (n×n×n) of eq. (4) at posture q, from the Pinocchio model of ``robot``."""
    n = robot.n
    axes = [np.asarray(m.axis, float) for m in robot.modules]
    rotor_axes = [np.asarray(m.rotor_axis, float) for m in robot.modules]
    parallel = all(abs(abs(float(a @ axes[0])) - 1.0) < 1e-12 for a in axes + rotor_axes) and all(
        np.allclose(m.origin_rpy, 0.0) for m in robot.modules)
    if parallel:  # same axis everywhere: D = ±1 below the diagonal, Θ = 0 (no Pinocchio needed)
        D = np.tril(np.array([[float(rotor_axes[i] @ axes[j]) for j in range(n)] for i in range(n)]), k=-1)
        return D, np.zeros((n, n, n))
    from mrm_description.model import RobotModel  # deliberate: Pinocchio (heavy) only where the axes are not parallel

    model = RobotModel(robot)
    return model.coupling_D(q), model.coupling_Theta(q)


def joint_estimates(scenario: Scenario, robot) -> list[JointEstimate]:
    """The :class:`JointEstimate` of every joint of ``robot`` under ``scenario``."""
    n = robot.n
    plant = scenario["plant"]
    oracle = scenario["controller"].get("model", "nominal") == "true"
    err = 0.0 if oracle else plant["friction_estimate_error"]
    scale = scenario["control"]["effort_limit_scale"]
    q0 = scenario["initial_q"]
    q0 = np.asarray(robot.home_q if q0 is None else q0, dtype=float)
    if q0.shape != (n,):
        raise ScenarioError("initial_q", f"must have {n} elements (one per module), got {q0.size}")
    if oracle:
        frictions = true_friction(robot, plant)
        robot = true_spec(robot, plant)
        tau_gain, tau_offset = torque_sensor_calibration(n, plant)
    else:
        frictions = [m.friction_estimate for m in robot.modules]
        tau_gain, tau_offset = np.ones(n), np.zeros(n)
    D, Theta = coupling_estimates(robot, q0)
    chain_g = tuple(1.0 / (m.rotor_inertia * m.gear_ratio) for m in robot.modules)
    out = []
    for i, m in enumerate(robot.modules):
        fe = frictions[i]
        k = 1.0 + err
        out.append(JointEstimate(
            joint_index=i + 1, n_joints=n, gear_ratio=m.gear_ratio, rotor_inertia=m.rotor_inertia,
            friction_viscous=fe.viscous * k, friction_coulomb=fe.coulomb * k, friction_static=fe.static * k,
            friction_stribeck=fe.stribeck, motor_torque_limit=m.effort_limit / m.gear_ratio * scale,
            coupling_d={j + 1: float(D[i, j]) for j in range(i) if D[i, j] != 0.0},
            coupling_theta={(kk + 1, j + 1): float(Theta[i, kk, j]) for j in range(i) for kk in range(j)
                            if Theta[i, kk, j] != 0.0},
            chain_g=chain_g, torque_sensor_gain=float(tau_gain[i]), torque_sensor_offset=float(tau_offset[i]),
            velocity_limit=m.velocity_limit,
        ))
    return out


def make_player(scenario: Scenario, robot, joint_index: int, estimate: JointEstimate | None = None,
                lockstep: bool = True) -> JointPlayer:
    """One player (e.g. for a ``joint_<i>_controller`` node); ``lockstep``: the run's mode (defaults, above)."""
    ctrl = scenario["controller"]
    cls = controller_class(ctrl["name"])
    est = estimate or joint_estimates(scenario, robot)[joint_index - 1]
    player = cls(est, scenario_controller_params(scenario, lockstep), scenario.period_s)
    wf = ctrl.get("weights_file")
    if wf and hasattr(player, "critic"):
        path = Path(wf)
        if not path.is_absolute() and scenario.path is not None:
            path = scenario.path.parent / path
        player.load_weights(path)  # a named file that is missing or does not fit is an error
    return player


def make_players(scenario: Scenario, robot, lockstep: bool = True) -> list[JointPlayer]:
    """All players of the scenario, joint 1..n (``lockstep``: the run's mode, see :func:`scenario_controller_params`).

    Raises:
        ParameterError: a controller parameter is unknown or out of range (key named).
        WeightsFileError: ``controller.weights_file`` is missing, unreadable or does not fit.
    """
    ests = joint_estimates(scenario, robot)
    return [make_player(scenario, robot, i + 1, est, lockstep) for i, est in enumerate(ests)]
