"""``human.force_source: estimated``: the handle force computed from τ_s instead of a force sensor.

:class:`EstimatedWrenchPlant` wraps a plant so that :meth:`measure` returns
``WrenchSample(f̂, estimated=True)`` with f̂ = J⁻ᵀ(τ_link − τ_s) from
:class:`~mrm_control.force_estimate.ForceEstimator`; everything else is the
plant's own. Used by the in-process lockstep runner (``mrm sim``); the graph
bridges publish the force sensor only (they refuse ``estimated``).
"""

from __future__ import annotations

from typing import Any

from mrm_common.signals import JointStateSample, WrenchSample
from mrm_control.force_estimate import ForceEstimator


class EstimatedWrenchPlant:
    """A plant whose wrench is estimated from the joint torque sensors.

    Args:
        plant: the emulated plant (``mrm_sim.plant.Plant``).
        model: its ``RobotModel`` (links + rotors), for J and the link-side torque.
        period_s: control period [s].
    """

    def __init__(self, plant: Any, model: Any, period_s: float) -> None:
        self._plant = plant
        self._estimator = ForceEstimator(model, period_s)

    def measure(self, stamp_ns: int) -> tuple[JointStateSample, WrenchSample]:
        js, _sensor = self._plant.measure(stamp_ns)
        f = self._estimator.update(js.position, js.velocity, js.effort)
        return js, WrenchSample(stamp_ns, f, True)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._plant, name)
