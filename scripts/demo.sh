#!/usr/bin/env bash
# The main job (README): set up, then the nominal emulated handshake with no hardware and
# no ROS install; prints the metrics table and where the bag and figures went.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec bash scripts/in_netns.sh .venv/bin/mrm sim nominal --out runs/nominal "$@"
