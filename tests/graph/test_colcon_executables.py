"""The colcon-built executables (``install/<pkg>/lib/<pkg>/<exe>``) run the graph the way
``ros2 run`` starts them: build the workspace in a temp copy of ros2_ws, source its
``install/setup.bash`` and run a short lockstep graph from those executables."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from graph_support import PROBES, run_in_private_netns

REPO = Path(__file__).resolve().parents[2]
COLCON = Path(sys.executable).parent / "colcon"


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    if not COLCON.is_file():
        pytest.skip("colcon is not installed in this environment")
    ws = tmp_path_factory.mktemp("ros2_ws")
    (ws / "src").symlink_to(REPO / "src", target_is_directory=True)  # ros2_ws/src -> ../src, made absolute
    cp = subprocess.run([str(COLCON), "build", "--base-paths", "src"], cwd=ws, capture_output=True, text=True,
                        timeout=840)
    assert cp.returncode == 0, cp.stdout[-3000:] + cp.stderr[-3000:]
    return ws


@pytest.mark.timeout(900)  # the colcon build of 7 packages on a loaded 2-core machine
def test_colcon_install_has_every_contract_executable(workspace):
    for pkg, exe in (("mrm_sim", "sim_bridge"), ("mrm_control", "joint_controller"),
                     ("mrm_control", "intention_estimator"), ("mrm_control", "recorder"), ("mrm_tools", "mrm")):
        path = workspace / "install" / pkg / "lib" / pkg / exe
        assert path.is_file(), path
    for launch_file in ("mrm.launch.py", "can_hardware.launch.py", "can_bench.launch.py"):
        assert (workspace / "install" / "mrm_bringup" / "share" / "mrm_bringup" / "launch" / launch_file).is_file()
    urdf = workspace / "install" / "mrm_description" / "share" / "mrm_description" / "urdf"
    robots = sorted(f"{p.stem}.urdf" for p in (REPO / "config" / "robots").glob("*.yaml"))  # one per robot file
    assert "planar2.urdf" in robots and sorted(p.name for p in urdf.glob("*.urdf")) == robots
    config = workspace / "install" / "mrm_common" / "share" / "mrm_common" / "config"
    for rel in ("robots/planar2.yaml", "scenarios/nominal.yaml", "params/mrm.yaml", "can/mrm_modules.dbc",
                "fastdds_localhost.xml"):
        assert (config / rel).is_file(), rel


def test_graph_runs_from_the_colcon_executables(workspace, tmp_path):
    install = workspace / "install"
    out = tmp_path / "run"
    # as after `source install/setup.bash` (the PyPI ament_package leaves AMENT_PREFIX_PATH unset: set it),
    # from another working directory and without MRM_CONFIG_DIR: config/ comes from share/mrm_common/config
    where = tmp_path / "config_dir.txt"
    script = (f'source "{install}/setup.bash" && export AMENT_PREFIX_PATH="$COLCON_PREFIX_PATH_ALL" && '
              f'unset MRM_CONFIG_DIR && cd "{tmp_path}" && '
              f'"{sys.executable}" -c "from mrm_common.scenario import config_dir; print(config_dir())" > "{where}" && '
              f'exec "{sys.executable}" "{PROBES / "launch_plan.py"}" nominal "{out}" 0.2 lockstep "{install}"')
    prefixes = ":".join(str(p) for p in sorted(install.iterdir()) if p.is_dir())
    cp = run_in_private_netns(["bash", "-c", script.replace("$COLCON_PREFIX_PATH_ALL", prefixes)], timeout=180)
    assert cp.returncode == 0, cp.stdout[-4000:] + cp.stderr[-4000:]
    info = json.loads((out / "launch.json").read_text())
    for name, argv in info["argv"].items():
        assert argv[0].startswith(str(install)), (name, argv[0])
        assert "/lib/" in argv[0] and argv[1:3] == ["--ros-args", "-r"]
    assert all(code == 0 for code in info["exit_codes"].values()), info["exit_codes"]
    assert (out / "bag" / "metadata.yaml").is_file()
    assert Path(where.read_text().strip()) == install / "mrm_common" / "share" / "mrm_common" / "config"
    from mrm_common import topics
    from mrm_common.bag.series import read_series

    (urdf,) = read_series(out / "bag", [topics.ROBOT_DESCRIPTION.name])[topics.ROBOT_DESCRIPTION.name].values
    assert "<ros2_control" in urdf and urdf.count("<visual") >= urdf.count("<link ")
