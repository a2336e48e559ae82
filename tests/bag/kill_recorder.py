"""A recorder process for the kill tests: synthetic contract messages at 1 kHz into a BagWriter.

Usage: python kill_recorder.py BAG_DIR COUNTER_FILE [--threaded]
Every cycle writes 11 messages (the lockstep set for 2 joints) and then stores the number of
messages handed to ``write`` in COUNTER_FILE (8 bytes, mmap), so the parent knows it even after
SIGKILL. Prints "recording" once the first chunk is on disk. Runs until it is signalled (max 60 s).
"""

from __future__ import annotations

import mmap
import os
import struct
import sys
import time

import numpy as np

from mrm_common import messages as M

from mrm_common import signal_cdr
from mrm_common.bag import BagWriter, TopicSpec
from mrm_common.bag.finaliser import install_signal_finaliser
from mrm_common.signals import CriticState, EffortCommand, IntentionSample, JointStateSample, PlayerState, WrenchSample

TOPICS = [TopicSpec("/mrm/joint_states", M.JOINT_STATE), TopicSpec("/mrm/wrench", M.WRENCH_STAMPED),
          TopicSpec("/mrm/intention", M.JOINT_TRAJECTORY), TopicSpec("/mrm/intention_cartesian", M.POINT_STAMPED),
          TopicSpec("/mrm/run_info", M.STRING, "transient_local"), TopicSpec("/clock", M.CLOCK)]
for _i in (1, 2):
    TOPICS += [TopicSpec(f"/mrm/joint_{_i}/player_state", M.JOINT_TRAJECTORY),
               TopicSpec(f"/mrm/joint_{_i}/effort_command", M.JOINT_STATE),
               TopicSpec(f"/mrm/joint_{_i}/critic", M.FLOAT64_MULTI_ARRAY)]


def main() -> None:
    bag_dir, counter_path = sys.argv[1], sys.argv[2]
    with open(counter_path, "r+b") as f:
        counter = mmap.mmap(f.fileno(), 8)
    writer = BagWriter(bag_dir, TOPICS, chunk_size=64 * 1024, run_info="scenario: kill-test\n",
                       threaded="--threaded" in sys.argv)
    install_signal_finaliser(writer)
    handed = [0]

    def write(topic: str, t: int, data: bytes) -> None:
        writer.write(topic, t, data)
        handed[0] += 1
        counter[:8] = struct.pack("<Q", handed[0])

    write("/mrm/run_info", 1, M.encode_string("scenario: kill-test\n"))
    period, t_start = 0.001, time.monotonic()
    announced = False
    for k in range(60_000):
        t = 10**9 + k * 1_000_000
        q = np.array([np.sin(k * 1e-3), np.cos(k * 1e-3)])
        write("/clock", t, M.encode_clock(t))
        write("/mrm/joint_states", t, signal_cdr.joint_state_to_cdr(JointStateSample(t, q, q, q)))
        write("/mrm/wrench", t, signal_cdr.wrench_to_cdr(WrenchSample(t, np.array([k, 0.0, 1.0]))))
        intent = IntentionSample(t, q, q, q, np.array([0.3, 0.0, 0.1]))
        write("/mrm/intention", t, signal_cdr.intention_to_cdr(intent))
        write("/mrm/intention_cartesian", t, signal_cdr.intention_cartesian_to_cdr(intent))
        for i in (1, 2):
            write(f"/mrm/joint_{i}/player_state", t, signal_cdr.player_state_to_cdr(PlayerState(t, i, k, 0.0, 0.0, 1.0)))
            write(f"/mrm/joint_{i}/effort_command", t, signal_cdr.effort_command_to_cdr(EffortCommand(t, i, float(k))))
            write(f"/mrm/joint_{i}/critic", t, signal_cdr.critic_to_cdr(CriticState(t, i, np.full(6, k), k, 0.0)))
        if not announced and os.path.getsize(writer.mcap_path) > 100_000:
            print("recording", flush=True)
            announced = True
        delay = t_start + (k + 1) * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    writer.close()


if __name__ == "__main__":
    main()
