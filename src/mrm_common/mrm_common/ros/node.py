"""MrmNode (guarded callbacks, stop requests) and :func:`run_node`, the Jazzy ``main()`` idiom.

Executor: ``rclpy.experimental.EventsExecutor`` by default (measured 2-4× lower latency than
the SingleThreadedExecutor here); ``MRM_EXECUTOR=single`` (or an rclpy without it) selects
``SingleThreadedExecutor``. The EventsExecutor hangs when a callback raises, so every
callback goes through :meth:`MrmNode.guard`, which logs the error and stops the node with
exit code 1 instead. A node ends its own run with :meth:`MrmNode.request_stop`.
"""

from __future__ import annotations

import functools
import gc
import os
import sys
import traceback
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from mrm_common.errors import MrmError
from mrm_common.topics import NAMESPACE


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
        super().__init__(name, **kwargs)
        self.exit_code: int | None = None

    def request_stop(self, code: int = 0, reason: str = "") -> None:
        """End :func:`run_node`'s spin loop with this exit code (first request wins)."""
        if self.exit_code is None:
            self.exit_code = code
            if reason:
                (self.get_logger().error if code else self.get_logger().info)(reason)

    def guard(self, fn: Callable) -> Callable:
        """Wrap a callback: an exception is logged and stops the node (exit code 1)."""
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
        return wrapped

    def close(self) -> None:
        """Release resources (override: e.g. finalise a bag). Called once at the end of the run."""


def run_node(factory: Callable[[], MrmNode], args: list[str] | None = None, name: str = "mrm") -> int:
    """Init rclpy, build the node, spin until Ctrl-C / SIGTERM / :meth:`request_stop`, clean up.

    Returns the exit code: 0 clean stop, 2 bad parameter or configuration (one line on
    stderr naming it), 1 unexpected error, 3 an :class:`MrmError` during the run
    (e.g. a lockstep timeout), or the code the node requested.
    """
    rclpy.init(args=args if args is not None else sys.argv)
    node: MrmNode | None = None
    code = 0
    try:
        node = factory()
        gc.collect()
        gc.freeze()  # start-up objects (models, tables, modules) leave the collector: shorter pauses in the cycle
        executor = make_executor()
        executor.add_node(node)
        while rclpy.ok() and node.exit_code is None:
            executor.spin_once(timeout_sec=0.1)
        code = node.exit_code or 0
    except (KeyboardInterrupt, ExternalShutdownException):
        code = (node.exit_code or 0) if node is not None else 0
    except MrmError as exc:
        who = node.get_name() if node is not None else name
        print(f"[{who}] error: {exc}", file=sys.stderr, flush=True)
        code = 2
    finally:
        if node is not None:
            try:
                node.close()
            finally:
                node.destroy_node()
        rclpy.try_shutdown()
    return code
