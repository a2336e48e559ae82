"""Two graphs in ONE ROS domain under two namespaces: each bag holds only its own topics.

Lockstep (paced by the data, so the test holds on a loaded machine); ``/clock`` and ``/diagnostics``
are global by contract (docs/graph.md "Namespaces"), everything else is the namespace's own.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from mrm_common import topics as T
from mrm_common.bag.series import read_series

pytestmark = [pytest.mark.ros, pytest.mark.slow]

MRM = Path(sys.executable).parent / "mrm"
GLOBAL = {T.DIAGNOSTICS.name, T.CLOCK.name}
JOINTS = {"/arm_a": 2, "/arm_b": 3}  # nominal (planar2) and chain3: the content tells the graphs apart


def test_two_namespaced_graphs_in_one_domain_do_not_cross_talk(tmp_path, ros_env):
    runs = {}
    for ns, scenario in (("/arm_a", "nominal"), ("/arm_b", "chain3")):
        out = tmp_path / ns.strip("/")
        argv = [str(MRM), "launch", scenario, "--duration", "1.0", "--out", str(out), "--namespace", ns,
                "--domain-id", ros_env["ROS_DOMAIN_ID"], "--lockstep"]
        runs[ns] = (out, subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                          env=ros_env))
    logs = {ns: p.communicate(timeout=280)[0] for ns, (_, p) in runs.items()}
    for ns, (_, p) in runs.items():
        assert p.returncode == 0, logs[ns][-3000:]
    for ns, (out, _) in runs.items():
        other = "/arm_b" if ns == "/arm_a" else "/arm_a"
        series = read_series(out / "bag")
        names = set(series)
        assert all(n.startswith(ns + "/") or n in GLOBAL for n in names), sorted(names)
        assert not any(n.startswith((other + "/", T.NAMESPACE + "/")) for n in names), sorted(names)
        expected = {t.name for t in T.contract_topics(JOINTS[ns], lockstep=True, namespace=ns)}
        assert names == expected, (sorted(expected - names), sorted(names - expected))
        js = series[T.JOINT_STATES.in_namespace(ns).name]
        assert len(js) > 10 and js.names == tuple(f"joint_{i}" for i in range(1, JOINTS[ns] + 1))
        for i in range(1, 4):
            cmd = series.get(T.EFFORT_COMMAND.for_joint(i).in_namespace(ns).name)
            assert (cmd is not None and len(cmd) > 10) == (i <= JOINTS[ns]), (ns, i)
        urdf = series[T.ROBOT_DESCRIPTION.in_namespace(ns).name].values[-1]
        assert f'name="joint_{JOINTS[ns]}"' in urdf and f'name="joint_{JOINTS[ns] + 1}"' not in urdf
        diag = series[T.DIAGNOSTICS.name].values  # global: its statuses carry the node's namespace
        assert any(st.hardware_id.startswith(ns + "/") for arr in diag for st in arr.status)
        assert (out / "metrics.json").is_file()  # the namespaced bag reads back into the metrics
