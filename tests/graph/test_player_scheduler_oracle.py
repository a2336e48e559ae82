"""PlayerScheduler (real time) against a brute-force oracle: the same ticks, inputs and counters for random
arrival orders, gaps, repeats and late inputs. The scheduler keeps each stream's newest stamp on arrival
instead of scanning its buffer; the oracle scans every buffer on every question, as the module docstring
states the rules."""

from __future__ import annotations

import random
from collections import deque

import numpy as np
import pytest

from mrm_common.signals import IntentionSample, JointMeasurement, PlayerState
from mrm_control.nodes.player_core import PlayerScheduler, skip_late

T = 1_000_000


class OracleScheduler:
    """The real-time rules, by scanning (no incremental state but the buffers, prev_stamp and the tick log)."""

    def __init__(self, neighbours, alive_ticks, intention_lag, keep=4):
        self.neighbours, self.alive, self.lag, self.keep = tuple(neighbours), alive_ticks, intention_lag, keep
        self.meas, self.intent, self.states = {}, {}, {j: {} for j in neighbours}
        self.prev = None
        self.ticks = deque(maxlen=max(1, alive_ticks or 1))
        self.waiting = None
        self.waited = self.ended = 0

    def _add(self, buf, s):
        buf[s.stamp_ns] = s
        while len(buf) > self.keep:
            del buf[min(buf)]

    def awaits(self, stamp):
        if self.alive is None or any(t > stamp for t in self.meas):
            return False
        if self.prev is None:
            return self.lag == 0 and stamp not in self.intent
        oldest, young = self.ticks[0], len(self.ticks) < self.alive
        due_intent = stamp if self.lag == 0 else self.prev
        for due, buf in [(due_intent, self.intent)] + [(self.prev, b) for b in self.states.values()]:
            newest = max(buf, default=None)
            if newest is None:
                if young:
                    return True
            elif due > newest >= oldest:
                return True
        return False

    def ready(self, now, late_ns):
        out = []
        while self.meas:
            stamp = min(self.meas)
            if self.prev is not None and stamp <= self.prev:
                del self.meas[stamp]
                continue
            newer = sum(1 for t in self.meas if t > stamp)
            late = skip_late(stamp, now, late_ns, newer)
            if not late and not newer and self.awaits(stamp):
                if self.waiting != stamp:
                    self.waiting, self.waited = stamp, self.waited + 1
                return out
            if self.waiting == stamp and newer:
                self.ended += 1
            bound = stamp + (1 if self.lag == 0 else 0)
            older = [t for t in self.intent if t < bound]
            intent = self.intent[max(older)] if older else None
            states = {j: b[max(t for t in b if t < stamp)] for j, b in self.states.items() if any(t < stamp for t in b)}
            m = self.meas.pop(stamp)
            self.prev = stamp
            self.ticks.append(stamp)
            if not late:
                out.append((m, intent, states))
        return out


@pytest.mark.parametrize("seed", range(12))
def test_real_time_scheduler_equals_the_oracle(seed):
    rng = random.Random(seed)
    neighbours = (1, 3) if seed % 2 else (2,)
    lag, alive = seed % 3 == 0 and 1 or 0, rng.choice([None, 2, 3, 5])
    fast = PlayerScheduler(neighbours, False, alive_ticks=alive, intention_lag=lag)
    ref = OracleScheduler(neighbours, alive, lag)
    late_ns = rng.choice([None, 3 * T])
    events = []
    for k in range(300):
        events.append((k + rng.random() * 0.5, "m", k))
        if rng.random() > 0.1:           # the estimator skips a tick now and then
            events.append((k + rng.random() * 3, "i", k))
        for j in neighbours:
            if rng.random() > 0.05:
                events.append((k + rng.random() * 2 + (20 if rng.random() < 0.01 else 0), "s", (j, k)))
        if rng.random() < 0.02:          # a repeated joint_states
            events.append((k + 1.5, "m", k))
    events.sort()
    z = np.zeros(2)
    for when, kind, what in events:
        if kind == "m":
            m = JointMeasurement(what * T, 0.0, 0.0, 0.0)
            fast.add_measurement(m)
            ref._add(ref.meas, m)
        elif kind == "i":
            s = IntentionSample(what * T, z, z, z, np.zeros(3))
            fast.add_intention(s)
            ref._add(ref.intent, s)
        else:
            j, k = what
            p = PlayerState(k * T, j, 0.0, 0.0, 0.0, float(k))
            fast.add_state(p)
            ref._add(ref.states[j], p)
        now = int(when * T)
        got, want = fast.ready(now, late_ns), ref.ready(now, late_ns)
        assert [(m.stamp_ns, i and i.stamp_ns, {j: s.stamp_ns for j, s in nb.items()}) for m, i, nb in got] == \
               [(m.stamp_ns, i and i.stamp_ns, {j: s.stamp_ns for j, s in nb.items()}) for m, i, nb in want]
    assert (fast.waited_ticks, fast.wait_ended_by_newer) == (ref.waited, ref.ended)
    assert fast.waited_ticks > 0 or alive is None
