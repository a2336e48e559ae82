"""ROS-free module emulator process: ``python -m mrm_sim.module_emulator.run --scenario nominal ...``.

Serves a ModuleEmulator on any python-can bus until SIGINT/SIGTERM or ``--seconds``.
Used by the CAN benchmark (transport rate); ``--plant null`` replaces the physics
by a frozen state to measure the transport alone.
"""

from __future__ import annotations

import argparse
import signal
import time

import numpy as np

from mrm_common.signals import JointStateSample, WrenchSample
from mrm_sim.module_emulator.emulator import ModuleEmulator
from mrm_hw_bridge.transport import open_bus


class NullPlant:
    """A plant that never moves (transport benchmarks only)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.truth = type("Truth", (), {"z_hd": np.zeros(3)})()

    def step(self, effort) -> None:
        pass

    def measure(self, stamp_ns: int):
        z = np.zeros(self.n)
        return JointStateSample(stamp_ns, z, z, z), WrenchSample(stamp_ns, np.zeros(3))


def serve(emu: ModuleEmulator, bus, seconds: float | None = None) -> None:
    """Answer frames until stopped."""
    stop = {"flag": False}

    def _stop(*_):
        stop["flag"] = True

    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    end = None if seconds is None else time.monotonic() + seconds
    while not stop["flag"] and (end is None or time.monotonic() < end):
        msg = bus.recv(0.005)
        now = time.monotonic()
        out = emu.receive(msg, now) if msg is not None else []
        out += emu.poll(now)
        for f in out:
            bus.send(f)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="nominal")
    ap.add_argument("--plant", choices=("scenario", "null"), default="scenario")
    ap.add_argument("--modules", type=int, default=0, help="module count for --plant null")
    ap.add_argument("--interface", default="mrm_loopback")
    ap.add_argument("--channel", default="127.0.0.1:47500")
    ap.add_argument("--index", type=int, default=1)
    ap.add_argument("--size", type=int, default=2)
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--timeout", type=float, default=0.5, help="module command timeout [s]")
    ap.add_argument("--seconds", type=float, default=None)
    ap.add_argument("--protocol", default="", help="mrm or cia402 ('' = the robot description's; --plant scenario)")
    a = ap.parse_args()
    kw = {"index": a.index, "size": a.size} if a.interface == "mrm_loopback" else {}
    bus = open_bus(a.interface, a.channel, **kw)
    if a.plant == "null":
        n = a.modules or 2
        emu = ModuleEmulator(NullPlant(n), list(range(1, n + 1)), 16, 1.0 / a.rate, [30.0] * n, a.timeout)
    else:
        # deliberate: --plant null (the transport alone) runs without loading the plant (Pinocchio)
        from mrm_common.scenario import load_scenario
        from mrm_sim.module_emulator.build import emulator_from_scenario

        sc = load_scenario(a.scenario, {"control.rate_hz": a.rate})
        emu = emulator_from_scenario(sc, command_timeout_s=a.timeout, protocol=a.protocol)
    try:
        serve(emu, bus, a.seconds)
    finally:
        bus.shutdown()


if __name__ == "__main__":
    main()
