"""Which received commands are this run's, before the policy sees them (pure: no ROS).

A command is admitted only if it carries the run's id (TetherState.run_id, copied by the
controller from the state it answers) and was published by the node the wiring names as the
controller (`controller_node`; None or "" = any node, for a sim started with
`controller_node:=''`). Anything else is dropped, counted per kind, and the first drop of each
kind is reported once (an Event), not once per message: a flood must not flood the log.
The step and the values are the policy's and the gate's business (command_policy.py,
command_gate.py).
"""

from __future__ import annotations

from dataclasses import dataclass

from tether_base.events import Event

__all__ = ["CommandAdmission", "FOREIGN_RUN", "UNEXPECTED_PUBLISHER", "DROP_KINDS"]

FOREIGN_RUN = "foreign_run_command"
UNEXPECTED_PUBLISHER = "unexpected_publisher_command"
DROP_KINDS = (FOREIGN_RUN, UNEXPECTED_PUBLISHER)


@dataclass
class CommandAdmission:
    run_id: str
    controller_node: str | None = None

    def __post_init__(self) -> None:
        if not self.run_id:
            raise ValueError("a run needs a non-empty run_id")
        self.controller_node = self.controller_node or None
        self.dropped = dict.fromkeys(DROP_KINDS, 0)
        self.pending_events: list[Event] = []

    def admit(self, run_id: str, publisher_node: str | None) -> bool:
        """True if the command is this run's; otherwise it is dropped and counted, and the
        first drop of each kind queues an Event in `pending_events` for the node to publish.

        publisher_node: the node that published it (None: not known, e.g. the middleware
        gave no publisher id, or a publisher the graph does not name yet).
        """
        if run_id != self.run_id:
            kind = FOREIGN_RUN
            detail = (f"a command of run {run_id!r} dropped (this run is {self.run_id!r}; "
                      f"from node {publisher_node or '(unknown)'})")
        elif self.controller_node is not None and publisher_node != self.controller_node:
            kind = UNEXPECTED_PUBLISHER
            detail = (f"a command from node {publisher_node or '(unknown)'} dropped: this "
                      f"run takes commands from {self.controller_node!r} only")
        else:
            return True
        self.dropped[kind] += 1
        if self.dropped[kind] == 1:
            self.pending_events.append(Event(
                kind, detail + " (reported once; the count is in run_complete)"))
        return False
