"""Finalise a bag on SIGINT / SIGTERM (contract: Ctrl-C stops a run cleanly and keeps the bag).

``install_signal_finaliser(writer)`` installs Python signal handlers (main thread only)
that close the :class:`~mrm_common.bag.writer.BagWriter` and then end the process the way
the signal would have: the previous Python handler is called if there was one (for
SIGINT that is ``default_int_handler``, i.e. ``KeyboardInterrupt``), otherwise
``SystemExit(128 + signum)`` is raised so ``finally`` blocks still run.

A signal that lands while the main thread is inside ``write`` or ``close`` is deferred
to the end of that call, so no record is torn.

With rclpy: call this *before* ``rclpy.init()`` (rclpy's own handler chains to the
Python handler it finds), or init rclpy with ``SignalHandlerOptions.NO``.
"""

from __future__ import annotations

import signal
from collections.abc import Callable, Iterable
from typing import Any

from mrm_common.bag.writer import BagWriter

Handler = Callable[[int, Any], Any] | int | None


def install_signal_finaliser(writer: BagWriter, signals: Iterable[int] = (signal.SIGINT, signal.SIGTERM),
                             exit_after: bool = True,
                             on_close: Callable[[int], None] | None = None) -> dict[int, Handler]:
    """Close ``writer`` on each of ``signals``; returns the previous handlers (to restore them).

    Args:
        writer: the bag to finalise.
        signals: signal numbers to handle.
        exit_after: after closing, end the process (previous handler or SystemExit); if False
            only close the bag and continue.
        on_close: called with the signal number after the bag is closed (e.g. to log).
    """
    previous: dict[int, Handler] = {}

    def finish(signum: int) -> None:
        writer.close()
        if on_close is not None:
            on_close(signum)
        if not exit_after:
            return
        before = previous.get(signum)
        if callable(before):
            before(signum, None)
        raise SystemExit(128 + signum)

    def handler(signum: int, frame: Any) -> None:
        if writer.busy:
            writer.pending_signal = signum  # write()/close() will call finish at its end
            return
        finish(signum)

    writer.signal_hook = finish
    for signum in signals:
        previous[signum] = signal.signal(signum, handler)
    return previous


def restore_signal_handlers(previous: dict[int, Handler]) -> None:
    """Put back the handlers :func:`install_signal_finaliser` replaced."""
    for signum, handler in previous.items():
        signal.signal(signum, handler if handler is not None else signal.SIG_DFL)
