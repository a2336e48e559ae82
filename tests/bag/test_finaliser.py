"""install_signal_finaliser in-process: a signal closes the bag; one landing inside write() waits for it."""

from __future__ import annotations

import os
import signal

import pytest

from mrm_common.bag import BagWriter, TopicSpec, install_signal_finaliser, read_bag, restore_signal_handlers
from mrm_common.bag.metadata import read_metadata_file
from mrm_common.messages import BOOL, encode_bool


@pytest.fixture
def writer(tmp_path):
    bag = BagWriter(tmp_path / "bag", [TopicSpec("/x", BOOL)])
    yield bag
    bag.close()


def test_sigterm_closes_and_exits(writer):
    previous = install_signal_finaliser(writer)
    try:
        writer.write("/x", 1, encode_bool(True))
        with pytest.raises(SystemExit) as exit_info:
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(10_000):  # the handler runs at the next bytecode boundary
                pass
        assert exit_info.value.code == 128 + signal.SIGTERM
    finally:
        restore_signal_handlers(previous)
    assert read_metadata_file(writer.path)["message_count"] == 1


def test_sigint_chains_to_keyboard_interrupt(writer):
    previous = install_signal_finaliser(writer)
    try:
        with pytest.raises(KeyboardInterrupt):
            signal.getsignal(signal.SIGINT)(signal.SIGINT, None)
    finally:
        restore_signal_handlers(previous)
    assert (writer.path / "metadata.yaml").is_file()


def test_signal_during_write_is_deferred(writer):
    closed = []
    previous = install_signal_finaliser(writer, exit_after=False, on_close=closed.append)
    try:
        handler = signal.getsignal(signal.SIGTERM)
        writer._busy = True  # as if the main thread were inside write() when the signal arrived
        handler(signal.SIGTERM, None)
        writer._busy = False
        assert closed == [] and not (writer.path / "metadata.yaml").exists()
        writer.write("/x", 7, encode_bool(False))  # finishes, then the deferred close runs
        assert closed == [signal.SIGTERM]
    finally:
        restore_signal_handlers(previous)
    assert [m.log_time_ns for m in read_bag(writer.path)] == [7]
    assert read_metadata_file(writer.path)["message_count"] == 1


@pytest.mark.parametrize("where", ["between write_many items", "in flush"])
def test_signal_while_the_lock_is_held_between_records_is_deferred(writer, where):
    """The handler closes the bag, which takes the writer's lock: a signal landing while the main thread
    holds the lock outside a record (between the items of write_many, in flush) must wait, not deadlock.
    (It did: a SIGTERM test hung 30 s under load.) The handler is called where the signal would land."""
    closed = []
    previous = install_signal_finaliser(writer, exit_after=False, on_close=closed.append)
    handler = signal.getsignal(signal.SIGTERM)
    try:
        if where == "in flush":
            real = writer._mcap.close_chunk
            fired = []

            def close_chunk():
                if not fired:
                    fired.append(1)
                    handler(signal.SIGTERM, None)  # the lock is held here
                return real()

            writer._mcap.close_chunk = close_chunk
            writer.write("/x", 1, encode_bool(True))
            writer.flush()
        else:
            real_one = writer._write_one
            calls = []

            def write_one(*args):
                real_one(*args)
                calls.append(1)
                if len(calls) == 1:
                    handler(signal.SIGTERM, None)  # after the first record, the lock still held

            writer._write_one = write_one
            writer.write_many(3, [("/x", encode_bool(True)), ("/x", encode_bool(False))])
        assert closed == [signal.SIGTERM]  # handled at the end of the call, bag closed
    finally:
        restore_signal_handlers(previous)
    assert read_metadata_file(writer.path)["message_count"] == (1 if where == "in flush" else 2)
