"""Build the intention estimator of a scenario (``estimator.params``) for a module chain."""

from __future__ import annotations

from typing import Any

from mrm_common.errors import ModelError, ParameterError
from mrm_control.factory import controller_params, controller_params_schema
from mrm_control.ik import DampedLeastSquaresIK, Planar2Link
from mrm_control.intention import IntentionEstimator, validate_params
from mrm_control.player_common import design_bandwidth

PREFIX = "estimator.params."

#: α_A used when the scenario's force is estimated from τ_s (``human.force_source: estimated``) and
#: ``estimator.params`` sets no ``learning_rate``: the estimate's filter delay lowers the force loop's
#: stability limit (docs/algorithm.md, "Intention estimator", E8).
ESTIMATED_FORCE_LEARNING_RATE = 0.02

#: With ``human.force_source: estimated`` the force loop's zero is moved from the players' PD zero
#: ω_d = ω_n/(2ζ) to this fraction of it (``lead_zero_rad_s``; α_A, the integral action, unchanged):
#: the loop that α_A = 0.02 puts with its crossover on ω_d gets the phase a zero below the crossover
#: gives. Ratio measured 0.45 / 0.6 / 0.75 / 1 (off) on nominal, stiff_fast and chain3: 0.6 is the best
#: on all three together (docs/algorithm.md E10).
ESTIMATED_FORCE_LEAD_ZERO_RATIO = 0.6


#: The force loop's delay outside the estimator (docs/algorithm.md E11) [periods]: in lockstep the
#: command of t_k drives [t_k, t_k+T) (the zero-order hold: ½ period); in real time it drives the period
#: after (``command_delay_periods`` 1 of sim_bridge, the next SYNC of a CAN module): 1½.
LOCKSTEP_LOOP_DELAY_PERIODS = 0.5
REAL_TIME_LOOP_DELAY_PERIODS = 1.5


def players_pd(scenario) -> tuple[float, float]:
    """(ω_n [rad/s], ζ) of the scenario's players (their ``bandwidth_rad_s``, ``damping_ratio``), or (0, 0)
    for a controller without them."""
    name = scenario["controller"]["name"]
    schema = controller_params_schema(name)
    raw = controller_params(name, scenario["controller"]["params"])
    if "bandwidth_rad_s" not in schema or "damping_ratio" not in schema:
        return 0.0, 0.0
    wn = float(design_bandwidth(dict(raw), 1.0 / scenario.rate_hz)["bandwidth_rad_s"])  # the players' own rule
    return wn, float(raw.get("damping_ratio", schema["damping_ratio"].default))




def make_kinematics(model: Any, params: dict[str, Any]):
    """ξ and ξ⁻¹ for ``model`` (a ``mrm_description.model.RobotModel``) per ``params["ik"]``.

    ``auto``: the closed form for a 2-joint chain with parallel axes, else damped least squares.

    Raises:
        ParameterError: ``ik: analytic`` on a chain that is not a planar 2-joint arm.
    """
    choice = params["ik"]
    if choice in ("auto", "analytic") and model.n == 2:
        try:
            return Planar2Link.from_model(model.handle_position, model.handle_jacobian)
        except ModelError as exc:
            if choice == "analytic":
                raise ParameterError(PREFIX + "ik", f"analytic IK needs a planar 2-joint arm: {exc}") from exc
    elif choice == "analytic":
        raise ParameterError(PREFIX + "ik", f"analytic IK needs a planar 2-joint arm, the chain has {model.n} joints")
    return DampedLeastSquaresIK.from_robot_model(model, damping_m=params["ik_damping_m"],
                                                 iterations=params["ik_iterations"],
                                                 tolerance_m=params["ik_tolerance_m"])


def make_estimator(scenario, robot_spec, model: Any | None = None, lockstep: bool = True) -> IntentionEstimator:
    """The scenario's intention estimator.

    Args:
        scenario: a validated ``mrm_common.scenario.Scenario`` (uses ``estimator.params``,
            ``control.rate_hz``, ``initial_q``, the players' ω_n and ζ (``pd_zero_rad_s``) and
            ``human.force_source``: with an estimated force the defaults are the lead at
            :data:`ESTIMATED_FORCE_LEAD_ZERO_RATIO` × ω_d and α_A = :data:`ESTIMATED_FORCE_LEARNING_RATE`).
        robot_spec: the module chain (``mrm_description.robot_spec.RobotSpec``).
        model: an existing ``RobotModel`` of that chain (built here if None).
        lockstep: the run's mode, for the force loop's delay (E11: :data:`LOCKSTEP_LOOP_DELAY_PERIODS` or
            :data:`REAL_TIME_LOOP_DELAY_PERIODS`).

    Raises:
        ParameterError: a bad ``estimator.params`` key (named with its full dotted path).
    """
    raw = dict(scenario["estimator"]["params"] or {})
    wn, zeta = players_pd(scenario)
    raw.setdefault("pd_zero_rad_s", wn / (2.0 * zeta) if zeta > 0.0 else 0.0)   # ω_d = ω_n/(2ζ)
    raw.setdefault("pd_bandwidth_rad_s", wn)
    if "force_loop_delay_periods" not in raw:
        raw["force_loop_delay_periods"] = LOCKSTEP_LOOP_DELAY_PERIODS if lockstep else REAL_TIME_LOOP_DELAY_PERIODS
    if scenario["human"]["force_source"] == "estimated":
        if "lead_zero_rad_s" not in raw and raw["pd_zero_rad_s"] > 0.0:
            raw["lead_zero_rad_s"] = ESTIMATED_FORCE_LEAD_ZERO_RATIO * raw["pd_zero_rad_s"]
        if "learning_rate" not in raw:
            raw["learning_rate"] = ESTIMATED_FORCE_LEARNING_RATE
    params = validate_params(raw, PREFIX)
    if model is None:
        from mrm_description.model import RobotModel  # deliberate: Pinocchio (heavy) only when no model is passed in

        model = RobotModel(robot_spec)
    kin = make_kinematics(model, params)
    q0 = scenario["initial_q"]
    if q0 is None:
        q0 = list(robot_spec.home_q)
    limits = (list(robot_spec.lower_limits), list(robot_spec.upper_limits))
    return IntentionEstimator(kin, params, scenario.period_s, initial_position=q0, joint_limits=limits,
                              param_prefix=PREFIX)
