"""CanPlant: the CAN path (bridge core ↔ bus ↔ emulated modules) behind the plant interface.

``measure(t_k)`` runs the first half of a CAN cycle (SYNC, feedback) and returns the
bridge's samples; ``step(effort)`` hands the players' commands to the bridge core
(through the SafetySupervisor) and sends the command frames, after which the emulated
modules step the physics. So ``mrm_tools.lockstep.run_scenario`` — the same loop as
``mrm sim`` — runs unchanged through CAN: the in-process CAN bench.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mrm_common.errors import LockstepTimeout
from mrm_common.signals import EffortCommand, JointStateSample, WrenchSample
from mrm_hw_bridge.loop import CanLoop


class CanPlant:
    """Plant-shaped adapter over a :class:`CanLoop` (lockstep: every cycle must be complete).

    Args:
        loop: the CAN loop (its core must be enabled for torque to flow).
        truth_source: the emulated plant (for ``truth``: evaluation only), or None.
        require_complete: raise LockstepTimeout if a cycle's feedback is incomplete.
    """

    def __init__(self, loop: CanLoop, truth_source: Any = None, require_complete: bool = True) -> None:
        self.loop = loop
        self.truth_source = truth_source
        self.require_complete = require_complete
        self._stamp: int | None = None
        self.incomplete = 0

    @property
    def truth(self) -> Any:
        return self.truth_source.truth if self.truth_source is not None else None

    def measure(self, stamp_ns: int) -> tuple[JointStateSample, WrenchSample]:
        js, wr, complete = self.loop.start()
        if not complete:
            self.incomplete += 1
            if self.require_complete:
                raise LockstepTimeout(f"CAN cycle {self.loop.core.cycle}: feedback incomplete "
                                      f"({self.loop.core.diagnostics(self.loop._now()).message})")
        self._stamp = js.stamp_ns
        if js.stamp_ns != stamp_ns:
            js = JointStateSample(stamp_ns, js.position, js.velocity, js.effort)
            wr = WrenchSample(stamp_ns, wr.force, wr.estimated)
        return js, wr

    def step(self, effort: np.ndarray) -> None:
        t = self._stamp if self._stamp is not None else self.loop.core.stamp()
        self.loop.finish([EffortCommand(t, i + 1, float(e)) for i, e in enumerate(np.asarray(effort, dtype=float))])
