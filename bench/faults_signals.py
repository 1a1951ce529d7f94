"""Fault kind `signals`: SIGINT, SIGTERM or SIGKILL to the runner or to one node of a run.

A short lock-step run (`tethersim run <4000 s retrieval> --out DIR` over ROS 2) is started;
the target's pid is read from the run folder's runner.pid (tether_sim.run_folders: the
runner's pid, and the nodes' as they start); after a random delay the signal goes to that pid
alone. Documented outcome (tethersim --help, docs/usage.md "Run folders", tether_sim/ros_runner.py,
tether_base/node/runtime.py EXIT_*):
    the run had completed            exit 0, final folder, the numbers of the in-process run
    runner SIGINT                    exit 130 ("tethersim: interrupted"), `.failed`
    runner SIGTERM                   exit 143, `.failed`
    runner SIGKILL                   the folder stays `.partial`; its nodes die with the runner
                                     (parent-death signal); `tethersim analyze` of the folder
                                     recognises the dead runner and marks it `.failed`
    a node (sim, controller,         exit 1 ("tethersim: run failed: ..."), `.failed`, the
    recorder), any signal            reason in metrics.json naming the node (a run whose
                                     node did not finish is failed)
Always: metrics.json of a failed run says why, the MCAP is readable or refused with a
message, no traceback, and no process of the run is left.
"""

from __future__ import annotations

import os
import random
import signal
import time
from pathlib import Path

from bench.faults_base import FaultContext, Outcome, exit_code_in, no_traceback, same_run
from bench.faults_procs import ProcessRef, cli_argv, fault_env, run_bounded
from bench.faults_runs import RUN_TIMEOUT_S, RunFolder, check_log, start_run, wait_for

__all__ = ["KIND", "Signals"]

TARGETS = ("runner", "sim", "lyapunov_controller", "recorder")
SIGNALS = ("SIGINT", "SIGTERM", "SIGKILL")
RUN_S = 4000.0  # sim s of the run (4000 lock-steps: about 2-4 s of stepping after start-up)
# a node stopped during start-up leaves the sim waiting for it: 10 s, not the default 30 s
STARTUP_TIMEOUT_S = 10.0
MAX_DELAY_S = 7.0  # the signal comes 0..7 s after the target's pid is known (start-up: 2-4 s)
STARTUP_WAIT_S = 60.0
NODES_GONE_WAIT_S = 10.0  # parent-death signal, and the peers stop 3 s after the sim is gone
RUNNER_EXIT = {"SIGINT": 130, "SIGTERM": 143, "SIGKILL": -9}
SIGTERM_DEFECT = ("T1: tethersim run handles SIGTERM only inside the ROS runner: before it or "
                  "during the analysis after it the default action kills it (exit -15, the "
                  "folder left .partial without a reason)")


def draw(rng: random.Random) -> dict:
    return {"target": rng.choice(TARGETS), "signal": rng.choice(SIGNALS),
            "delay_s": round(rng.uniform(0.0, MAX_DELAY_S), 3)}


def _partial(out: Path) -> Path | None:
    found = sorted(out.glob("*.partial")) if out.exists() else []
    return found[0] if found else None


def _node_refs(folder: Path | None) -> dict[str, ProcessRef]:
    """The nodes the runner wrote into runner.pid, with their start times (pid reuse)."""
    from tether_sim.run_folders import process_start_ticks, read_runner_file

    info = read_runner_file(folder) if folder is not None else None
    refs = {}
    for name, pid in ((info or {}).get("nodes") or {}).items():
        ticks = process_start_ticks(pid)
        if ticks is not None:
            refs[name] = ProcessRef(pid, ticks, name)
    return refs


def _find_target(target: str, runner, out: Path) -> tuple[ProcessRef | None, dict[str, ProcessRef]]:
    """(the target's process, the nodes seen so far) once the run is under way: the runner
    once its .partial folder exists, a node once runner.pid names it."""
    from tether_sim.run_folders import process_start_ticks

    deadline = time.monotonic() + STARTUP_WAIT_S
    while time.monotonic() < deadline and runner.poll() is None:
        folder = _partial(out)
        refs = _node_refs(folder)
        if target == "runner" and folder is not None:
            ticks = process_start_ticks(runner.pid)
            return (ProcessRef(runner.pid, ticks, "runner") if ticks else None), refs
        if target in refs:
            return refs[target], refs
        time.sleep(0.05)
    return None, {}


def _phase(out: Path, refs: dict[str, ProcessRef]) -> str:
    """Where the run was when the signal went: start-up, stepping, or after the sim's end."""
    folder = _partial(out)
    sim = refs.get("sim")
    if sim is not None and not sim.alive():
        return "after the run"
    log = folder / "logs" / "sim.log" if folder is not None else None
    if log is not None and log.exists() and "start:" in log.read_text(errors="replace"):
        return "stepping"
    return "start-up"


def _send(ref: ProcessRef, sig_name: str) -> bool:
    if not ref.alive():
        return False
    try:
        os.kill(ref.pid, getattr(signal, sig_name))
    except ProcessLookupError:
        return False
    return True


def _check_completed(outcome: Outcome, run: RunFolder, reading, reference: list[dict]) -> None:
    """A final folder holds the whole run, with the in-process run's numbers."""
    metrics = (run.metrics() or {}).get("metrics") or {}
    outcome.check("a final folder has metrics of every state",
                  metrics.get("n_states") == len(reference), f"n_states {metrics.get('n_states')}")
    if reading is None or not reading.states:
        return
    same, why = same_run(reading.states, reference)
    kinds = sorted({e.kind for e in reading.events})
    outcome.check("a completed run has the numbers of the in-process run", same,
                  f"{why}; events {kinds}")


def _check_failed(outcome: Outcome, run: RunFolder, params: dict, runner_out) -> None:
    metrics = run.metrics() or {}
    reason = str(metrics.get("reason", ""))
    outcome.check("metrics.json of a failed run says why", metrics.get("failed") is True and reason,
                  f"metrics.json: {str(metrics)[:200]}")
    outcome.check("failure.txt holds the reason", bool(run.file_text("failure.txt").strip()))
    if params["target"] == "runner":
        if params["signal"] == "SIGINT":
            outcome.check("the terminal says interrupted", "interrupted" in runner_out.stderr,
                          runner_out.stderr[-200:])
        return
    outcome.check("the reason names the node", params["target"] in reason or
                  (params["target"] == "lyapunov_controller" and "controller" in reason),
                  reason[:300])
    outcome.check("the terminal says the run failed", "run failed" in runner_out.stderr,
                  runner_out.stderr[-200:])


def _check_dead_runner(outcome: Outcome, run: RunFolder, nodes: dict[str, ProcessRef],
                       fault_dir: Path, marker: str) -> None:
    """SIGKILL to the runner: nodes gone by themselves, folder stale, analyze marks it."""
    from tether_sim.run_folders import stale_reason

    left = wait_for(lambda: not [n for n, r in nodes.items() if r.alive()], NODES_GONE_WAIT_S)
    outcome.check("the nodes die with their runner", left,
                  f"alive {NODES_GONE_WAIT_S:g} s later: "
                  f"{[n for n, r in nodes.items() if r.alive()]}")
    outcome.check("the folder stays .partial", run.state == ".partial", run.state)
    if run.state != ".partial":
        return
    outcome.check("the dead runner's folder is recognised", stale_reason(run.path) is not None)
    analyze = run_bounded(cli_argv("analyze", run.path), fault_env(marker), fault_dir,
                          "analyze-stale", 120.0)
    no_traceback(outcome, analyze, "analyze of the dead runner's folder")
    marked = RunFolder.find(run.path.parent)
    outcome.check("analyze marks the folder .failed with failure.txt",
                  marked.state == ".failed" and bool(marked.file_text("failure.txt")),
                  f"{marked.state}; {analyze.stderr[-200:]}")


class Signals:
    name = "signals"

    def draw(self, rng: random.Random) -> dict:
        return draw(rng)

    def unavailable(self, ctx: FaultContext) -> str:
        return ""

    def run(self, params: dict, ctx: FaultContext, fault_dir: Path, marker: str,
            domain: int) -> Outcome:
        scenario = ctx.short_scenario(RUN_S, startup_timeout_s=STARTUP_TIMEOUT_S)
        reference = ctx.inprocess_states(scenario)
        out = fault_dir / "runs"
        outcome = Outcome("")
        with start_run(scenario, out, domain, marker, fault_dir) as runner:
            target, nodes = _find_target(params["target"], runner, out)
            if not outcome.check("the target process appeared", target is not None,
                                 f"{params['target']} not seen; runner exit {runner.poll()}"):
                outcome.label = "no target"
                return outcome
            deadline = time.monotonic() + params["delay_s"]
            while time.monotonic() < deadline and runner.poll() is None:
                time.sleep(0.01)
            nodes = {**nodes, **_node_refs(_partial(out))}
            phase = _phase(out, nodes)
            sent = _send(target, params["signal"])
            code = runner.wait(RUN_TIMEOUT_S + 30.0)
            finished = runner.finished(timed_out=code is None)
        return self._check(params, outcome, finished, out, nodes, phase if sent else "target gone",
                           reference, fault_dir, marker)

    def _check(self, params, outcome, finished, out, nodes, phase, reference, fault_dir, marker):
        run = RunFolder.find(out)
        completed = run.state == "final"
        outcome.label = f"{phase}: exit {finished.returncode}, {run.state}"
        no_traceback(outcome, finished, "tethersim run")
        if completed and params["target"] == "runner" and params["signal"] == "SIGKILL":
            # the folder was final before the kill landed (while the runner printed its
            # summary): a complete run, and the shell sees the kill
            exit_code_in(outcome, finished, {0, -signal.SIGKILL}, "completed run, then killed")
        elif completed:
            exit_code_in(outcome, finished, {0}, "completed run")
        elif params["target"] == "runner":
            exit_code_in(outcome, finished, {RUNNER_EXIT[params["signal"]]}, "runner")
            if params["signal"] == "SIGTERM" and finished.returncode == -signal.SIGTERM:
                outcome.known_defect = SIGTERM_DEFECT
        else:
            exit_code_in(outcome, finished, {1}, "run with a stopped node")
        reading = check_log(outcome, run, required=completed)
        if completed:
            _check_completed(outcome, run, reading, reference)
        elif params["target"] == "runner" and params["signal"] == "SIGKILL":
            _check_dead_runner(outcome, run, nodes, fault_dir, marker)
        else:
            outcome.check("a run that did not complete is .failed", run.state == ".failed",
                          run.state)
            _check_failed(outcome, run, params, finished)
        gone = wait_for(lambda: not [r for r in nodes.values() if r.alive()], NODES_GONE_WAIT_S)
        outcome.check("no node of the run left alive", gone,
                      f"{[n for n, r in nodes.items() if r.alive()]}")
        return outcome


KIND = Signals()
