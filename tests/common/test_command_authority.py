"""command_authority: signed, graph-only and in-process modes; the report; the intake seam."""

from __future__ import annotations

import hashlib
import hmac
import struct

import pytest

from mrm_common.command_authority import (COMMAND_KEY_ENV, CONTESTED, IN_PROCESS, NOT_IN_PROCESS, UNAUTHORISED,
                                          CommandAuthority, CommandSigner, PublisherInfo, command_key_from_env,
                                          new_command_key)
from mrm_common.errors import ConfigError
from mrm_common.signal_cdr import effort_command_to_cdr
from mrm_common.ros import wire
from mrm_common.ros.command_intake import intake_command
from mrm_common.ros.diagnostics import DropCounter
from mrm_common.signals import EffortCommand

KEY = bytes(range(32))
CMD = EffortCommand(3_000_000, 1, 0.25)
OWN = PublisherInfo("joint_1_controller", "/", "aa")
ROGUE = PublisherInfo("rogue", "/", "bb")


def test_credential_is_the_documented_hmac_and_travels_in_frame_id():
    tag = CommandSigner(KEY).credential(CMD)
    expect = hmac.new(KEY, struct.pack("<Iqd", 1, 3_000_000, 0.25), hashlib.sha256).hexdigest()[:32]
    assert tag == expect
    data = effort_command_to_cdr(CMD, tag)
    assert wire.command_credential(data) == tag
    assert wire.effort_command_in(data, 1)[0] == CMD      # the decoder is unchanged by the credential
    assert wire.command_credential(b"\x00\x01") == ""
    assert CommandSigner(None).credential(CMD) == ""


def test_signed_mode_takes_only_the_key_holders_commands():
    auth = CommandAuthority(2, KEY)
    signer = CommandSigner(KEY)
    assert auth.mode == "signed"
    assert auth.check(CMD, signer.credential(CMD)) is None
    forged = EffortCommand(CMD.stamp_ns, 1, 1e9)                       # same stamp, other effort
    assert auth.check(forged, signer.credential(CMD)) == UNAUTHORISED  # a copied tag does not fit
    assert auth.check(forged, "") == UNAUTHORISED
    assert auth.check(forged, CommandSigner(bytes(32)).credential(forged)) == UNAUTHORISED  # other key
    other_joint = EffortCommand(CMD.stamp_ns, 2, CMD.effort)
    assert auth.check(other_joint, signer.credential(CMD)) == UNAUTHORISED  # joint is part of the MAC
    assert auth.refused_total(1) == 3 and auth.refused_total(2) == 1
    assert auth.level() == 2 and "joint_1: 3 command(s) refused" in auth.message()
    assert auth.status()["joint_1_refused_unauthorised"] == "3"


def test_graph_only_mode_refuses_all_while_contested_and_reports_the_foreigner():
    auth = CommandAuthority(1, None)
    assert auth.mode == "graph_only"
    auth.observe_publishers(1, [OWN])
    assert auth.check(CMD, "") is None and auth.level() == 0 and auth.message() == ""
    auth.observe_publishers(1, [OWN, ROGUE])
    assert auth.check(CMD, "") == CONTESTED
    auth.observe_publishers(1, [OWN])                  # the rogue left: taken again, the report stays
    assert auth.check(CMD, "") is None
    assert auth.level() == 2 and "/rogue (gid bb)" in auth.status()["joint_1_foreign_publishers"]


def test_a_second_node_with_the_controllers_name_is_foreign_without_a_key():
    auth = CommandAuthority(1)
    auth.observe_publishers(1, [OWN, PublisherInfo("joint_1_controller", "/", "cc")])
    assert len(auth.foreign[1]) == 1 and auth.level() == 2


def test_with_a_key_a_restarted_controller_beside_its_stale_endpoint_is_no_rogue():
    # the killed controller's endpoint lingers until its DDS lease runs out; the restarted one signs
    auth = CommandAuthority(1, KEY)
    auth.observe_publishers(1, [OWN, PublisherInfo("joint_1_controller", "/", "cc")])
    assert auth.foreign[1] == () and auth.level() == 0
    assert auth.check(CMD, "") == UNAUTHORISED and auth.level() == 2   # an unsigned copy is still refused


def test_an_endpoint_of_a_node_not_yet_discovered_is_not_reported():
    auth = CommandAuthority(1, KEY)
    auth.observe_publishers(1, [PublisherInfo("_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_", "dd")])
    assert auth.level() == 0


def test_in_process_mode_takes_only_in_process_commands():
    auth = CommandAuthority(1, KEY, in_process=True)
    assert auth.check(CMD, IN_PROCESS) is None
    assert auth.check(CMD, CommandSigner(KEY).credential(CMD)) == NOT_IN_PROCESS


def test_intake_counts_the_refusal_and_never_offers_the_command():
    auth, drops, offered = CommandAuthority(1, KEY), DropCounter(), []
    assert intake_command(drops, 1, (CMD, ""), True, lambda c: offered.append(c), auth, "beef") is None
    assert offered == [] and drops.values()["dropped_mrm.joint_1.effort_command_unauthorised"] == "1"
    tag = CommandSigner(KEY).credential(CMD)
    assert intake_command(drops, 1, (CMD, ""), True, lambda c: offered.append(c), auth, tag) is CMD
    # refused before the start too (counted as foreign, not as not_started)
    assert intake_command(drops, 1, (CMD, ""), False, lambda c: None, auth, "") is None
    assert auth.refused_total() == 2


def test_key_from_env():
    k = new_command_key()
    assert command_key_from_env({COMMAND_KEY_ENV: k}) == bytes.fromhex(k)
    assert command_key_from_env({}) is None and command_key_from_env({COMMAND_KEY_ENV: " "}) is None
    with pytest.raises(ConfigError, match="hex"):
        command_key_from_env({COMMAND_KEY_ENV: "xyz"})
    with pytest.raises(ConfigError, match="16 bytes"):
        command_key_from_env({COMMAND_KEY_ENV: "abcd"})
