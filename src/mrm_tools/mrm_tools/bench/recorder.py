"""``mrm bench`` section ``recorder``: p99 sensor → command latency of the real-time graph at
500 Hz with the recorder off and on (the recorder must not slow the control loop). Runs with
SCHED_FIFO where permitted: with normal scheduling on a busy machine the other work's noise
is larger than the recorder's effect."""

from __future__ import annotations

from mrm_tools.bench.graph import RT_PRIORITY, row, rt_permitted, run_graph


def run(quick: bool = False) -> list[dict]:
    seconds = 3.0 if quick else 10.0
    prio = RT_PRIORITY if rt_permitted() else 0
    sched = f"SCHED_FIFO {prio}" if prio else "normal scheduling"
    rows = []
    for record in (False, True):
        r = run_graph("rate500", seconds, record, rt_priority=prio)
        rows.append(row("recorder", f"500 Hz, recorder {'on' if record else 'off'}, {sched}", 2.0, r))
    return rows
