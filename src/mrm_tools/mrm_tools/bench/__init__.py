"""Benchmarks behind ``mrm bench``.

Each module ``mrm_tools.bench.<section>`` has ``run(quick: bool = False) -> list[dict]``
returning rows such as ``{"section": "plant", "case": "...", "p50_us": 3.1, "p99_us": 4.0,
"note": "..."}``; any other keys become extra columns. ``SECTIONS`` is the order they run in.
"""

from __future__ import annotations

SECTIONS = ("plant", "bag", "control", "estimator", "lockstep", "graph", "can", "recorder", "replay", "realtime")
