"""Every package.xml dependency is a rosdep key of docs/rosdep_keys.yaml (taken from ros/rosdistro)
or a package of this workspace, and every Python import has its key (mcap: no key, said so)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / "src"
KEYS = yaml.safe_load((REPO / "docs" / "rosdep_keys.yaml").read_text())
PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").is_file())
DEP_TAGS = ("depend", "exec_depend", "build_depend", "build_export_depend", "test_depend", "buildtool_depend")


def _deps(pkg: str) -> set[str]:
    root = ET.parse(SRC / pkg / "package.xml").getroot()
    return {e.text.strip() for tag in DEP_TAGS for e in root.iter(tag)}


def test_the_list_names_its_source():
    assert len(KEYS["snapshot"]) == 40
    assert set(KEYS["keys"].values()) <= {"rosdep/python.yaml", "rosdep/base.yaml", "jazzy/distribution.yaml"}
    assert set(KEYS["workspace"]) == set(PACKAGES)


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_key_resolves(pkg: str):
    unknown = sorted(_deps(pkg) - set(KEYS["keys"]) - set(KEYS["workspace"]))
    assert not unknown, f"src/{pkg}/package.xml: not rosdep keys (docs/rosdep_keys.yaml): {unknown}"


def test_a_dependency_without_a_key_is_said_so_in_package_xml():
    for module in KEYS["no_key"]:
        users = [p for p in PACKAGES if any(f"import {module}" in f.read_text() or f"from {module}" in f.read_text()
                                            for f in (SRC / p / p).rglob("*.py"))]
        for pkg in users:
            text = (SRC / pkg / "package.xml").read_text()
            assert re.search(rf"<!--[^>]*\b{module}[^>]*no rosdep key", text), (pkg, module)
            assert f"<exec_depend>python3-{module}</exec_depend>" not in text, pkg
