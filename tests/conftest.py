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


GRAPH_RERUNS = 1
"""Reruns of a test that starts a graph of rclpy processes (``ros`` marker, or under tests/graph or
tests/view): their timing shares 2 cores with everything else on the machine, as ROS 2's own CI
retests its multi-process tests (``colcon test --retest-until-pass``). A rerun is reported (``R`` in
the progress line, "RERUN" with the first failure's reason in the summary): a flake to chase, not a
pass to forget; a test that fails twice fails. Nothing else is rerun."""

_GRAPH_DIRS = ("graph", "view")


def _starts_a_graph(item) -> bool:
    rel = Path(str(item.fspath)).resolve().relative_to(REPO / "tests").parts
    return "ros" in item.keywords or (len(rel) > 1 and rel[0] in _GRAPH_DIRS)


def pytest_collection_modifyitems(config, items):
    inside = in_private_netns()
    skip = pytest.mark.skip(reason="starts rclpy: run inside a private network namespace (bash scripts/in_netns.sh pytest ...)")
    for item in items:
        if not inside and "ros" in item.keywords:
            item.add_marker(skip)
        elif _starts_a_graph(item) and item.get_closest_marker("flaky") is None:
            item.add_marker(pytest.mark.flaky(reruns=GRAPH_RERUNS, reruns_delay=2))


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


_RERUN_REASONS: list[tuple[str, str, str]] = []
RERUN_REPORT_LINES = 120
"""Lines of a rerun test's first failure kept for the summary (its assertion message carries the graph's
log tail: where a process hung, which input a node lacked)."""


def pytest_runtest_logreport(report):
    """Keep why a rerun test failed first (its crash line and the end of its report): printed in the summary."""
    if report.outcome == "rerun":
        crash = getattr(report.longrepr, "reprcrash", None)
        line = crash.message.splitlines()[0][:300] if crash else str(report.longrepr)[:300]
        tail = "\n".join(str(report.longreprtext).splitlines()[-RERUN_REPORT_LINES:])
        _RERUN_REASONS.append((report.nodeid, line, tail))


def pytest_terminal_summary(terminalreporter):
    if _RERUN_REASONS:
        terminalreporter.section("first failures of rerun graph tests")
        for nodeid, why, tail in _RERUN_REASONS:
            terminalreporter.write_line(f"{nodeid}: {why}")
            for text in tail.splitlines():
                terminalreporter.write_line(f"    {text}")
