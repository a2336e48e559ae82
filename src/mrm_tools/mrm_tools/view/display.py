"""What the view shows for a stream of contract messages: decimation and the derived signals. ROS-free.

:class:`DisplayRate` passes at most one message per topic and display period (by header
stamp, so ``joint_states`` and ``wrench`` of one cycle pass together; by log time for
topics without a header). :class:`CycleJoin` pairs a cycle's ``joint_states`` with its
``wrench`` (and the newest q̂ and true intention) so the transforms, the handle and the
force arrow of one frame belong to one t_k.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from mrm_common import topics as T
from mrm_common.stamp_window import StampWindow, header_stamp

__all__ = ["header_stamp"]   # re-exported: the view's modules and tests read stamps from here

LATCHED = frozenset((T.ROBOT_DESCRIPTION.name, T.RUN_INFO.name, T.ENABLE.name, T.ESTOP.name))
"""Never decimated (rare, and the view must not miss a state change)."""

NOT_DECIMATED = LATCHED | {T.DIAGNOSTICS.name}
PAIRED = (T.JOINT_STATES.name, T.WRENCH.name)
"""Shown as a pair of one cycle (the 3D frame needs q and f of one t_k)."""
PAIR_DEPTH = 8
"""Samples kept of each paired topic between polls (≥ 2: the bridge may publish a cycle between the two takes)."""
NOT_SHOWN = frozenset((T.CLOCK.name, T.INTENTION_CARTESIAN.name, T.HUMAN_FORCE_TRUE.name))
"""Topics the live view does not take (each message it takes costs it; these it does not draw)."""
SHOWN_PER_JOINT = (T.EFFORT_COMMAND, T.CRITIC)
"""Per-joint topics the view shows (its plots: torques, critic weights)."""


def shown_topics(n_joints: int) -> frozenset[str]:
    """Every topic name (default namespace) the live view takes, for an ``n_joints`` robot."""
    names = {t.name for t in T.GLOBAL_TOPICS if t.name not in NOT_SHOWN}
    names.update(t.for_joint(i).name for i in range(1, n_joints + 1) for t in SHOWN_PER_JOINT)
    return frozenset(names)
def newest_pair(first: list[bytes], second: list[bytes]) -> tuple[bytes, bytes] | None:
    """The newest messages of two stamped streams that carry the same header stamp (None if none do).

    The live view polls ``joint_states`` and ``wrench`` one after the other; the bridge may publish
    a cycle between the two takes, so their newest samples need not belong to one t_k, while the
    few kept samples (the subscription's depth) almost always hold a common one."""
    by_stamp = {header_stamp(d): d for d in first}
    for d in reversed(second):
        s = header_stamp(d)
        if s is not None and s in by_stamp:
            return by_stamp[s], d
    return None


class DisplayRate:
    """Per-topic decimation to ``rate_hz`` (0 = pass everything).

    Args:
        rate_hz: display rate [Hz]; a topic passes once per 1/rate_hz window of its time.
    """

    def __init__(self, rate_hz: float) -> None:
        if not rate_hz >= 0:
            raise ValueError(f"display rate must be >= 0 Hz, got {rate_hz}")
        self._window = StampWindow(int(round(1e9 / rate_hz)) if rate_hz > 0 else 0)
        self.passed = 0
        self.skipped = 0

    @property
    def window_ns(self) -> int:
        """The display period [ns] (0: every message)."""
        return self._window.window_ns

    def passes(self, topic: str, time_ns: int) -> bool:
        """True if the message of ``topic`` at ``time_ns`` (its stamp or log time) is shown."""
        if topic in NOT_DECIMATED or self._window.passes(topic, time_ns):
            self.passed += 1
            return True
        self.skipped += 1
        return False

    def reset(self) -> None:
        """Forget the windows (after a seek)."""
        self._window.reset()


@dataclass
class CycleFrame:
    """One displayed cycle: q [rad], f [N] of t_k, the newest q̂ [rad] and true intention z_Hd [m] (or None)."""

    stamp_ns: int
    position: np.ndarray
    force: np.ndarray
    intention: np.ndarray | None
    intention_true: np.ndarray | None


class CycleJoin:
    """Pairs joint_states and wrench of the same stamp (keeps the last ``keep`` unmatched)."""

    def __init__(self, keep: int = 64) -> None:
        self.keep = keep
        self._q: OrderedDict[int, np.ndarray] = OrderedDict()
        self._f: OrderedDict[int, np.ndarray] = OrderedDict()
        self.intention: np.ndarray | None = None
        self.intention_true: np.ndarray | None = None
        self.q_by_stamp: OrderedDict[int, np.ndarray] = OrderedDict()

    def _put(self, store: OrderedDict, stamp: int, value: np.ndarray) -> None:
        store[stamp] = value
        while len(store) > self.keep:
            store.popitem(last=False)

    def joint_states(self, stamp: int, q: np.ndarray) -> CycleFrame | None:
        self._put(self.q_by_stamp, stamp, q)
        if stamp in self._f:
            return self._frame(stamp, q, self._f.pop(stamp))
        self._put(self._q, stamp, q)
        return None

    def wrench(self, stamp: int, f: np.ndarray) -> CycleFrame | None:
        if stamp in self._q:
            return self._frame(stamp, self._q.pop(stamp), f)
        self._put(self._f, stamp, f)
        return None

    def tracking_error(self, stamp: int, q_hat: np.ndarray) -> np.ndarray | None:
        """q − q̂ of t_k [rad] if q of that stamp was seen (and keeps q̂ as the newest intention)."""
        self.intention = q_hat
        q = self.q_by_stamp.get(stamp)
        return None if q is None or q.shape != q_hat.shape else q - q_hat

    def _frame(self, stamp: int, q: np.ndarray, f: np.ndarray) -> CycleFrame:
        return CycleFrame(stamp, q, f, self.intention, self.intention_true)

    def reset(self) -> None:
        self._q.clear()
        self._f.clear()
        self.q_by_stamp.clear()
        self.intention = self.intention_true = None
