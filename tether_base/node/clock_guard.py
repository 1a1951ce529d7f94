"""Keep a node alive when someone publishes a /clock it cannot take.

With `use_sim_time`, rclpy's TimeSource subscribes to /clock and builds a Time of every message;
a `Clock{sec: -1}` from any process raised ValueError in that callback and the executor passed
it on: the controller died (exit 4, issue 19). The guard wraps the subscription's callback
(Subscription.callback is public): a clock it cannot hold is dropped, counted and said once.
"""

from __future__ import annotations

__all__ = ["ClockGuard", "guard_clock"]

_NS_PER_S = 1_000_000_000


class ClockGuard:
    """The wrapped /clock callback of one node; `dropped` counts the clocks it refused."""

    def __init__(self, node, subscription):
        self._node, self._inner = node, subscription.callback
        self.dropped = 0
        subscription.callback = self

    def __call__(self, msg) -> None:
        stamp = msg.clock
        if stamp.sec < 0 or stamp.nanosec >= _NS_PER_S:
            self._drop(f"sec {stamp.sec}, nanosec {stamp.nanosec}")
            return
        try:
            self._inner(msg)
        except ValueError as exc:  # anything else rclpy's Time refuses
            self._drop(str(exc))

    def _drop(self, why: str) -> None:
        self.dropped += 1
        if self.dropped == 1:
            self._node.get_logger().warning(
                f"a /clock message that is no valid time dropped ({why}; said once)")


def guard_clock(node) -> ClockGuard | None:
    """Guard the node's /clock subscription (there is one with use_sim_time); None if none."""
    for sub in node.subscriptions:
        if sub.topic_name == "/clock" and not isinstance(sub.callback, ClockGuard):
            return ClockGuard(node, sub)
    return None
