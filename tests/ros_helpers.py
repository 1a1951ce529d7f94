"""Process helpers for the ROS 2 tests: private domains, node processes, guaranteed clean-up.

Every process a test starts goes through `NodeProcesses`, which starts it in a session of its
own (process group = its pid) and, on leaving the `with` block (also on failure), stops what
is still running with SIGINT -> SIGTERM -> SIGKILL on its group and then checks that no
process of any group it started is left.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
import zlib
from pathlib import Path

import yaml

from tether_base.dds import apply_dds_defaults
from tether_sim.ros_runner import stop_process

REPO = Path(__file__).resolve().parents[1]
RETRIEVAL = REPO / "config" / "scenarios" / "retrieval.yaml"
SIM_MODULE = "tether_sim.nodes.sim_node"
CONTROLLER_MODULE = "tether_control.nodes.lyapunov_controller"
RECORDER_MODULE = "tether_sim.nodes.recorder_node"


def shortened_scenario(source: Path, path: Path, duration_s: float,
                       drop_expect: bool = False) -> Path:
    """A copy of a scenario that runs `duration_s` of sim time (tests need short runs)."""
    data = yaml.safe_load(Path(source).read_text())
    data["run"].pop("duration_orbits", None)
    data["run"]["duration_s"] = float(duration_s)
    if drop_expect:
        data.pop("expect", None)  # the paper's numbers are for the whole manoeuvre
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def domain_in(base: int, name: str, width: int = 10) -> int:
    """A private ROS_DOMAIN_ID in base..base+width-1 (name and pid mixed). Under pytest-xdist
    worker k of n takes the ids = base + k (mod n) only; every base is even, so with two
    workers one has the even ids and the other the odd ones, and two tests running at once on
    different workers never share a domain, whichever ranges they draw from."""
    mixed = zlib.crc32(name.encode()) + os.getpid()
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1") or 1)
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")  # "gw0", "gw1", ...
    if workers > 1 and worker.startswith("gw") and width >= workers:
        return base + workers * (mixed % (width // workers)) + int(worker[2:]) % workers
    return base + mixed % width


def domain_for(name: str) -> int:
    """A private ROS_DOMAIN_ID in 100..199 for one test (name and pid mixed, so parallel
    sessions of the suite rarely meet)."""
    return domain_in(100, name, 100)


def run_failure(result, *nodes: str, tail_chars: int = 2000) -> str:
    """Why a RosRunResult is not ok, as one untruncated text for an assert's message: its
    problems (the end event's detail among them) and the tail of each named node's log."""
    parts = [f"problems: {result.problems}", f"exit codes: {result.exit_codes}"]
    for node in nodes or ("sim",):
        parts.append(f"--- {node} log (tail) ---\n{result.log_text(node)[-tail_chars:]}")
    return "\n".join(parts)


def ros_env(domain_id: int) -> dict:
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    apply_dds_defaults(env)  # and loopback-only sockets, as the runner gives its nodes
    env["ROS_DOMAIN_ID"] = str(domain_id)
    inherited = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join([str(REPO)] + inherited)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def write_scenario(path: Path, duration_s: float, **run) -> Path:
    """The retrieval scenario, shortened to duration_s, with run: overrides."""
    data = yaml.safe_load(RETRIEVAL.read_text())
    data["run"].pop("duration_orbits", None)
    data["run"]["duration_s"] = float(duration_s)
    data["run"].update(run)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class NodeProcesses:
    """Start node processes; stop and check them all on exit (see the module docstring)."""

    def __init__(self, env: dict, log_dir: Path):
        self.env, self.log_dir = env, log_dir
        self.procs: dict[str, subprocess.Popen] = {}
        log_dir.mkdir(parents=True, exist_ok=True)

    def start(self, name: str, module: str, *ros_args: str) -> subprocess.Popen:
        return self.start_command(name, [sys.executable, "-m", module, "--ros-args", *ros_args])

    def start_command(self, name: str, argv: list[str]) -> subprocess.Popen:
        """Start any command (e.g. a user's script) under the same clean-up."""
        log = (self.log_dir / f"{name}.log").open("wb")
        try:
            proc = subprocess.Popen(argv,
                                    stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                    env=self.env, start_new_session=True, cwd=str(self.log_dir))
        finally:
            log.close()
        self.procs[name] = proc
        return proc

    def log(self, name: str) -> str:
        path = self.log_dir / f"{name}.log"
        return path.read_text(errors="replace") if path.exists() else ""

    def wait_for_log(self, name: str, needle: str, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if needle in self.log(name):
                return True
            if self.procs[name].poll() is not None:
                return needle in self.log(name)
            time.sleep(0.02)
        return False

    def wait(self, name: str, timeout_s: float) -> int:
        return self.procs[name].wait(timeout_s)

    def signal(self, name: str, sig: int) -> None:
        proc = self.procs[name]
        if proc.poll() is None:
            os.killpg(proc.pid, sig)

    def stop(self, name: str) -> int | None:
        # the runner's own escalation (SIGINT, SIGTERM, SIGKILL to the group), 5 s each
        return stop_process(self.procs[name], (5.0, 5.0, 5.0))

    def __enter__(self) -> "NodeProcesses":
        return self

    def __exit__(self, *exc) -> None:
        for name in reversed(list(self.procs)):
            self.stop(name)
        left = [n for n, p in self.procs.items() if p.poll() is None or group_alive(p.pid)]
        assert not left, f"processes still alive after the test: {left}"


def read_log(mcap_path: Path) -> dict[str, list]:
    """{topic: [decoded messages]} of a log, in log order."""
    from tether_sim.logs import open_log

    out: dict[str, list] = {}
    for m in open_log(mcap_path).messages():
        out.setdefault(m.topic, []).append(m.message)
    return out


def write_small_log(path: Path, n_steps: int = 20) -> dict:
    """An in-process retrieval of n_steps written as a ROS-style log (/clock, /tether/state,
    /tether/command, stamps as publish times); returns the run's record."""
    from tether_msgs_py.convert import clock_to_dict
    from tether_msgs_py.topics import TOPIC_TYPES
    from tether_sim.inprocess import run_inprocess
    from tether_sim.logs import McapLogWriter
    from tether_base.scenario import load_scenario

    record = run_inprocess(load_scenario(RETRIEVAL), n_steps=n_steps)
    with McapLogWriter(path) as w:
        for topic, type_name in TOPIC_TYPES.items():
            w.add_topic(topic, type_name)
        for i, (s, c) in enumerate(zip(record.states, record.commands)):
            t_ns = s["header"]["stamp"]["sec"] * 10**9 + s["header"]["stamp"]["nanosec"]
            w.write_message("/clock", clock_to_dict(t_ns * 1e-9), 1000 + 3 * i)
            w.write_message("/tether/state", s, 1001 + 3 * i, t_ns)
            w.write_message("/tether/command", c, 1002 + 3 * i, t_ns)
    return record
