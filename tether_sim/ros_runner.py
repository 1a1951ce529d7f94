"""Run a scenario over ROS 2: sim, controller and recorder as separate processes.

    result = run_ros("config/scenarios/retrieval.yaml", "runs/retrieval")
    result.mcap_path, result.exit_codes, result.steps_per_s

Layout of the run directory (everything a node needs to be started again by hand):
    scenario.yaml            the scenario text the run used
    params/<node>.yaml       ROS 2 parameter files (`<node>: {ros__parameters: {...}}`), e.g.
                             python -m tether_sim.nodes.sim_node --ros-args --params-file params/sim.yaml
    logs/<node>.log          stdout and stderr of each node
    <scenario name>.mcap     the recording

Controller "hybrid" runs three nodes: lqr_thruster and lqr_offset (the lqr_controller module
started with `-r __node:=<name>`, parameters from controller.params.thruster / .offset,
commands on /tether/command/<name>) and hybrid_switch, which forwards one of them to
/tether/command; the sim waits for all three on /tether/state and for hybrid_switch on
/tether/command.

Environment of the children: the caller's, plus ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST unless
the caller set it, ROS_DOMAIN_ID = `domain_id`, else the caller's, else 1 + pid % 100 (never 0,
so a run does not land in the default domain of a ROS system next door), and PYTHONPATH
starting with the directory that holds the imported tether_sim package (the children run this
code). Every child gets its own session (process group); the runner stops them with
SIGINT -> SIGTERM -> SIGKILL on that group, and only those it started: after the sim exits it
waits for the recorder (bounded), then stops the controller; on Ctrl-C, an exception or the
timeout it stops every child still running.
"""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from tether_base.threads import limit_math_threads
from tether_sim.scenario import Scenario, load_scenario, parse_scenario

__all__ = ["RosRunResult", "run_ros", "node_parameters", "write_params_files", "stop_process",
           "ros_environment", "CONTROLLER_NODES"]

SIM_NODE = "sim"
RECORDER_NODE = "recorder"
# controller name in a scenario -> (module with main, node name)
CONTROLLER_NODES = {"lyapunov": ("tether_control.nodes.lyapunov_controller", "lyapunov_controller"),
                    "lqr": ("tether_control.nodes.lqr_controller", "lqr_controller"),
                    "hybrid": ("tether_control.nodes.hybrid_switch", "hybrid_switch")}
_LQR_MODULE = "tether_control.nodes.lqr_controller"
# controller name -> {helper node: (module, its controller.params section, input_set)}: nodes
# behind the controller node (started renamed, `-r __node:=<helper>`; they publish on
# /tether/command/<helper> and the controller node forwards one of them)
HELPER_NODES = {"hybrid": {"lqr_thruster": (_LQR_MODULE, "thruster", "thruster"),
                           "lqr_offset": (_LQR_MODULE, "offset", "offset_thruster")}}
_MODULES = {SIM_NODE: "tether_sim.nodes.sim_node", RECORDER_NODE: "tether_sim.nodes.recorder_node"}
_PROGRESS = re.compile(rb"step (\d+)/(\d+)")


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
    end_kind: str = ""  # run_complete, run_aborted or '' (no end event recorded)

    @property
    def ok(self) -> bool:
        return not self.timed_out and all(c == 0 for c in self.exit_codes.values())

    def log_text(self, node: str) -> str:
        path = self.logs.get(node)
        return path.read_text(errors="replace") if path and path.exists() else ""


# ---- parameters ---------------------------------------------------------------------------

def _lqr_parameters(scenario: Scenario, scenario_file: str, config: dict | None = None) -> dict:
    """Flat lqr_controller parameters (None -> -1: the node's default, inf -> 0: unlimited) of
    `config` (default: the scenario's controller.params)."""
    import dataclasses

    from tether_control.elevator_lqr import ElevatorLqrParams
    from tether_base.errors import ScenarioError

    known = {f.name for f in dataclasses.fields(ElevatorLqrParams)}
    config = dict(scenario.controller_params or {}) if config is None else config
    unknown = sorted(set(config) - known)
    if unknown:
        raise ScenarioError(f"controller.params: unknown field(s) {unknown}; known: {sorted(known)}")
    lp = ElevatorLqrParams(**config)
    out: dict = {"scenario_file": scenario_file}
    for f in dataclasses.fields(lp):
        v = getattr(lp, f.name)
        if isinstance(v, str) or (isinstance(v, int) and not isinstance(v, bool)):
            out[f.name] = v
        elif v is None:
            out[f.name] = -1.0
        else:
            out[f.name] = float(v) if math.isfinite(v) else 0.0
    return out


def _hybrid_parameters(scenario: Scenario, model, scenario_file: str) -> dict[str, dict]:
    """{node: parameters} of the hybrid_switch and its two lqr_controller nodes; the in-process
    equivalent is tether_control.registry._build_hybrid (validated by building it)."""
    scenario.build_controller(model)  # the scenario's errors, named as in-process
    cfg = dict(scenario.controller_params or {})
    out = {}
    for node, (_, section, input_set) in HELPER_NODES["hybrid"].items():
        p = _lqr_parameters(scenario, scenario_file,
                            {"input_set": input_set, **dict(cfg.get(section) or {})})
        p.update(controller_name=node, command_topic="/tether/command/{controller_name}")
        out[node] = p
    out["hybrid_switch"] = {"scenario_file": scenario_file,
                            "threshold_l1_m": float(cfg["threshold_l1_m"]),
                            "thruster_topic": "/tether/command/lqr_thruster",
                            "offset_topic": "/tether/command/lqr_offset"}
    if "blend_time_s" in cfg:
        out["hybrid_switch"]["blend_time_s"] = float(cfg["blend_time_s"])
    return out


def _controller_parameters(scenario: Scenario, model, scenario_file: str = "") -> dict:
    from tether_control.registry import lyapunov_params_from

    if scenario.controller_name == "lqr":
        return _lqr_parameters(scenario, scenario_file)
    if scenario.controller_name == "hybrid":
        return _hybrid_parameters(scenario, model, scenario_file)["hybrid_switch"]
    if scenario.controller_name != "lyapunov":
        raise ValueError(f"no ROS node for controller {scenario.controller_name!r}; "
                         f"known: {sorted(CONTROLLER_NODES)}")
    lp = lyapunov_params_from(scenario.controller_params, model)
    out = {
        "phase": lp.phase,
        "target_length_m": float(lp.target_length_m),
        "reference_length_m": float(lp.reference_length_m),
        "subsatellite_mass_kg": float(lp.subsatellite_mass_kg),
        "mean_motion_rad_s": float(lp.mean_motion_rad_s),
        "tension_max_N": float(lp.tension_max_N) if math.isfinite(lp.tension_max_N) else 0.0,
        "thrust_max_N": float(lp.thrust_max_N) if math.isfinite(lp.thrust_max_N) else 0.0,
        "form": lp.form,
        "target_tolerance_m": float(lp.target_tolerance_m),
    }
    if lp.gains is not None:  # else the node takes the phase's Table 1 gains, as in-process
        out.update(k1=float(lp.gains.k1), k2=float(lp.gains.k2), k3=float(lp.gains.k3),
                   k4=float(lp.gains.k4))
    return out


def node_parameters(scenario: Scenario, scenario_file: str, mcap_path: str) -> dict[str, dict]:
    """{node name: ros__parameters} for the sim, the scenario's controller and the recorder."""
    run = scenario.run
    controller = CONTROLLER_NODES.get(scenario.controller_name or "", (None, ""))[1]
    if scenario.controller_name and not controller:
        raise ValueError(f"no ROS node for controller {scenario.controller_name!r}; "
                         f"known: {sorted(CONTROLLER_NODES)}")
    helpers = list(HELPER_NODES.get(scenario.controller_name or "", {}))
    subscribers = helpers + ([controller] if controller else []) + [RECORDER_NODE]
    params = {
        SIM_NODE: {
            "scenario_file": scenario_file,
            "mode": run.mode,
            "control_period_s": float(run.control_period_s),
            "duration_s": float(run.duration_s),
            "command_timeout_s": float(run.command_timeout_s),
            "real_time_factor": float(run.real_time_factor),
            "startup_timeout_s": float(run.startup_timeout_s),
            "fallback": run.fallback,
            "wait_for_subscribers": subscribers,
            "controller_node": controller,
        },
        RECORDER_NODE: {
            "output_path": mcap_path,
            "topics": list(scenario.record_topics),
            "scenario_file": scenario_file,
        },
    }
    if helpers:
        params.update(_hybrid_parameters(scenario, scenario.build_model(), scenario_file))
    elif controller:
        params[controller] = _controller_parameters(scenario, scenario.build_model(), scenario_file)
    for node in helpers + ([controller] if controller else []):
        params[node]["use_sim_time"] = True  # DESIGN: nodes follow /clock
    return params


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
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(int(domain_id))
    elif not env.get("ROS_DOMAIN_ID"):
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


def stop_process(proc: subprocess.Popen, grace_s: tuple[float, float, float] = (3.0, 3.0, 5.0)) -> int | None:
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


class _Progress:
    """Tails the sim log for its 'step k/N' lines (cheap: reads only the new bytes)."""

    def __init__(self, path: Path, enabled: bool):
        self.path, self.enabled, self.offset, self.shown = path, enabled, 0, False

    def update(self) -> None:
        if not self.enabled:
            return
        try:
            with self.path.open("rb") as f:
                f.seek(self.offset)
                chunk = f.read()
        except OSError:
            return
        self.offset += len(chunk)
        found = _PROGRESS.findall(chunk)
        if found:
            k, n = (int(v) for v in found[-1])
            sys.stderr.write(f"\r  sim step {k}/{n} ({100.0 * k / max(n, 1):5.1f} %)")
            sys.stderr.flush()
            self.shown = True

    def done(self) -> None:
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _end_event(mcap_path: Path) -> tuple[str, dict]:
    """(kind, {value name: value}) of the sim's run_complete/run_aborted event in the log."""
    import warnings

    from tether_sim.logs import open_log

    if not mcap_path.exists():
        return "", {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log = open_log(mcap_path)
        if "/tether/events" not in log.topics():
            return "", {}
        for m in log.messages("/tether/events"):
            msg = m.message
            if msg.kind in ("run_complete", "run_aborted") and msg.source == SIM_NODE:
                return msg.kind, dict(zip(msg.value_names, msg.values))
    return "", {}


def run_ros(scenario: str | os.PathLike | Scenario, run_dir: str | os.PathLike, *,
            domain_id: int | None = None, timeout_s: float | None = None,
            progress: bool = True, recorder_wait_s: float = 15.0) -> RosRunResult:
    """Run `scenario` with one process per node; see the module docstring.

    timeout_s: wall-time limit of the whole run (None: none); when it passes every child is
    stopped and the result has timed_out set.

    Raises:
        ScenarioError / ParameterError: the scenario is invalid (before anything starts).
    """
    if isinstance(scenario, Scenario):
        text = scenario.source_yaml
        scenario = parse_scenario(text, scenario.path)
    else:
        scenario = load_scenario(scenario)
        text = scenario.source_yaml
    run_dir = Path(run_dir).resolve()
    (run_dir / "logs").mkdir(parents=True, exist_ok=True)
    scenario_file = run_dir / "scenario.yaml"
    scenario_file.write_text(text)
    mcap_path = run_dir / f"{scenario.name}.mcap"
    for stale in (mcap_path, mcap_path.with_name(mcap_path.name + ".part")):
        stale.unlink(missing_ok=True)  # a run directory holds one run
    params = node_parameters(scenario, str(scenario_file), str(mcap_path))
    param_files = write_params_files(params, run_dir / "params")
    env, domain = ros_environment(domain_id)
    modules = dict(_MODULES)
    renamed = {}  # helper nodes: one module, started under the helper's name
    for node, (module, _, _) in HELPER_NODES.get(scenario.controller_name or "", {}).items():
        modules[node], renamed[node] = module, ["-r", f"__node:={node}"]
    if scenario.controller_name:
        module, node = CONTROLLER_NODES[scenario.controller_name]
        modules[node] = module
    order = [RECORDER_NODE] + [n for n in modules if n not in (SIM_NODE, RECORDER_NODE)] + [SIM_NODE]
    procs: dict[str, subprocess.Popen] = {}
    logs = {n: run_dir / "logs" / f"{n}.log" for n in order}
    exit_codes: dict[str, int | None] = {}
    timed_out = False
    started = time.monotonic()
    deadline = started + timeout_s if timeout_s is not None else math.inf
    meter = _Progress(logs[SIM_NODE], progress)
    try:  # SIGTERM to the runner also stops the children (through the finally below)
        previous_term = signal.signal(signal.SIGTERM, _raise_exit)
    except ValueError:  # not the main thread: Ctrl-C and exceptions still stop them
        previous_term = None
    try:
        for node in order:
            with logs[node].open("wb") as log:
                procs[node] = subprocess.Popen(
                    [sys.executable, "-m", modules[node], "--ros-args", *renamed.get(node, []),
                     "--params-file", str(param_files[node])],
                    stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                    env=env, cwd=str(run_dir), start_new_session=True)
        sim = procs[SIM_NODE]
        while sim.poll() is None:
            if time.monotonic() > deadline:
                timed_out = True
                break
            peer_failed = [n for n, p in procs.items() if n != SIM_NODE and p.poll() not in (None, 0)]
            if peer_failed and not _sim_started(logs[SIM_NODE]):
                break  # a peer died during start-up: the sim would only time out
            meter.update()
            time.sleep(0.1)
        meter.update()
        if sim.poll() is not None and not timed_out:
            recorder = procs[RECORDER_NODE]
            try:
                recorder.wait(max(0.0, min(recorder_wait_s, deadline - time.monotonic())))
            except subprocess.TimeoutExpired:
                pass
    finally:
        meter.done()
        for node in reversed(order):  # sim, controller(s), recorder (the recorder last: it closes)
            if node in procs and procs[node].poll() is None:
                stop_process(procs[node])
        for node, proc in procs.items():
            exit_codes[node] = proc.wait() if proc.poll() is None else proc.returncode
        if previous_term is not None:
            signal.signal(signal.SIGTERM, previous_term)
    runner_wall = time.monotonic() - started
    kind, values = _end_event(mcap_path)
    steps = int(values.get("steps", 0))
    wall = float(values.get("wall_time_s", runner_wall))
    return RosRunResult(
        run_dir=run_dir, mcap_path=mcap_path, exit_codes=exit_codes, wall_time_s=wall,
        steps=steps, steps_per_s=steps / wall if wall > 0 else 0.0, domain_id=domain,
        logs=logs, pids={n: p.pid for n, p in procs.items()}, timed_out=timed_out, end_kind=kind)


def _raise_exit(signum, frame):
    raise SystemExit(128 + signum)


def _sim_started(log_path: Path) -> bool:
    try:
        return b"sim: start:" in log_path.read_bytes()
    except OSError:
        return False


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
    print(f"{result.end_kind or 'no end event'}: {result.steps} steps in {result.wall_time_s:.3f} s "
          f"({result.steps_per_s:.0f} steps/s), exit codes {result.exit_codes}, log {result.mcap_path}")
    return 0 if result.ok else 1


if __name__ == "__main__":
    sys.exit(main())
