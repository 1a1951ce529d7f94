"""Which node published each recorded /tether/command: the log's metadata record for it.

The recorder writes every command of its run, whoever sent it, and remembers each one's
publisher (the middleware's publisher id, named by the ROS graph). On closing the log (also
when a signal closes it) it writes the metadata record ``tethersim_command_publishers``:

    integrated_node   the node whose commands the sim integrates (the wiring's controller;
                      '' when the sim took any node's)
    nodes             JSON list of node names ('(unknown)': a publisher the graph never named)
    runs              JSON list of [first_sequence, count, node_index]: the /tether/command
                      messages with MCAP sequence first_sequence .. first_sequence+count-1
                      came from nodes[node_index]

Runs, not one name per message: a run's commands come from one node in long stretches, so a
20,000-step run's record is a few bytes. A log without the record (in-process runs, logs older
than it) has no publishers: readers then treat every command as the integrated node's.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

__all__ = ["COMMAND_PUBLISHERS_METADATA", "UNKNOWN_PUBLISHER", "CommandPublishers",
           "PublisherRuns"]

COMMAND_PUBLISHERS_METADATA = "tethersim_command_publishers"
UNKNOWN_PUBLISHER = "(unknown)"


@dataclass
class PublisherRuns:
    """The writer's side: publisher keys (e.g. gids) of the written commands, in sequence order,
    kept as runs; `record(names)` names the keys and gives the metadata record."""

    keys: list = field(default_factory=list)  # distinct keys, first seen first
    runs: list[list[int]] = field(default_factory=list)  # [first_sequence, count, key index]
    count: int = 0

    def add(self, key) -> None:
        """One more command (the next sequence number) from the publisher `key`."""
        last = self.runs[-1] if self.runs else None
        if last is not None and self.keys[last[2]] == key:
            last[1] += 1
        else:
            if key not in self.keys:
                self.keys.append(key)
            self.runs.append([self.count, 1, self.keys.index(key)])
        self.count += 1

    def record(self, name_of, integrated_node: str) -> dict[str, str]:
        """The metadata record; `name_of(key)` is a node name or None (then '(unknown)')."""
        names = [name_of(k) or UNKNOWN_PUBLISHER for k in self.keys]
        nodes = list(dict.fromkeys(names))
        runs = []
        for first, count, key in self.runs:
            index = nodes.index(names[key])
            if runs and runs[-1][2] == index and runs[-1][0] + runs[-1][1] == first:
                runs[-1][1] += count  # two keys of one node (a restarted publisher)
            else:
                runs.append([first, count, index])
        return {"integrated_node": integrated_node, "nodes": json.dumps(nodes),
                "runs": json.dumps(runs, separators=(",", ":"))}


@dataclass(frozen=True)
class CommandPublishers:
    """The reader's side: the publisher of each recorded command, by MCAP sequence."""

    integrated_node: str
    by_sequence: dict[int, str]

    @classmethod
    def from_record(cls, record: dict[str, str],
                    max_commands: int | None = None) -> "CommandPublishers":
        """max_commands: the most commands the record may name (the log's count): a damaged
        record naming 1e12 would build a dict of that size."""
        try:
            nodes = json.loads(record["nodes"])
            runs = json.loads(record["runs"])
            named = sum(int(count) for _, count, _ in runs)
            if max_commands is not None and named > max_commands:
                raise ValueError(f"it names {named:,} commands, the log holds {max_commands:,}")
            by_sequence = {first + i: str(nodes[index])
                           for first, count, index in runs for i in range(int(count))}
        except (KeyError, ValueError, TypeError, IndexError) as err:
            raise ValueError(f"metadata {COMMAND_PUBLISHERS_METADATA!r} does not parse: "
                             f"{type(err).__name__}: {err}") from None
        return cls(str(record.get("integrated_node", "")), by_sequence)

    def of(self, sequence: int) -> str:
        return self.by_sequence.get(int(sequence), UNKNOWN_PUBLISHER)
