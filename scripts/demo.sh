#!/usr/bin/env bash
# The main job (README): set up, then the nominal emulated handshake as the ROS 2 node graph
# (sim_bridge, intention_estimator, one joint_<i>_controller per joint composed in one process,
# the recorder in its own; `--per-process` for one process per node; rclpy from PyPI, lockstep
# so the result does not depend on the machine's load),
# in a private network namespace. No hardware, no ROS install. Prints the metrics table and
# where the bag and the figures went. Extra arguments go to `mrm launch`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
out="runs/nominal_$(date -u +%Y%m%dT%H%M%SZ)"
# --report: the figures and the page from the series the metrics were computed on (the bag read once)
bash scripts/in_netns.sh .venv/bin/mrm launch nominal --lockstep --report --out "$out" "$@"
