"""When a player may compute tick k, ROS-free: buffers by stamp (contract "The cycle").

Lockstep: tick k needs ``joint_states``(k), ``intention``(k−1) and every neighbour's
``player_state``(k−1), where k−1 is the previous tick this player computed; its first tick
uses no intention and no neighbour states (as the in-process run at k = 0). Real time: a
tick is computed as soon as ``joint_states``(k) arrives, with the newest intention and
neighbour states older than t_k (missing ones are simply absent).

Real time, a player (or the estimator) that fell behind catches up (:func:`skip_late`): a tick
older than the lateness bound is skipped. The bound is the bridge's command lifetime: within
it an answer is still applied (held), and a late answer is always a better torque than the even
older command the bridge would hold instead; past it the bridge refuses the answer (``stale``),
so computing it is wasted time a player that fell behind does not have.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

from mrm_common.signals import IntentionSample, JointMeasurement, PlayerState


def skip_late(stamp_ns: int, now_ns: int, late_ns: float | None) -> bool:
    """True when the tick stamped ``stamp_ns`` is to be skipped at ``now_ns`` [ns, the run clock]:
    it is older than ``late_ns`` [ns] (None: never late, lockstep)."""
    return late_ns is not None and now_ns - stamp_ns > late_ns


class PlayerScheduler:
    """Buffers the inputs of one player and releases ready ticks in order.

    Args:
        neighbours: the joints whose player_state the player reads.
        lockstep: wait for exact k−1 inputs (True) or use the newest (False).
        keep: how many stamps of each input to keep (default: 64 in lockstep, where a tick waits for
            exact stamps; 4 in real time, where only the newest inputs older than the tick count).
    """

    def __init__(self, neighbours: tuple[int, ...], lockstep: bool, keep: int | None = None) -> None:
        self.neighbours = tuple(neighbours)
        self.lockstep = lockstep
        self.keep = keep if keep is not None else (64 if lockstep else 4)
        self.prev_stamp: int | None = None
        self._meas: dict[int, JointMeasurement] = {}
        self._intent: dict[int, IntentionSample] = {}
        self._states: dict[int, dict[int, PlayerState]] = {j: {} for j in self.neighbours}

    def add_measurement(self, m: JointMeasurement) -> None:
        self._meas[m.stamp_ns] = m
        self._prune(self._meas)

    def add_intention(self, s: IntentionSample) -> None:
        self._intent[s.stamp_ns] = s
        self._prune(self._intent)

    def add_state(self, s: PlayerState) -> None:
        buf = self._states.get(s.joint_index)
        if buf is not None:
            buf[s.stamp_ns] = s
            self._prune(buf)

    def _prune(self, buf: dict) -> None:
        while len(buf) > self.keep:
            del buf[min(buf)]

    def ready(self, now_ns: int = 0, late_ns: float | None = None, on_late: Callable[[], None] | None = None,
              ) -> Iterator[tuple[JointMeasurement, IntentionSample | None, dict[int, PlayerState]]]:
        """Yield every tick that can be computed now, oldest first (each exactly once).

        Real time with ``late_ns``: a tick older than ``late_ns`` at ``now_ns`` [ns] is skipped
        (``on_late`` is called for it), see :func:`skip_late`.
        """
        while self._meas:
            stamp = min(self._meas)
            if self.prev_stamp is not None and stamp <= self.prev_stamp:
                del self._meas[stamp]
                continue
            if self.lockstep:
                got = self._inputs_lockstep()
                if got is None:
                    return
            else:
                got = self._inputs_newest(stamp)
            m = self._meas.pop(stamp)
            self.prev_stamp = stamp
            if not self.lockstep and skip_late(stamp, now_ns, late_ns):
                if on_late is not None:
                    on_late()
                continue
            yield m, got[0], got[1]

    def _inputs_lockstep(self):
        prev = self.prev_stamp
        if prev is None:
            return None, {}
        intent = self._intent.get(prev)
        if intent is None:
            return None
        states = {}
        for j in self.neighbours:
            s = self._states[j].get(prev)
            if s is None:
                return None
            states[j] = s
        return intent, states

    def _inputs_newest(self, stamp: int):
        older = [t for t in self._intent if t < stamp]
        intent = self._intent[max(older)] if older else None
        states = {}
        for j, buf in self._states.items():
            ts = [t for t in buf if t < stamp]
            if ts:
                states[j] = buf[max(ts)]
        return intent, states


class NewRunDetector:
    """Recognises a bridge that started a new run (restarted: new stamp origin, or stamps from 0
    again): ``needed`` consecutive rejected ``joint_states`` stamps, each a whole number of periods
    after the previous (one, or more where an emulator slipped or waited). A single stale or
    off-grid message never qualifies.
    """

    def __init__(self, period_ns: int, needed: int = 3) -> None:
        self.period_ns = period_ns
        self.needed = needed
        self._last: int | None = None
        self._count = 0

    def rejected(self, stamp_ns: int) -> bool:
        """Note a rejected stamp; True when it completes a new run's sequence."""
        step = stamp_ns - self._last if self._last is not None else 0
        if step > 0 and step % self.period_ns == 0:
            self._count += 1
        else:
            self._count = 1
        self._last = stamp_ns
        if self._count >= self.needed:
            self.clear()
            return True
        return False

    def clear(self) -> None:
        self._last, self._count = None, 0
