#!/usr/bin/env bash
# Set up a fresh machine: uv (from PyPI if missing) and the locked virtualenv at .venv/
# (rclpy + message packages from PyPI wheels, Pinocchio, python-can, mcap, rosbags, ...).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v uv >/dev/null 2>&1; then
  echo "[mrm setup] installing uv from PyPI" >&2
  python3 -m pip install --quiet --disable-pip-version-check uv
fi
UV=$(command -v uv || echo "python3 -m uv")
# Only the package registries are reachable: use an installed interpreter, never download one.
export UV_PYTHON_DOWNLOADS="${UV_PYTHON_DOWNLOADS:-never}"
echo "[mrm setup] uv sync --frozen (Python 3.11-3.13)" >&2
# --inexact: the ROS wheels carry colcon egg-info folders (e.g. rclpy-7.1.5.egg-info) that uv sees
# as extra distributions; an exact sync would "uninstall" them and delete rclpy's own files.
# --compile-bytecode: with PYTHONDONTWRITEBYTECODE set (as on these machines) nothing ever caches
# bytecode, and every process (each node, each test subprocess) recompiled ~600 modules at start:
# `import mrm_tools.cli` 2.0 s before, 0.8 s after (measured on the 2-core machine).
$UV sync --frozen --inexact --compile-bytecode --python "${MRM_PYTHON:-3.11}" --quiet
PYTHONDONTWRITEBYTECODE= .venv/bin/python -m compileall -q src >/dev/null || true
if ! .venv/bin/python -c "import rclpy, std_msgs.msg, pinocchio, can, mcap, rosbags" 2>/dev/null; then
  echo "[mrm setup] the environment is broken (an import failed); repairing with a full reinstall" >&2
  $UV sync --frozen --inexact --reinstall --python "${MRM_PYTHON:-3.11}" --quiet
fi
echo "[mrm setup] ready: .venv/bin/mrm" >&2
