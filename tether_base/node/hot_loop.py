"""`HotLoop`: take the messages of a few subscriptions fast, with rclpy internals kept in one place.

Why: the per-step cost of rclpy's SingleThreadedExecutor (it rebuilds a wait set of every entity
of the node and goes through tasks and futures on each spin_once) dominates a lock-step round
trip; a wait set holding only the hot subscriptions, built once and re-armed each wait, answers
in a few µs (bench/wait_set.py; the numbers: docs/benchmarks.md).

Every use of rclpy internals (rclpy.impl.implementation_singleton's WaitSet, a subscription's
`handle.take_message`) is in `_WaitSetTaker`, used only when `internals_usable()` says so: the
installed rclpy is the major version they were checked against (Kilted's rclpy 9) and the
pieces exist. Otherwise, or with TETHERSIM_HOT_LOOP=executor, the loop takes messages through
the node's executor (`spin_once`, public API), slower but the same behaviour.
"""

from __future__ import annotations

import os
import sys
import time
from typing import Any, Callable, Sequence

__all__ = ["HotLoop", "ContextShutdown", "rclpy_version", "internals_usable",
           "CHECKED_RCLPY_MAJOR", "FORCE_ENV", "hot_qos", "DEFAULT_HISTORY_DEPTH",
           "HISTORY_DEPTH_DESCRIPTION"]

CHECKED_RCLPY_MAJOR = 9  # ROS 2 Kilted; the internals below were read and tested against 9.1
FORCE_ENV = "TETHERSIM_HOT_LOOP"  # "executor": the public fallback; anything else: automatic

HISTORY_DEPTH_DESCRIPTION = (
    "messages kept by the hot publishers for reliable re-sends; a sample lost on the way (a "
    "busy subscriber's transport queue overflowing) is repaired only while it is still in "
    "the writer's history, and Fast DDS asks again on its heartbeat (3 s by default): "
    "10,000 covers 5 s at 2,000 steps/s")
DEFAULT_HISTORY_DEPTH = 10000


def hot_qos(spec, depth: int):
    """rclpy QoS of a contract QosSpec with a deeper keep-last history (depth is not part of
    QoS compatibility, so subscribers with the contract's depth still match)."""
    import dataclasses

    from tether_msgs_py.qos import to_rclpy

    return to_rclpy(dataclasses.replace(spec, depth=max(int(depth), spec.depth)))


def rclpy_version() -> str | None:
    """rclpy's version: the `ros-rclpy` (PyPI wheels) or `rclpy` distribution, else the
    <version> of rclpy's package.xml in an ament prefix; None if none is found."""
    from importlib import metadata

    for dist in ("ros-rclpy", "rclpy"):
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            pass
    import re
    from pathlib import Path

    prefixes = [sys.prefix, *os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)]
    for prefix in filter(None, prefixes):
        xml = Path(prefix) / "share" / "rclpy" / "package.xml"
        if xml.is_file():
            match = re.search(r"<version>\s*([^<\s]+)\s*</version>", xml.read_text())
            if match:
                return match.group(1)
    return None


def internals_usable() -> tuple[bool, str]:
    """(True, version) if the private wait set may be used, else (False, why not)."""
    if os.environ.get(FORCE_ENV, "") == "executor":
        return False, f"{FORCE_ENV}=executor"
    version = rclpy_version()
    if version is None:
        return False, "rclpy version unknown"
    try:
        major = int(version.split(".")[0])
    except ValueError:
        return False, f"rclpy version {version!r} not understood"
    if major != CHECKED_RCLPY_MAJOR:
        return False, f"rclpy {version}: the wait set was checked with {CHECKED_RCLPY_MAJOR}.x only"
    try:
        from rclpy.impl.implementation_singleton import rclpy_implementation
    except ImportError as exc:
        return False, f"rclpy {version}: {exc}"
    if not hasattr(rclpy_implementation, "WaitSet"):
        return False, f"rclpy {version}: no WaitSet in its implementation module"
    return True, version


class ContextShutdown(RuntimeError):
    """The node's ROS context was shut down while the loop waited: rclpy's SIGINT/SIGTERM
    handler does that before Python raises KeyboardInterrupt, so under load the loop can see
    the shutdown first. Callers treat it as the signal it stands for."""


class _WaitSetTaker:
    """The rclpy internals: a wait set of the hot subscriptions and `take_message` on them."""

    def __init__(self, node, entries):
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

        self._entries = [(sub.handle, sub.msg_type, sub.raw, handler, with_info)
                         for sub, handler, with_info in entries]
        for handle, *_ in self._entries:
            if not hasattr(handle, "take_message"):
                raise AttributeError("subscription handle has no take_message")
        self._handles = [e[0] for e in self._entries]
        # No guard condition for the signals: rclpy's signal thread triggers every registered
        # one, and destroying ours at a stop while that thread walked them crashed a node in
        # librcl (rcl_guard_condition_get_options, SIGSEGV). The callers wait 50 ms at most, so
        # Python's KeyboardInterrupt comes within that without a wake-up.
        self._wait_set = _rclpy.WaitSet(len(self._entries), 0, 0, 0, 0, 0, node.context.handle)
        self._context = node.context

    def take_all(self) -> int:
        n = 0
        for handle, msg_type, raw, handler, with_info in self._entries:
            while True:
                taken = handle.take_message(msg_type, raw)
                if taken is None:
                    break
                n += 1
                if with_info:
                    handler(taken[0], taken[1])
                else:
                    handler(taken[0])
        return n

    def block(self, timeout_s: float) -> int:
        """Wait for a message (or a signal); handles none itself."""
        ws = self._wait_set
        ws.clear_entities()
        for handle in self._handles:
            ws.add_subscription(handle)
        try:
            ws.wait(max(int(timeout_s * 1e9), 0))
        except RuntimeError:  # rcl refuses to wait once a signal shut the context down
            if self._context.ok():
                raise
            raise ContextShutdown("ROS context shut down") from None
        return 0

    def destroy(self) -> None:
        # before the node: the wait set still holds the subscriptions it last waited on
        try:
            self._wait_set.clear_entities()
            self._wait_set.destroy_when_not_in_use()
        except Exception:  # already gone with the context
            pass


class _ExecutorTaker:
    """The public fallback: the subscriptions' callbacks run from the executor's spin_once;
    each callback is wrapped (Subscription.callback is public) so the loop counts them."""

    def __init__(self, node, entries, executor):
        if executor is None:
            from rclpy.executors import SingleThreadedExecutor

            executor = SingleThreadedExecutor(context=node.context)
            executor.add_node(node)
        self.executor = executor
        self.count = 0
        for sub, handler, with_info in entries:
            sub.callback = self._counting(handler, with_info)

    def _counting(self, handler: Callable, with_info: bool) -> Callable:
        if with_info:
            def on_message(msg, info):
                self.count += 1
                handler(msg, info)
        else:
            def on_message(msg):
                self.count += 1
                handler(msg)
        return on_message

    def take_all(self) -> int:
        start = self.count
        while True:  # spin_once runs at most one callback
            before = self.count
            self.executor.spin_once(timeout_sec=0.0)
            if self.count == before:
                return self.count - start

    def block(self, timeout_s: float) -> int:
        """Wait for a callback and run it; return how many hot messages that was (0 or 1)."""
        from rclpy.executors import ExternalShutdownException

        before = self.count
        try:
            self.executor.spin_once(timeout_sec=max(timeout_s, 0.0))
        except ExternalShutdownException:  # the executor's word for the same signal
            raise ContextShutdown("ROS context shut down") from None
        return self.count - before

    def destroy(self) -> None:
        pass


class HotLoop:
    """Take messages of a few subscriptions (see the module docstring).

    handlers: (subscription, handler, with_info); handler(msg) or handler(msg, message_info).
    The subscription's own callback should be the same handler, so a message the executor
    takes (while serving the rest of the node) is handled the same way. The rest of the node
    (parameter services, the /clock subscription of use_sim_time) is served by `executor`
    between hot messages at most every `service_period_s` and whenever the loop is idle.
    use_internals: None = `internals_usable()`, False = the public executor path.
    """

    def __init__(self, node, handlers: Sequence[tuple[Any, Callable, bool]], executor=None,
                 service_period_s: float = 0.02, use_internals: bool | None = None):
        ok, why = internals_usable() if use_internals is None else (use_internals, "requested")
        self._taker = None
        if ok:
            try:
                self._taker = _WaitSetTaker(node, handlers)
            except (AttributeError, TypeError, ImportError) as exc:  # internals changed
                why = f"rclpy internals: {exc}"
        self.uses_internals = self._taker is not None
        if self._taker is None:
            self._taker = _ExecutorTaker(node, handlers, executor)
            executor = None  # it serves the whole node already
            sys.stderr.write(f"{node.get_name()}: hot loop through the rclpy executor ({why})\n")
        self._executor = executor
        self._service_period_s = service_period_s
        self._next_service = time.monotonic() + service_period_s
        self._context = node.context

    def take_all(self) -> int:
        """Handle every message already queued on the hot subscriptions; return how many."""
        return self._taker.take_all()

    def wait(self, timeout_s: float) -> int:
        """Wait up to timeout_s for hot messages, handle them, return how many were handled.

        Raises:
            KeyboardInterrupt / SystemExit: from the signal handlers (rclpy wakes the wait set).
            ContextShutdown: the context was shut down (by a signal, before Python saw it).
        """
        n = self._taker.take_all()
        if n == 0:
            n = self._taker.block(timeout_s)
            n += self._taker.take_all()
            if n == 0 and not self._context.ok():
                raise ContextShutdown("ROS context shut down")
        if self._executor is not None:
            now = time.monotonic()
            if n == 0 or now >= self._next_service:
                self._next_service = now + self._service_period_s
                self._executor.spin_once(timeout_sec=0.0)
        return n

    def destroy(self) -> None:
        self._taker.destroy()
