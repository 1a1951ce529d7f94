"""Run folders of `tethersim run`, from birth to rest: made, moved, who is running one, and
what a dead runner left behind.

A run is built in `<out>/<name>-<UTC>.partial` (`new_run_folder`) and renamed when it ends
(`move_run_folder`, which also rewrites the paths its params files and metrics.json name,
`relocate_params_files`). The runner writes `runner.pid` into that folder as soon as it exists: JSON
with its pid, the start time of that process (field 22 of /proc/<pid>/stat, clock ticks since boot,
so a pid taken by another process later is told apart), the host, and the pids of the node processes
it started (`nodes`, filled in by tether_sim.ros_runner as they start).

A `.partial` folder whose runner is gone (killed with SIGKILL, the machine restarted) is never
going to be finished: `stale_reason` says so, and `mark_stale_partials` (called by the next
`tethersim run` into the same --out folder, and by `tethersim analyze` of a log in such a
folder) renames it to `.failed` and writes `failure.txt` with the reason. Folders without a
runner.pid (a run just being created, or one by an older tethersim) and folders of another host
are left alone.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import socket
import time
from pathlib import Path

import yaml

from tether_base.scenario_yaml import load_yaml

__all__ = ["RUNNER_FILE", "FAILURE_FILE", "MAX_LABEL_CHARS", "folder_label", "new_run_folder",
           "move_run_folder", "relocate_params_files", "write_runner_file", "read_runner_file",
           "process_start_ticks", "stale_reason", "mark_failed", "mark_stale_partials",
           "write_failure"]

RUNNER_FILE = "runner.pid"
FAILURE_FILE = "failure.txt"
# the label's share of a folder name: with "-<UTC>-<n>.partial" (about 30 more) well within
# the file systems' NAME_MAX of 255 bytes
MAX_LABEL_CHARS = 120
_DIGEST_CHARS = 12


def folder_label(label: str) -> str:
    """The part of a run folder's name a label gives: characters outside [A-Za-z0-9_-] become
    '_' (no separator or dot makes it a path), and a label longer than MAX_LABEL_CHARS is cut
    and ends in a digest of the whole, so two long labels stay two names."""
    safe = re.sub(r"[^A-Za-z0-9_-]", "_", str(label)) or "run"
    if len(safe) <= MAX_LABEL_CHARS:
        return safe
    digest = hashlib.sha256(str(label).encode("utf-8", "surrogatepass")).hexdigest()
    return f"{safe[:MAX_LABEL_CHARS - _DIGEST_CHARS - 1]}-{digest[:_DIGEST_CHARS]}"


def new_run_folder(out_root: Path, name: str) -> tuple[Path, Path]:
    """Make `<out_root>/<label>-<UTC>.partial` (a free name; the label from `name` by
    `folder_label`, whatever its length or characters); return it and its final name."""
    name = folder_label(name)
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    final = out_root / f"{name}-{stamp}"
    i = 1
    while final.exists() or final.with_name(final.name + ".partial").exists():
        final = out_root / f"{name}-{stamp}-{i}"
        i += 1
    partial = final.with_name(final.name + ".partial")
    partial.mkdir(parents=True)
    return partial, final


def move_run_folder(src: Path, dst: Path) -> None:
    """Rename a run folder; its params files and metrics.json then name paths in `dst`."""
    src.rename(dst)
    relocate_params_files(dst, src)
    metrics = dst / "metrics.json"
    if metrics.exists():
        data = json.loads(metrics.read_text())
        log = Path(data.get("log") or "")
        if log.parent.resolve() == src.resolve():
            data["log"] = str(dst / log.name)
            metrics.write_text(json.dumps(data, indent=2) + "\n")


def relocate_params_files(run_dir: str | os.PathLike,
                          old_dir: str | os.PathLike) -> list[Path]:
    """Rewrite the params files of a run folder that was moved from `old_dir` to `run_dir`.

    The runner writes params/<node>.yaml with the absolute paths of the folder it ran in
    (tethersim run builds runs/<name>.partial and renames it when complete, or to
    <name>.failed); every string parameter naming `old_dir` or a path below it is made to
    name the same path below `run_dir`, so the files work with --params-file afterwards.
    Returns the files rewritten (none when the folder has no params/).
    """
    new, old = Path(run_dir).resolve(), Path(old_dir).resolve()
    old_s = str(old)

    def moved(value):
        if isinstance(value, str) and (value == old_s or value.startswith(old_s + os.sep)):
            return str(new) + value[len(old_s):]
        if isinstance(value, list):
            return [moved(v) for v in value]
        if isinstance(value, dict):
            return {k: moved(v) for k, v in value.items()}
        return value

    rewritten = []
    for path in sorted((new / "params").glob("*.yaml")):
        data = load_yaml(path.read_text(), str(path))  # the project's one safe loader
        fixed = moved(data)
        if fixed != data:
            path.write_text(yaml.safe_dump(fixed, sort_keys=False))
            rewritten.append(path)
    return rewritten


def process_start_ticks(pid: int) -> int | None:
    """Start time of process `pid` (clock ticks since boot), None if unknown or not running."""
    try:
        stat = Path(f"/proc/{int(pid)}/stat").read_text()
    except (OSError, ValueError):
        return None
    fields = stat[stat.rfind(")") + 2:].split()  # after "pid (comm) "
    try:
        if fields[0] == "Z":  # a zombie has finished; only its exit status is left
            return None
        return int(fields[19])  # field 22 of stat: starttime
    except (IndexError, ValueError):
        return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def write_runner_file(folder: str | os.PathLike, nodes: dict[str, int] | None = None) -> Path:
    """Record this process as the runner of `folder` (atomically; `nodes`: node -> pid)."""
    folder = Path(folder)
    pid = os.getpid()
    info = {"pid": pid, "start_ticks": process_start_ticks(pid), "host": socket.gethostname(),
            "nodes": dict(nodes or {})}
    path = folder / RUNNER_FILE
    tmp = folder / f".{RUNNER_FILE}.{pid}.tmp"
    tmp.write_text(json.dumps(info) + "\n")
    os.replace(tmp, path)
    return path


def read_runner_file(folder: str | os.PathLike) -> dict | None:
    try:
        info = json.loads((Path(folder) / RUNNER_FILE).read_text())
    except (OSError, ValueError):
        return None
    return info if isinstance(info, dict) and isinstance(info.get("pid"), int) else None


def stale_reason(folder: str | os.PathLike) -> str | None:
    """Why `folder` (a .partial run folder) will never be finished, or None if it may be."""
    info = read_runner_file(folder)
    if info is None:
        return None  # being created right now, or an older tethersim's: not ours to judge
    if info.get("host") not in (None, socket.gethostname()):
        return None  # a runner on another machine (a shared file system)
    pid = info["pid"]
    if pid == os.getpid():
        return None
    if not _alive(pid):
        return f"its runner (pid {pid}) is no longer running: the run never finished"
    ticks = info.get("start_ticks")
    now = process_start_ticks(pid)
    if ticks is not None and now is None and Path("/proc/self/stat").exists():
        return f"its runner (pid {pid}) is no longer running: the run never finished"
    if ticks is not None and now is not None and now != ticks:
        return (f"its runner (pid {pid}) is no longer running (that pid is another process "
                f"now): the run never finished")
    return None


RESERVE_FILE = ".reserve"
RESERVE_BYTES = 8 * 1024  # two 4 KiB blocks: failure.txt and metrics.json


def reserve_space(folder: str | os.PathLike, n_bytes: int = RESERVE_BYTES) -> None:
    """Hold `n_bytes` of the run's filesystem in `.reserve`: if the disk fills during the run,
    releasing it leaves room for failure.txt and metrics.json (the reason must be written
    where the run is). Best effort: no reserve when even that does not fit."""
    path = Path(folder) / RESERVE_FILE
    try:
        with open(path, "wb") as f:
            f.write(b"\0" * n_bytes)  # written, not sparse: the blocks are really taken
            f.flush()
            os.fsync(f.fileno())
    except OSError:
        path.unlink(missing_ok=True)


def release_space(folder: str | os.PathLike) -> None:
    (Path(folder) / RESERVE_FILE).unlink(missing_ok=True)


def write_failure(folder: str | os.PathLike, reason: str) -> Path:
    path = Path(folder) / FAILURE_FILE
    path.write_text(reason.rstrip("\n") + "\n")
    return path


def mark_failed(folder: str | os.PathLike, reason: str) -> Path:
    """Rename `<name>.partial` to `<name>.failed` (a free name), write the reason; return it."""
    folder = Path(folder)
    base = folder.name[:-len(".partial")] if folder.name.endswith(".partial") else folder.name
    dst = folder.with_name(base + ".failed")
    i = 1
    while dst.exists():
        dst = folder.with_name(f"{base}-{i}.failed")
        i += 1
    folder.rename(dst)
    try:
        relocate_params_files(dst, folder)
    except Exception:  # a params file the dead run left half-written: the reason still counts
        pass
    write_failure(dst, reason)
    return dst


def mark_stale_partials(out_root: str | os.PathLike) -> list[tuple[Path, Path, str]]:
    """Mark every stale .partial folder directly below `out_root` failed.

    Returns (old path, new path, reason) of each folder renamed.
    """
    root = Path(out_root)
    if not root.is_dir():
        return []
    done = []
    for folder in sorted(root.glob("*.partial")):
        if not folder.is_dir():
            continue
        reason = stale_reason(folder)
        if reason is None:
            continue
        try:
            done.append((folder, mark_failed(folder, reason), reason))
        except OSError:  # another tethersim renamed it first
            continue
    return done
