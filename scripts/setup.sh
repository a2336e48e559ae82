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
$UV sync --frozen --python "${MRM_PYTHON:-3.11}" --quiet
echo "[mrm setup] ready: .venv/bin/mrm" >&2
