"""The module emulator as an in-process python-can backend (``interface="mrm_emulator"``).

``can.Bus(interface="mrm_emulator", scenario="nominal", module_ids=[1, 2], force_id=16)``
(registered through the ``can.interface`` entry point group) or
``EmulatorBus(emulator=ModuleEmulator(...))``: every frame the application
sends reaches the emulated modules, and what they answer comes back from
``recv``. No second process, no sockets. Bus-off (injected) makes ``send``
raise :class:`can.CanOperationError`, ``state`` report ``BusState.ERROR`` and
``recv`` deliver one error frame. An optional ``log_path`` writes every frame
on the bus (both directions) in a python-can format (.asc, .blf, .log, .csv …).
"""

from __future__ import annotations

import collections
import time
from typing import Any, Callable

import can
from can.bus import BusState
from can.typechecking import AutoDetectedConfig

from mrm_common.errors import ParameterError
from mrm_sim.module_emulator.build import emulator_from_scenario
from mrm_sim.module_emulator.emulator import ModuleEmulator


class ManualClock:
    """A settable clock [s] for deterministic tests and simulated-time benches."""

    def __init__(self, start_s: float = 0.0) -> None:
        self.now_s = float(start_s)

    def __call__(self) -> float:
        return self.now_s

    def set(self, now_s: float) -> None:
        self.now_s = float(now_s)

    def advance(self, dt_s: float) -> None:
        self.now_s += float(dt_s)


class EmulatorBus(can.BusABC):
    """python-can bus whose other end is a :class:`ModuleEmulator`.

    Args:
        channel: a label (unused).
        emulator: the emulator to talk to; or build one from ``scenario`` (+ ``module_ids``,
            ``force_id``, ``faults``, ``command_timeout_s``, ``stale_cycles``).
        clock: time source [s] (default ``time.monotonic``; a :class:`ManualClock` for tests).
        log_path: also write every frame to this python-can log file.
        receive_own_messages: also return sent frames from ``recv``.
    """

    def __init__(self, channel: Any = "mrm0", emulator: ModuleEmulator | None = None,
                 clock: Callable[[], float] | None = None, log_path: str | None = None,
                 receive_own_messages: bool = False, scenario: Any = None, **kwargs: Any) -> None:
        emu_keys = ("module_ids", "force_id", "faults", "command_timeout_s", "stale_cycles", "protocol")
        emu_kwargs = {k: kwargs.pop(k) for k in emu_keys if k in kwargs}
        super().__init__(channel, **kwargs)
        if emulator is None:
            if scenario is None:
                raise ParameterError("scenario", "EmulatorBus needs an emulator= or a scenario=")
            emulator = emulator_from_scenario(scenario, **emu_kwargs)
        self.emulator = emulator
        self.clock = clock or time.monotonic
        self.channel_info = f"mrm module emulator ({len(emulator.modules)} modules)"
        self.frame_channel = str(channel).replace(" ", "_") or "mrm0"
        self.receive_own_messages = receive_own_messages
        self._rx: collections.deque[can.Message] = collections.deque()
        self._error_pending = False
        self._logger = can.Logger(log_path) if log_path else None
        self.sent = 0

    # ------------------------------------------------------------------ python-can API
    @property
    def state(self) -> BusState:
        return BusState.ERROR if self.emulator.is_bus_off(self.clock()) else BusState.ACTIVE

    @state.setter
    def state(self, new_state: BusState) -> None:  # python-can API; the emulated bus ignores it
        pass

    def _log(self, msg: can.Message) -> None:
        if self._logger is not None:
            self._logger(msg)

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        now = self.clock()
        if self.emulator.is_bus_off(now):
            raise can.CanOperationError("mrm_emulator: bus-off")
        out = can.Message(arbitration_id=msg.arbitration_id, data=bytes(msg.data), dlc=msg.dlc,
                          is_extended_id=msg.is_extended_id, is_remote_frame=msg.is_remote_frame,
                          is_error_frame=msg.is_error_frame, timestamp=now, is_rx=False, channel=self.frame_channel)
        self.sent += 1
        self._log(out)
        if self.receive_own_messages:
            self._rx.append(out)
        self._queue(self.emulator.receive(out, now), now)

    def _queue(self, frames: list[can.Message], now: float) -> None:
        for f in frames:
            f.timestamp = max(f.timestamp or 0.0, now) if f.timestamp else now
            f.is_rx = True
            f.channel = self.frame_channel
            self._log(f)
            self._rx.append(f)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            now = self.clock()
            self._queue(self.emulator.poll(now), now)
            if self._rx:
                return self._rx.popleft(), False
            if timeout == 0 or isinstance(self.clock, ManualClock):
                return None, False
            due = self.emulator.next_due()
            wait = 0.001 if due is None else max(0.0, min(0.001, due - now))
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0:
                    return None, False
                wait = min(wait, left)
            time.sleep(wait)

    def shutdown(self) -> None:
        if self._logger is not None:
            self._logger.stop()
            self._logger = None
        super().shutdown()

    @staticmethod
    def _detect_available_configs() -> list[AutoDetectedConfig]:
        return [{"interface": "mrm_emulator", "channel": "mrm_emulator"}]
