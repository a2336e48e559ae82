#!/usr/bin/env bash
# Python 3.12 (the Jazzy interpreter) check: the same lock in a second venv (.venv312), then the
# ROS-free core suites. Skipped, with a message, where no Python 3.12 is installed.
set -euo pipefail
cd "$(dirname "$0")/.."
py=$(command -v python3.12 2>/dev/null || true)
[ -n "$py" ] && "$py" --version >/dev/null 2>&1 || py=$(ls -d /root/.pyenv/versions/3.12*/bin/python3.12 2>/dev/null | head -1)
if [ -z "$py" ] || ! "$py" --version >/dev/null 2>&1; then
  echo "[mrm] no Python 3.12 on this machine: 3.12 check skipped" >&2
  exit 0
fi
command -v uv >/dev/null 2>&1 || python3 -m pip install --quiet --disable-pip-version-check uv
UV_PYTHON_DOWNLOADS=never UV_PROJECT_ENVIRONMENT=.venv312 uv sync --frozen --inexact --compile-bytecode --python "$py" --quiet
exec bash scripts/in_netns.sh .venv312/bin/python -m pytest -q -p no:cacheprovider \
  tests/common tests/sim tests/control tests/bag tests/tools tests/safety
