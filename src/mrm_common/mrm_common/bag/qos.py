"""QoS profiles of recorded topics, in rosbag2's version-9 ``offered_qos_profiles`` form.

Presets (contract "Topics"): ``default`` = reliable, volatile, keep-last 10;
``transient_local`` = reliable, transient-local, keep-last 1 (estop, enable,
robot_description, run_info); ``best_effort`` = best-effort, volatile, keep-last 10;
``sensor_data`` = best-effort, volatile, keep-last 5 (rclpy's sensor profile).
Deadline, lifespan and liveliness lease are "infinite", written as Fast DDS
reports them to rosbag2 (sec 9223372036, nsec 854775807), liveliness automatic.
"""

from __future__ import annotations

from typing import Any

import yaml

from mrm_common.errors import BagError

INFINITE = {"sec": 9223372036, "nsec": 854775807}
PRESETS: dict[str, tuple[str, str, int]] = {
    # name: (reliability, durability, depth)
    "default": ("reliable", "volatile", 10),
    "transient_local": ("reliable", "transient_local", 1),
    "best_effort": ("best_effort", "volatile", 10),
    "sensor_data": ("best_effort", "volatile", 5),
}


def qos_profile(preset: str, depth: int | None = None) -> dict[str, Any]:
    """One QoS profile dict (rosbag2 v9 keys and string values) for a preset name."""
    if preset not in PRESETS:
        raise BagError(f"unknown QoS preset {preset!r}; allowed: {', '.join(PRESETS)}")
    reliability, durability, default_depth = PRESETS[preset]
    if depth is not None and (not isinstance(depth, int) or depth < 1):
        raise BagError(f"QoS depth must be a positive integer, got {depth!r}")
    return {
        "history": "keep_last",
        "depth": default_depth if depth is None else depth,
        "reliability": reliability,
        "durability": durability,
        "deadline": dict(INFINITE),
        "lifespan": dict(INFINITE),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(INFINITE),
        "avoid_ros_namespace_conventions": False,
    }


def qos_yaml(profiles: list[dict[str, Any]]) -> str:
    """The profiles as the YAML string stored in MCAP channel metadata."""
    return yaml.safe_dump(profiles, sort_keys=False, default_flow_style=False).strip()
