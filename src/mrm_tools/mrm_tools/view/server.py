"""The Foxglove WebSocket server of ``mrm view`` (foxglove-sdk), fed contract messages as CDR bytes.

Channels (docs/viewing.md):

* every contract topic it is fed, as received (``cdr`` with the complete ``ros2msg`` schema, so
  the Foxglove app decodes and plots them): joint states, wrench, intention, commands, critic
  weights, diagnostics, run_info, robot_description, …, decimated to the display rate;
* ``/tf`` (foxglove.FrameTransforms): one transform per URDF link, Pinocchio forward kinematics of q;
* ``/mrm/view/robot`` (foxglove.SceneUpdate): the URDF's ``<visual>`` shapes in the link frames;
* ``/mrm/view/markers`` (foxglove.SceneUpdate): handle, handle at q̂, true intention, force arrow;
* ``/mrm/view/tracking_error`` (JSON): q − q̂ per joint [rad] of the cycle of q̂.

Bound to 127.0.0.1 by default; the caller decides nothing else. ROS-free.
"""

from __future__ import annotations

import numpy as np
import foxglove
from foxglove.channels import FrameTransformsChannel, SceneUpdateChannel

from mrm_common import messages as M

from mrm_common import message_decoding as MD
from mrm_common import topics as T
from mrm_common.bag.msgdefs import message_definition
from mrm_common.errors import MrmError
from mrm_common.bag import cdr_reader
from mrm_tools.view.display import CycleFrame, CycleJoin, DisplayRate, header_stamp
from mrm_tools.view.robot_scene import RobotScene
from mrm_tools.view.scene_messages import markers_message, robot_message, transforms_message

DEFAULT_PORT = 8765
DEFAULT_RATE_HZ = 60.0
TF, ROBOT, MARKERS, ERRORS = "/tf", "/mrm/view/robot", "/mrm/view/markers", "/mrm/view/tracking_error"
ERROR_SCHEMA = {"type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "error_rad": {"type": "array", "items": {"type": "number"}},
    "error_mrad": {"type": "array", "items": {"type": "number"}}}}


def topic_types(n_joints: int) -> dict[str, str]:
    """Contract topic → ROS type of an n-joint robot (what the view subscribes to / plays)."""
    return {t.name: t.msgtype for t in T.contract_topics(n_joints, lockstep=True) if t is not T.CLOCK}


class ViewServer:
    """The view: ``feed`` it contract messages; it serves them and the derived 3D scene.

    Args:
        host, port: where the WebSocket listens (port 0 = any free port, see :attr:`port`).
        rate_hz: display rate [Hz] (0 = every message).
        playback_range_ns: (start, end) of a bag being played (advertises playback control).
        listener: handles ``on_playback_control_request`` (the bag player's play/pause/seek).

    A client that subscribes to ``robot_description``, ``run_info`` or ``/mrm/view/robot`` after they
    were sent gets them again (they are latched in ROS; the SDK keeps no last message).
    """

    def __init__(self, host: str = "127.0.0.1", port: int = DEFAULT_PORT, rate_hz: float = DEFAULT_RATE_HZ,
                 playback_range_ns: tuple[int, int] | None = None, listener=None) -> None:
        self.context = foxglove.Context()
        self.playback = listener
        self._resend: set[str] = set()
        caps = [foxglove.Capability.Time]
        try:
            self.server = foxglove.start_server(name="mrm view", host=host, port=port, context=self.context,
                                                capabilities=caps,
                                                # foxglove's stub makes ServerListener a Protocol of every callback;
                                                # this listener implements the two it uses (a partial one works)
                                                server_listener=self,  # type: ignore[arg-type]
                                                playback_time_range=playback_range_ns)
        except Exception as exc:   # the SDK raises its own error type for a busy port
            raise MrmError(f"mrm view: cannot serve on {host}:{port}: {exc}") from exc
        self.rate = DisplayRate(rate_hz)
        self.join = CycleJoin()
        self.scene: RobotScene | None = None
        self.urdf = ""
        self._raw: dict[str, foxglove.Channel] = {}
        self._types: dict[str, str] = {}
        self._latched: dict[str, tuple[int, bytes]] = {}
        self.tf = FrameTransformsChannel(TF, context=self.context)
        self.robot = SceneUpdateChannel(ROBOT, context=self.context)
        self.markers = SceneUpdateChannel(MARKERS, context=self.context)
        self.errors = foxglove.Channel(ERRORS, schema=ERROR_SCHEMA, context=self.context)
        self.frames = 0
        self.last_time_ns = 0
        self.declare({t.name: t.msgtype for t in T.GLOBAL_TOPICS if t is not T.CLOCK})

    @property
    def port(self) -> int:
        return self.server.port

    def declare(self, types: dict[str, str]) -> None:
        """Advertise these topics (topic → ROS type) before their first message."""
        for topic, msgtype in types.items():
            self._channel(topic, msgtype)

    def _channel(self, topic: str, msgtype: str) -> foxglove.Channel:
        ch = self._raw.get(topic)
        if ch is None:
            schema = foxglove.Schema(name=msgtype, encoding="ros2msg", data=message_definition(msgtype).encode())
            ch = self._raw[topic] = foxglove.Channel(topic, message_encoding="cdr", schema=schema, context=self.context)
            self._types[topic] = msgtype
        return ch

    # ------------------------------------------------------------------ input
    def feed(self, topic: str, log_time_ns: int, data: bytes, msgtype: str | None = None,
             decimate: bool = True) -> bool:
        """One message; returns True if it was shown (not decimated). Bad bytes are skipped.

        ``decimate=False``: the caller already chose it (the live view's poll takes one per display period
        of wall time); its stamp still becomes the log time."""
        self.resend_pending()
        msgtype = msgtype or self._types.get(topic) or topic_types(64).get(topic)
        if msgtype is None:
            return False
        t = header_stamp(data) if _has_header(msgtype) else log_time_ns
        if t is None or (decimate and not self.rate.passes(topic, t)):
            return False
        when = t
        self._channel(topic, msgtype).log(data, log_time=when)
        self.last_time_ns = max(self.last_time_ns, when)
        if topic in (T.ROBOT_DESCRIPTION.name, T.RUN_INFO.name):
            self._latched[topic] = (when, data)
        try:
            self._derive(topic, data, when)
        except (cdr_reader.Malformed, ValueError, MrmError, KeyError, IndexError):
            pass   # a malformed or foreign message is shown raw only
        return True

    def _derive(self, topic: str, data: bytes, when: int) -> None:
        if topic == T.ROBOT_DESCRIPTION.name:
            text = str(MD.decode(T.ROBOT_DESCRIPTION.msgtype, data).data)
            if text != self.urdf:
                scene = self.scene = RobotScene(text)
                self.urdf = text
                self.join.reset()
                self.declare(topic_types(scene.n))
            if self.scene is not None:
                self.robot.log(robot_message(self.scene, when), log_time=when)
        elif topic == T.JOINT_STATES.name:
            stamp, _f, _names, q, _v, _e = cdr_reader.decode_joint_state(data)
            self._show(self.join.joint_states(stamp, np.array(q)))
        elif topic == T.WRENCH.name:
            stamp, _f, force, _t = cdr_reader.decode_wrench_stamped(data)
            self._show(self.join.wrench(stamp, np.array(force)))
        elif topic == T.INTENTION.name:
            stamp, _names, points = cdr_reader.decode_joint_trajectory(data)
            err = self.join.tracking_error(stamp, np.array(points[0][0]))
            if err is not None:
                self.errors.log({"stamp_ns": stamp, "error_rad": err.tolist(), "error_mrad": (1e3 * err).tolist()},
                                log_time=when)
        elif topic == T.HUMAN_INTENTION_TRUE.name:
            p = MD.decode(T.HUMAN_INTENTION_TRUE.msgtype, data).point
            self.join.intention_true = np.array([p.x, p.y, p.z])

    def _show(self, frame: CycleFrame | None) -> None:
        if frame is None or self.scene is None or frame.position.shape != (self.scene.n,):
            return
        self.tf.log(transforms_message(self.scene, frame), log_time=frame.stamp_ns)
        self.markers.log(markers_message(self.scene, frame), log_time=frame.stamp_ns)
        self.server.broadcast_time(frame.stamp_ns)
        self.frames += 1

    # ---------------------------------------------------------------- foxglove ServerListener (server thread)
    def on_subscribe(self, client, channel) -> None:
        if channel.topic in (T.ROBOT_DESCRIPTION.name, T.RUN_INFO.name, ROBOT):
            self._resend.add(channel.topic)   # sent from the feeding thread (never log inside this callback)

    def on_unsubscribe(self, client, channel) -> None:
        """Nothing to undo (the SDK calls it on every unsubscribe)."""

    def on_playback_control_request(self, request):
        return self.playback.on_playback_control_request(request) if self.playback is not None else None

    def resend_pending(self) -> None:
        """Send the latched messages a client subscribed to since the last call (the feeding thread calls it)."""
        if self._resend:
            self._resend.clear()
            self.replay_latched()

    def replay_latched(self) -> None:
        """Send robot_description / run_info again (after a seek the app starts afresh)."""
        for topic, (when, data) in list(self._latched.items()):
            self._channel(topic, self._types[topic]).log(data, log_time=when)
            if topic == T.ROBOT_DESCRIPTION.name and self.scene is not None:
                self.robot.log(robot_message(self.scene, when), log_time=when)

    def reset(self) -> None:
        """Forget decimation and cycle pairing (after a seek)."""
        self.rate.reset()
        self.join.reset()

    def stop(self) -> None:
        self.server.stop()


def _has_header(msgtype: str) -> bool:
    return msgtype in M.HEADER_TYPES


