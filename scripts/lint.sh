#!/usr/bin/env bash
# Static checks of all of src/ (.ci/run): ruff (rules in pyproject.toml [tool.ruff]) and mypy
# ([tool.mypy]). mypy came to an existing code base: findings older than the checker are listed in
# .ci/mypy-baseline.txt and fail nothing; every NEW finding fails. Fixing one: remove its line
# (`.venv/bin/mypy | .venv/bin/mypy-baseline sync --baseline-path .ci/mypy-baseline.txt` rewrites it).
set -euo pipefail
cd "$(dirname "$0")/.."
echo "[mrm lint] ruff check src" >&2
.venv/bin/ruff check src
echo "[mrm lint] mypy src (new findings against .ci/mypy-baseline.txt)" >&2
{ .venv/bin/mypy --no-error-summary --hide-error-context 2>&1 || true; } | \
  .venv/bin/mypy-baseline filter --baseline-path .ci/mypy-baseline.txt --no-colors --hide-stats
