"""The names of the counts the sim's end event carries, in one place for the code that writes
them (tether_sim.core.lockstep, the sim node) and the code that reads them
(tether_sim.analysis.outcome)."""

from __future__ import annotations

from tether_sim.core.command_admission import DROP_KINDS

__all__ = ["DROPPED_COMMANDS", "UNDECODABLE_EVENTS", "DROPPED_MESSAGES", "COMMANDS_FROM_NODE",
           "FREE_RUN_COUNTS"]

# commands that answered no step, by reason: stale or undecodable (the policy), another run's or
# another publisher's (the admission's kinds, pluralised as the end event writes them)
DROPPED_COMMANDS = ("stale_commands", "undecodable_commands") + tuple(f"{k}s" for k in DROP_KINDS)
# messages of other topics a node dropped: bytes that are no message of the topic's type
UNDECODABLE_EVENTS = "undecodable_events"
DROPPED_MESSAGES = (UNDECODABLE_EVENTS,)
# + a node name (from the graph): how many commands the sim admitted from that node
COMMANDS_FROM_NODE = "commands_from_node:"
# a free run's: how old the commands it integrated were (tether_sim.core.command_policy)
FREE_RUN_COUNTS = ("uncommanded_steps", "old_command_steps", "command_age_0_steps",
                   "command_age_1_steps", "command_age_max_steps", "command_age_mean_steps")
