"""``human.force_source: estimated``: the intention estimator runs on f̂ from τ_s, not a force sensor.

:class:`EstimatedForceIntention` wraps an intention estimator: each cycle it
computes f̂ = J⁻ᵀ(τ_link − τ_s) from the ``joint_states`` it is given
(:class:`~mrm_control.force_estimate.ForceEstimator`) and passes
``WrenchSample(f̂, estimated=True)`` on; the ``wrench`` input is ignored (a robot
without a handle force sensor may publish NaN there). :func:`make_estimator`
applies it, so ``mrm sim``, the ``intention_estimator`` node (sim or CAN bridge)
and the regression check all estimate the force the same way.
"""

from __future__ import annotations

from typing import Any

from mrm_common.signals import IntentionSample, JointStateSample, WrenchSample
from mrm_control.base import IntentionEstimatorBase
from mrm_control.force_estimate import ForceEstimator


class EstimatedForceIntention(IntentionEstimatorBase):
    """An intention estimator fed with the handle force estimated from the joint torque sensors.

    Args:
        inner: the intention estimator proper.
        model: the chain's ``RobotModel`` (links + rotors), for J and the link-side torque.
        period_s: control period [s].
    """

    def __init__(self, inner: IntentionEstimatorBase, model: Any, period_s: float) -> None:
        self.inner = inner
        self._model, self._period_s = model, period_s
        self.force = ForceEstimator(model, period_s)

    def update(self, joint_state: JointStateSample, wrench: WrenchSample | None) -> IntentionSample:
        f = self.force.update(joint_state.position, joint_state.velocity, joint_state.effort)
        return self.inner.update(joint_state, WrenchSample(joint_state.stamp_ns, f, True))

    def reset(self) -> None:
        self.inner.reset()
        self.force = ForceEstimator(self._model, self._period_s)

    def __getattr__(self, name: str) -> Any:   # inverse_kinematics, counts, … of the inner estimator
        if name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)
