"""Kill tests (issue 6): SIGINT / SIGTERM finalise the bag; after SIGKILL it is readable up to the last
complete chunk and `repair` makes it a complete bag that rosbags opens."""

from __future__ import annotations

import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mrm_common.bag import read_bag
from mrm_common.bag.repair import repair

rosbags_highlevel = pytest.importorskip("rosbags.highlevel")
RECORDER = Path(__file__).with_name("kill_recorder.py")


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _record_then(sig: int, tmp_path: Path, threaded: bool = False) -> tuple[Path, int, int]:
    """Start the recorder, let it run ≈0.5 s past its first chunk, send ``sig``; (bag, handed, returncode)."""
    bag, counter = tmp_path / "bag", tmp_path / "counter"
    counter.write_bytes(b"\0" * 8)
    cmd = [sys.executable, str(RECORDER), str(bag), str(counter)] + (["--threaded"] if threaded else [])
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert line.strip() == "recording", proc.stderr.read()
        time.sleep(0.5)
        proc.send_signal(sig)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    handed = struct.unpack("<Q", counter.read_bytes())[0]
    return bag, handed, proc.returncode


def _rosbags_count(bag: Path) -> int:
    with rosbags_highlevel.AnyReader([bag], default_typestore=_typestore()) as reader:
        assert sum(1 for _ in reader.messages()) == reader.message_count
        return reader.message_count


@pytest.mark.parametrize("sig,threaded", [(signal.SIGINT, False), (signal.SIGTERM, False), (signal.SIGTERM, True)],
                         ids=["SIGINT", "SIGTERM", "SIGTERM-threaded"])
def test_sigint_sigterm_finalise(tmp_path, sig, threaded):
    bag, handed, code = _record_then(sig, tmp_path, threaded)
    assert code in (-sig, 128 + sig, 1)  # SIGINT: KeyboardInterrupt; SIGTERM: SystemExit(143)
    assert (bag / "metadata.yaml").is_file()
    count = _rosbags_count(bag)
    assert handed <= count <= handed + 1  # the signal may land between write() and the counter update
    assert count > 1000
    report = repair(bag)
    assert not report.repaired and report.messages_recovered == count  # nothing to repair


def test_sigkill_keeps_complete_chunks_and_repairs(tmp_path):
    bag, handed, code = _record_then(signal.SIGKILL, tmp_path)
    assert code == -signal.SIGKILL
    assert not (bag / "metadata.yaml").exists()
    recovered = sum(1 for _ in read_bag(bag))  # readable as it is, up to the last complete chunk
    report = repair(bag)
    lost = handed - recovered
    print(f"SIGKILL: {handed} messages handed to write(), {recovered} recovered, {lost} lost "
          f"({report.chunks_recovered} chunks, {report.bytes_dropped} bytes dropped)")
    assert report.repaired and report.messages_recovered == recovered > 1000
    per_chunk = recovered / report.chunks_recovered
    assert 0 <= lost <= 2 * per_chunk + 11  # at most the chunk being built (and the cycle in flight)
    assert _rosbags_count(bag) == recovered
    from mrm_common.bag.metadata import read_metadata_file

    info = read_metadata_file(bag)
    assert info["message_count"] == recovered and info["custom_data"]["run_info"] == "scenario: kill-test\n"
    times = [m.log_time_ns for m in read_bag(bag, ["/clock"])]
    assert times == sorted(times) and len(times) >= recovered // 11 - 1
