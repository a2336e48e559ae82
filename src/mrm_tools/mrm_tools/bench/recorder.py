"""``mrm bench`` section ``recorder``: p99 sensor → command latency of the real-time graph at
500 Hz with the recorder off and on (the recorder must not slow the control loop)."""

from __future__ import annotations

from mrm_tools.bench.graph import row, run_graph


def run(quick: bool = False) -> list[dict]:
    seconds = 3.0 if quick else 10.0
    rows = []
    for record in (False, True):
        r = row("recorder", f"500 Hz, recorder {'on' if record else 'off'}", 2.0, run_graph("rate500", seconds, record))
        rows.append(r)
    return rows
