"""Resolutions and ranges of the CAN signals (``config/can/mrm_modules.dbc``).

The plant's optional "DBC quantisation" and the DBC file share these numbers;
``tests/can`` checks that the DBC agrees with them.

Each entry: (resolution, minimum, maximum) in SI units.
"""

from __future__ import annotations

import math

POSITION = (1e-6, -8.388608, 8.388607)            # rad, signed 24 bit
VELOCITY = (2e-4, -6.5536, 6.5534)                # rad/s, signed 16 bit
JOINT_TORQUE = (1e-3, -32.768, 32.767)            # N·m (τ_s feedback), signed 16 bit
EFFORT_COMMAND = (1e-3, -32.768, 32.767)          # N·m, motor torque reflected to the output, signed 16 bit
FORCE = (1e-3, -32.768, 32.767)                   # N per axis, signed 16 bit


def quantise(value: float, scale: tuple[float, float, float]) -> float:
    """Round ``value`` to the signal's resolution and clip it to its range (NaN stays NaN)."""
    res, lo, hi = scale
    if math.isnan(value):
        return value
    return min(max(round(value / res) * res, lo), hi)
