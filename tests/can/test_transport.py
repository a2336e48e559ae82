"""A full transmit queue is retried and counted, never taken for bus-off (transport.send_frame)."""

from __future__ import annotations

import errno

import can
import pytest

from mrm_hw_bridge.transport import TX_RETRIES, TxStats, send_frame, tx_queue_full


class FlakyBus(can.BusABC):
    """Refuses the first ``full`` sends with ENOBUFS (as SocketCAN does), then accepts."""

    def __init__(self, full: int, other: Exception | None = None) -> None:
        self.full, self.other, self.sent = full, other, []
        self.channel_info = "flaky"

    def send(self, msg, timeout=None):
        if self.other is not None:
            raise self.other
        if self.full > 0:
            self.full -= 1
            raise can.CanOperationError("Failed to transmit: [Errno 105] No buffer space available",
                                        error_code=errno.ENOBUFS)
        self.sent.append(msg)

    def _recv_internal(self, timeout):
        return None, False


MSG = can.Message(arbitration_id=0x201, data=[1, 2, 3, 4], is_extended_id=False)


@pytest.mark.parametrize("full", [0, 1, TX_RETRIES])
def test_queue_full_is_retried_until_sent(full):
    stats, bus, waits = TxStats(), FlakyBus(full), []
    assert send_frame(bus, MSG, stats, sleep=waits.append)
    assert bus.sent == [MSG] and stats.retries == full and stats.dropped == 0 and len(waits) == full


def test_queue_still_full_after_the_retries_drops_and_counts_without_raising():
    stats, bus = TxStats(), FlakyBus(TX_RETRIES + 5)
    assert not send_frame(bus, MSG, stats, sleep=lambda s: None)
    assert not bus.sent and stats.dropped == 1 and stats.retries == TX_RETRIES


def test_other_errors_propagate_as_before():
    with pytest.raises(can.CanOperationError):
        send_frame(FlakyBus(0, can.CanOperationError("Network is down", error_code=errno.ENETDOWN)), MSG, TxStats())


def test_queue_full_detection():
    assert tx_queue_full(can.CanOperationError("x", error_code=errno.ENOBUFS))
    assert tx_queue_full(can.CanOperationError("Transmit buffer full"))  # pcan / kvaser wording
    assert not tx_queue_full(can.CanOperationError("bus off", error_code=errno.ENETDOWN))
