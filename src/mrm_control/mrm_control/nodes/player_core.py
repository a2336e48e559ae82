"""When a player may compute tick k, ROS-free: buffers by stamp (contract "The cycle").

Lockstep: tick k needs ``joint_states``(k), ``intention``(k) (``intention_lag`` 0, the default;
``intention``(k−1) with 1) and every neighbour's ``player_state``(k−1), where k−1 is the previous
tick this player computed; its first tick uses no neighbour states (and, with lag 1, no intention),
as the in-process run at k = 0. Real time: a tick is computed with the newest intention at or before
t_k (lag 0; before t_k with lag 1) and the newest neighbour states older than t_k (missing ones are
simply absent) once those the tick is due are in, or are not coming: a *bounded
wait* (:meth:`PlayerScheduler.awaits_inputs`). It ends when they arrive, when a newer
``joint_states`` arrives (the tick is then a period late), or at once for an input whose
newest sample is more ticks old than the lateness bound in periods (its node is dead or that
far behind; one never heard from is waited for during the first that many ticks). Why:
the intention loop (force → q̂ → players → force) is delay-sensitive — a q̂ a few periods
late made it ring up to a compliant stop (separate processes on a loaded machine: q̂
reached the players 4 ms late at 1 kHz); waiting keeps the lockstep's delays, and the
emulator's command wait (:mod:`mrm_common.command_wait`) then slows the run instead.

Real time, a player (or the estimator) that fell behind catches up (:func:`skip_late`): a tick
older than the lateness bound is skipped when newer ones are in (:data:`CATCH_UP_NEWER`). The bound is the bridge's command lifetime: within
it an answer is still applied (held), and a late answer is always a better torque than the even
older command the bridge would hold instead; past it the bridge refuses the answer (``stale``),
so computing it is wasted time a player that fell behind does not have.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Iterator

from mrm_common.signals import IntentionSample, JointMeasurement, PlayerState


CATCH_UP_NEWER = 2
"""A late tick is skipped only with at least this many newer ones in (:func:`skip_late`)."""


def skip_late(stamp_ns: int, now_ns: int, late_ns: float | None, newer: int = CATCH_UP_NEWER) -> bool:
    """True when the tick stamped ``stamp_ns`` is to be skipped at ``now_ns`` [ns, the run clock]:
    it is older than ``late_ns`` [ns] (None: never late, lockstep) and ``newer`` ticks are in, at
    least :data:`CATCH_UP_NEWER`.

    On hardware a tick that late always has that many (one is published every period, ≈ lifetime /
    period of them by then): the node catches up. An emulator that waits for the answers (its time
    slipping, :mod:`mrm_common.command_wait`) cannot be two ticks ahead of a node it waits for — its
    next sample needs this node's answer, or a player's answer that needs this estimate — so there
    the late tick is taken, however late, and the run keeps the cycle order exactly.
    """
    return newer >= CATCH_UP_NEWER and late_ns is not None and now_ns - stamp_ns > late_ns


class PlayerScheduler:
    """Buffers the inputs of one player and releases ready ticks in order.

    Args:
        neighbours: the joints whose player_state the player reads.
        lockstep: wait for exact inputs (True) or use the newest (False).
        intention_lag: 0 = tick k uses intention(k), 1 = intention(k−1) (docs/algorithm.md D11).
        keep: how many stamps of each input to keep (default: 64 in lockstep, where a tick waits for
            exact stamps; 4 in real time, where only the newest inputs older than the tick count).
    """

    def __init__(self, neighbours: tuple[int, ...], lockstep: bool, keep: int | None = None,
                 alive_ticks: int | None = None, intention_lag: int = 0) -> None:
        if intention_lag not in (0, 1):
            raise ValueError(f"intention_lag must be 0 or 1 ticks, got {intention_lag!r}")
        self.neighbours = tuple(neighbours)
        self.lockstep = lockstep
        self.intention_lag = intention_lag
        self.keep = keep if keep is not None else (64 if lockstep else 4)
        self.alive_ticks = alive_ticks
        """Real time: an input is waited for while its newest sample is at most this many ticks old
        (None: never wait). Counted in ticks, not in ns: an emulator that waits or slips spaces its
        stamps several periods apart, and the inputs of the previous tick are then 'old' in ns."""
        self._ticks: deque[int] = deque(maxlen=max(1, alive_ticks or 1))
        self.prev_stamp: int | None = None
        self.waited_ticks = 0
        """Real time: ticks that waited for the previous tick's intention or neighbour states."""
        self.wait_ended_by_newer = 0
        """Real time: of those, ticks released by a newer joint_states before their inputs came."""
        self._waiting: int | None = None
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

        Real time with ``late_ns``: a tick older than ``late_ns`` at ``now_ns`` [ns] with newer ones in is
        skipped (``on_late`` is called for it), see :func:`skip_late`; a tick whose previous tick's inputs
        are still coming is held back (:meth:`awaits_inputs`).
        """
        while self._meas:
            stamp = min(self._meas)
            if self.prev_stamp is not None and stamp <= self.prev_stamp:
                del self._meas[stamp]
                continue
            late = False
            if self.lockstep:
                got = self._inputs_lockstep(stamp)
                if got is None:
                    return
            else:
                newer = sum(1 for t in self._meas if t > stamp)
                late = skip_late(stamp, now_ns, late_ns, newer)
                if not late and not newer and self.awaits_inputs(stamp):
                    if self._waiting != stamp:
                        self._waiting = stamp
                        self.waited_ticks += 1
                    return
                if self._waiting == stamp and newer:
                    self.wait_ended_by_newer += 1
                got = self._inputs_newest(stamp)
            m = self._meas.pop(stamp)
            self.prev_stamp = stamp
            self._ticks.append(stamp)
            if late:
                if on_late is not None:
                    on_late()
                continue
            yield m, got[0], got[1]

    def awaits_inputs(self, stamp: int) -> bool:
        """Real time: tick ``stamp`` still waits for the intention it is due (of this tick with lag 0, of
        the previous one, ``prev_stamp``, with lag 1) or a neighbour state of the previous tick: one of
        them has no sample at or after the due stamp yet, and its newest sample is at most
        ``alive_ticks`` ticks old (it is coming). One never received is waited for during the first
        ``alive_ticks`` ticks only (the estimator or a neighbour may start later than the bridge).
        The first tick waits only for its own intention (lag 0), until a newer ``joint_states`` releases it.
        Never without ``alive_ticks`` or once a newer ``joint_states`` is in."""
        prev = self.prev_stamp
        if self.alive_ticks is None or self._has_newer(stamp):
            return False
        if prev is None:
            return self.intention_lag == 0 and stamp not in self._intent
        oldest_alive = self._ticks[0]  # the tick alive_ticks before this one (or the oldest seen)
        young = len(self._ticks) < self.alive_ticks  # a stream not heard from yet may still be starting
        due_intent = stamp if self.intention_lag == 0 else prev
        streams: list[tuple[int, Iterable[int]]] = [(due_intent, self._intent.keys()),
                                                    *((prev, b.keys()) for b in self._states.values())]
        for due, stamps in streams:
            newest = max(stamps, default=None)
            if newest is None:
                if young:
                    return True
                continue
            # at or past the due stamp already (in, or that one was skipped), or dead
            if due > newest >= oldest_alive:
                return True
        return False

    def _has_newer(self, stamp: int) -> bool:
        return any(t > stamp for t in self._meas)

    def _inputs_lockstep(self, stamp: int):
        prev = self.prev_stamp
        intent = None
        if self.intention_lag == 0:
            intent = self._intent.get(stamp)
            if intent is None:
                return None
        if prev is None:
            return intent, {}
        if self.intention_lag == 1:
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
        older = [t for t in self._intent if t < stamp + (1 if self.intention_lag == 0 else 0)]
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
