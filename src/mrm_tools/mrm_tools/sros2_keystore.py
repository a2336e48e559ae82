"""An SROS2 keystore for the mrm graph, in the layout ``ros2 security`` makes, without the sros2 CLI.

There is no ``sros2`` on PyPI, so this writes the documented layout (design.ros2.org, "ROS 2
DDS-Security integration"; the sros2 package's ``create_keystore`` / ``create_enclave``) with the
``cryptography`` library::

    KEYSTORE/public/ca.cert.pem              (identity_ca.cert.pem, permissions_ca.cert.pem → it)
    KEYSTORE/private/ca.key.pem              (identity_ca.key.pem, permissions_ca.key.pem → it)
    KEYSTORE/enclaves/governance.xml, governance.p7s
    KEYSTORE/enclaves/mrm/<node>/cert.pem, key.pem, permissions.xml, permissions.p7s,
                                 identity_ca.cert.pem, permissions_ca.cert.pem, governance.p7s

Keys are ECDSA P-256 as sros2's; ``.p7s`` files are S/MIME detached signatures by the
permissions CA. One enclave per node (``/mrm/<node>``), with permissions from
:func:`node_topics`: joint i's ``effort_command`` may be published by ``/mrm/joint_<i>_controller``
only. Whether the middleware enforces it is another matter (docs/security.md: the PyPI Fast DDS
has no security plugins).
"""

from __future__ import annotations

import datetime as dt
import os
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.hazmat.primitives.serialization import pkcs7
from cryptography.x509.oid import NameOID

from mrm_common import topics as T
from mrm_common.errors import ConfigError

CA_NAME = "mrm keystore CA"
VALID_DAYS = 3650
DOMAINS = (0, 232)
ROS_INFRA = ("ros_discovery_info", "rt/rosout", "rt/parameter_events")


def _dds(name: str) -> str:
    """ROS topic → DDS topic (``/mrm/x`` → ``rt/mrm/x``)."""
    return "rt" + name


def node_topics(n: int) -> dict[str, tuple[list[str], list[str]]]:
    """Node → (published, subscribed) ROS topics of the mrm graph with n joints (``*`` = any)."""
    cmd = [T.EFFORT_COMMAND.for_joint(i).name for i in range(1, n + 1)]
    states = [T.PLAYER_STATE.for_joint(i).name for i in range(1, n + 1)]
    bridge_out = [T.JOINT_STATES.name, T.WRENCH.name, T.HUMAN_INTENTION_TRUE.name, T.HUMAN_FORCE_TRUE.name,
                  T.ROBOT_DESCRIPTION.name, T.CLOCK.name, T.DIAGNOSTICS.name]
    out = {
        "sim_bridge": (bridge_out, cmd + [T.ENABLE.name, T.ESTOP.name]),
        "can_bridge": (bridge_out, cmd + [T.ENABLE.name, T.ESTOP.name]),
        "module_emulator": ([T.HUMAN_INTENTION_TRUE.name, T.HUMAN_FORCE_TRUE.name, T.DIAGNOSTICS.name],
                            [T.ENABLE.name, T.ESTOP.name, T.CLOCK.name]),
        "intention_estimator": ([T.INTENTION.name, T.INTENTION_CARTESIAN.name, T.DIAGNOSTICS.name],
                                [T.JOINT_STATES.name, T.WRENCH.name, T.CLOCK.name]),
        "recorder": ([T.DIAGNOSTICS.name], ["*"]),
        "mrm_view": ([], ["*"]),
        "mrm_operator": ([T.ENABLE.name, T.ESTOP.name, T.RUN_INFO.name], [T.DIAGNOSTICS.name, "*"]),
        # the Jazzy launch files' /tf publisher (tf2 publishes the global /tf, /tf_static)
        "robot_state_publisher": (["/tf", "/tf_static", T.ROBOT_DESCRIPTION.name], [T.JOINT_STATES.name, T.CLOCK.name]),
    }
    for i in range(1, n + 1):
        out[f"joint_{i}_controller"] = (
            [T.EFFORT_COMMAND.for_joint(i).name, T.PLAYER_STATE.for_joint(i).name, T.CRITIC.for_joint(i).name,
             T.DIAGNOSTICS.name],
            [T.JOINT_STATES.name, T.INTENTION.name, T.CLOCK.name, *states])
    # the composed process (mrm_bringup control_graph): one participant, one enclave, its nodes' union
    parts = ["sim_bridge", "intention_estimator", *(f"joint_{i}_controller" for i in range(1, n + 1))]
    pubs, subs = (sorted({t for p in parts for t in out[p][k]}) for k in (0, 1))
    out["control_graph"] = (pubs, subs)
    return out


def _name(cn: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, cn)])


def _write_key(path: Path, key) -> None:
    path.write_bytes(key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                       serialization.NoEncryption()))
    os.chmod(path, 0o600)


def _cert(subject: str, issuer_name: x509.Name, public_key, signing_key, ca: bool) -> x509.Certificate:
    now = dt.datetime.now(dt.timezone.utc)
    b = (x509.CertificateBuilder().subject_name(_name(subject)).issuer_name(issuer_name).public_key(public_key)
         .serial_number(x509.random_serial_number()).not_valid_before(now - dt.timedelta(days=1))
         .not_valid_after(now + dt.timedelta(days=VALID_DAYS))
         .add_extension(x509.BasicConstraints(ca=ca, path_length=None), critical=True))
    return b.sign(signing_key, hashes.SHA256())


def _sign(path: Path, data: bytes, cert: x509.Certificate, key) -> None:
    """``path``: S/MIME detached signature of ``data`` (what sros2 writes as ``.p7s``)."""
    smime = (pkcs7.PKCS7SignatureBuilder().set_data(data).add_signer(cert, key, hashes.SHA256())
             .sign(serialization.Encoding.SMIME, [pkcs7.PKCS7Options.Text, pkcs7.PKCS7Options.DetachedSignature]))
    path.write_bytes(smime)


def governance_xml() -> str:
    lo, hi = DOMAINS
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>{lo}</min><max>{hi}</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"""


def permissions_xml(enclave: str, node: str, published: list[str], subscribed: list[str],
                    cert: x509.Certificate) -> str:
    lo, hi = DOMAINS
    fmt = "%Y-%m-%dT%H:%M:%S"
    infra_rq = [f"rq/{enclave.strip('/')}/*", f"rr/{enclave.strip('/')}/*", f"rq/{node}/*", f"rr/{node}/*"]

    def topics(names: list[str]) -> str:
        return "".join(f"<topic>{t if t == '*' else _dds(t)}</topic>" for t in names)

    pub = topics(published) + "".join(f"<topic>{t}</topic>" for t in (*ROS_INFRA, *infra_rq))
    sub = topics(subscribed) + "".join(f"<topic>{t}</topic>" for t in (*ROS_INFRA, *infra_rq))
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{enclave}">
      <subject_name>CN={enclave}</subject_name>
      <validity><not_before>{cert.not_valid_before_utc.strftime(fmt)}</not_before><not_after>{cert.not_valid_after_utc.strftime(fmt)}</not_after></validity>
      <allow_rule>
        <domains><id_range><min>{lo}</min><max>{hi}</max></id_range></domains>
        <publish><topics>{pub}</topics></publish>
        <subscribe><topics>{sub}</topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"""


def _link(path: Path, target: str) -> None:
    if path.is_symlink() or path.exists():
        path.unlink()
    path.symlink_to(target)


def create_keystore(path: Path | str, n_joints: int, prefix: str = "/mrm") -> list[str]:
    """Write the keystore at ``path`` (must not exist or be empty) with one enclave per node; returns the enclaves.

    Raises:
        ConfigError: ``path`` exists and is not empty.
    """
    root = Path(path)
    if root.exists() and any(root.iterdir()):
        raise ConfigError("keystore", f"{root} exists and is not empty")
    for d in ("public", "private", "enclaves"):
        (root / d).mkdir(parents=True, exist_ok=True)
    ca_key = ec.generate_private_key(ec.SECP256R1())
    ca = _cert(CA_NAME, _name(CA_NAME), ca_key.public_key(), ca_key, ca=True)
    (root / "public" / "ca.cert.pem").write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    _write_key(root / "private" / "ca.key.pem", ca_key)
    for kind in ("identity_ca", "permissions_ca"):
        _link(root / "public" / f"{kind}.cert.pem", "ca.cert.pem")
        _link(root / "private" / f"{kind}.key.pem", "ca.key.pem")
    gov = governance_xml().encode()
    (root / "enclaves" / "governance.xml").write_bytes(gov)
    _sign(root / "enclaves" / "governance.p7s", gov, ca, ca_key)
    enclaves = []
    for node, (pub, sub) in node_topics(n_joints).items():
        enclave = f"{prefix.rstrip('/')}/{node}"
        edir = root / "enclaves" / enclave.strip("/")
        edir.mkdir(parents=True, exist_ok=True)
        depth = "../" * (len(enclave.strip("/").split("/")) + 1)
        key = ec.generate_private_key(ec.SECP256R1())
        cert = _cert(enclave, ca.subject, key.public_key(), ca_key, ca=False)
        (edir / "cert.pem").write_bytes(cert.public_bytes(serialization.Encoding.PEM))
        _write_key(edir / "key.pem", key)
        perm = permissions_xml(enclave, node, pub, sub, cert).encode()
        (edir / "permissions.xml").write_bytes(perm)
        _sign(edir / "permissions.p7s", perm, ca, ca_key)
        _link(edir / "identity_ca.cert.pem", f"{depth}public/identity_ca.cert.pem")
        _link(edir / "permissions_ca.cert.pem", f"{depth}public/permissions_ca.cert.pem")
        _link(edir / "governance.p7s", f"{depth[3:]}governance.p7s")
        enclaves.append(enclave)
    return enclaves
