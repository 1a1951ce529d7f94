"""The one Event type: what the gate, the plant, the controllers and the loop report.

An Event becomes a tether_msgs/Event on /tether/events (tether_msgs_py.convert.event_to_dict):
`kind` is a short word (slack, command_timeout, switch, run_complete, ...), `detail` a sentence
for people, `value_names`/`values` the numbers behind it (SI, named). `time_s` is set only when
the event happened inside a control period (a located slack onset); otherwise it is stamped with
the time of the step that reports it.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Event"]


@dataclass(frozen=True)
class Event:
    kind: str
    detail: str = ""
    value_names: tuple[str, ...] = ()
    values: tuple[float, ...] = ()
    time_s: float | None = None  # None: at the reporting step's time

    def __post_init__(self):
        if len(self.value_names) != len(self.values):
            raise ValueError(f"event {self.kind!r}: {len(self.value_names)} value names for "
                             f"{len(self.values)} values")
