"""The in-process CAN loop of :mod:`harness` with the CiA 402 protocol (emulated drives ↔ master)."""

from __future__ import annotations

from harness import FORCE_ID, GEAR, LIMIT, RES, T, Rig, fake_robot
from harness import make_rig as _make_rig

__all__ = ["FORCE_ID", "GEAR", "LIMIT", "RES", "T", "Rig", "fake_robot", "make_rig"]


def make_rig(faults: dict | None = None, n: int = 2, timeout_s: float = 0.02, log_path: str | None = None,
             start: bool = True) -> Rig:
    """``harness.make_rig(protocol="cia402", ...)``."""
    return _make_rig(faults, n, timeout_s, log_path, protocol="cia402", start=start)
