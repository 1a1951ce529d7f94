"""Follow a run from /tether/events, in the runner's own process.

The sim announces its run on /tether/events (reliable, transient-local, so a late subscriber
still gets what was published): `run_started` (values n_steps, control_period_s) once step 0
is about to go out, `run_progress` (step, n_steps, steps_per_s) every `progress_period_s` of
wall time, and one `run_complete` or `run_aborted` (steps, wall_time_s, ...; the detail says
why a run was aborted, including a start-up timeout naming the peers that did not appear).
`RunMonitor` subscribes with its own rclpy context in the run's domain, so the runner learns
progress and outcome from the contract, not from the text of a node's log.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from tether_base.dds import apply_dds_defaults
from tether_base.wiring import SIM_NODE
from tether_msgs_py.qos import EVENTS_QOS, to_rclpy
from tether_msgs_py.topics import EVENTS_TOPIC

__all__ = ["RunMonitor", "RunEnd", "END_KINDS", "STARTED", "PROGRESS", "NODE_ERROR"]

from tether_base.run_identity import NODE_ERROR  # noqa: E402

STARTED = "run_started"
PROGRESS = "run_progress"
END_KINDS = ("run_complete", "run_aborted")
EVENTS_HISTORY_DEPTH = 10000  # the reader's; a sim publishes a few events a second


@dataclass
class RunEnd:
    kind: str  # run_complete | run_aborted
    detail: str
    values: dict[str, float] = field(default_factory=dict)


class RunMonitor:
    """Subscribes to the sim's run events; `poll()` handles what arrived.

    run_id: only the events of that run count (another run in the domain has its own sim);
    '' = any run's (a monitor of a sim it did not start)."""

    def __init__(self, domain_id: int, sim_node: str = SIM_NODE, run_id: str = ""):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        from tether_msgs.msg import Event

        apply_dds_defaults()  # this participant too: loopback only (tether_base.dds)
        self.sim_node = sim_node
        self.run_id = run_id
        self.started = False
        self.n_steps = 0
        self.step = 0
        self.steps_per_s = 0.0
        self.end: RunEnd | None = None
        self.node_errors: list[str] = []  # "node: what went wrong", from node_error Events
        self._context = Context()
        # the runner keeps its own SIGINT/SIGTERM handling (it must stop the children)
        rclpy.init(args=[], context=self._context, domain_id=int(domain_id),
                   signal_handler_options=SignalHandlerOptions.NO)
        self._node = rclpy.create_node("tethersim_runner", context=self._context,
                                       start_parameter_services=False)
        # deep, and drained on every poll: a flood on /tether/events from another process
        # must not push the sim's end event out of the history before the runner took it
        self._sub = self._node.create_subscription(
            Event, EVENTS_TOPIC, self._on_event,
            to_rclpy(dataclasses.replace(EVENTS_QOS, depth=EVENTS_HISTORY_DEPTH)))
        self._handled = 0
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)

    def _on_event(self, msg) -> None:
        self._handled += 1
        if self.run_id and msg.run_id != self.run_id:
            return
        if msg.kind == NODE_ERROR:  # a peer's own failure (e.g. the recorder's disk full)
            self.node_errors.append(f"{msg.source}: {msg.detail}")
            return
        if msg.source != self.sim_node:
            return
        values = dict(zip(msg.value_names, msg.values))
        if msg.kind == STARTED:
            self.started = True
            self.n_steps = int(values.get("n_steps", 0))
        elif msg.kind == PROGRESS:
            self.started = True
            self.step = int(values.get("step", self.step))
            self.n_steps = int(values.get("n_steps", self.n_steps))
            self.steps_per_s = float(values.get("steps_per_s", 0.0))
        elif msg.kind in END_KINDS and self.end is None:
            self.end = RunEnd(msg.kind, msg.detail, values)
            self.step = int(values.get("steps", self.step))

    def poll(self, timeout_s: float = 0.0) -> None:
        """Handle the events that arrived, waiting up to timeout_s for the first; then every
        one queued (spin_once runs one callback), at most a history's worth per poll."""
        self._executor.spin_once(timeout_sec=timeout_s)
        for _ in range(EVENTS_HISTORY_DEPTH):
            before = self._handled
            self._executor.spin_once(timeout_sec=0.0)
            if self._handled == before:
                break

    def close(self) -> None:
        import rclpy

        try:
            self._executor.shutdown(timeout_sec=1.0)
            self._node.destroy_node()
        finally:
            rclpy.try_shutdown(context=self._context)
