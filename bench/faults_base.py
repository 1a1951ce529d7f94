"""What every fault kind of the campaign shares: checks, outcomes, the campaign's workspace.

A fault kind (bench/faults_<kind>.py) is an object with
    name                      the kind's name in the table
    draw(rng) -> dict         the fault's parameters (JSON-able: printed, and enough to re-run it)
    unavailable(ctx) -> str   why the kind cannot run on this machine ('' = it can)
    run(params, ctx, fault) -> Outcome
An Outcome is a short label of what happened (the table counts them) and the checks made
against what is documented; a fault fails when one of its checks fails.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import yaml

from bench.faults_procs import REPO, Finished

__all__ = ["Check", "Outcome", "FaultContext", "RETRIEVAL", "no_traceback", "exit_code_in",
           "one_error_line", "states_equal", "same_run", "SHORT_RUN_S"]

RETRIEVAL = REPO / "config" / "scenarios" / "retrieval.yaml"
SHORT_RUN_S = 300.0  # sim seconds of the short run (300 lock-steps of 1 s: about 6 s over ROS 2)


@dataclass
class Check:
    name: str
    ok: bool
    detail: str = ""

    def line(self) -> str:
        detail = f" ({self.detail})" if self.detail else ""
        return f"{'ok' if self.ok else 'FAILED'}: {self.name}{detail}"


@dataclass
class Outcome:
    label: str  # what happened, e.g. "refused", "exit 1, .failed"
    checks: list[Check] = field(default_factory=list)
    skipped: str = ""  # why the fault was not run ('' = it ran)
    known_defect: str = ""  # the known defect a failure is (set by the kind when it can tell)

    @property
    def failures(self) -> list[Check]:
        return [c for c in self.checks if not c.ok]

    def check(self, name: str, ok: bool, detail: str = "") -> bool:
        self.checks.append(Check(name, bool(ok), detail if not ok else ""))
        return bool(ok)


@dataclass
class FaultContext:
    """The campaign's workspace and what it builds once (scenario files, the baseline log,
    in-process reference runs)."""

    work: Path
    marker_prefix: str
    cache: dict[str, Any] = field(default_factory=dict)

    def once(self, key: str, build: Callable[[], Any]) -> Any:
        if key not in self.cache:
            self.cache[key] = build()
        return self.cache[key]

    def short_scenario(self, duration_s: float = SHORT_RUN_S, **run: Any) -> Path:
        """The retrieval scenario cut to duration_s of sim time, run: overrides applied, no
        expectations (the paper's numbers are for the whole manoeuvre)."""
        key = json.dumps({"duration_s": duration_s, **run}, sort_keys=True)

        def write() -> Path:
            data = yaml.safe_load(RETRIEVAL.read_text())
            data["run"].pop("duration_orbits", None)
            data["run"]["duration_s"] = float(duration_s)
            data["run"].update(run)
            data.pop("expect", None)
            folder = self.work / "scenarios"
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / f"short-{len(list(folder.iterdir()))}.yaml"
            path.write_text(yaml.safe_dump(data, sort_keys=False))
            return path

        return self.once("scenario " + key, write)

    def inprocess_states(self, scenario_path: Path) -> list[dict]:
        """The states of the in-process run of a scenario (the reference numbers)."""
        def run() -> list[dict]:
            from tether_sim.inprocess import run_inprocess
            from tether_base.scenario import load_scenario

            return run_inprocess(load_scenario(scenario_path)).states

        return self.once(f"inprocess {scenario_path}", run)

    def marker(self, index: int | str) -> str:
        return f"{self.marker_prefix}-{index}"


# ---- checks on a finished command --------------------------------------------------------

def no_traceback(outcome: Outcome, finished: Finished, who: str) -> bool:
    lines = [ln for ln in finished.output.splitlines() if "Traceback" in ln]
    return outcome.check(f"{who}: no traceback", not lines,
                         _tail(finished.output) if lines else "")


def exit_code_in(outcome: Outcome, finished: Finished, allowed, who: str) -> bool:
    allowed = set(allowed) if not isinstance(allowed, int) else {allowed}
    if finished.timed_out:
        return outcome.check(f"{who}: ends in time", False,
                             f"still running after {finished.seconds:.0f} s: stopped")
    return outcome.check(f"{who}: exit code in {sorted(allowed)}", finished.returncode in allowed,
                         f"exit {finished.returncode}; {_tail(finished.output)}")


def one_error_line(finished: Finished) -> str | None:
    """The single `tethersim: error: ...` line of stderr, or None when stderr is not just that."""
    lines = [ln for ln in finished.stderr.strip().splitlines() if ln.strip()]
    if len(lines) == 1 and lines[0].startswith("tethersim: error: "):
        return lines[0]
    return None


def _tail(text: str, n: int = 3) -> str:
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    return " | ".join(lines[-n:])[-400:]


# ---- numbers ------------------------------------------------------------------------------

def _close(a, b, rtol: float = 1e-9) -> bool:
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        x, y = float(x), float(y)
        if not (math.isfinite(x) and math.isfinite(y)):
            return False
        if abs(x - y) > rtol * max(abs(x), abs(y)) + 1e-300:
            return False
    return True


def states_equal(logged, reference: dict, rtol: float = 1e-9) -> bool:
    """q and q_dot of a logged state (message object) equal a reference state (dict)."""
    return (int(logged.step) == int(reference["step"]) and _close(logged.q, reference["q"], rtol)
            and _close(logged.q_dot, reference["q_dot"], rtol))


def same_run(logged_states, reference: list[dict]) -> tuple[bool, str]:
    """(the logged states are the reference run's, one per step; the first difference).

    The recorder logs in receive order (rosbag2's log time), which is not always step order
    (re-sent messages come late), so the states are compared by step."""
    by_step = sorted(logged_states, key=lambda s: int(s.step))
    steps = [int(s.step) for s in by_step]
    if steps != [int(r["step"]) for r in reference]:
        return False, (f"{len(steps)} states logged (steps {_ranges(steps)}), "
                       f"{len(reference)} in process")
    for logged, ref in zip(by_step, reference):
        if not states_equal(logged, ref):
            return False, (f"from step {ref['step']} on the numbers differ: q {list(logged.q)} "
                           f"logged, {list(ref['q'])} in process")[:300]
    return True, ""


def _ranges(steps: list[int]) -> str:
    if not steps:
        return "none"
    return f"{steps[0]}..{steps[-1]}" + (f", {len(steps) - len(set(steps))} repeated"
                                         if len(set(steps)) != len(steps) else "")
