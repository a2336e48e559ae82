"""Project-wide pytest setup.

Tests that start rclpy (marker ``ros``) only run inside a private network
namespace (``scripts/in_netns.sh``, which ``scripts/test.sh`` uses), so no DDS
packet can leave the host; elsewhere they are skipped with the reason.
Each such test gets its own random ``ROS_DOMAIN_ID``.
"""

from __future__ import annotations

import os
import random
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FASTDDS_PROFILE = REPO / "config" / "fastdds_localhost.xml"


def in_private_netns() -> bool:
    """True when running under scripts/in_netns.sh's private namespace."""
    return os.environ.get("MRM_IN_NETNS") == "1"


def pytest_collection_modifyitems(config, items):
    if in_private_netns():
        return
    skip = pytest.mark.skip(reason="starts rclpy: run inside a private network namespace (bash scripts/in_netns.sh pytest ...)")
    for item in items:
        if "ros" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def ros_env(monkeypatch) -> dict[str, str]:
    """Environment for rclpy processes: localhost-only discovery, loopback profile, random domain."""
    env = {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "FASTRTPS_DEFAULT_PROFILES_FILE": str(FASTDDS_PROFILE),
        "FASTDDS_DEFAULT_PROFILES_FILE": str(FASTDDS_PROFILE),
        "ROS_DOMAIN_ID": str(random.randint(1, 100)),
    }
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    return dict(os.environ)


@pytest.fixture
def variant():
    """variant(name, edit) -> RobotSpec: the shipped robot ``config/robots/<name>.yaml`` after ``edit(raw_dict)``."""
    import yaml

    from mrm_common.scenario import config_dir
    from mrm_description.robot_spec import robot_from_dict

    def make(name: str, edit=None):
        d = yaml.safe_load((config_dir() / "robots" / f"{name}.yaml").read_text())
        if edit is not None:
            edit(d)
        return robot_from_dict(d)

    return make
