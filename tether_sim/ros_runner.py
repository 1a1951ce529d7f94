"""Run a scenario over ROS 2: every node of its wiring as a separate process.

    result = run_ros("config/scenarios/retrieval.yaml", "runs/retrieval")
    result.mcap_path, result.exit_codes, result.steps_per_s, result.end_kind

The scenario is resolved once, here, into a RunSpec (tether_base.run_spec); the nodes, their
parameters and their start order come from its wiring: the recorder, the controller's nodes
(from its plug), the sim last. Layout of the run directory (everything a node needs to be
started again by hand):
    scenario.yaml            the scenario text the run used
    run_spec.json            the resolved run every node reads (parameter run_spec)
    params/<node>.yaml       ROS 2 parameter files (`<node>: {ros__parameters: {...}}`) with
                             absolute paths into the run directory, e.g.
        python -m tether_sim.nodes.sim_node --ros-args --params-file params/sim.yaml
                             (a run directory moved afterwards:
                             tether_sim.run_folders.relocate_params_files)
    logs/<node>.log          stdout and stderr of each node (for people; the runner reads none)
    <scenario name>.mcap     the recording

The runner follows the run on /tether/events (tether_sim.run_monitor): run_started,
run_progress, and run_complete or run_aborted with its reason; the logs are for people.

Environment of the children: the caller's, plus ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST unless
the caller set it, the loopback-only Fast DDS profile (tether_base.dds), ROS_DOMAIN_ID =
`domain_id`, else the caller's, else one that no other run on this machine holds
(tether_sim.domains: a lock per id in 1-232, held for the run), and PYTHONPATH
starting with the directories that hold the imported project packages (the children run this
code). Every child gets its own session (process group); the runner stops them with
SIGINT -> SIGTERM -> SIGKILL on that group, and only those it started: after the sim exits it
waits for the recorder (bounded), then stops the controllers; on Ctrl-C, an exception or the
timeout it stops every child still running. A node the user starts (controller `external`)
is waited for by the sim, never started or stopped by the runner.

A runner that dies without stopping them (SIGKILL) takes its children along: each is started
with a parent-death signal (SIGTERM, Linux prctl PR_SET_PDEATHSIG, set before exec; a child
whose runner died before that exits at once), and the controllers also stop by themselves
once the sim's run is over (tether_base.node.run_peer.RunPeer). The runner writes its pid
and its children's into runner.pid of the run directory (tether_sim.run_folders).

A run is `ok` only when every node finished normally, the sim sent run_complete, and the
closed log holds that event and steps + 1 states; `problems` says what is missing. A recorder
that exits while the sim still steps ends the run 3 s later (stopped_early), unless it exited 0
with the sim's end event in its closed log: then the event reached the recorder before this
process, and the sim ends by itself after its bounded linger.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from tether_base.dds import apply_dds_defaults
from tether_base.run_identity import RUN_ID_PARAMETER, RUN_OVER_SAID
from tether_base.run_spec import RUN_SPEC_FILE, RunSpec
from tether_base.scenario import load_scenario
from tether_base.threads import limit_math_threads
from tether_base.wiring import RECORDER_NODE, RUN_SPEC_PARAMETER, SIM_NODE, RunWiring
from tether_sim.domains import claim_domain
from tether_sim.run_folders import write_runner_file

__all__ = ["RosRunResult", "run_ros", "node_parameters", "write_params_files", "stop_process",
           "ros_environment", "node_command"]


@dataclass
class RosRunResult:
    run_dir: Path
    mcap_path: Path
    exit_codes: dict[str, int | None]  # node -> exit code (negative: killed by that signal)
    wall_time_s: float  # of the stepping loop, from the sim's run_complete event (else runner's)
    steps: int
    steps_per_s: float
    domain_id: int
    logs: dict[str, Path] = field(default_factory=dict)
    pids: dict[str, int] = field(default_factory=dict)
    timed_out: bool = False
    end_kind: str = ""  # run_complete, run_aborted or '' (no end event seen)
    end_detail: str = ""  # the end event's detail (why a run was aborted)
    wiring: RunWiring | None = None
    # what the closed log holds: /tether/state messages (-1: no readable log) and the sim's
    # end event as the recorder saw it; None where the scenario does not record that topic
    recorded_states: int | None = -1
    recorded_end: str | None = ""
    stopped_early: str = ""  # why the runner stopped the run before the sim ended
    run_id: str = ""  # the run's id (TetherState.run_id), given to every node
    node_errors: list[str] = field(default_factory=list)  # "node: error" from node_error Events
    left_early: dict[str, int] = field(default_factory=dict)  # controllers gone before the end
    last_step_seen: int = 0  # the sim's step in its last progress (or end) event
    # nodes the runner had to kill after they had said their run was over (RUN_OVER_SAID, their
    # last commands acknowledged) in a run that completed: a hang in their rclpy teardown,
    # after the run; a warning, not a problem of the run (their exit codes say it)
    hung_after_run: dict[str, int] = field(default_factory=dict)

    @property
    def problems(self) -> list[str]:
        """Why the run failed (empty: it completed and the log holds all of it)."""
        out = list(self.node_errors)  # first: the cause (e.g. the recorder's "No space left")
        if self.timed_out:
            out.append("timed out")
        if self.stopped_early:
            out.append(self.stopped_early)
        bad = {n: c for n, c in self.exit_codes.items() if c != 0 and n not in self.hung_after_run}
        if bad:
            out.append("not finished normally: " + ", ".join(
                f"""{n} {'still running' if c is None
                         else f'killed by signal {-c}' if c < 0 else f'exit code {c}'}"""
                for n, c in bad.items()))
        for node, code in self.left_early.items():
            out.append(f"{node} exited (code {code}) before the sim's end: the run went on "
                       "without it (its fallback steps are in run_complete)")
        if self.end_kind != "run_complete":
            out.append(f"the sim ended with {self.end_kind or 'no end event'}"
                       + (f" ({self.end_detail})" if self.end_detail else ""))
        if self.recorded_states == -1:
            out.append(f"no readable log {self.mcap_path.name}")
        else:
            if self.recorded_end is not None and self.recorded_end != "run_complete":
                out.append("the log does not hold the sim's run_complete "
                           f"({self.recorded_end or 'no end event recorded'})")
            if self.recorded_states is not None and not self.end_kind:
                out.append(f"the log holds {self.recorded_states} states; the sim had reached "
                           f"step {self.last_step_seen} by its last progress event and sent "
                           "no end")
            elif self.recorded_states is not None and self.recorded_states != self.steps + 1:
                out.append(f"the log holds {self.recorded_states} states, the run had "
                           f"{self.steps + 1} (steps 0..{self.steps})")
        return out

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def warnings(self) -> list[str]:
        """What went wrong after the run and cost it nothing."""
        return [f"{n} hung in its teardown after saying its run was over and was killed "
                f"(exit {c}); its log has the stack" for n, c in self.hung_after_run.items()]

    def log_text(self, node: str) -> str:
        path = self.logs.get(node)
        return path.read_text(errors="replace") if path and path.exists() else ""


# ---- parameters ----------------------------------------------------------------------------

def node_parameters(spec: RunSpec, spec_file: str, mcap_path: str) -> dict[str, dict]:
    """{node name: ros__parameters} of every node the runner starts: the wiring's, with the
    run (its spec file and id) and the recorder's output file."""
    return spec.wiring.with_run({RUN_SPEC_PARAMETER: str(spec_file),
                                 RUN_ID_PARAMETER: spec.run_id}, mcap_path).parameters()


def write_params_files(params: dict[str, dict], directory: Path) -> dict[str, Path]:
    directory.mkdir(parents=True, exist_ok=True)
    paths = {}
    for node, values in params.items():
        path = directory / f"{node}.yaml"
        path.write_text(yaml.safe_dump({node: {"ros__parameters": values}}, sort_keys=False))
        paths[node] = path
    return paths


# ---- processes ----------------------------------------------------------------------------

def ros_environment(domain_id: int | None = None, base: dict | None = None) -> tuple[dict, int]:
    """Environment for the node processes (see the module docstring) and its domain id."""
    import importlib.util

    env = dict(os.environ if base is None else base)
    apply_dds_defaults(env)  # loopback discovery and loopback-only sockets (tether_base.dds)
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(int(domain_id))
    elif not env.get("ROS_DOMAIN_ID"):  # run_ros claims a free one first (tether_sim.domains)
        env["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
    roots = []
    for pkg in ("tether_base", "tether_sim", "tether_control", "tether_msgs_py"):
        root = str(Path(importlib.util.find_spec(pkg).origin).resolve().parent.parent)
        if root not in roots:
            roots.append(root)
    rest = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p and p not in roots]
    env["PYTHONPATH"] = os.pathsep.join(roots + rest)
    env["PYTHONUNBUFFERED"] = "1"
    limit_math_threads(env)  # one BLAS thread per node (tether_base.threads); a user's setting wins
    return env, int(env["ROS_DOMAIN_ID"])


def stop_process(proc: subprocess.Popen,
                 grace_s: tuple[float, float, float] = (3.0, 3.0, 5.0)) -> int | None:
    """Stop a child started with start_new_session: SIGINT, SIGTERM, SIGKILL to its group.

    Only signals while the child is not reaped (its pid, the group id, cannot be reused yet).
    Returns its exit code.
    """
    for sig, wait_s in zip((signal.SIGINT, signal.SIGTERM, signal.SIGKILL), grace_s):
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        except PermissionError:  # the group is gone and the id taken: only signal the child
            proc.send_signal(sig)
        try:
            proc.wait(wait_s)
        except subprocess.TimeoutExpired:
            continue
    return proc.poll()


def node_command(spec, params_file: Path) -> list[str]:
    """The command line that starts one node of the wiring under its name."""
    return [sys.executable, "-m", spec.module, "--ros-args", "-r", f"__node:={spec.name}",
            "--params-file", str(params_file)]


class _ProgressLine:
    """One updating line on stderr from the sim's run_progress events."""

    def __init__(self, enabled: bool):
        self.enabled, self.shown, self.last = enabled, False, -1

    def update(self, monitor) -> None:
        if not self.enabled or monitor.step == self.last or not monitor.n_steps:
            return
        self.last = k = monitor.step
        n = monitor.n_steps
        sys.stderr.write(f"\r  sim step {k}/{n} ({100.0 * k / max(n, 1):5.1f} %, "
                         f"{monitor.steps_per_s:.0f} steps/s)")
        sys.stderr.flush()
        self.shown = True

    def done(self) -> None:
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _recorded(mcap_path: Path, run_id: str = "") -> tuple[str, dict, int, str]:
    """(end kind, its values, number of /tether/state messages, its detail) of a closed log;
    ("", {}, -1, "") when there is no readable log."""
    import warnings

    from tether_sim.logs import open_log
    from tether_sim.run_monitor import END_KINDS

    if not mcap_path.exists():
        return "", {}, -1, ""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            log = open_log(mcap_path)
            topics = log.topics()
            states = topics["/tether/state"].message_count if "/tether/state" in topics else 0
            if "/tether/events" in topics:
                for m in log.messages("/tether/events"):
                    msg = m.message
                    if msg.kind in END_KINDS and msg.source == SIM_NODE and \
                            (not run_id or msg.run_id == run_id):
                        return (msg.kind, dict(zip(msg.value_names, msg.values)), states,
                                msg.detail)
    except Exception:  # a log the recorder could not close
        return "", {}, -1, ""
    return "", {}, states, ""


def _parent_death_setup(parent_pid: int):
    """preexec_fn of a node: SIGTERM when the runner dies (Linux prctl PR_SET_PDEATHSIG), and
    exit at once when it died before that was set (the child is re-parented then), so there is
    no window in which a node outlives its runner. None where prctl is unavailable.

    PR_SET_PDEATHSIG fires when the *thread* that started the child ends: run_ros starts and
    stops its children from one thread, so that is the runner's lifetime. The function only
    calls a prepared foreign function and os.getppid (the child of a threaded parent must not
    take locks before exec)."""
    if not sys.platform.startswith("linux"):
        return None
    import ctypes

    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong]
    prctl.restype = ctypes.c_int
    pr_set_pdeathsig, sigterm = 1, int(signal.SIGTERM)

    def setup() -> None:
        prctl(pr_set_pdeathsig, sigterm, 0, 0, 0)
        if os.getppid() != parent_pid:
            os._exit(143)  # the runner is gone already

    return setup


def run_ros(scenario: str | os.PathLike | RunSpec, run_dir: str | os.PathLike, *,
            domain_id: int | None = None, timeout_s: float | None = None,
            progress: bool = True, recorder_wait_s: float = 15.0) -> RosRunResult:
    """Run `scenario` (a RunSpec, or a scenario file resolved here) with one process per node
    of its wiring; see the module docstring.

    timeout_s: wall-time limit of the whole run (None: none); when it passes every child is
    stopped and the result has timed_out set.

    Raises:
        ScenarioError / ParameterError: the scenario is invalid (before anything starts).
    """

    spec = scenario if isinstance(scenario, RunSpec) else load_scenario(scenario)
    run_dir = Path(run_dir).resolve()
    (run_dir / "logs").mkdir(parents=True, exist_ok=True)
    (run_dir / "scenario.yaml").write_text(spec.source_yaml)
    spec_file = spec.write(run_dir / RUN_SPEC_FILE)
    mcap_path = run_dir / f"{spec.name}.mcap"
    for stale in (mcap_path, mcap_path.with_name(mcap_path.name + ".part")):
        stale.unlink(missing_ok=True)  # a run directory holds one run
    wiring: RunWiring = spec.wiring.with_run({RUN_SPEC_PARAMETER: str(spec_file),
                                              RUN_ID_PARAMETER: spec.run_id}, str(mcap_path))
    started_here = [n for n in wiring.nodes if n.started_by_runner]
    param_files = write_params_files(wiring.parameters(), run_dir / "params")
    run_id = spec.run_id  # every node serves this run only (tether_base.run_identity)
    with contextlib.ExitStack() as held:
        if domain_id is None and not os.environ.get("ROS_DOMAIN_ID"):
            domain_id = held.enter_context(claim_domain())  # no other run on this machine has it
        return _run_nodes(spec, wiring, started_here, param_files, run_dir, mcap_path,
                          domain_id, timeout_s, progress, recorder_wait_s, run_id)


@dataclass
class _Watch:
    """What the runner learned while following a run (filled by _follow)."""

    timed_out: bool = False
    stopped_early: str = ""  # why the runner stopped the run before the sim ended
    left_early: dict[str, int] = field(default_factory=dict)  # peers gone before the end


def _run_nodes(scenario, wiring, started_here, param_files, run_dir, mcap_path, domain_id,
               timeout_s, progress, recorder_wait_s, run_id) -> RosRunResult:
    """Start the wiring's nodes in `domain_id`, follow the run, stop them (run_ros's body)."""
    from tether_sim.run_monitor import RunMonitor

    env, domain = ros_environment(domain_id)
    if progress:  # at the start: a user's own node must join this domain
        sys.stderr.write(f"  ROS_DOMAIN_ID {domain} (discovery on loopback only)\n")
    procs: dict[str, subprocess.Popen] = {}
    logs = {n.name: run_dir / "logs" / f"{n.name}.log" for n in started_here}
    exit_codes: dict[str, int | None] = {}
    watch = _Watch()
    started = time.monotonic()
    deadline = started + timeout_s if timeout_s is not None else math.inf
    meter = _ProgressLine(progress)
    monitor = None
    try:  # SIGTERM to the runner also stops the children (through the finally below)
        previous_term = signal.signal(signal.SIGTERM, _raise_exit)
    except ValueError:  # not the main thread: Ctrl-C and exceptions still stop them
        previous_term = None
    try:
        monitor = RunMonitor(domain, run_id=run_id)
        _start_nodes(started_here, param_files, logs, env, run_dir, procs)
        _follow(procs, monitor, meter, watch, deadline, mcap_path, run_id)
        _await_end(procs, monitor, meter, watch, deadline, recorder_wait_s)
    finally:
        meter.done()
        _stop_nodes(procs, exit_codes)
        _write_exit_codes(run_dir, exit_codes)
        if monitor is not None:
            monitor.close()
        if previous_term is not None:
            signal.signal(signal.SIGTERM, previous_term)
    return _result(wiring, run_dir, mcap_path, run_id, procs, logs, exit_codes, monitor, watch,
                   domain, time.monotonic() - started)


def _start_nodes(started_here, param_files, logs, env, run_dir, procs) -> None:
    """One process per node, in wiring order (recorder, controllers, sim), each in its own
    session and stopped with the runner; the runner file lists them as they start."""
    setup = _parent_death_setup(os.getpid())
    for spec in started_here:
        with logs[spec.name].open("wb") as log:
            procs[spec.name] = subprocess.Popen(
                node_command(spec, param_files[spec.name]),
                stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                env=env, cwd=str(run_dir), start_new_session=True, preexec_fn=setup)
        write_runner_file(run_dir, {n: p.pid for n, p in procs.items()})


def _follow(procs, monitor, meter, watch: _Watch, deadline, mcap_path, run_id) -> None:
    """Follow the run until the sim exits, the deadline passes, a peer dies during start-up or
    the recorder leaves before the sim's end."""
    sim, recorder = procs[SIM_NODE], procs[RECORDER_NODE]
    recorder_gone_at = None
    recorder_saw_end = False  # its closed log holds the sim's end event
    while sim.poll() is None:
        if time.monotonic() > deadline:
            watch.timed_out = True
            return
        peer_failed = [n for n, p in procs.items()
                       if n != SIM_NODE and p.poll() not in (None, 0)]
        if monitor.end is None:  # a controller stopped mid-run exits 0, yet did not finish
            for n, p in procs.items():
                if n not in (SIM_NODE, RECORDER_NODE) and n not in watch.left_early \
                        and p.poll() is not None:
                    watch.left_early[n] = p.returncode
        if peer_failed and not monitor.started:
            return  # a peer died during start-up: the sim would only time out
        if recorder_gone_at is None and recorder.poll() is not None:
            recorder_gone_at = time.monotonic()
        if recorder_gone_at is not None and monitor.end is None and not recorder_saw_end \
                and time.monotonic() - recorder_gone_at > 3.0:
            # the end event may have reached the recorder and not (yet) this process: DDS
            # matched the runner late, once in CI. Then the closed log holds it, and the
            # sim, still waiting for our acknowledgement, exits within its linger_s.
            recorder_saw_end = (recorder.returncode == 0
                                and _recorded(mcap_path, run_id)[0] != "")
            if not recorder_saw_end:  # not the end of the run
                watch.stopped_early = (f"the recorder exited (code {recorder.returncode}) "
                                       "before the sim's end: stopped the run")
                return
        monitor.poll(0.1)
        meter.update(monitor)


def _await_end(procs, monitor, meter, watch: _Watch, deadline, recorder_wait_s) -> None:
    """After the sim: what arrived meanwhile (a node_error that explains a stop), the end
    event that may trail the sim's exit, and the recorder closing its log."""
    monitor.poll(0.0)
    if watch.timed_out or watch.stopped_early:
        return
    end_by = time.monotonic() + 2.0
    while monitor.end is None and time.monotonic() < min(end_by, deadline):
        monitor.poll(0.05)
    meter.update(monitor)
    if procs[SIM_NODE].poll() is not None:
        try:
            procs[RECORDER_NODE].wait(max(0.0, min(recorder_wait_s, deadline - time.monotonic())))
        except subprocess.TimeoutExpired:
            pass


def _stop_nodes(procs, exit_codes) -> None:
    """Stop what still runs: sim, controllers, recorder (the recorder last: it closes)."""
    for name in reversed(list(procs)):
        if procs[name].poll() is None:
            stop_process(procs[name])
    for name, proc in procs.items():
        exit_codes[name] = proc.wait() if proc.poll() is None else proc.returncode


def _result(wiring, run_dir, mcap_path, run_id, procs, logs, exit_codes, monitor,
            watch: _Watch, domain, runner_wall_s) -> RosRunResult:
    """The run's result from the sim's end event (or the log's), the log and the watch."""
    log_kind, log_values, log_states, log_detail = _recorded(mcap_path, run_id)
    if monitor is not None and monitor.end is not None:
        kind, values, detail = monitor.end.kind, monitor.end.values, monitor.end.detail
    else:  # the runner missed the event (it left first, or a flood): the log's is the same
        kind, values, detail = log_kind, log_values, log_detail
    recorded = next((n for n in wiring.nodes if n.name == RECORDER_NODE), None)
    recorded_topics = set(recorded.parameters.get("topics") or ()) if recorded else set()
    steps = int(values.get("steps", 0))
    wall = float(values.get("wall_time_s", runner_wall_s))
    # a controller that leaves mid-run ends it (the sim's graph check: "controller lost"), so
    # with run_complete every exit the runner saw before the end event came after the last
    # answer (the controller saw the end first); fallback steps are no sign of it (a late
    # answer has them too)
    felt = kind != "run_complete"
    return RosRunResult(
        run_dir=run_dir, mcap_path=mcap_path, exit_codes=exit_codes, wall_time_s=wall,
        steps=steps, steps_per_s=steps / wall if wall > 0 else 0.0, domain_id=domain,
        logs=logs, pids={n: p.pid for n, p in procs.items()}, timed_out=watch.timed_out,
        end_kind=kind, end_detail=detail, wiring=wiring, run_id=run_id,
        recorded_states=(log_states if log_states == -1 or "/tether/state" in recorded_topics
                         else None),
        recorded_end=log_kind if "/tether/events" in recorded_topics else None,
        stopped_early=watch.stopped_early,
        left_early=watch.left_early if felt else {},
        hung_after_run=_hung_after_run(exit_codes, logs, kind),
        last_step_seen=monitor.step if monitor is not None else 0,
        node_errors=list(monitor.node_errors) if monitor is not None else [])


def _hung_after_run(exit_codes: dict, logs: dict, end_kind: str) -> dict[str, int]:
    """The peers (not the sim, not the recorder) killed by a signal after their log said their
    run was over, in a run that completed."""
    if end_kind != "run_complete":
        return {}
    out = {}
    for name, code in exit_codes.items():
        if name in (SIM_NODE, RECORDER_NODE) or code is None or code >= 0:
            continue
        path = logs.get(name)
        text = path.read_text(errors="replace") if path is not None and path.exists() else ""
        if f"{name}: {RUN_OVER_SAID}" in text:
            out[name] = code
    return out


def _write_exit_codes(run_dir: Path, exit_codes: dict) -> None:
    """logs/exit_codes.json: how each node ended (negative: the signal that killed it), also
    when the runner itself is being stopped and returns no result."""
    import json

    try:
        (run_dir / "logs" / "exit_codes.json").write_text(json.dumps(exit_codes) + "\n")
    except OSError:  # a full disk: the codes are in the runner's message when it returns
        pass


def _raise_exit(signum, frame):
    raise SystemExit(128 + signum)


def main(argv: list[str] | None = None) -> int:
    """python -m tether_sim.ros_runner SCENARIO RUN_DIR [--domain-id N] [--timeout S]"""
    import argparse

    parser = argparse.ArgumentParser(description="Run a TetherSim scenario over ROS 2")
    parser.add_argument("scenario")
    parser.add_argument("run_dir")
    parser.add_argument("--domain-id", type=int, default=None)
    parser.add_argument("--timeout", type=float, default=None, help="s wall time")
    args = parser.parse_args(argv)
    result = run_ros(args.scenario, args.run_dir, domain_id=args.domain_id, timeout_s=args.timeout)
    print(f"{result.end_kind or 'no end event'}: {result.steps} steps in "
          f"{result.wall_time_s:.3f} s ({result.steps_per_s:.0f} steps/s), "
          f"exit codes {result.exit_codes}, log {result.mcap_path}")
    return 0 if result.ok else 1


if __name__ == "__main__":
    sys.exit(main())
