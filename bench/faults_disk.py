"""Fault kind `disk`: a run whose --out folder is on a full (16-200 kB) file system.

Only where `mount -t tmpfs -o size=... tmpfs DIR` works (root on Linux); elsewhere every disk
fault is skipped and the table says why. The run is the 2000 s retrieval over ROS 2, whose log
(about 0.5 MB) cannot fit. Documented (docs/reliability.md): a non-zero exit, and the OS
error ("No space left on device") in the terminal and in the run folder; the folder `.failed`;
the MCAP (if any) readable or refused with a message; no process left. A fault whose reason
does not reach the run folder is reported as the known defect D10b (docs/reliability.md).
"""

from __future__ import annotations

import random
import shutil
import subprocess
from pathlib import Path

from bench.faults_base import FaultContext, Outcome, exit_code_in, no_traceback
from bench.faults_runs import RUN_TIMEOUT_S, RunFolder, check_log, start_run

__all__ = ["KIND", "FullDisk", "can_mount_tmpfs"]

SIZES_KB = (16, 64, 200)
RUN_S = 2000.0
ENOSPC = "No space left on device"
SMALL_DEFECT = ("D10b: on a file system below ~100 kB the reason is not written into the run "
                "folder (failure.txt empty, no metrics.json); the terminal shows it")


def _mount(folder: Path, size_kb: int) -> subprocess.CompletedProcess:
    folder.mkdir(parents=True, exist_ok=True)
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_kb}k", "tmpfs", str(folder)],
                          capture_output=True, text=True, timeout=20)


def _umount(folder: Path) -> None:
    for args in (["umount", str(folder)], ["umount", "-l", str(folder)]):  # lazy if still busy
        if subprocess.run(args, capture_output=True, timeout=20).returncode == 0:
            return


def can_mount_tmpfs(ctx: FaultContext) -> str:
    """'' when a tmpfs can be mounted here, else why not (once per campaign)."""
    def probe() -> str:
        folder = ctx.work / "tmpfs-probe"
        try:
            done = _mount(folder, 16)
        except (OSError, subprocess.SubprocessError) as exc:
            return f"mount -t tmpfs is not available ({exc})"
        if done.returncode != 0:
            return f"mount -t tmpfs failed: {(done.stderr or done.stdout).strip()[:120]}"
        _umount(folder)
        return ""

    return ctx.once("tmpfs", probe)


class FullDisk:
    name = "disk"

    def draw(self, rng: random.Random) -> dict:
        return {"size_kB": rng.choice(SIZES_KB)}

    def unavailable(self, ctx: FaultContext) -> str:
        return can_mount_tmpfs(ctx)

    def known_defect(self, params: dict) -> str:
        return SMALL_DEFECT if params["size_kB"] < 100 else ""

    def run(self, params: dict, ctx: FaultContext, fault_dir: Path, marker: str,
            domain: int) -> Outcome:
        outcome = Outcome("")
        mount = fault_dir / "full"
        done = _mount(mount, params["size_kB"])
        if not outcome.check("tmpfs mounted", done.returncode == 0, done.stderr.strip()[:200]):
            outcome.label = "no tmpfs"
            return outcome
        try:
            with start_run(ctx.short_scenario(RUN_S), mount / "runs", domain, marker,
                           fault_dir) as runner:
                code = runner.wait(RUN_TIMEOUT_S + 30.0)
                finished = runner.finished(timed_out=code is None)
            self._check(outcome, finished, RunFolder.find(mount / "runs"))
            if outcome.failures:  # keep what the full disk held for a look afterwards
                shutil.copytree(mount / "runs", fault_dir / "runs", dirs_exist_ok=True)
        finally:
            _umount(mount)
        return outcome

    @staticmethod
    def _check(outcome: Outcome, finished, run: RunFolder) -> None:
        outcome.label = f"exit {finished.returncode}, {run.state}"
        no_traceback(outcome, finished, "tethersim run")
        exit_code_in(outcome, finished, {1}, "run on a full disk")
        outcome.check("the terminal shows the OS error", ENOSPC in finished.output,
                      finished.stderr.strip()[-200:])
        outcome.check("the run folder is .failed", run.state == ".failed", run.state)
        outcome.check("the run folder holds the OS error", ENOSPC in run.all_text(),
                      f"not in {run.path}")
        check_log(outcome, run, required=False)


KIND = FullDisk()
