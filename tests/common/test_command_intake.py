"""intake_command: the bridges' effort-command gate and its drop reasons."""

from __future__ import annotations

import pytest

from mrm_common.ros.command_intake import STALE_REASONS, intake_command
from mrm_common.ros.diagnostics import DropCounter
from mrm_common.signals import EffortCommand

TOPIC = "/mrm/joint_2/effort_command"
CMD = EffortCommand(1_000_000, 2, 0.5)


class Offer:
    def __init__(self, answer):
        self.answer, self.seen = answer, []

    def __call__(self, cmd):
        self.seen.append(cmd)
        return self.answer


def test_taken_command_is_returned_and_nothing_counted():
    drops, offer = DropCounter(), Offer(None)
    assert intake_command(drops, 2, (CMD, ""), True, offer) is CMD
    assert offer.seen == [CMD] and drops.total() == 0


def test_malformed_is_counted_with_the_decoder_reason_and_not_offered():
    drops, offer = DropCounter(), Offer(None)
    assert intake_command(drops, 2, (None, "not_finite"), True, offer) is None
    assert offer.seen == [] and dict(drops.counts) == {(TOPIC, "not_finite"): 1}


def test_before_the_start_nothing_is_offered():
    drops, offer = DropCounter(), Offer(None)
    assert intake_command(drops, 2, (CMD, ""), False, offer) is None
    assert offer.seen == [] and dict(drops.counts) == {(TOPIC, "not_started"): 1}


@pytest.mark.parametrize("refusal", sorted(STALE_REASONS))
def test_timing_refusals_count_as_stale(refusal):
    drops = DropCounter()
    assert intake_command(drops, 2, (CMD, ""), True, Offer(refusal)) is None
    assert dict(drops.counts) == {(TOPIC, "stale"): 1}


def test_other_refusals_keep_their_reason():
    drops = DropCounter()
    assert intake_command(drops, 2, (CMD, ""), True, Offer("estop")) is None
    assert dict(drops.counts) == {(TOPIC, "estop"): 1}
