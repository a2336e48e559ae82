#!/usr/bin/env bash
# The test command (README, .ci/run): set up, then the whole suite inside a private
# network namespace. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec bash scripts/in_netns.sh .venv/bin/python -m pytest -q "$@"
