"""The ``run_info`` record (contract): YAML with scenario, parameters, seed, initial weights, versions.

Published latched on ``/mrm/run_info`` by the launcher and stored in every bag,
so a bag alone is enough to re-run or regress it (``mrm replay --regress``).
"""

from __future__ import annotations

import datetime as _dt
import importlib.util
import platform
from importlib import metadata
from typing import Any

import numpy as np
import yaml

from mrm_common.scenario import Scenario

_PACKAGES = ("mrm_common", "mrm_description", "mrm_sim", "mrm_control", "mrm_hw_bridge", "mrm_tools", "mrm_bringup",
             "numpy", "pin", "python-can", "cantools", "mcap", "rosbags")


def versions() -> dict[str, str]:
    """Installed versions of mrm and the libraries that shape a run's numbers."""
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    if importlib.util.find_spec("rclpy") is not None:   # located, not imported: run_info stays ROS-free
        out["rclpy"] = metadata.version("ros-jazzy-rclpy") if _has("ros-jazzy-rclpy") else "system"
    return out


def _has(dist: str) -> bool:
    try:
        metadata.version(dist)
        return True
    except metadata.PackageNotFoundError:
        return False


def initial_weights(players: list) -> dict[str, list[float]]:
    """Critic weights of every player that has one, before the run."""
    out = {}
    for p in players:
        critic = getattr(p, "critic", None)
        if critic is None:
            continue
        w = getattr(p, "weights", None)  # everything the player learns (critic, actor, identifier)
        if w is None:
            w = list(critic.w) + list(getattr(p, "actor", []) or [])
        out[f"joint_{p.joint_index}"] = [float(x) for x in np.asarray(w, dtype=float).ravel()]
    return out


def make_run_info(scenario: Scenario, players: list, mode: str, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """The run_info mapping (``mode``: ``sim``, ``graph-lockstep``, ``graph-realtime``, ``can-bench``)."""
    info: dict[str, Any] = {
        "mode": mode,
        "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "scenario_file": str(scenario.path) if scenario.path else None,
        "scenario": scenario.data,
        "seed": scenario["seed"],
        "controller": scenario["controller"]["name"],
        "initial_weights": initial_weights(players),
        "versions": versions(),
    }
    if extra:
        info.update(extra)
    return info


def run_info_yaml(info: dict[str, Any]) -> str:
    """Serialise run_info as YAML (what the topic and the bag carry)."""
    return yaml.safe_dump(info, sort_keys=False, allow_unicode=True)
