"""Processes of the node graph: executable resolution, environment, prefixed logs, CPU time.

ROS-free: it only starts executables and reads ``/proc``.
"""

from __future__ import annotations

import functools
import os
import random
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

from mrm_common.errors import MrmError
from mrm_common.scenario import config_dir

STACK_DUMP_SIGNAL = signal.SIGUSR1
"""Asks an mrm node for the stack of its threads (faulthandler; the node keeps running)."""
STACK_DUMP_WAIT_S = 1.0
"""How long the launcher waits for that dump before the SIGKILL [s]."""

NETNS_SCRIPT = 'ip link set lo up && (ip route add 224.0.0.0/4 dev lo 2>/dev/null || true); exec "$@"'
EXECUTABLES = {"sim_bridge": ("mrm_sim", "sim_bridge", "mrm_sim.nodes.sim_bridge"),
               "joint_controller": ("mrm_control", "joint_controller", "mrm_control.nodes.joint_controller"),
               "intention_estimator": ("mrm_control", "intention_estimator", "mrm_control.nodes.intention_estimator"),
               "recorder": ("mrm_control", "recorder", "mrm_control.nodes.recorder")}
"""Short names of the executables tests start by hand (package, executable, module); the graph's
nodes come from :mod:`mrm_bringup.graph_description`."""


def repo_root() -> Path:
    return config_dir().parent


def _ours(cand: Path, module: str) -> bool:
    """An executable file that runs ``module`` (python-can ships a ``can_bridge`` script too)."""
    if not (cand.is_file() and os.access(cand, os.X_OK)):
        return False
    try:
        head = cand.read_bytes()[:4096].decode(errors="replace")
    except OSError:
        return False
    return not head.startswith("#!") or "python" not in head.split("\n", 1)[0] or module in head


def resolve_executable(exe: str, install_dirs: list[Path] | None = None, package: str | None = None,
                       module: str | None = None) -> list[str]:
    """argv prefix of an mrm executable, as ``ros2 run`` would find it.

    ``exe`` is a short name of :data:`EXECUTABLES`, or any executable with its ``package`` and
    ``module`` given. Order: ``install/<pkg>/lib/<pkg>/<exe>`` of the given colcon install folders,
    the virtualenv's ``bin/`` (next to this Python), ``lib/<pkg>/<exe>`` under every
    ``AMENT_PREFIX_PATH`` entry, ``PATH`` (a Python script there only if it runs our module), and
    finally ``python -m <module>``.
    """
    if package is None or module is None:
        package, exe, module = EXECUTABLES[exe]
    for base in install_dirs or []:
        cand = Path(base) / package / "lib" / package / exe
        if cand.is_file() and os.access(cand, os.X_OK):
            return [str(cand)]
    cand = Path(sys.executable).parent / exe
    if cand.is_file() and _ours(cand, module) and module in cand.read_text(errors="replace"):
        return [str(cand)]
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        cand = Path(prefix) / "lib" / package / exe
        if cand.is_file() and os.access(cand, os.X_OK):
            return [str(cand)]
    found = shutil.which(exe)
    if found and _ours(Path(found), module):
        return [found]
    return [sys.executable, "-m", module]


def graph_env(domain_id: int | None = None, network: bool = False, base: dict | None = None) -> dict[str, str]:
    """Environment of every graph process (contract "Network"): localhost-only unless ``network``."""
    env = dict(os.environ if base is None else base)
    env["ROS_DOMAIN_ID"] = str(random.randint(1, 100) if domain_id is None else domain_id)
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    if not network:
        profile = str(repo_root() / "config" / "fastdds_localhost.xml")
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = profile
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = profile
    return env


def netns_permitted() -> bool:
    """True if ``unshare -n`` works here (root or user namespaces)."""
    if not shutil.which("unshare") or not shutil.which("ip"):
        return False
    try:
        return subprocess.run(["unshare", "-n", "true"], capture_output=True, timeout=10).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def in_netns(argv: list[str]) -> list[str]:
    """``argv`` wrapped to run in a private network namespace with only loopback up."""
    return ["unshare", "-n", "bash", "-c", NETNS_SCRIPT, "bash", *argv]


def private_netns(argv: list[str], env: dict[str, str], refused_note: str,
                  say: Callable[[str], object] = print) -> list[str]:
    """``argv`` to run in a private network namespace unless this process is in one already
    (``MRM_IN_NETNS=1``); sets ``env["MRM_IN_NETNS"] = "1"`` when it wraps. Where ``unshare -n``
    is not permitted, ``say(refused_note)`` and ``argv`` unchanged (localhost-only DDS still)."""
    if os.environ.get("MRM_IN_NETNS") == "1":
        return argv
    if netns_permitted():
        env["MRM_IN_NETNS"] = "1"
        return in_netns(argv)
    say(refused_note)
    return argv


def wait_forwarding_sigint(proc: subprocess.Popen) -> int:
    """Exit code of ``proc``; a Ctrl-C meanwhile is passed on to it as SIGINT and the wait goes on
    (the child shuts down cleanly and finalises its outputs)."""
    while True:
        try:
            return proc.wait()
        except KeyboardInterrupt:
            proc.send_signal(signal.SIGINT)


def _preexec(rt_priority: int = 0) -> None:
    """preexec: SIGTERM this child when the launcher dies (no orphaned nodes; the recorder still
    finalises); SCHED_FIFO at ``rt_priority`` if > 0 and permitted."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if rt_priority > 0:
        try:  # real-time scheduling where permitted (root / CAP_SYS_NICE); silently normal otherwise
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(rt_priority))
        except (OSError, AttributeError):
            pass


def cpu_seconds(pid: int) -> float:
    """utime + stime of a process (and its reaped children) from /proc [s]; nan if gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return float("nan")
    ticks = os.sysconf("SC_CLK_TCK")
    return (int(fields[11]) + int(fields[12])) / ticks


@dataclass
class ManagedProcess:
    """One graph process with its output prefixed by the node name (console and log file).

    Attributes:
        name: node name (log prefix).
        argv: command line.
    """

    name: str
    argv: list[str]
    env: dict[str, str]
    log_dir: Path | None = None
    echo: TextIO | None = sys.stdout
    proc: subprocess.Popen | None = None
    started_at: float = 0.0
    lines: list[str] = field(default_factory=list)
    _thread: threading.Thread | None = None

    def start(self) -> "ManagedProcess":
        self.proc = subprocess.Popen(self.argv, env=self.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True, text=True, bufsize=1,
                                     preexec_fn=functools.partial(_preexec, int(self.env.get("MRM_RT_PRIORITY", 0) or 0)))
        self.started_at = time.monotonic()
        log = None
        if self.log_dir is not None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            log = open(self.log_dir / f"{self.name}.log", "a", encoding="utf-8")
        self._thread = threading.Thread(target=self._pump, args=(log,), daemon=True)
        self._thread.start()
        return self

    def _pump(self, log) -> None:
        assert self.proc is not None and self.proc.stdout is not None
        for line in self.proc.stdout:
            line = line.rstrip("\n")
            self.lines.append(line)
            if log is not None:
                log.write(line + "\n")
                log.flush()
            if self.echo is not None:
                print(f"[{self.name}] {line}", file=self.echo, flush=True)
        if log is not None:
            log.close()

    @property
    def pid(self) -> int:
        assert self.proc is not None
        return self.proc.pid

    def poll(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def signal(self, sig: int = signal.SIGINT) -> None:
        if self.proc is not None and self.proc.poll() is None:
            try:
                self.proc.send_signal(sig)
            except ProcessLookupError:
                pass

    def wait(self, timeout: float | None = None) -> int | None:
        if self.proc is None:
            return None
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            return None
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        return code

    def stop(self, timeout: float = 5.0, interrupted: bool = False) -> int | None:
        """SIGINT (unless ``interrupted`` already), then SIGTERM, then SIGKILL, ``timeout`` s apart.

        Before the SIGKILL the process is sent :data:`STACK_DUMP_SIGNAL`: an mrm node answers it with
        the Python stack of every thread on its output (:func:`mrm_common.ros.node.run_nodes`), so a
        hung shutdown says where it hung in the node's log."""
        sigs = (signal.SIGTERM, signal.SIGKILL) if interrupted else (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)
        if interrupted and self.wait(timeout) is not None:
            return self.poll()
        for sig in sigs:
            if self.poll() is not None:
                break
            if sig == signal.SIGKILL:
                self.signal(STACK_DUMP_SIGNAL)
                if self.wait(STACK_DUMP_WAIT_S) is not None:
                    break
                print(f"[launcher] {self.name} did not stop on SIGINT and SIGTERM ({timeout:g} s each): killed "
                      f"(its stack at that moment is in its log above)", file=self.echo or sys.stderr, flush=True)
            self.signal(sig)
            if self.wait(timeout) is not None:
                break
        return self.poll()


class LaunchError(MrmError):
    """The graph could not be started or stopped cleanly."""
