"""One error root for mrm, with informative subclasses.

Every error mrm raises on purpose derives from :class:`MrmError`, so a user can
catch them all, and each subclass says which part of the system refused what.
"""

from __future__ import annotations


class MrmError(Exception):
    """Root of every error mrm raises on purpose."""


class ConfigError(MrmError):
    """A configuration file or value is wrong.

    Args:
        key: dotted path of the offending key (e.g. ``human.stiffness``), or ``""``.
        message: what is wrong and what is allowed.
        source: file the value came from, if any.
    """

    def __init__(self, key: str, message: str, source: str | None = None) -> None:
        self.key = key
        self.source = source
        where = f"{source}: " if source else ""
        what = f"'{key}': " if key else ""
        super().__init__(f"{where}{what}{message}")


class ScenarioError(ConfigError):
    """A scenario file has an unknown key or a bad value."""


class RobotDescriptionError(ConfigError):
    """A module-chain description (config/robots/*.yaml) is invalid."""


class ParameterError(ConfigError):
    """A node or controller parameter is outside its allowed range."""


class ModelError(MrmError):
    """The dynamic model cannot be built or evaluated (e.g. singular inertia)."""


class DivergenceError(MrmError):
    """A learning law or the plant left its admissible region."""


class BagError(MrmError):
    """A bag cannot be written, read or repaired."""


class ProtocolError(MrmError):
    """A CAN frame or a ROS message violates the mrm protocol."""


class LockstepTimeout(MrmError):
    """In lockstep mode a participant's message for the current cycle did not arrive in time."""


class SafetyError(MrmError):
    """The safety supervisor refused a request (e.g. enable while estop is latched)."""


class CalibrationError(MrmError):
    """A start-up calibration (e.g. the torque-sensor offsets) failed one of its checks."""
