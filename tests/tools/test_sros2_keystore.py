"""SROS2 keystore (mrm_tools.sros2_keystore): the documented layout, a verifiable chain and signatures,
one enclave per node with the command topics granted to their controllers only; and what
ROS_SECURITY_ENABLE=true does with the PyPI wheels (docs/security.md)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import textwrap

import pytest
from cryptography import x509

from mrm_common.errors import ConfigError
from mrm_tools.sros2_keystore import create_keystore


@pytest.fixture(scope="module")
def keys(tmp_path_factory):
    root = tmp_path_factory.mktemp("ks") / "keys"
    return root, create_keystore(root, 2)


def test_layout_and_one_enclave_per_node(keys):
    root, enclaves = keys
    assert {"/mrm/sim_bridge", "/mrm/intention_estimator", "/mrm/recorder", "/mrm/mrm_view",
            "/mrm/joint_1_controller", "/mrm/joint_2_controller"} <= set(enclaves)
    for f in ("public/ca.cert.pem", "public/identity_ca.cert.pem", "public/permissions_ca.cert.pem",
              "private/ca.key.pem", "enclaves/governance.xml", "enclaves/governance.p7s"):
        assert (root / f).is_file(), f
    for e in enclaves:
        d = root / "enclaves" / e.strip("/")
        for f in ("cert.pem", "key.pem", "permissions.xml", "permissions.p7s", "identity_ca.cert.pem",
                  "permissions_ca.cert.pem", "governance.p7s"):
            assert (d / f).is_file(), (e, f)          # the links resolve
        assert (d / "key.pem").stat().st_mode & 0o077 == 0
    with pytest.raises(ConfigError, match="not empty"):
        create_keystore(root, 2)


def test_certificates_chain_to_the_ca(keys):
    root, enclaves = keys
    ca = x509.load_pem_x509_certificate((root / "public/identity_ca.cert.pem").read_bytes())
    for e in enclaves:
        cert = x509.load_pem_x509_certificate((root / "enclaves" / e.strip("/") / "cert.pem").read_bytes())
        cert.verify_directly_issued_by(ca)
        assert cert.subject.rfc4514_string() == f"CN={e}"


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs the openssl CLI")
def test_signatures_verify_with_openssl(keys):
    root, enclaves = keys
    ca = root / "public/permissions_ca.cert.pem"
    for p7s in [root / "enclaves/governance.p7s"] + [root / "enclaves" / e.strip("/") / "permissions.p7s"
                                                     for e in enclaves]:
        cp = subprocess.run(["openssl", "smime", "-verify", "-in", str(p7s), "-CAfile", str(ca)],
                            capture_output=True, text=True)
        assert cp.returncode == 0 and "Verification successful" in cp.stderr, (p7s, cp.stderr)


def test_effort_command_is_granted_to_its_controller_only(keys):
    root, enclaves = keys
    for e in enclaves:
        xml = (root / "enclaves" / e.strip("/") / "permissions.xml").read_text()
        pub = re.search(r"<publish><topics>(.*?)</topics></publish>", xml).group(1)
        for i in (1, 2):
            granted = f"<topic>rt/mrm/joint_{i}/effort_command</topic>" in pub
            # the composed process holds every controller (one participant, one enclave)
            assert granted == (e in (f"/mrm/joint_{i}_controller", "/mrm/control_graph")), (e, i)
        assert "<default>DENY</default>" in xml and f"<subject_name>CN={e}</subject_name>" in xml


@pytest.mark.ros
def test_security_enable_with_the_pypi_wheels_fails_closed(keys, tmp_path):
    """rcl finds the enclave in this keystore; the PyPI Fast DDS has no security plugins, so the node
    is not created (it never runs unsecured). A wheel with security would have to create it."""
    root, _ = keys
    script = textwrap.dedent("""
        import rclpy
        rclpy.init(args=["x", "--ros-args", "--enclave", "/mrm/joint_1_controller"])
        try:
            n = rclpy.create_node("joint_1_controller")
            print("CREATED")
        except Exception as exc:
            print("REFUSED", exc)
    """)
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[1] / "graph"))
    from graph_support import run_in_private_netns

    env = {**__import__("os").environ, "ROS_SECURITY_KEYSTORE": str(root), "ROS_SECURITY_ENABLE": "true",
           "ROS_SECURITY_STRATEGY": "Enforce"}
    cp = run_in_private_netns([sys.executable, "-c", script], timeout=60, env=env)
    out = cp.stdout + cp.stderr
    assert "does not exist" not in out, out          # the layout is what rcl looks for
    if "REFUSED" in out:
        assert "security libraries" in out, out       # Fast DDS built without -DSECURITY=ON
    else:
        assert "CREATED" in out, out
