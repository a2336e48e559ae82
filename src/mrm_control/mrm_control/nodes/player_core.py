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
from collections.abc import Callable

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
        # the newest stamp of each input stream (None: none yet), kept on arrival (the buffers only lose their oldest)
        self._newest_intent: int | None = None
        self._newest_state: dict[int, int | None] = {j: None for j in self.neighbours}

    def add_measurement(self, m: JointMeasurement) -> None:
        self._meas[m.stamp_ns] = m
        if len(self._meas) > self.keep:
            self._prune(self._meas)

    def add_intention(self, s: IntentionSample) -> None:
        t = s.stamp_ns
        self._intent[t] = s
        if self._newest_intent is None or t > self._newest_intent:
            self._newest_intent = t
        if len(self._intent) > self.keep:
            self._prune(self._intent)

    def add_state(self, s: PlayerState) -> None:
        j = s.joint_index
        buf = self._states.get(j)
        if buf is not None:
            t = s.stamp_ns
            buf[t] = s
            newest = self._newest_state[j]
            if newest is None or t > newest:
                self._newest_state[j] = t
            if len(buf) > self.keep:
                self._prune(buf)

    def _prune(self, buf: dict) -> None:
        while len(buf) > self.keep:
            del buf[min(buf)]

    def ready(self, now_ns: int = 0, late_ns: float | None = None, on_late: Callable[[], None] | None = None,
              ) -> list[tuple[JointMeasurement, IntentionSample | None, dict[int, PlayerState]]]:
        """Every tick that can be computed now, oldest first (each exactly once).

        Real time with ``late_ns``: a tick older than ``late_ns`` at ``now_ns`` [ns] with newer ones in is
        skipped (``on_late`` is called for it), see :func:`skip_late`; a tick whose previous tick's inputs
        are still coming is held back (:meth:`awaits_inputs`).
        """
        out: list[tuple[JointMeasurement, IntentionSample | None, dict[int, PlayerState]]] = []
        meas = self._meas
        while meas:
            stamp = min(meas)
            if self.prev_stamp is not None and stamp <= self.prev_stamp:
                del meas[stamp]
                continue
            late = False
            if self.lockstep:
                got = self._inputs_lockstep(stamp)
                if got is None:
                    return out
            else:
                newer = len(meas) - 1   # stamp is the oldest: every other one is newer
                late = skip_late(stamp, now_ns, late_ns, newer)
                if not late and not newer and self.awaits_inputs(stamp):
                    if self._waiting != stamp:
                        self._waiting = stamp
                        self.waited_ticks += 1
                    return out
                if self._waiting == stamp and newer:
                    self.wait_ended_by_newer += 1
                got = self._inputs_newest(stamp)
            m = meas.pop(stamp)
            self.prev_stamp = stamp
            self._ticks.append(stamp)
            if late:
                if on_late is not None:
                    on_late()
                continue
            out.append((m, got[0], got[1]))
        return out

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
        due = stamp if self.intention_lag == 0 else prev
        newest = self._newest_intent
        # at or past the due stamp already (in, or that one was skipped), or dead: not waited for
        if (young if newest is None else due > newest >= oldest_alive):
            return True
        for newest in self._newest_state.values():
            if (young if newest is None else prev > newest >= oldest_alive):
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
        """The newest intention at or before the tick (lag 0; before it with lag 1) and each neighbour's newest
        state before it (the newest ones, in the usual case, without a scan)."""
        bound = stamp + (1 if self.intention_lag == 0 else 0)
        newest = self._newest_intent
        intent = None
        if newest is not None:
            if newest < bound:
                intent = self._intent.get(newest)
            if intent is None:
                older = [t for t in self._intent if t < bound]
                intent = self._intent[max(older)] if older else None
        states = {}
        for j, buf in self._states.items():
            newest = self._newest_state[j]
            if newest is None:
                continue
            s = buf.get(newest) if newest < stamp else None
            if s is None:
                ts = [t for t in buf if t < stamp]
                if not ts:
                    continue
                s = buf[max(ts)]
            states[j] = s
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
