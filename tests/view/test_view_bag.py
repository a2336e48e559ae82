"""``mrm view BAG``: the bag's robot, transforms and force reach a WebSocket client; pause and seek work."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from fox_client import listen
from mrm_common.bag import read_series
from mrm_tools.sim_recorder import record_lockstep_bag
from mrm_tools.view.bag_player import BagPlayer


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    return record_lockstep_bag(tmp_path_factory.mktemp("viewbag") / "bag", "nominal", 1.0)


def test_bag_is_played_with_transforms_and_force(bag):
    player = BagPlayer(bag, port=0, rate_hz=50.0, speed=2.0)
    got = {}
    th = threading.Thread(target=lambda: got.setdefault("rx", listen(player.server.port, 2.5)))
    th.start()
    time.sleep(0.6)
    player.run(until=1.5)
    th.join()
    player.stop()
    rx = got["rx"]
    assert rx.server_info["capabilities"] and "playbackControl" in rx.server_info["capabilities"]
    assert len(rx.messages.get("/mrm/view/robot", [])) >= 1
    tf, markers = rx.messages["/tf"], rx.messages["/mrm/view/markers"]
    assert len(tf) >= 20 and len(markers) >= 20          # 1 s of bag at ×2 → ≥ 0.5 s shown at 50 Hz
    wrench = read_series(bag, ["/mrm/wrench"])["/mrm/wrench"]
    by_stamp = {int(t): np.asarray(f) for t, f in zip(wrench.stamp_ns, np.asarray(wrench.fields["force"]))}
    for log_time, _, upd in markers:
        meta = {kv["key"]: kv["value"] for e in upd["entities"] if e["id"] == "force" for kv in e["metadata"]}
        assert np.allclose([float(x) for x in meta["force_n"].split()], by_stamp[log_time], atol=1e-6)


def test_pause_and_seek(bag):
    from foxglove.websocket import PlaybackCommand

    player = BagPlayer(bag, port=0, rate_hz=50.0, start_playing=False)

    class Req:
        playback_command, playback_speed, request_id = PlaybackCommand.Play, 1.0, "r1"
        seek_time = None

    state = player.on_playback_control_request(Req())
    assert player.playing and state.request_id == "r1"
    Req.playback_command, Req.seek_time = PlaybackCommand.Pause, player.start_ns + 500_000_000
    player.on_playback_control_request(Req())
    t = threading.Thread(target=player.run, kwargs={"until": 0.3})
    t.start()
    t.join()
    player.stop()
    assert not player.playing
    assert player.position_ns == player.start_ns + 500_000_000
    assert player.times[player.index] >= player.position_ns > player.times[player.index - 1]
