"""docs/scenarios.md documents every scenario key (it is the user's reference)."""

from __future__ import annotations

from pathlib import Path

from mrm_common.scenario import SCENARIO_SCHEMA

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"


def _keys(schema, prefix=""):
    for k, f in schema.items():
        if isinstance(f, dict):
            yield from _keys(f, prefix + k + ".")
        else:
            yield prefix + k


def test_every_key_is_documented():
    text = DOC.read_text()
    missing = [k for k in _keys(SCENARIO_SCHEMA) if f"`{k}`" not in text]
    assert not missing, f"docs/scenarios.md lacks: {missing}"
