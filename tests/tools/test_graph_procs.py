"""ManagedProcess.stop: SIGINT → SIGTERM → stack dump → SIGKILL, and a clean child stops at the first step.

The child processes here are plain Python (no rclpy): one that exits on SIGINT, one that ignores
SIGINT and SIGTERM in a function whose name must appear in the dumped stack."""

from __future__ import annotations

import io
import os
import sys
import time

from mrm_tools.graph_procs import ManagedProcess

STUCK = r"""
import faulthandler, signal, sys, time
signal.signal(signal.SIGINT, signal.SIG_IGN)
signal.signal(signal.SIGTERM, signal.SIG_IGN)
faulthandler.register(signal.SIGUSR1, all_threads=True)
def shutdown_stuck_here():
    print("ready", flush=True)
    while True:
        time.sleep(0.05)
shutdown_stuck_here()
"""

POLITE = r"""
import sys, time
print("ready", flush=True)
try:
    while True:
        time.sleep(0.05)
except KeyboardInterrupt:
    sys.exit(0)
"""


def start(code: str, echo: io.StringIO) -> ManagedProcess:
    p = ManagedProcess("child", [sys.executable, "-c", code], dict(os.environ), None, echo).start()
    deadline = time.monotonic() + 20
    while "ready" not in p.lines and time.monotonic() < deadline:
        time.sleep(0.02)
    assert "ready" in p.lines, p.lines
    return p


def test_a_child_that_ignores_sigint_and_sigterm_is_dumped_then_killed():
    echo = io.StringIO()
    p = start(STUCK, echo)
    t0 = time.monotonic()
    code = p.stop(timeout=0.5)
    assert code == -9  # SIGKILL
    assert time.monotonic() - t0 < 5.0
    p.wait(2.0)  # the output pump has joined
    assert any("shutdown_stuck_here" in line for line in p.lines), p.lines  # where it hung
    assert "did not stop on SIGINT and SIGTERM" in echo.getvalue()


def test_a_child_that_stops_on_sigint_is_neither_dumped_nor_killed():
    echo = io.StringIO()
    p = start(POLITE, echo)
    assert p.stop(timeout=5.0) == 0
    assert "did not stop" not in echo.getvalue()
    assert not any("Traceback" in line or "Thread 0x" in line for line in p.lines), p.lines
