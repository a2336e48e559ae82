"""mrm_description.urdf_files: the shipped URDFs are current, installed by setup.py, found through the ament index."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from mrm_common.errors import ConfigError
from mrm_common.scenario import config_dir
from mrm_description import urdf_files as uf
from mrm_description.robot_spec import load_robot

PKG = Path(uf.__file__).resolve().parents[1]


def test_shipped_urdfs_are_current_one_per_robot_file():
    robots = sorted(p.stem for p in (config_dir() / "robots").glob("*.yaml"))
    assert sorted(p.stem for p in uf.SOURCE_URDF_DIR.glob("*.urdf")) == robots
    assert uf.stale_urdfs() == [], "run: python -m mrm_description.urdf_files"
    for name in robots:  # the same URDF robot_state_publisher gets, with the ros2_control tag and visuals
        root = ET.parse(uf.SOURCE_URDF_DIR / f"{name}.urdf").getroot()
        assert root.get("name") == name and root.find("ros2_control") is not None
        assert all(link.find("visual") is not None for link in root.findall("link"))
        assert len([j for j in root.findall("joint") if j.get("type") == "revolute"]) == load_robot(name).n


def test_a_stale_or_orphan_file_is_reported(tmp_path):
    uf.write_urdfs(tmp_path)
    assert uf.stale_urdfs(tmp_path) == [] and uf.main(["--check", "--out", str(tmp_path)]) == 0
    (tmp_path / "planar2.urdf").write_text((tmp_path / "planar2.urdf").read_text().replace("planar2", "x"))
    (tmp_path / "gone.urdf").write_text("<robot/>")
    (tmp_path / "chain3.urdf").unlink()
    assert uf.stale_urdfs(tmp_path) == ["chain3", "planar2", "gone"]
    assert uf.main(["--check", "--out", str(tmp_path)]) == 1


def test_setup_installs_them_under_share():
    text = (PKG / "setup.py").read_text()
    assert "('share/mrm_description/urdf', sorted(glob('urdf/*.urdf')))" in text


def test_the_ament_index_finds_the_installed_files(tmp_path, monkeypatch):
    """A colcon install's layout: the ament index marker and share/mrm_description/urdf (package_share_dir,
    the lookup config_dir uses for share/mrm_common/config)."""
    marker = tmp_path / "share" / "ament_index" / "resource_index" / "packages" / "mrm_description"
    marker.parent.mkdir(parents=True)
    marker.write_text("")
    installed = tmp_path / "share" / "mrm_description" / "urdf"
    uf.write_urdfs(installed)
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    assert uf.installed_urdf_dir() == installed
    assert uf.urdf_file("planar2") == uf.SOURCE_URDF_DIR / "planar2.urdf"  # the checkout first, as config_dir
    monkeypatch.setattr(uf, "SOURCE_URDF_DIR", tmp_path / "no_checkout")
    assert uf.urdf_file("chain3") == installed / "chain3.urdf"
    with pytest.raises(ConfigError, match="no URDF file for 'nope'"):
        uf.urdf_file("nope")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "elsewhere"))
    assert uf.installed_urdf_dir() is None
