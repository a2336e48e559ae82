"""A Foxglove WebSocket client for the suite (protocol foxglove.sdk.v1 / foxglove.websocket.v1).

Connects, records the advertised channels, subscribes to all, and decodes each message with the
schema the server advertised: protobuf from its FileDescriptorSet, JSON, and CDR (ros2msg) with
mrm's rosbags type store — so a wrong schema or encoding fails here, as it would in the app.
"""

from __future__ import annotations

import base64
import json
import struct
import time
from dataclasses import dataclass, field

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.json_format import MessageToDict
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect


from mrm_common import message_decoding as MD


@dataclass
class Received:
    channels: dict[str, dict] = field(default_factory=dict)        # topic -> advertised channel
    messages: dict[str, list[tuple[int, float, object]]] = field(default_factory=dict)  # (log time, rx time, decoded)
    server_info: dict = field(default_factory=dict)


def _protobuf_class(channel: dict):
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


def _decoder(channel: dict):
    enc = channel["encoding"]
    if enc == "protobuf":
        cls = _protobuf_class(channel)
        return lambda b: MessageToDict(cls.FromString(b), preserving_proto_field_name=True)
    if enc == "json":
        return lambda b: json.loads(b)
    if enc == "cdr":
        assert channel["schemaEncoding"] == "ros2msg" and channel["schema"].strip(), channel
        return lambda b, t=channel["schemaName"]: MD.decode(t, b)
    raise AssertionError(f"unknown encoding {enc}")


def listen(port: int, seconds: float, topics: set[str] | None = None, until=None) -> Received:
    """Collect for ``seconds`` (or until ``until(received)``) from ws://127.0.0.1:port."""
    rx = Received()
    by_sub: dict[int, tuple[str, object]] = {}
    next_id = [1]
    with connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"],
                 max_size=None) as ws:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                m = ws.recv(timeout=0.1)
            except TimeoutError:
                if until is not None and until(rx):
                    break
                continue
            except ConnectionClosed:   # the server stopped (the run ended)
                break
            if isinstance(m, str):
                d = json.loads(m)
                if d["op"] == "serverInfo":
                    rx.server_info = d
                elif d["op"] == "advertise":
                    subs = []
                    for c in d["channels"]:
                        rx.channels[c["topic"]] = c
                        if topics is None or c["topic"] in topics:
                            by_sub[next_id[0]] = (c["topic"], _decoder(c))
                            subs.append({"id": next_id[0], "channelId": c["id"]})
                            next_id[0] += 1
                    if subs:
                        # foxglove-sdk 0.30 advertises a channel created while a client is connected a moment
                        # before it accepts subscriptions to it (seen as "unknown channel"); the app subscribes
                        # later anyway (when a panel asks)
                        time.sleep(0.05)
                        ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                continue
            if m[0] != 1:
                continue
            sub, log_time = struct.unpack_from("<IQ", m, 1)
            topic, decode = by_sub[sub]
            rx.messages.setdefault(topic, []).append((log_time, time.monotonic(), decode(m[13:])))
            if until is not None and until(rx):
                break
    return rx
