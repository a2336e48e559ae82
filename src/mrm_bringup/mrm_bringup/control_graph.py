"""``control_graph``: the control cycle's nodes composed in one process, like a ROS 2 component container.

    ros2 run mrm_bringup control_graph [--bridge sim|can] [--nodes a,b,…] --ros-args --params-file P

Builds the nodes of :mod:`mrm_bringup.graph_description` (default: the bridge, every
``joint_<i>_controller`` of the scenario's robot and the ``intention_estimator``) — the same
classes, names, parameters, topics and QoS as one process per node — under one executor,
with the in-process hand-over of :mod:`mrm_common.ros.intra_process`: the cycle's data goes
from node to node inside the process; DDS carries only what subscribers outside need (recorder,
observers). The bridge in here takes ``effort_command`` only from its in-process controllers.
The process ends when the bridge has run the scenario (its exit code), or when any node stops
with an error (that code).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable
from functools import partial

from mrm_bringup.graph_description import COMPOSED_PROCESS, ROLE_BRIDGE, describe_graph
from mrm_common.errors import MrmError
from mrm_common.ros.intra_process import load_component
from mrm_common.ros.node import MrmNode, run_nodes
from mrm_common.ros.scenario_select import node_scenario
from mrm_description.robot_spec import load_robot


def _factory(path: str):
    mod, cls = path.split(":")
    return getattr(importlib.import_module(mod), cls)


def _common_params(argv: list[str]) -> dict:
    """The ``/**`` parameters of the ``--params-file`` files."""
    import yaml

    files = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--params-file"]
    common: dict = {}
    for f in files:
        data = yaml.safe_load(open(f, encoding="utf-8")) or {}
        common.update((data.get("/**") or {}).get("ros__parameters", {}))
    return common


def _joints_from_params(argv: list[str]) -> int:
    """The robot's module count from the ``--params-file`` scenario (when ``--nodes`` is not given)."""
    common = _common_params(argv)
    sc = node_scenario(common.get("scenario", "nominal"), common.get("controller", ""), int(common.get("seed", -1)),
                       float(common.get("duration", 0.0)), robot=common.get("robot", ""))
    return load_robot(sc.robot_path).n


def parse(argv: list[str]) -> tuple[argparse.Namespace, list[str]]:
    """Own options before ``--ros-args``; the rest goes to rclpy."""
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    ap = argparse.ArgumentParser(prog=COMPOSED_PROCESS, description=__doc__.splitlines()[0])
    ap.add_argument("--bridge", choices=("sim", "can"), default="sim")
    ap.add_argument("--nodes", default="", help="comma-separated node names (default: the whole cycle)")
    return ap.parse_args(argv[1:cut]), [argv[0], *argv[cut:]]


def main(args: list[str] | None = None) -> None:
    """Entry point (``ros2 run mrm_bringup control_graph``)."""
    argv = list(sys.argv if args is None else args)
    opts, ros_argv = parse(argv)
    try:
        names = [x for x in opts.nodes.split(",") if x]
        joints = [int(x.split("_")[1]) for x in names if x.startswith("joint_") and x.endswith("_controller")]
        n = max(joints) if joints else _joints_from_params(ros_argv)
        desc = describe_graph(n, bridge=opts.bridge, record=False, composed=True)
        specs = [desc.node(x) for x in names] if names else list(desc.composed_nodes)
    except (KeyError, ValueError, OSError, MrmError) as exc:
        print(f"[{COMPOSED_PROCESS}] error: {exc}", file=sys.stderr, flush=True)
        sys.exit(2)
    specs.sort(key=lambda s: s.role != ROLE_BRIDGE)  # the bridge first: it is closed first (torque off)
    factories: list[Callable[[], MrmNode]] = [partial(load_component, _factory(s.factory), s.name) for s in specs]
    bridge = specs[0] if specs and specs[0].role == ROLE_BRIDGE else None

    def stop_when(nodes) -> int | None:
        for nd in nodes:
            if nd.exit_code is not None and (nd.exit_code != 0 or bridge is None or nd.get_name() == bridge.name):
                return nd.exit_code
        return None

    sys.exit(run_nodes(factories, ros_argv, COMPOSED_PROCESS, composed=True, stop_when=stop_when))


if __name__ == "__main__":
    main()
