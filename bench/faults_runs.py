"""Runs of `tethersim run` for the fault kinds: starting one, finding its folder, reading its log.

A run folder is built as `<out>/<name>-<UTC>.partial` and renamed to `<name>-<UTC>` when the
run completed, `.failed` when it did not (tether_sim.cli; a `.partial` left by a runner that
died is recognised by tether_sim.run_folders.stale_reason).
"""

from __future__ import annotations

import json
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from bench.faults_base import Outcome
from bench.faults_procs import Spawned, cli_argv, fault_env

__all__ = ["RUN_TIMEOUT_S", "RunFolder", "LogReading", "start_run", "read_log", "check_log",
           "wait_for"]

RUN_TIMEOUT_S = 120.0  # wall-time limit given to every short run (tethersim run --timeout)


def start_run(scenario: Path, out: Path, domain: int, marker: str, log_dir: Path,
              name: str = "runner", timeout_s: float = RUN_TIMEOUT_S, *extra: str) -> Spawned:
    """`tethersim run SCENARIO --out OUT` over ROS 2 in `domain`, in a session of its own."""
    argv = cli_argv("run", scenario, "--out", out, "--domain-id", domain, "--quiet",
                    "--timeout", f"{timeout_s:g}", *extra)
    return Spawned(argv, fault_env(marker, domain), log_dir, name)


def wait_for(predicate, timeout_s: float, period_s: float = 0.05):
    """predicate() until it returns something true, at most timeout_s; its last value."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value or time.monotonic() >= deadline:
            return value
        time.sleep(period_s)


@dataclass
class RunFolder:
    """The one run folder below an --out folder, and what it holds."""

    path: Path | None
    state: str  # "final", ".failed", ".partial", "none" or "several"

    @classmethod
    def find(cls, out: Path) -> "RunFolder":
        folders = sorted(p for p in out.iterdir() if p.is_dir()) if out.exists() else []
        if not folders:
            return cls(None, "none")
        if len(folders) > 1:
            return cls(folders[0], "several")
        path = folders[0]
        state = next((s for s in (".failed", ".partial") if path.name.endswith(s)), "final")
        return cls(path, state)

    def file_text(self, name: str) -> str:
        if self.path is None or not (self.path / name).exists():
            return ""
        return (self.path / name).read_text(errors="replace")

    def metrics(self) -> dict | None:
        try:
            return json.loads(self.file_text("metrics.json"))
        except ValueError:
            return None

    def log_path(self) -> Path | None:
        """The run's MCAP (or the recorder's unfinished `.mcap.part`), None when there is none."""
        if self.path is None:
            return None
        for pattern in ("*.mcap", "*.mcap.part"):
            found = sorted(self.path.glob(pattern))
            if found:
                return found[0]
        return None

    def all_text(self) -> str:
        """Every small text file of the folder (failure.txt, metrics.json, logs/*.log)."""
        if self.path is None:
            return ""
        parts = []
        for path in sorted(self.path.rglob("*")):
            if path.is_file() and path.suffix in (".txt", ".json", ".log") \
                    and path.stat().st_size < 1_000_000:
                parts.append(path.read_text(errors="replace"))
        return "\n".join(parts)


@dataclass
class LogReading:
    verdict: str  # "readable", "truncated" (read up to the damage, said so), "refused", "crashed"
    detail: str = ""
    states: list = field(default_factory=list)
    commands: list = field(default_factory=list)
    events: list = field(default_factory=list)
    messages: int = 0


def read_log(path: Path) -> LogReading:
    """Every message of a log through the project's reader (tether_sim.logs).

    A LogError is a refusal with a message (documented); any other exception is a crash."""
    from tether_sim.logs import LogError, TruncatedLogWarning, open_log

    reading = LogReading("readable")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            log = open_log(path)
            for m in log.messages():
                reading.messages += 1
                bucket = {"/tether/state": reading.states, "/tether/command": reading.commands,
                          "/tether/events": reading.events}.get(m.topic)
                if bucket is not None:
                    bucket.append(m.message)
        truncated = [w for w in caught if issubclass(w.category, TruncatedLogWarning)]
        if truncated:
            reading.verdict, reading.detail = "truncated", str(truncated[0].message)[:300]
    except LogError as exc:
        reading.verdict, reading.detail = "refused", str(exc)[:300]
    except Exception as exc:  # noqa: BLE001 - what the reader must never do
        reading.verdict, reading.detail = "crashed", f"{type(exc).__name__}: {exc}"[:300]
    return reading


def check_log(outcome: Outcome, folder: RunFolder, required: bool) -> LogReading | None:
    """The run's MCAP is readable, or read up to its damage, or refused with a message; never
    a crash of the reader. `required`: the run must have a log at all."""
    path = folder.log_path()
    if path is None:
        outcome.check("the run folder holds its MCAP", not required,
                      f"no .mcap in {folder.path}")
        return None
    reading = read_log(path)
    outcome.check("the MCAP is readable or refused with a message", reading.verdict != "crashed",
                  f"{path.name}: {reading.detail}")
    return reading
