"""The mrm robot description: ``config/robots/*.yaml`` → :class:`RobotSpec` → URDF → Pinocchio :class:`RobotModel`.

ROS-free. ``RobotModel`` (Pinocchio) is imported on first use of the attribute, so reading a robot file
does not pay for Pinocchio.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from mrm_description.friction import FrictionModel, FrictionParams, friction_torque
from mrm_description.mismatch import per_joint, torque_sensor_calibration, true_friction, true_spec
from mrm_description.robot_spec import ModuleSpec, RobotSpec, SensorSpec, load_robot, robot_from_dict
from mrm_description.urdf import RotorInfo, read_rotors, spec_to_urdf

if TYPE_CHECKING:
    from mrm_description.model import RobotModel

__all__ = ["FrictionModel", "FrictionParams", "ModuleSpec", "RobotModel", "RobotSpec", "RotorInfo", "SensorSpec",
           "friction_torque", "load_robot", "per_joint", "read_rotors", "robot_from_dict", "spec_to_urdf",
           "torque_sensor_calibration", "true_friction", "true_spec"]


def __getattr__(name: str) -> Any:
    if name == "RobotModel":
        from mrm_description.model import RobotModel  # deliberate: Pinocchio (heavy) on first use only

        return RobotModel
    raise AttributeError(f"module 'mrm_description' has no attribute {name!r}")
