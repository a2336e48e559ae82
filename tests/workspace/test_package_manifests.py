"""Each ament_python package's package.xml names the ROS packages its code imports (rosdep keys)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").is_file())
ROS_IMPORT = re.compile(r"^\s*(?:from|import)\s+(rclpy|[a-z_]+_msgs|mrm_[a-z_]+)\b", re.M)
# Python modules whose rosdep key differs from the import name.
# (mcap has none: docs/rosdep_keys.yaml)
ROSDEP_KEY = {"pinocchio": "pinocchio", "can": "python3-can", "cantools": "python3-cantools-pip",
              "yaml": "python3-yaml", "numpy": "python3-numpy"}


def _depends(pkg: str) -> set[str]:
    root = ET.parse(SRC / pkg / "package.xml").getroot()
    assert root.get("format") == "3", f"{pkg}: package.xml must be format 3"
    return {e.text for tag in ("depend", "exec_depend") for e in root.iter(tag)}


def _imports(pkg: str) -> set[str]:
    found: set[str] = set()
    for py in (SRC / pkg / pkg).rglob("*.py"):
        found |= set(ROS_IMPORT.findall(py.read_text()))
    return found - {pkg}


@pytest.mark.parametrize("pkg", PACKAGES)
def test_ros_imports_are_declared(pkg: str):
    missing = sorted(_imports(pkg) - _depends(pkg))
    assert not missing, f"src/{pkg}/package.xml lacks <exec_depend> for {missing}"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_layout_is_ament_python(pkg: str):
    d = SRC / pkg
    for f in ("setup.py", "setup.cfg", f"resource/{pkg}", f"{pkg}/__init__.py"):
        assert (d / f).exists(), f"{pkg}: missing {f}"
    root = ET.parse(d / "package.xml").getroot()
    assert root.findtext("name") == pkg
    assert root.find("export/build_type").text == "ament_python"
