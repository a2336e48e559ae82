"""The shipped URDF files: ``src/mrm_description/urdf/<robot>.urdf``, one per ``config/robots/<robot>.yaml``.

They are generated from the robot files (:func:`mrm_description.urdf.spec_to_urdf`, the same URDF
the launch files give robot_state_publisher) and kept in the repository, so a colcon build installs
them as plain data (``setup.py`` data_files → ``share/mrm_description/urdf/``) without running mrm
code at build time, for tools that take a URDF file (RViz, ``ros2_control``, MoveIt's setup
assistant, ``check_urdf``). After changing a robot file, regenerate them::

    python -m mrm_description.urdf_files          # rewrite src/mrm_description/urdf/*.urdf
    python -m mrm_description.urdf_files --check  # exit 1 if one is stale (a test does this)

:func:`urdf_file` finds a robot's file: in the source checkout, else in the installed share folder
(through the ament index, as ``mrm_common.scenario.config_dir`` finds ``config/``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mrm_common.errors import ConfigError
from mrm_common.scenario import config_dir, package_share_dir
from mrm_description.robot_spec import load_robot

PACKAGE = "mrm_description"
SOURCE_URDF_DIR = Path(__file__).resolve().parents[1] / "urdf"
"""``src/mrm_description/urdf`` (the shipped files; setup.py installs them)."""


def generated_urdfs() -> dict[str, str]:
    """``{robot name: URDF}`` for every ``config/robots/*.yaml``, as generated now."""
    return {p.stem: load_robot(p).to_urdf() for p in sorted((config_dir() / "robots").glob("*.yaml"))}


def write_urdfs(out_dir: Path = SOURCE_URDF_DIR) -> list[Path]:
    """Write ``<robot>.urdf`` for every robot file into ``out_dir``; returns the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, urdf in generated_urdfs().items():
        path = out_dir / f"{name}.urdf"
        path.write_text(urdf, encoding="utf-8")
        paths.append(path)
    return paths


def stale_urdfs(directory: Path = SOURCE_URDF_DIR) -> list[str]:
    """Robots whose file in ``directory`` is missing or differs from the generated URDF; plus files of
    robots that no longer exist."""
    want = generated_urdfs()
    stale = [n for n, u in want.items() if not (directory / f"{n}.urdf").is_file()
             or (directory / f"{n}.urdf").read_text(encoding="utf-8") != u]
    return stale + sorted(p.stem for p in directory.glob("*.urdf") if p.stem not in want)


def installed_urdf_dir() -> Path | None:
    """``share/mrm_description/urdf`` of a colcon install (ament index), or None."""
    share = package_share_dir(PACKAGE)
    return share / "urdf" if share is not None and (share / "urdf").is_dir() else None


def urdf_file(robot: str) -> Path:
    """The URDF file of robot ``robot`` (e.g. ``planar2``): the source checkout's, else the installed one.

    Raises:
        ConfigError: no such file in either place.
    """
    dirs = [d for d in (SOURCE_URDF_DIR, installed_urdf_dir()) if d is not None and d.is_dir()]
    for d in dirs:
        if (d / f"{robot}.urdf").is_file():
            return d / f"{robot}.urdf"
    raise ConfigError("robot", f"no URDF file for {robot!r} (looked in {', '.join(map(str, dirs)) or 'nowhere'}; "
                               "python -m mrm_description.urdf_files writes them)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Write (or --check) src/mrm_description/urdf/<robot>.urdf.")
    ap.add_argument("--check", action="store_true", help="only report stale files (exit 1 if any)")
    ap.add_argument("--out", type=Path, default=SOURCE_URDF_DIR, help="directory (default: the shipped one)")
    a = ap.parse_args(argv)
    if a.check:
        stale = stale_urdfs(a.out)
        for name in stale:
            print(f"stale: {a.out / (name + '.urdf')} (run python -m mrm_description.urdf_files)", file=sys.stderr)
        return 1 if stale else 0
    for p in write_urdfs(a.out):
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
