"""A run's outcome, from its log alone: complete, degraded or failed, and the counts behind it.

The sim's last event (`run_complete` or `run_aborted`, tether_sim.core.lockstep.end_of_run)
carries the counts; this module only reads them, so `tethersim run` (either path) and
`tethersim analyze` of the same log say the same thing:

    complete   run_complete, and no step ran on a fallback beyond what the scenario tolerates
               (`run.max_fallback_steps`, 0 by default)
    degraded   run_complete, but more steps than that ran without their controller's command;
               in free run also a step that integrated a command answering a state more than
               one step back, or none after step 0 (the loop was open in effect)
    failed     run_aborted (a fallback abort, a lost controller, a model's stop, a simulation
               error), or no end event at all
"""

from __future__ import annotations

from tether_sim.logs.command_publishers import UNKNOWN_PUBLISHER
from tether_sim.core.end_counts import (COMMANDS_FROM_NODE, DROPPED_COMMANDS, DROPPED_MESSAGES,
                                        FREE_RUN_COUNTS)

COMPLETE, DEGRADED, FAILED = "complete", "degraded", "failed"
END_KINDS = ("run_complete", "run_aborted")
__all__ = ["COMPLETE", "DEGRADED", "FAILED", "run_outcome", "outcome_line"]


def run_outcome(events, tolerated_fallback_steps: int = 0,
                logged: dict[str, int] | None = None) -> dict:
    """The outcome of a run from its events (dicts with kind, detail, value_names, values, as
    RunData.events holds them). `logged`: what the log holds of the run ("states",
    "commands", and "commands_by_node" where the log names each command's publisher),
    reconciled with the sim's counts: a log with fewer states than the sim published, or
    fewer commands (of a node) than it admitted (from that node), fails the run with both
    numbers."""
    end = next((e for e in reversed(list(events)) if e["kind"] in END_KINDS), None)
    if end is None:
        return {"outcome": FAILED, "why": "the log holds no end event of the sim"}
    values = dict(zip(end["value_names"], end["values"]))
    steps = int(values.get("steps", 0))
    fallback = int(values.get("fallback_steps", 0))
    out = {
        "end": end["kind"], "steps": steps,
        "fallback_steps": fallback,
        "answered_steps": steps + 1 - fallback if end["kind"] == "run_complete" else None,
        "timeouts": int(values.get("timeouts", 0)),
        # answers that came after their step was given up on, or for no step asked (stale)
        "late_commands": int(values.get("stale_commands", 0)),
        "clipped_commands": int(values.get("clipped_commands", 0)),
        "rejected_commands": int(values.get("rejected_commands", 0)),
        "dropped_commands": {k: int(values[k]) for k in DROPPED_COMMANDS if values.get(k)},
        "dropped_messages": {k: int(values[k]) for k in DROPPED_MESSAGES if values.get(k)},
        # the nodes whose commands the sim admitted, named from the graph (over ROS 2 only)
        "answered_by": {k[len(COMMANDS_FROM_NODE):]: int(v) for k, v in values.items()
                        if k.startswith(COMMANDS_FROM_NODE)},
        "tolerated_fallback_steps": int(tolerated_fallback_steps),
    }
    if end["kind"] != "run_complete":
        return {"outcome": FAILED, "why": end["detail"], **out}
    missing = _unreconciled(steps, out["answered_by"], logged)
    if missing:
        return {"outcome": FAILED, "why": missing, **out}
    if "old_command_steps" in values:  # a free run: how old the integrated commands were
        out["free_run"] = {k: values[k] for k in FREE_RUN_COUNTS if k in values}
    open_loop = int(values.get("old_command_steps", 0) + values.get("uncommanded_steps", 0))
    if fallback + open_loop > tolerated_fallback_steps:
        parts = [f"{fallback} step(s) ran on the fallback, not on the controller's command"
                 ] if fallback else []
        if open_loop:
            parts.append(f"{open_loop} free-run step(s) integrated a command more than one step "
                         "old or none (the loop was open in effect)")
        why = "; ".join(parts) + (f" (tolerated: {tolerated_fallback_steps}; "
                                  "run.max_fallback_steps)")
        return {"outcome": DEGRADED, "why": why, **out}
    return {"outcome": COMPLETE, "why": "", **out}


def _unreconciled(steps: int, answered_by: dict[str, int], logged: dict | None) -> str:
    """Why the log's counts do not agree with the sim's end event ('' when they do)."""
    if logged is None:
        return ""
    why = []
    if logged["states"] != steps + 1:
        why.append(f"the log holds {logged['states']} states, the sim published {steps + 1}")
    admitted = sum(answered_by.values())  # over ROS 2 only; commands after the end add
    by_node = logged.get("commands_by_node")
    if answered_by and by_node:  # the recorder named each command's publisher: per node
        unnamed = by_node.get(UNKNOWN_PUBLISHER, 0)  # the recorder's graph never named these
        for node, n in answered_by.items():
            if by_node.get(node, 0) + unnamed < n:
                why.append(f"the log holds {by_node.get(node, 0)} commands from {node}, the "
                           f"sim admitted {n}")
    elif answered_by and logged.get("commands") is not None and logged["commands"] < admitted:
        why.append(f"the log holds {logged['commands']} commands, the sim admitted {admitted}")
    return "; ".join(why) + (" (the recorder lost messages)" if why else "")


def outcome_line(outcome: dict) -> str:
    """One line for people: the outcome and what made it so."""
    text = outcome["outcome"]
    if outcome.get("why"):
        text += f": {outcome['why']}"
    counts = [f"{outcome[k]} {k.replace('_', ' ')}" for k in ("timeouts",)
              if outcome.get(k)]
    for group in ("dropped_commands", "dropped_messages"):
        counts += [f"{n} {k.replace('_', ' ')}" for k, n in (outcome.get(group) or {}).items()]
    text += f" ({', '.join(counts)})" if counts else ""
    if outcome.get("answered_by"):
        text += "; commands from " + ", ".join(
            f"node '{name}' ({n})" for name, n in outcome["answered_by"].items())
    free = outcome.get("free_run")
    if free:  # the age distribution of the commands a free run integrated
        f = {k: float(v) for k, v in free.items()}
        text += (f"; free run, command age in steps: 0 on {f['command_age_0_steps']:.0f}, "
                 f"1 on {f['command_age_1_steps']:.0f}, older on "
                 f"{f['old_command_steps']:.0f} step(s) (max {f['command_age_max_steps']:.0f}, "
                 f"mean {f['command_age_mean_steps']:.2f}), none on "
                 f"{f['uncommanded_steps']:.0f}")
    return text
