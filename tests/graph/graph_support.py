"""Graph tests: every rclpy process runs in a private network namespace.

:func:`netns_run` (fixture) runs a command inside ``unshare -n`` with only loopback up,
localhost-only discovery, the loopback Fast DDS profile and a random ``ROS_DOMAIN_ID``;
where ``unshare -n`` is not permitted it runs the command directly only if this pytest is
already inside such a namespace (``scripts/in_netns.sh``), else the test is skipped with
the reason. The pytest process itself never starts rclpy. Probe scripts in ``probes/``
print their findings as one ``RESULT {json}`` line (:func:`probe_result`).
"""

from __future__ import annotations

import functools
import json
import os
import random
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from mrm_tools.graph_procs import graph_env, in_netns, netns_permitted

HERE = Path(__file__).resolve().parent
PROBES = HERE / "probes"
PYTHON = sys.executable


@functools.lru_cache(maxsize=1)
def _netns_ok() -> bool:
    return netns_permitted()


def run_in_private_netns(argv: list[str], timeout: float = 120.0, env: dict | None = None,
                         cwd: str | Path | None = None) -> subprocess.CompletedProcess:
    """Run ``argv`` in a fresh private network namespace (random domain id); skip if impossible."""
    if _netns_ok():
        cmd = in_netns(argv)
    elif os.environ.get("MRM_IN_NETNS") == "1":
        cmd = argv
    else:
        pytest.skip("needs a private network namespace: `unshare -n` is not permitted here "
                    "(run inside scripts/in_netns.sh or as a user allowed to unshare)")
    full = graph_env(random.randint(1, 100), network=False, base=env)
    full["MRM_IN_NETNS"] = "1"
    proc = subprocess.Popen(cmd, env=full, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd,
                            start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)  # the whole namespace's session; nodes die with their parent
        out, err = proc.communicate()
        pytest.fail(f"{' '.join(argv)} timed out after {timeout} s\n{out[-4000:]}\n{err[-4000:]}")
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def probe_result(cp: subprocess.CompletedProcess) -> dict:
    """The ``RESULT {json}`` line of a probe's output (fails with the output tail if absent)."""
    for line in reversed(cp.stdout.splitlines()):
        if line.startswith("RESULT "):
            return json.loads(line[len("RESULT "):])
    pytest.fail(f"probe printed no RESULT (exit {cp.returncode})\nstdout:\n{cp.stdout[-6000:]}\n"
                f"stderr:\n{cp.stderr[-6000:]}")


def run_probe(name: str, *args: str, timeout: float = 120.0) -> dict:
    """Run ``probes/<name>.py ARGS`` in a private namespace and return its RESULT."""
    cp = run_in_private_netns([PYTHON, str(PROBES / f"{name}.py"), *args], timeout=timeout)
    return probe_result(cp)


_SHARED: dict[tuple, dict] = {}


def shared_probe(request, name: str, *args: str, timeout: float = 120.0) -> dict:
    """:func:`run_probe`, run once for all the tests that read it (a module's checks of one run).

    One run per attempt: a test rerun after a failure (tests/conftest.py ``GRAPH_RERUNS``) gets a
    fresh run, shared with the other reruns; a module-scoped fixture would hand it the failed run's
    result again.
    """
    key = (name, args, getattr(request.node, "execution_count", 1))
    if key not in _SHARED:
        _SHARED[key] = run_probe(name, *args, timeout=timeout)
    return _SHARED[key]
