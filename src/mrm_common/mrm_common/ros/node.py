"""MrmNode (guarded callbacks, stop requests) and :func:`run_node`, the Jazzy ``main()`` idiom.

Executor: ``rclpy.experimental.EventsExecutor`` by default (measured 2-4× lower latency than
the SingleThreadedExecutor here); ``MRM_EXECUTOR=single`` (or an rclpy without it) selects
``SingleThreadedExecutor``. The EventsExecutor hangs when a callback raises, so every
callback goes through :meth:`MrmNode.guard`, which logs the error and stops the node with
exit code 1 instead. A node ends its own run with :meth:`MrmNode.request_stop`.
"""

from __future__ import annotations

import cProfile
import faulthandler
import functools
import gc
import os
import signal
import sys
import json
import time
import traceback
from pathlib import Path
from time import monotonic_ns, perf_counter_ns
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile

from mrm_common.errors import MrmError
from mrm_common.ros import intra_process, record_link
from mrm_common.ros.cycle_timer import CycleTimer, next_due_ns, run_background
from mrm_common.ros.qos import writer_qos
from mrm_common.topics import NAMESPACE

PROFILE_DIR_ENV = "MRM_PROFILE_DIR"
"""Set to a folder: every mrm process profiles its spin with cProfile into ``<folder>/<process>.prof``
(``python -m pstats``; for tuning: cProfile roughly doubles the callbacks' cost)."""
SPIN_TIMEOUT_S = 0.1
"""The spin loop's longest wait for an event [s]: how soon it notices a stop request."""


def make_executor(kind: str | None = None):
    """``events`` (default) or ``single``."""
    kind = kind or os.environ.get("MRM_EXECUTOR", "events")
    if kind == "events":
        try:
            from rclpy.experimental import EventsExecutor

            return EventsExecutor()
        except ImportError:
            pass
    return SingleThreadedExecutor()


class MrmNode(Node):
    """A node that can stop its own run and never lets a callback exception hang the executor."""

    def __init__(self, name: str, **kwargs) -> None:
        # contract topics are relative names: a node without ``-r __ns:=…`` lives in /mrm
        kwargs.setdefault("namespace", NAMESPACE)
        super().__init__(name, **{**intra_process.node_options(), **kwargs})
        self.exit_code: int | None = None
        # time in this node's callbacks [ns], by the wall clock (a vDSO read, ≈ 0.1 µs; the thread's CPU
        # clock is a system call: a pair per callback was ≈ 1.7 µs, 11 callbacks a cycle). It is the
        # callbacks' CPU time while the thread is not preempted (SCHED_FIFO, lockstep on a free core).
        self.callback_ns = 0

    # ------------------------------------------------------------ publishers / subscriptions
    def create_publisher(self, msg_type, topic, qos_profile, **kwargs):
        """An rclpy publisher that counts its messages (:class:`~mrm_common.ros.intra_process.CountingPublisher`);
        in a composed process it also hands them over to the process' own subscribers. A reliable
        volatile writer keeps :data:`~mrm_common.ros.qos.WRITER_HISTORY_DEPTH` samples for a slow reader."""
        if isinstance(qos_profile, QoSProfile):
            qos_profile = writer_qos(qos_profile)
        pub = super().create_publisher(msg_type, topic, qos_profile, **kwargs)
        ipc = intra_process.active()
        tap = record_link.tap_for(pub.topic_name)
        wrapped = (ipc.add_publisher(pub, msg_type, tap) if ipc is not None
                   else intra_process.CountingPublisher(pub, msg_type, tap=tap))
        self.__dict__.setdefault("_mrm_publishers", []).append(wrapped)
        return wrapped

    def create_subscription(self, msg_type, topic, callback, qos_profile, *, raw: bool = False, **kwargs):
        """A DDS subscription, or in a composed process one served in-process where the topic has an
        in-process publisher (:mod:`mrm_common.ros.intra_process`)."""
        ipc = intra_process.active()
        if ipc is None:
            return super().create_subscription(msg_type, topic, callback, qos_profile, raw=raw, **kwargs)
        return ipc.add_subscription(self, msg_type, topic, callback, qos_profile, raw, kwargs)

    def dds_subscription(self, msg_type, topic, callback, qos_profile, *, raw: bool = False, **kwargs):
        """rclpy's own ``create_subscription`` (always DDS)."""
        return super().create_subscription(msg_type, topic, callback, qos_profile, raw=raw, **kwargs)

    def create_cycle_timer(self, period_s: float, callback) -> CycleTimer:
        """The control-rate timer (:mod:`mrm_common.ros.cycle_timer`): fired by :func:`run_nodes`' spin loop
        itself; an rclpy timer with the same period and callback stands in until (unless) the loop adopts it."""
        return self._loop_timer("_mrm_cycle_timers", period_s, callback)

    def create_background_timer(self, period_s: float, callback) -> CycleTimer:
        """A periodic housekeeping callback (diagnostics, polls): in a process with a cycle timer,
        :func:`run_nodes` runs it right after a tick, one per tick (:mod:`mrm_common.ros.cycle_timer`);
        otherwise the rclpy timer standing in for it runs it."""
        return self._loop_timer("_mrm_background_timers", period_s, callback)

    def _loop_timer(self, registry: str, period_s: float, callback) -> CycleTimer:
        timer = CycleTimer(int(round(period_s * 1e9)), callback, self.create_timer(period_s, callback))
        self.__dict__.setdefault(registry, []).append(timer)
        return timer

    def cycle_timers(self) -> list[CycleTimer]:
        return self.__dict__.get("_mrm_cycle_timers", [])

    def background_timers(self) -> list[CycleTimer]:
        return self.__dict__.get("_mrm_background_timers", [])

    def publish_counts(self) -> dict[str, int]:
        """Messages published per topic so far (the launcher compares them with the bag)."""
        out: dict[str, int] = {}
        for p in self.__dict__.get("_mrm_publishers", []):
            out[p.topic_name] = out.get(p.topic_name, 0) + p.count
        return out

    def wait_acknowledged(self, timeout_s: float = 1.0) -> None:
        """Before the node goes: let every reliable DDS subscriber (the recorder) take every sample."""
        deadline = time.monotonic() + timeout_s
        for p in self.__dict__.get("_mrm_publishers", []):
            left = deadline - time.monotonic()
            if left <= 0:
                break
            try:
                if p.count and p.get_subscription_count():
                    p.wait_for_all_acked(left)
            except Exception:  # noqa: BLE001 - the context went (a SIGINT meanwhile): nothing more to wait for
                return

    def request_stop(self, code: int = 0, reason: str = "") -> None:
        """End :func:`run_node`'s spin loop with this exit code (first request wins)."""
        if self.exit_code is None:
            self.exit_code = code
            if reason:
                (self.get_logger().error if code else self.get_logger().info)(reason)

    def log_at(self, level: str, text: str) -> None:
        """Log ``text`` at ``info``, ``warn`` or ``error`` (for ROS-free cores that report through a callback;
        rclpy ties a severity to its call site, so each level has its own line here)."""
        logger = self.get_logger()
        if level == "error":
            logger.error(text)
        elif level == "warn":
            logger.warning(text)
        else:
            logger.info(text)

    def guard(self, fn: Callable) -> Callable:
        """Wrap a callback: an exception is logged and stops the node (exit code 1)."""
        ipc = intra_process.active()

        @functools.wraps(fn)
        def wrapped(*args):
            if self.exit_code is not None:
                return None
            try:
                return fn(*args)
            except Exception as exc:  # noqa: BLE001 - reported, then the node stops
                self.get_logger().error(f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}")
                self.request_stop(3 if isinstance(exc, MrmError) else 1)
                return None

        if ipc is None:
            @functools.wraps(fn)
            def single(*args):
                t0 = perf_counter_ns()
                try:
                    return wrapped(*args)
                finally:
                    record_link.flush()  # what the callback published, to the recorder in one send
                    self.callback_ns += perf_counter_ns() - t0
            return single

        @functools.wraps(fn)
        def composed(*args):
            # composed process: account this node's time, then (outermost callback) deliver what it published
            ipc.enter()
            t0 = perf_counter_ns()
            try:
                return wrapped(*args)
            finally:
                self.callback_ns += perf_counter_ns() - t0
                ipc.exit()   # the outermost callback: its drain, then one send to the recorder
        return composed

    def close(self) -> None:
        """Release resources (override: e.g. finalise a bag). Called once at the end of the run."""


def write_publish_counts(nodes: list[MrmNode], process: str) -> None:
    """``$MRM_COUNTS_DIR/<process>.json``: per node, per topic, the messages it published (if the variable is set)."""
    folder = os.environ.get("MRM_COUNTS_DIR")
    if not folder:
        return
    try:
        Path(folder).mkdir(parents=True, exist_ok=True)
        data = {n.get_name(): {"published": n.publish_counts(), "callback_s": n.callback_ns * 1e-9}
                for n in nodes}
        (Path(folder) / f"{process}.json").write_text(json.dumps(data, indent=1))
    except OSError as exc:
        print(f"[{process}] could not write publish counts: {exc}", file=sys.stderr, flush=True)


def run_node(factory: Callable[[], MrmNode], args: list[str] | None = None, name: str = "mrm") -> int:
    """Init rclpy, build the node, spin until Ctrl-C / SIGTERM / :meth:`request_stop`, clean up.

    Returns the exit code: 0 clean stop, 2 bad parameter or configuration (one line on
    stderr naming it), 1 unexpected error, 3 an :class:`MrmError` during the run
    (e.g. a lockstep timeout), or the code the node requested.
    """
    return run_nodes([factory], args, name)


def run_nodes(factories: list[Callable[[], MrmNode]], args: list[str] | None = None, name: str = "mrm",
              composed: bool = False, stop_when: Callable[[list[MrmNode]], int | None] | None = None) -> int:
    """:func:`run_node` for several nodes in one process under one executor (``composed``: with the
    in-process hand-over of :mod:`mrm_common.ros.intra_process`). The run ends when ``stop_when(nodes)``
    returns an exit code (default: the first node's stop request). At the end every node waits until
    its reliable DDS subscribers acknowledged everything it published (up to 1 s), its publish counts
    are written (:func:`write_publish_counts`) and the nodes are closed in start order (bridge first)."""
    rclpy.init(args=args if args is not None else sys.argv)
    if hasattr(signal, "SIGUSR1"):  # `kill -USR1 <pid>`: every thread's stack on stderr (the launcher asks before a SIGKILL)
        faulthandler.register(signal.SIGUSR1, all_threads=True)
    nodes: list[MrmNode] = []
    code = 0
    executor = None
    ipc = intra_process.activate() if composed else None
    stop_when = stop_when or _first_stop

    def process() -> str:  # logs, counts and profile name the process (composed) or its one node
        return name if composed or not nodes else nodes[0].get_name()

    try:
        for factory in factories:
            nodes.append(factory())
        if ipc is not None:
            ipc.finalize(nodes[0])
        gc.collect()
        gc.freeze()  # start-up objects (models, tables, modules) leave the collector: shorter pauses in the cycle
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        stopped: int | None = None
        profiler = _profiler()
        timers = [t for node in nodes for t in node.cycle_timers()]
        # housekeeping goes into the slack after the ticks, where there are ticks
        background = [t for node in nodes for t in node.background_timers()] if timers else []
        for t in timers + background:
            t.adopt()
        try:
            while rclpy.ok() and (stopped := stop_when(nodes)) is None:
                _spin_once(executor, timers, background)
        finally:
            if profiler is not None:
                _dump_profile(profiler, process())
        code = stopped or 0
    except (KeyboardInterrupt, ExternalShutdownException):
        code = stop_when(nodes) or 0
    except MrmError as exc:
        print(f"[{process()}] error: {exc}", file=sys.stderr, flush=True)
        code = 2
    finally:
        for node in nodes:
            if rclpy.ok():
                node.wait_acknowledged()
        record_link.close()  # the backlog to the recorder before the counts that it is compared with
        write_publish_counts(nodes, process())
        if executor is not None:
            _release(executor, nodes)
        for node in nodes:
            try:
                node.close()
            finally:
                node.destroy_node()
        if ipc is not None:
            intra_process.deactivate()
        rclpy.try_shutdown()
    return code


def _spin_once(executor, timers: list[CycleTimer], background: list[CycleTimer] | None = None,
               now_ns: Callable[[], int] = monotonic_ns) -> None:
    """One turn of the spin loop: an executor event, or the wait until the next cycle tick and the tick, then
    at most one due background timer."""
    due = next_due_ns(timers)
    if due is None:
        executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
        return
    now = now_ns()
    if due > now:
        executor.spin_once(timeout_sec=min(SPIN_TIMEOUT_S, (due - now) * 1e-9))
        now = now_ns()
    fired = False
    for t in timers:
        fired = t.fire_if_due(now) or fired
    if fired and background:
        run_background(background, now_ns())


def _release(executor, nodes: list[MrmNode]) -> None:
    """Take the nodes out of the executor and shut it down before they are destroyed (as the rclpy
    examples do): destroying entities an executor still holds is where rclpy shutdowns have hung
    (ros2/rclpy#456, ros2/launch#124); a process killed at the end of a CI run had not stopped on
    SIGINT or SIGTERM. Failures here (the context already gone) change nothing and are ignored."""
    for node in nodes:
        try:
            executor.remove_node(node)
        except Exception:  # noqa: BLE001 - best effort at shutdown
            pass
    try:
        executor.shutdown(timeout_sec=1.0)
    except Exception:  # noqa: BLE001 - best effort at shutdown
        pass


def _profiler() -> cProfile.Profile | None:
    """With ``MRM_PROFILE_DIR`` set: a running cProfile of the spin (what the callbacks cost, per function)."""
    if not os.environ.get(PROFILE_DIR_ENV):
        return None
    prof = cProfile.Profile()
    prof.enable()
    return prof


def _dump_profile(prof: cProfile.Profile, process: str) -> None:
    prof.disable()
    folder = Path(os.environ[PROFILE_DIR_ENV])
    try:
        folder.mkdir(parents=True, exist_ok=True)
        prof.dump_stats(str(folder / f"{process}.prof"))
    except OSError as exc:
        print(f"[{process}] could not write the profile: {exc}", file=sys.stderr, flush=True)


def _first_stop(nodes: list[MrmNode]) -> int | None:
    for n in nodes:
        if n.exit_code is not None:
            return n.exit_code
    return None
