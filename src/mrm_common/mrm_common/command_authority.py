"""Command authority: a bridge takes joint i's commands only from joint i's controller. ROS-free.

Why a credential in the message: rclpy 7.1.6 cannot tell the publisher of a sample. Its
``message_info`` carries only ``source_timestamp``, ``received_timestamp`` and the
publication/reception sequence numbers (no publisher GID, although rmw has one), and
``Node.get_publishers_info_by_topic`` lists the publishers of a topic (node name,
namespace, endpoint GID) without saying which one sent a given sample. DDS access control
(SROS2) would stop a foreign writer at the middleware, but the PyPI Fast DDS 2.14.5 is
built without the security plugins (docs/security.md). So each command carries a
credential, and the graph is watched for the report:

* **signed** (a run key is set, :data:`COMMAND_KEY_ENV`; ``mrm launch`` and ``mrm can-bench``
  make one per run): the controller puts ``HMAC-SHA256(key, joint ‖ stamp ‖ effort)``
  (first 16 bytes, hex) into the command's ``header.frame_id``; the bridge refuses any
  command whose credential does not verify (``unauthorised``). A foreign writer cannot
  make one without the key (it is in the environment of the run's processes only, not in
  a ROS parameter anyone on the domain could read); a copied command is the controller's
  own (same stamp: the supervisor takes one command per stamp).
* **graph only** (no key, e.g. a hand-made launch): while a command topic has more than one
  publisher, none of its commands is taken (``contested``): the joint goes to the safe torque
  through the watchdog. Safe, but the run does not go on as it would.
* **in-process** (the composed process, controllers called directly, not via DDS): only
  :data:`IN_PROCESS` is taken; whatever arrives on the DDS topic is refused (``not_in_process``).

In every mode the publishers the graph shows on ``joint_<i>/effort_command`` other than the
one node ``joint_<i>_controller`` are reported (``foreign_publishers``), and any refused
command or foreign publisher makes the level ERROR.
"""

from __future__ import annotations

import hmac
import os
import secrets
import struct
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from mrm_common.errors import ConfigError
from mrm_common.signals import EffortCommand

COMMAND_KEY_ENV = "MRM_COMMAND_KEY"
"""Environment variable holding the run's command key (hex, ≥ 16 bytes)."""

TAG_BYTES = 16
_PACK = struct.Struct("<Iqd")

UNAUTHORISED, CONTESTED, NOT_IN_PROCESS = "unauthorised", "contested", "not_in_process"
"""Refusal reasons (counted per joint)."""

SIGNED, GRAPH_ONLY, IN_PROCESS_ONLY = "signed", "graph_only", "in_process"
"""Authority modes (:attr:`CommandAuthority.mode`)."""


class _InProcess:
    """Credential of a command handed over in the same process (never crosses DDS)."""

    def __repr__(self) -> str:
        return "IN_PROCESS"


IN_PROCESS = _InProcess()


def new_command_key() -> str:
    """A fresh random run key (32 bytes, hex) for :data:`COMMAND_KEY_ENV`."""
    return secrets.token_hex(32)


def command_key_from_env(env: Mapping[str, str] | None = None) -> bytes | None:
    """The run key from :data:`COMMAND_KEY_ENV` (None when unset or empty).

    Raises:
        ConfigError: not hex, or shorter than 16 bytes.
    """
    text = (os.environ if env is None else env).get(COMMAND_KEY_ENV, "").strip()
    if not text:
        return None
    try:
        key = bytes.fromhex(text)
    except ValueError:
        raise ConfigError(COMMAND_KEY_ENV, "must be hex digits") from None
    if len(key) < 16:
        raise ConfigError(COMMAND_KEY_ENV, f"must be at least 16 bytes (32 hex digits), got {len(key)}")
    return key


class CommandSigner:
    """Makes the credential of a controller's commands (``header.frame_id``).

    Args:
        key: the run key, or None (no key: the credential is ``""``).
    """

    def __init__(self, key: bytes | None) -> None:
        self.key = key
        # the keyed state made once, copied per command: 2.1 µs against 3.5 µs for hmac.digest (same tag)
        self._keyed = hmac.new(key, digestmod="sha256") if key is not None else None

    def credential(self, command: EffortCommand) -> str:
        """``HMAC-SHA256(key, joint ‖ stamp ‖ effort)[:16]`` in hex; ``""`` without a key."""
        if self._keyed is None:
            return ""
        mac = self._keyed.copy()
        mac.update(_PACK.pack(int(command.joint_index), int(command.stamp_ns), float(command.effort)))
        return mac.digest()[:TAG_BYTES].hex()


@dataclass(frozen=True)
class PublisherInfo:
    """One publisher of a command topic, as the graph shows it."""

    node: str
    namespace: str = "/"
    gid: str = ""

    def __str__(self) -> str:
        ns = self.namespace.rstrip("/")
        return f"{ns}/{self.node}" + (f" (gid {self.gid})" if self.gid else "")


def controller_node(joint_index: int) -> str:
    """The node allowed to command joint ``joint_index``: ``joint_<i>_controller``."""
    return f"joint_{joint_index}_controller"


class CommandAuthority:
    """Who may command each joint of an n-joint bridge (see module docstring).

    Args:
        n: number of joints.
        key: the run key (signed mode), or None (graph only).
        in_process: the composed process: only :data:`IN_PROCESS` commands are taken.
        expected_node: the node allowed per joint (default ``joint_<i>_controller``).
    """

    def __init__(self, n: int, key: bytes | None = None, in_process: bool = False,
                 expected_node: Callable[[int], str] = controller_node) -> None:
        self.n = int(n)
        self.mode = IN_PROCESS_ONLY if in_process else (SIGNED if key is not None else GRAPH_ONLY)
        self._signer = CommandSigner(key)
        self._expected = expected_node
        self.refused: Counter = Counter()          # (joint, reason) -> count
        self.foreign: dict[int, tuple[PublisherInfo, ...]] = {}
        self.publisher_count: dict[int, int] = {}
        self.foreign_seen: dict[int, set[PublisherInfo]] = {}

    def check(self, command: EffortCommand, credential: object) -> str | None:
        """None if ``command`` may be applied, else why not (also counted).

        ``credential``: the command's ``header.frame_id`` (DDS) or :data:`IN_PROCESS`.
        """
        reason = self._judge(command, credential)
        if reason is not None:
            self.refused[(int(command.joint_index), reason)] += 1
        return reason

    def _judge(self, command: EffortCommand, credential: object) -> str | None:
        if self.mode == IN_PROCESS_ONLY:
            return None if credential is IN_PROCESS else NOT_IN_PROCESS
        if credential is IN_PROCESS:
            return None   # a bridge that also has in-process controllers
        if self.mode == SIGNED:
            good = self._signer.credential(command)
            ok = isinstance(credential, str) and hmac.compare_digest(credential.encode(), good.encode())
            return None if ok else UNAUTHORISED
        if self.publisher_count.get(int(command.joint_index), 1) > 1:
            return CONTESTED
        return None

    def observe_publishers(self, joint_index: int, publishers: Sequence[PublisherInfo]) -> None:
        """The graph's publishers on ``joint_<i>/effort_command`` now (the bridge polls them)."""
        j = int(joint_index)
        self.publisher_count[j] = len(publishers)
        # an endpoint whose node is not discovered yet (rmw: _NODE_NAME_UNKNOWN_) is judged at the next poll
        publishers = [p for p in publishers if p.node and not p.node.startswith("_NODE_NAME_UNKNOWN")]
        expected = self._expected(j)
        own = [p for p in publishers if p.node == expected]
        foreign = [p for p in publishers if p.node != expected]
        if self.mode != SIGNED:
            # a second 'controller' too; with signed commands a second endpoint of the controller's name is
            # the restarted controller beside the killed one's endpoint whose DDS lease has not run out yet
            # (its commands are authenticated either way)
            foreign += own[1:]
        self.foreign[j] = tuple(foreign)
        self.foreign_seen.setdefault(j, set()).update(foreign)

    def refused_total(self, joint_index: int | None = None) -> int:
        return sum(c for (j, _), c in self.refused.items() if joint_index is None or j == joint_index)

    def level(self) -> int:
        """0 OK, 2 ERROR (a command was refused, or a foreign publisher is or was on a command topic)."""
        return 2 if self.refused or any(self.foreign_seen.values()) else 0

    def message(self) -> str:
        """One line for the diagnostics message ('' when all is well)."""
        parts = []
        for j in range(1, self.n + 1):
            seen = sorted(map(str, self.foreign_seen.get(j, ())))
            count = self.refused_total(j)
            if count or seen:
                who = f" from {', '.join(seen)}" if seen else ""
                parts.append(f"joint_{j}: {count} command(s) refused{who}")
        return "foreign commands: " + "; ".join(parts) if parts else ""

    def status(self) -> dict[str, str]:
        """Key values for /diagnostics (and the run summary)."""
        kv = {"command_authority": self.mode, "commands_refused": str(self.refused_total())}
        for (j, reason), c in sorted(self.refused.items()):
            kv[f"joint_{j}_refused_{reason}"] = str(c)
        for j, pubs in sorted(self.foreign_seen.items()):
            if pubs:
                kv[f"joint_{j}_foreign_publishers"] = ", ".join(sorted(map(str, pubs)))
        return kv
