"""Processes of the fault campaign: private domains, bounded runs, and no process left behind.

Every process the campaign starts gets its own session (process group = its pid), loopback-only
DDS, a ROS_DOMAIN_ID in 150-170 (held by a lock while the fault runs) and an environment
marker, TETHERSIM_FAULT=<campaign pid>-<fault index>. The runner passes its environment on to
its nodes, so the marker finds every process of a fault through /proc, whatever wrote (or did
not write) runner.pid: that is how "no process of the run left alive" is checked, and how the
leftovers of the campaign's own runs are killed (never any other process).
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from tether_base.dds import apply_dds_defaults

REPO = Path(__file__).resolve().parents[1]
DOMAIN_IDS = range(150, 171)  # this campaign's ROS domains (others belong to other sessions)
MARKER = "TETHERSIM_FAULT"

__all__ = ["REPO", "DOMAIN_IDS", "MARKER", "Finished", "claimed_domain", "fault_env",
           "cli_argv", "run_bounded", "Spawned", "ProcessRef", "marked_processes",
           "reap_marked", "stop_group"]


class DomainsBusy(RuntimeError):
    """Every domain id of DOMAIN_IDS is held (another campaign runs on this machine)."""


@contextlib.contextmanager
def claimed_domain(wait_s: float = 60.0) -> Iterator[int]:
    """Hold one domain id of DOMAIN_IDS for the block, waiting up to `wait_s` for one.

    The project's own claim (tether_sim.domains), so a `tethersim run` without --domain-id
    never picks a domain a fault is using."""
    from tether_sim.domains import DomainsExhausted, claim_domain

    deadline = time.monotonic() + wait_s
    with contextlib.ExitStack() as held:
        while True:
            try:
                domain = held.enter_context(claim_domain(ids=DOMAIN_IDS))
                break
            except DomainsExhausted:
                if time.monotonic() > deadline:
                    raise DomainsBusy(f"all ROS domains {DOMAIN_IDS.start}-"
                                      f"{DOMAIN_IDS.stop - 1} are held") from None
                time.sleep(0.5)
        yield domain


def fault_env(marker: str, domain_id: int | None = None) -> dict:
    """Environment of a process of one fault: loopback DDS, its domain, the marker."""
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    apply_dds_defaults(env)
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(int(domain_id))
    else:
        env.pop("ROS_DOMAIN_ID", None)
    rest = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p and p != str(REPO)]
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *rest])  # this source tree's code
    env["PYTHONUNBUFFERED"] = "1"
    env[MARKER] = marker
    return env


def cli_argv(*args) -> list[str]:
    """`tethersim ARGS` as this interpreter runs it (the source tree's code)."""
    return [sys.executable, "-m", "tether_sim.cli", *map(str, args)]


@dataclass
class Finished:
    """A process that ran to its end (or was stopped at its time limit)."""

    argv: list[str]
    returncode: int | None
    stdout: str
    stderr: str
    seconds: float
    timed_out: bool = False

    @property
    def output(self) -> str:
        return self.stdout + self.stderr


def stop_group(proc: subprocess.Popen, grace_s: tuple[float, ...] = (3.0, 3.0, 5.0)) -> int | None:
    """SIGINT, SIGTERM, SIGKILL to the group of a child started with start_new_session, each
    followed by a bounded wait: the runner's own escalation (tether_sim.ros_runner.stop_process).
    Returns the exit code (None: still running)."""
    from tether_sim.ros_runner import stop_process

    return stop_process(proc, tuple(grace_s))


class Spawned:
    """One process in a session of its own, output to files; stopped by group on exit."""

    def __init__(self, argv: list[str], env: dict, log_dir: Path, name: str, cwd: Path = REPO):
        self.argv, self.name = argv, name
        log_dir.mkdir(parents=True, exist_ok=True)
        self.stdout_path = log_dir / f"{name}.stdout"
        self.stderr_path = log_dir / f"{name}.stderr"
        self.started = time.monotonic()
        with self.stdout_path.open("wb") as out, self.stderr_path.open("wb") as err:
            self.proc = subprocess.Popen(argv, stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                         env=env, cwd=str(cwd), start_new_session=True)
        self.pid = self.proc.pid

    def poll(self) -> int | None:
        return self.proc.poll()

    def wait(self, timeout_s: float) -> int | None:
        """The exit code, or None if it still runs after timeout_s."""
        try:
            return self.proc.wait(max(0.0, timeout_s))
        except subprocess.TimeoutExpired:
            return None

    def stop(self) -> int | None:
        return stop_group(self.proc)

    def text(self) -> tuple[str, str]:
        read = lambda p: p.read_text(errors="replace") if p.exists() else ""  # noqa: E731
        return read(self.stdout_path), read(self.stderr_path)

    def finished(self, timed_out: bool = False) -> Finished:
        out, err = self.text()
        return Finished(self.argv, self.proc.poll(), out, err,
                        time.monotonic() - self.started, timed_out)

    def __enter__(self) -> "Spawned":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def run_bounded(argv: list[str], env: dict, log_dir: Path, name: str, timeout_s: float,
                cwd: Path = REPO) -> Finished:
    """Run a command to its end within timeout_s (then stopped by group: timed_out)."""
    with Spawned(argv, env, log_dir, name, cwd) as proc:
        code = proc.wait(timeout_s)
        if code is None:
            proc.stop()
        return proc.finished(timed_out=code is None)


# ---- processes by marker ---------------------------------------------------------------------

@dataclass(frozen=True)
class ProcessRef:
    """A process named by pid and start time, so a reused pid is never mistaken for it."""

    pid: int
    start_ticks: int
    command: str = ""

    def alive(self) -> bool:
        from tether_sim.run_folders import process_start_ticks

        return process_start_ticks(self.pid) == self.start_ticks


def _environ_has(pid: str, needle: bytes) -> bool:
    try:
        return needle in Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
    except OSError:
        return False


def marked_processes(marker: str) -> list[ProcessRef]:
    """Live processes whose environment holds TETHERSIM_FAULT=<marker> (zombies excluded)."""
    from tether_sim.run_folders import process_start_ticks

    needle = f"{MARKER}={marker}".encode()
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        if not _environ_has(entry.name, needle):
            continue
        ticks = process_start_ticks(int(entry.name))
        if ticks is None:
            continue
        try:
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            cmd = ""
        found.append(ProcessRef(int(entry.name), ticks, cmd.strip()[:160]))
    return found


def reap_marked(marker: str, wait_s: float) -> list[ProcessRef]:
    """Wait up to wait_s for the marked processes to end by themselves; SIGKILL the ones left
    (they are this campaign's) and return them (empty: nothing was left behind)."""
    deadline = time.monotonic() + wait_s
    left = marked_processes(marker)
    while left and time.monotonic() < deadline:
        time.sleep(0.2)
        left = marked_processes(marker)
    for ref in left:
        if ref.alive():
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(ref.pid, signal.SIGKILL)
    return left
