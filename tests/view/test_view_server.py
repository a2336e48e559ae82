"""ViewServer over a real WebSocket: channels and schemas, the transforms against forward kinematics,
the force arrow against the wrench, the URDF's visual shapes, decimation to the display rate."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from fox_client import listen
from mrm_common import messages as M
from mrm_common import topics as T
from mrm_description.model import RobotModel
from mrm_description.robot_spec import load_robot
from mrm_tools.view.server import ViewServer

BOX = '<visual><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.05 0.06 0.2"/></geometry></visual>'


def quat_matrix(x, y, z, w):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def chain_position(transforms: list[dict], child: str) -> np.ndarray:
    """Compose the received parent→child transforms from base_link to ``child`` (own code, numpy)."""
    by_child = {t["child_frame_id"]: t for t in transforms}
    R, p, path = np.eye(3), np.zeros(3), []
    while child in by_child:
        path.append(by_child[child])
        child = by_child[child]["parent_frame_id"]
    assert child == "base_link"
    for t in reversed(path):
        tr, q = t.get("translation", {}), t.get("rotation", {})
        p = p + R @ np.array([tr.get(k, 0.0) for k in "xyz"])
        R = R @ quat_matrix(*(q.get(k, 0.0) for k in "xyzw"))
    return p


@pytest.fixture(scope="module")
def served():
    spec = load_robot("chain3")
    urdf = spec.to_urdf().replace('<link name="link_2">', '<link name="link_2">' + BOX, 1)
    n, rng = spec.n, np.random.default_rng(4)
    qs = [rng.uniform(-1, 1, n) for _ in range(400)]
    forces = [rng.normal(0, 3, 3) for _ in range(400)]
    srv = ViewServer(port=0, rate_hz=50.0)
    out = {}
    client = threading.Thread(target=lambda: out.setdefault("rx", listen(srv.port, 4.0)))
    client.start()
    time.sleep(0.8)   # connect and subscribe
    srv.feed(T.ROBOT_DESCRIPTION.name, 0, M.encode_string(urdf))
    for k in range(400):          # 1 kHz stamps, 0.4 s of cycles
        t = 1_000_000_000 + k * 1_000_000
        srv.feed(T.JOINT_STATES.name, t, M.encode_joint_state(t, M.joint_names(n), qs[k], np.zeros(n), np.zeros(n)))
        srv.feed(T.WRENCH.name, t, M.encode_wrench_stamped(t, forces[k]))
        srv.feed(T.INTENTION.name, t, M.encode_joint_trajectory(t, M.joint_names(n), qs[k] - 0.01, np.zeros(n),
                                                                  np.zeros(n)))
        time.sleep(0.0005)
    client.join()
    srv.stop()
    return out["rx"], RobotModel(spec), {1_000_000_000 + k * 1_000_000: (qs[k], forces[k]) for k in range(400)}


def test_channels_and_schemas(served):
    rx, _, _ = served
    ch = rx.channels
    assert ch["/tf"]["schemaName"] == "foxglove.FrameTransforms" and ch["/tf"]["encoding"] == "protobuf"
    assert ch["/mrm/view/markers"]["schemaName"] == "foxglove.SceneUpdate"
    assert ch["/mrm/view/robot"]["schemaName"] == "foxglove.SceneUpdate"
    assert ch["/mrm/joint_states"]["encoding"] == "cdr" and ch["/mrm/joint_states"]["schemaName"] == "sensor_msgs/msg/JointState"
    assert ch["/mrm/wrench"]["schemaName"] == "geometry_msgs/msg/WrenchStamped"
    assert ch["/mrm/view/tracking_error"]["encoding"] == "json"
    assert rx.server_info["name"] == "mrm view"


def test_decimated_to_the_display_rate_by_stamp(served):
    rx, _, _ = served
    # 0.4 s of 1 kHz stamps at 50 Hz: one per 20 ms window = 20 (joint_states and wrench pass together)
    assert len(rx.messages["/mrm/joint_states"]) == 20
    assert len(rx.messages["/tf"]) == 20 and len(rx.messages["/mrm/view/markers"]) == 20


def test_transforms_put_the_handle_where_forward_kinematics_puts_it(served):
    rx, model, sent = served
    for log_time, _rx, tf in rx.messages["/tf"]:
        q, _f = sent[log_time]
        assert np.allclose(chain_position(tf["transforms"], "tool0"), model.handle_position(q), atol=1e-9)
        assert {t["child_frame_id"] for t in tf["transforms"]} == {"link_1", "link_2", "link_3", "tool0"}


def test_force_arrow_equals_the_wrench_and_starts_at_the_handle(served):
    rx, model, sent = served
    for k, (log_time, _rx, upd) in enumerate(rx.messages["/mrm/view/markers"]):
        q, f = sent[log_time]
        ent = {e["id"]: e for e in upd["entities"]}
        arrow = ent["force"]["arrows"][0]
        meta = {kv["key"]: kv["value"] for kv in ent["force"]["metadata"]}
        length = arrow.get("shaft_length", 0.0) + arrow.get("head_length", 0.0)
        o = arrow["pose"]["orientation"]
        direction = quat_matrix(*(o.get(k, 0.0) for k in "xyzw"))[:, 0]
        assert np.allclose(direction * length / float(meta["m_per_n"]), f, atol=1e-6)
        pos = arrow["pose"]["position"]
        assert np.allclose([pos.get(k, 0.0) for k in "xyz"], model.handle_position(q), atol=1e-9)
        hp = ent["handle"]["spheres"][0]["pose"]["position"]
        assert np.allclose([hp.get(k, 0.0) for k in "xyz"], model.handle_position(q), atol=1e-9)
        assert ("intention_estimate" in ent) == (k > 0)   # q̂ of t_k arrives after q and f of t_k


def test_robot_shapes_come_from_the_urdf_visuals(served):
    rx, _, _ = served
    (_, _, upd), = rx.messages["/mrm/view/robot"]
    ents = upd["entities"]
    # the description's own shapes (one entity per link with visuals) plus the box added to link_2
    assert {e["frame_id"] for e in ents} >= {"link_1", "link_2"}
    (ent,) = [e for e in ents if e["frame_id"] == "link_2" and e.get("cubes")]
    cube = ent["cubes"][0]
    assert [cube["size"][k] for k in "xyz"] == pytest.approx([0.05, 0.06, 0.2])
    assert cube["pose"]["position"]["z"] == pytest.approx(0.1)


def test_tracking_error_is_q_minus_q_hat(served):
    rx, _, _ = served
    msgs = rx.messages["/mrm/view/tracking_error"]
    assert msgs and all(np.allclose(m["error_rad"], 0.01) for _, _, m in msgs)


def test_a_late_client_gets_the_robot_again():
    spec = load_robot("planar2")
    srv = ViewServer(port=0, rate_hz=50.0)
    srv.feed(T.ROBOT_DESCRIPTION.name, 0, M.encode_string(spec.to_urdf()))      # before anyone listens
    out = {}
    client = threading.Thread(target=lambda: out.setdefault("rx", listen(srv.port, 2.0)))
    client.start()
    time.sleep(0.8)
    for k in range(5):                                                          # the feed goes on
        t = 10**9 + k * 10**6
        srv.feed(T.JOINT_STATES.name, t, M.encode_joint_state(t, M.joint_names(2), np.zeros(2), np.zeros(2),
                                                                np.zeros(2)))
    client.join()
    srv.stop()
    rx = out["rx"]
    assert len(rx.messages["/mrm/robot_description"]) >= 1 and len(rx.messages["/mrm/view/robot"]) >= 1
