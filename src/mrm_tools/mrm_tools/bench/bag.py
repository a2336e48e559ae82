"""``mrm bench`` section ``bag``: CDR encoding (mrm vs rosbags) and BagWriter write cost/throughput.

Encode times are per call (each sample is the mean over a batch of calls; p50/p99 over batches).
Read times (the nodes' input path, :mod:`mrm_common.ros.wire`) are per message: decoding the bytes
a reader gets over DDS, against reading the sample handed over in the composed process
(:mod:`mrm_common.ros.in_process_message`; the command's credential check included, IN_PROCESS there).
Write times are per message, averaged over one simulated 1 ms cycle of 12 messages (p99 includes the
cycles that close a 256 KiB chunk); ``msgs_per_s`` is the sustained write rate without ``close``.
In threaded mode ``write`` only enqueues: the background thread's cost is not in ``p50_us``.
"""

from __future__ import annotations

import itertools
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from mrm_common import messages as M

from mrm_common import signal_cdr

from mrm_common import message_decoding as MD
from mrm_common.bag import BagWriter, TopicSpec
from mrm_common.command_authority import CommandAuthority, CommandSigner
from mrm_common.ros import wire
from mrm_common.ros.in_process_message import in_process_message
from mrm_common.signals import CriticState, EffortCommand, IntentionSample, JointStateSample, PlayerState, WrenchSample


def _per_call_us(func: Callable[[], Any], batches: int, batch: int) -> tuple[float, float]:
    samples = np.empty(batches)
    for b in range(batches):
        start = time.perf_counter_ns()
        for _ in range(batch):
            func()
        samples[b] = (time.perf_counter_ns() - start) / batch / 1000.0
    return float(np.percentile(samples, 50)), float(np.percentile(samples, 99))


def _rosbags_builders() -> dict[str, Callable[[], Any]]:
    """The same messages built and serialised with rosbags (objects built each call, as a node would)."""
    store = MD.typestore()
    T = store.types
    time_ = T["builtin_interfaces/msg/Time"]
    header = T["std_msgs/msg/Header"]
    js, v3 = T["sensor_msgs/msg/JointState"], T["geometry_msgs/msg/Vector3"]
    q = np.array([0.1, 0.2])

    def joint_state() -> Any:
        msg = js(header=header(stamp=time_(sec=1, nanosec=2), frame_id=""), name=["joint_1", "joint_2"],
                 position=q, velocity=q, effort=q)
        return store.serialize_cdr(msg, M.JOINT_STATE)

    def wrench() -> Any:
        msg = T["geometry_msgs/msg/WrenchStamped"](
            header=header(stamp=time_(sec=1, nanosec=2), frame_id="base_link"),
            wrench=T["geometry_msgs/msg/Wrench"](force=v3(x=1.0, y=2.0, z=3.0), torque=v3(x=0.0, y=0.0, z=0.0)))
        return store.serialize_cdr(msg, M.WRENCH_STAMPED)

    def player_state() -> Any:
        point = T["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=np.array([0.1]), velocities=np.array([0.2]), accelerations=np.array([0.3]),
            effort=np.array([0.4]), time_from_start=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0))
        msg = T["trajectory_msgs/msg/JointTrajectory"](header=header(stamp=time_(sec=1, nanosec=2), frame_id=""),
                                                       joint_names=["joint_1"], points=[point])
        return store.serialize_cdr(msg, M.JOINT_TRAJECTORY)

    return {"joint_state": joint_state, "wrench": wrench, "player_state": player_state}


def _encode_cases() -> list[tuple[str, Callable[[], Any], str | None]]:
    js2 = JointStateSample(10**9, np.array([0.1, 0.2]), np.array([0.3, 0.4]), np.array([0.5, 0.6]))
    js7 = JointStateSample(10**9, np.linspace(0, 1, 7), np.linspace(1, 2, 7), np.linspace(2, 3, 7))
    wrench = WrenchSample(10**9, np.array([1.0, 2.0, 3.0]))
    intent = IntentionSample(10**9, js2.position, js2.velocity, js2.effort, np.array([0.3, 0.0, 0.2]))
    player = PlayerState(10**9, 1, 0.1, 0.2, 0.3, 0.4)
    command = EffortCommand(10**9, 1, 1.5)
    critic = CriticState(10**9, 1, np.linspace(0, 1, 33), 1.0, 0.1, (("own", 27), ("neighbours", 6)))
    diag = [M.DiagnosticStatusEntry(0, "sim_bridge", "ok", "mrm", {"rate_hz": "1000", "dropped": "0"})]
    return [
        ("encode JointState (2 joints)", lambda: signal_cdr.joint_state_to_cdr(js2), "joint_state"),
        ("encode JointState (7 joints)", lambda: signal_cdr.joint_state_to_cdr(js7), None),
        ("encode WrenchStamped", lambda: signal_cdr.wrench_to_cdr(wrench), "wrench"),
        ("encode intention JointTrajectory (2)", lambda: signal_cdr.intention_to_cdr(intent), None),
        ("encode player_state JointTrajectory", lambda: signal_cdr.player_state_to_cdr(player), "player_state"),
        ("encode effort_command JointState", lambda: signal_cdr.effort_command_to_cdr(command), None),
        ("encode critic Float64MultiArray (33)", lambda: signal_cdr.critic_to_cdr(critic), None),
        ("encode PointStamped", lambda: signal_cdr.intention_cartesian_to_cdr(intent), None),
        ("encode Bool", lambda: M.encode_bool(True), None),
        ("encode Clock", lambda: M.encode_clock(10**9), None),
        ("encode DiagnosticArray (1 status)", lambda: M.encode_diagnostic_array(10**9, diag), None),
    ]


def _read_cases() -> list[tuple[str, Callable[[bytes], Any], Callable[[], tuple[bytes, Any]]]]:
    """(case, reader, (bytes, sample)) for the messages a planar2 cycle reads (9 reads a cycle)."""
    key = bytes(range(32))
    auth, signer = CommandAuthority(2, key), CommandSigner(key)
    js = JointStateSample(10**9, np.array([0.1, 0.2]), np.array([0.3, 0.4]), np.array([0.5, 0.6]))
    intent = IntentionSample(10**9, js.position, js.velocity, js.effort, np.array([0.3, 0.0, 0.2]))
    player, command = PlayerState(10**9, 1, 0.1, 0.2, 0.3, 0.4), EffortCommand(10**9, 1, 1.5)

    def command_in(data: bytes) -> Any:
        cmd, why = wire.effort_command_in(data, 1)
        return auth.check(cmd, wire.command_credential(data)) if cmd is not None else why

    return [
        ("read joint_states (2 joints)", lambda d: wire.joint_state_in(d, 2), lambda: (signal_cdr.joint_state_to_cdr(js), js)),
        ("read wrench", wire.wrench_in, lambda: (signal_cdr.wrench_to_cdr(WrenchSample(10**9, np.ones(3))), WrenchSample(10**9, np.ones(3)))),
        ("read intention (2 joints)", lambda d: wire.intention_in(d, 2), lambda: (signal_cdr.intention_to_cdr(intent), intent)),
        ("read player_state", lambda d: wire.player_state_in(d, 1), lambda: (signal_cdr.player_state_to_cdr(player), player)),
        ("read effort_command + credential", command_in,
         lambda: (signal_cdr.effort_command_to_cdr(command, signer.credential(command)), command)),
    ]


def _read_rows(batches: int, batch: int) -> list[dict]:
    rows = []
    for case, read, make in _read_cases():
        # two message objects in turn: a reader's per-object cache (joint_states) never hits
        plain = itertools.cycle([make()[0], make()[0]])
        handed = itertools.cycle([in_process_message(*make()), in_process_message(*make())])
        p50 = {}
        for label, msgs in (("decoded", plain), ("handed in-process", handed)):
            def one(r: Callable[[bytes], Any] = read, m: Iterator[bytes] = msgs) -> Any:
                return r(next(m))
            p50[label], p99 = _per_call_us(one, batches, batch)
            rows.append({"section": "bag", "case": f"{case}: {label}", "p50_us": p50[label], "p99_us": p99, "note": ""})
        rows[-1]["note"] = f"{p50['decoded'] / p50['handed in-process']:.1f}× cheaper than decoding"
    return rows


def _write_rows(quick: bool) -> list[dict]:
    rows = []
    cycles = 300 if quick else 3000
    topics = [TopicSpec("/mrm/joint_states", M.JOINT_STATE), TopicSpec("/mrm/wrench", M.WRENCH_STAMPED),
              TopicSpec("/clock", M.CLOCK)]
    per_cycle = [("/mrm/joint_states", signal_cdr.joint_state_to_cdr(JointStateSample(1, np.ones(2), np.ones(2), np.ones(2)))),
                 ("/mrm/wrench", signal_cdr.wrench_to_cdr(WrenchSample(1, np.ones(3)))), ("/clock", M.encode_clock(1))] * 4
    for threaded in (False, True):
        with tempfile.TemporaryDirectory() as tmp:
            writer = BagWriter(Path(tmp) / "bench", topics, threaded=threaded)
            samples = np.empty(cycles)
            start_all = time.perf_counter_ns()
            for k in range(cycles):
                t = 10**9 + k * 1_000_000
                start = time.perf_counter_ns()
                for topic, data in per_cycle:
                    writer.write(topic, t, data)
                samples[k] = (time.perf_counter_ns() - start) / len(per_cycle) / 1000.0
            elapsed = (time.perf_counter_ns() - start_all) * 1e-9
            start_close = time.perf_counter_ns()
            writer.close()
            close_ms = (time.perf_counter_ns() - start_close) * 1e-6
            size = sum(f.stat().st_size for f in (Path(tmp) / "bench").iterdir())
        count = cycles * len(per_cycle)
        rows.append({"section": "bag", "case": f"BagWriter.write ({'threaded' if threaded else 'direct'})",
                     "p50_us": float(np.percentile(samples, 50)), "p99_us": float(np.percentile(samples, 99)),
                     "msgs_per_s": count / elapsed,
                     "note": f"{count} msgs (12 per 1 ms cycle); close {close_ms:.1f} ms; {size / count:.0f} B/msg"})
    return rows


def run(quick: bool = False) -> list[dict]:
    """Rows for ``mrm bench``: per-message encode cost (with the rosbags cost in ``note``) and write cost."""
    batches, batch = (30, 200) if quick else (100, 500)
    rosbags = _rosbags_builders()
    rows = []
    for case, func, twin in _encode_cases():
        p50, p99 = _per_call_us(func, batches, batch)
        note = ""
        if twin is not None:
            r50, _ = _per_call_us(rosbags[twin], batches, batch)
            note = f"rosbags build+serialize_cdr: {r50:.2f} µs ({r50 / p50:.1f}×)"
        rows.append({"section": "bag", "case": case, "p50_us": p50, "p99_us": p99, "note": note})
    return rows + _read_rows(batches, batch) + _write_rows(quick)
