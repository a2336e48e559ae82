"""SI ↔ CiA 402 drive units for one joint module (from the robot description).

Position 0x6064 and velocity 0x606C are encoder counts and counts/s of the joint-output
encoder (``counts_per_rev`` per joint revolution, 0x608F); target torque 0x6071 and
torque actual 0x6077 are per mille of the motor rated torque 0x6076 on the motor side,
so the joint-output torque is ``gear_ratio · rated · ‰ / 1000`` (gear losses are the
plant's friction, not a scaling); the joint torque sensor object is ``sensor_unit_nm``
per count at the output.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mrm_common.errors import ConfigError, ProtocolError

INT16 = (-32768, 32767)
INT32 = (-(2**31), 2**31 - 1)


@dataclass(frozen=True)
class DriveScaling:
    """Units of one drive.

    Attributes:
        counts_per_rev: encoder counts per joint-output revolution.
        gear_ratio: γ, motor turns per joint turn.
        rated_torque_nm: motor rated torque 0x6076 [N·m, motor side].
        max_torque_permille: drive-side torque limit 0x6072 [‰ of rated].
        sensor_unit_nm: joint torque sensor resolution [N·m per count, output side].
    """

    counts_per_rev: int
    gear_ratio: float
    rated_torque_nm: float
    max_torque_permille: int
    sensor_unit_nm: float = 1e-4

    def __post_init__(self) -> None:
        if self.counts_per_rev < 1:
            raise ConfigError("can.counts_per_rev", f"must be >= 1, got {self.counts_per_rev}")
        if not (math.isfinite(self.rated_torque_nm) and self.rated_torque_nm > 0):
            raise ConfigError("can.rated_torque_nm", f"must be > 0 N·m, got {self.rated_torque_nm}")
        if not 1 <= self.max_torque_permille <= INT16[1]:
            raise ConfigError("can.rated_torque_nm", f"max torque {self.max_torque_permille} ‰ of rated is outside "
                              f"1..{INT16[1]}: the rated torque does not fit the joint's effort limit")

    @classmethod
    def for_module(cls, module, rated_torque_nm: float | None = None, sensor_unit_nm: float = 1e-4) -> "DriveScaling":
        """From a robot-description module: encoder from ``sensors.encoder_resolution``, γ, effort limit.

        ``rated_torque_nm`` default: the effort limit over 3γ in whole mN·m (peak = 3 × rated, the usual
        servo-motor overload, so 0x6072 ≈ 3000 ‰ is the joint's effort limit).
        """
        res = float(module.sensors.encoder_resolution)
        if res <= 0:
            raise ConfigError("sensors.encoder_resolution", "a CiA 402 drive needs an encoder resolution > 0")
        gear = float(module.gear_ratio)
        if rated_torque_nm is None:  # a whole mN·m, as 0x6076 holds it
            rated = max(1.0, round(1000.0 * module.effort_limit / (3.0 * gear))) / 1000.0
        else:
            rated = float(rated_torque_nm)
        max_pm = math.ceil(1000.0 * module.effort_limit / (gear * rated) - 1e-9)
        return cls(int(round(2 * math.pi / res)), gear, rated, max_pm, sensor_unit_nm)

    # ------------------------------------------------------------------ resolutions
    @property
    def rad_per_count(self) -> float:
        return 2 * math.pi / self.counts_per_rev

    @property
    def nm_per_permille(self) -> float:
        """Joint-output torque of one ‰ [N·m]."""
        return self.gear_ratio * self.rated_torque_nm / 1000.0

    # ------------------------------------------------------------------ drive → SI
    def position(self, counts: int) -> float:
        return counts * self.rad_per_count

    def velocity(self, counts_per_s: int) -> float:
        return counts_per_s * self.rad_per_count

    def torque(self, permille: int) -> float:
        return permille * self.nm_per_permille

    def sensor(self, raw: int) -> float:
        return raw * self.sensor_unit_nm

    # ------------------------------------------------------------------ SI → drive
    @staticmethod
    def _count(value: float, unit: float, bounds: tuple[int, int], what: str) -> int:
        if not math.isfinite(value):
            raise ProtocolError(f"{what} = {value!r}: not finite")
        return int(min(max(round(value / unit), bounds[0]), bounds[1]))

    def position_counts(self, rad: float) -> int:
        return self._count(rad, self.rad_per_count, INT32, "position")

    def velocity_counts(self, rad_s: float) -> int:
        return self._count(rad_s, self.rad_per_count, INT32, "velocity")

    def sensor_counts(self, nm: float) -> int:
        return self._count(nm, self.sensor_unit_nm, INT32, "joint torque")

    def permille(self, nm: float) -> int:
        """Target torque [‰] for a joint-output torque [N·m], rounded toward zero (so the quantised torque
        never exceeds the supervisor's limit; error < 1 ‰) and clipped to ±0x6072; NaN/inf raise ProtocolError."""
        if not math.isfinite(nm):
            raise ProtocolError(f"target torque = {nm!r}: not finite")
        lim = self.max_torque_permille
        return int(min(max(math.trunc(nm / self.nm_per_permille * (1 + 1e-12)), -lim), lim))
