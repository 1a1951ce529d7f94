"""The results table: rows appended in small parts, each whole or absent, as cases finish.

    <output>/campaign.json         the resolved spec and its fingerprint (identity.py)
    <output>/campaign.yaml         the campaign file as run (its text), written first
    <output>/parts/part-*.parquet  one file per batch of completed rows, each written to a
                                   temporary name and renamed, so a part is whole or absent
    <output>/results.parquet       the consolidated table, sorted by case_index (at the end)
    <output>/results.csv           the same as CSV
    <output>/logs/<case_id>.mcap   keep_logs: each run's log

Resume reads the parts and skips the case ids they hold, after checking that the folder's
campaign is this one (the fingerprint in campaign.json and in every row). The driver keeps
only the rows (a few hundred bytes each), never a run's time histories.

A full disk: the store holds RESERVE_BYTES (at most a quarter of the free space) in
`.reserve` from the start; a part that cannot
be written releases it and is written again, and the store then says the disk is full
(`disk_full`), so the driver stops with every completed row on disk. Only if even that fails
are the rows of that part lost, and the error says how many. No temporary file is left.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

from tether_base.errors import ScenarioError
from tether_sim.campaign.identity import (FINGERPRINT_COLUMN, MANIFEST_FILE, differences,
                                          fingerprint_of)
from tether_sim.campaign.spec import CampaignSpec

__all__ = ["ResultsStore", "read_parts", "require_pyarrow", "CampaignOutcome", "column_order",
           "RowsNotWritten"]

RESERVE_FILE = ".reserve"
RESERVE_BYTES = 512 * 1024  # room for the last parts and the table when the disk fills up
_SPACE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


class RowsNotWritten(OSError):
    """Completed rows that could not reach the disk, even after the reserve was released."""


@dataclass
class CampaignOutcome:
    """What a campaign run gives back: its counts, its time, its table and analysis."""

    output: Path
    n_cases: int
    n_run: int  # this session
    n_skipped: int  # done before (resume)
    n_failed: int
    wall_time_s: float
    executor: str
    workers: int
    table: object = None  # pandas DataFrame of every row
    analysis: dict = field(default_factory=dict)
    logs_not_written: int = 0  # keep_logs: rows whose log could not be written (log_error)


def column_order(spec: CampaignSpec) -> list[str]:
    """The results table's columns, in order: ids, inputs, metrics, then the run's status."""
    return (["case_index", "case_id", "seed"] + list(spec.input_columns) + list(spec.metrics)
            + ["status", "error", "loop", "wall_time_s", "cpu_time_s", "log_file", "log_error",
               FINGERPRINT_COLUMN])


def require_pyarrow():
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        raise ScenarioError("campaign results need pyarrow: pip install 'tethersim[campaign]' "
                            "(or .venv/bin/pip install -r requirements.txt)") from None
    return pyarrow


def _table(rows: list[dict]):
    pa = require_pyarrow()
    columns: dict[str, list] = {}
    for row in rows:
        for key in row:
            columns.setdefault(key, [])
    for row in rows:
        for key, values in columns.items():
            values.append(row.get(key))
    arrays = {}
    for key, values in columns.items():
        kinds = {type(v) for v in values if v is not None}
        if kinds <= {int, float} and float in kinds:  # ints among floats: one float column
            values = [None if v is None else float(v) for v in values]
        elif len(kinds) > 1:  # mixed inputs (e.g. a list parameter of numbers and strings)
            values = [None if v is None else str(v) for v in values]
        arrays[key] = pa.array(values)
    return pa.table(arrays)


def read_parts(parts_dir: Path, fingerprint: str | None = None):
    """Every row of the part files as one pandas DataFrame (empty if there are none). With
    `fingerprint`, a part holding a row of another campaign is refused, naming the part."""
    import pandas as pd

    require_pyarrow()
    import pyarrow.parquet as pq

    files = sorted(parts_dir.glob("part-*.parquet")) if parts_dir.is_dir() else []
    frames = []
    for f in files:
        frame = pq.read_table(f).to_pandas()
        if fingerprint is not None and len(frame):
            found = (set(frame[FINGERPRINT_COLUMN].astype(str))
                     if FINGERPRINT_COLUMN in frame.columns else {"(none)"})
            if found != {fingerprint}:
                raise ScenarioError(f"{f} holds rows of campaign {sorted(found)}, not of this "
                                    f"one ({fingerprint}): the folder mixes two campaigns; "
                                    "--out another directory or --overwrite")
        if len(frame):
            frames.append(frame)
    if not frames:
        return pd.DataFrame()
    table = pd.concat(frames, ignore_index=True)
    # a case completed twice (a rescheduled task) counts once
    return table.drop_duplicates(subset="case_id", keep="first")


def _remove_temporaries(folder: Path) -> None:
    """Temporary files of an earlier session that died while writing (`.<name>.tmp`,
    `.<case>.mcap.part*`): never results, always safe to delete."""
    for pattern in (".*.tmp", ".*.tmp.png", ".*.mcap.part*"):
        for path in folder.glob(pattern) if folder.is_dir() else ():
            path.unlink(missing_ok=True)


class ResultsStore:
    """Appends rows in small parts (every `batch_rows` rows or `batch_s` seconds)."""

    def __init__(self, output: Path, *, batch_rows: int = 100, batch_s: float = 2.0):
        self.output = Path(output)
        self.parts = self.output / "parts"
        self.batch_rows, self.batch_s = batch_rows, batch_s
        self._pending: list[dict] = []
        self._last = time.monotonic()
        self.n_written = 0
        self.disk_full = ""  # the OS error once the reserve had to be used: stop the campaign

    # ---- the folder: one campaign ------------------------------------------------------------
    def check(self, spec: CampaignSpec, resume: bool, overwrite: bool = False) -> set[str]:
        """The case ids already done (resume), writing nothing. Refuses a folder of another
        campaign (naming what changed), or results without --resume / --overwrite."""
        require_pyarrow()
        if resume and overwrite:
            raise ScenarioError("--resume and --overwrite: give one (finish the campaign in the "
                                "folder, or replace it)")
        if self.output.exists() and not self.output.is_dir():
            raise ScenarioError(f"output {self.output} is a file, not a directory")
        if overwrite:
            return set()
        manifest = self._manifest()
        has_rows = any(self.parts.glob("part-*.parquet")) if self.parts.is_dir() else False
        has_rows = has_rows or (self.output / "results.parquet").exists()
        if manifest is not None and manifest.get("fingerprint") != spec.fingerprint:
            changed = differences(manifest.get("resolved") or {}, spec.resolved)
            raise ScenarioError(
                f"{self.output} holds another campaign ({manifest.get('name')!r}, fingerprint "
                f"{manifest.get('fingerprint')}; this one is {spec.fingerprint}): "
                f"{'; '.join(changed) or 'its spec differs'}. Give a new --out, or "
                "--overwrite to replace its results")
        if has_rows and manifest is None:
            raise ScenarioError(f"{self.output} holds results without {MANIFEST_FILE} (an older "
                                "TetherSim, or not a campaign folder): --out another directory "
                                "or --overwrite")
        if has_rows and not resume:
            raise ScenarioError(f"{self.output} holds results of an earlier run: pass --resume "
                                "to finish it, --overwrite to replace them, or --out another "
                                "directory")
        if not has_rows:
            return set()
        table = read_parts(self.parts, spec.fingerprint)
        return set(table["case_id"]) if len(table) else set()

    def prepare(self, spec: CampaignSpec, resume: bool, overwrite: bool = False) -> set[str]:
        """check(), then make the folder this campaign's: --overwrite clears what a campaign
        wrote, temporaries of a dead session go, the reserve and campaign.json are written."""
        done = self.check(spec, resume, overwrite)
        if overwrite:
            self._clear()
        for folder in (self.output, self.parts, self.output / "logs"):
            _remove_temporaries(folder)
        self.parts.mkdir(parents=True, exist_ok=True)
        _reserve(self.output / RESERVE_FILE)
        self._write_manifest(spec)
        return done

    def _manifest(self) -> dict | None:
        path = self.output / MANIFEST_FILE
        if not path.is_file():
            return None
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ScenarioError(f"{path} is unreadable ({exc}): --out another directory or "
                                "--overwrite") from None
        return data if isinstance(data, dict) else {}

    def _write_manifest(self, spec: CampaignSpec) -> None:
        manifest = {"name": spec.name, "fingerprint": spec.fingerprint,
                    "campaign_file": spec.path, "base_scenario": spec.base_scenario_path,
                    "resolved": spec.resolved}
        assert fingerprint_of(manifest["resolved"]) == spec.fingerprint
        for name, text in ((MANIFEST_FILE, json.dumps(manifest, indent=1) + "\n"),
                           ("campaign.yaml", spec.source_text)):
            tmp = self.output / f".{name}.tmp"
            tmp.write_text(text)
            os.replace(tmp, self.output / name)

    def _clear(self) -> None:
        """--overwrite: remove what a campaign writes here (nothing else in the folder)."""
        if not self.output.is_dir():
            return
        for sub in ("parts", "logs"):
            if (self.output / sub).is_dir():
                shutil.rmtree(self.output / sub)
        names = {MANIFEST_FILE, "campaign.yaml", "results.parquet", "results.csv", RESERVE_FILE,
                 "summary.csv", "summary.png", "threshold.json", "threshold.png", "curves.csv",
                 "curves.png", "contour.csv", "contour.png", "optimum.json", "optimize.png"}
        for name in names:
            (self.output / name).unlink(missing_ok=True)

    # ---- rows -------------------------------------------------------------------------------
    def add(self, rows: Iterable[dict]) -> None:
        rows = list(rows)
        self._pending.extend(rows)
        if (len(self._pending) >= self.batch_rows
                or time.monotonic() - self._last >= self.batch_s):
            self.flush()

    def flush(self) -> None:
        """Write the pending rows as one part. A full disk: release the reserve and write
        again (then `disk_full` says so); RowsNotWritten if even that fails."""
        self._last = time.monotonic()
        if not self._pending:
            return
        try:
            self._write_part()
        except OSError as exc:
            if exc.errno not in _SPACE_ERRNOS:
                raise
            self.disk_full = exc.strerror or str(exc)
            self._release_reserve()
            try:
                self._write_part()
            except OSError as again:
                self._lose_pending(again)

    def _write_part(self) -> None:
        import pyarrow.parquet as pq

        name = f"part-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = self.parts / f".{name}.tmp"
        try:
            pq.write_table(_table(self._pending), tmp)
            os.replace(tmp, self.parts / name)  # atomic: a crash leaves the part whole or absent
        finally:
            tmp.unlink(missing_ok=True)
        self.n_written += len(self._pending)
        self._pending = []

    def _release_reserve(self) -> None:
        (self.output / RESERVE_FILE).unlink(missing_ok=True)

    def _lose_pending(self, exc: OSError) -> None:
        n = len(self._pending)
        self._pending = []
        raise RowsNotWritten(exc.errno, f"{n} completed row(s) could not be written to "
                             f"{self.parts} ({exc.strerror or exc}); they are lost and "
                             "--resume reruns them once there is space")

    def close(self) -> None:
        """The reserve back to the disk (the campaign is over)."""
        self._release_reserve()

    def consolidate(self, column_order: list[str], fingerprint: str | None = None):
        """results.parquet and results.csv from every part, sorted by case_index."""
        self.flush()
        table = read_parts(self.parts, fingerprint)
        if len(table):
            table = table.sort_values("case_index", kind="stable").reset_index(drop=True)
            order = [c for c in column_order if c in table.columns]
            table = table[order + [c for c in table.columns if c not in order]]
        import pyarrow as pa
        import pyarrow.parquet as pq

        self._release_reserve()  # the table is the last thing written: its room is the reserve
        for name, write in (("results.parquet", lambda p: pq.write_table(
                pa.Table.from_pandas(table, preserve_index=False), p)),
                            ("results.csv", lambda p: table.to_csv(p, index=False))):
            tmp = self.output / f".{name}.tmp"
            try:
                write(tmp)
                os.replace(tmp, self.output / name)
            finally:
                tmp.unlink(missing_ok=True)
        return table


def _reserve(path: Path, n_bytes: int = RESERVE_BYTES) -> None:
    """Hold up to n_bytes (a quarter of the free space at most) of the output's filesystem,
    written, not sparse; best effort."""
    try:
        fs = os.statvfs(path.parent)
        n_bytes = min(n_bytes, fs.f_bavail * fs.f_frsize // 4)
        with open(path, "wb") as f:
            f.write(b"\0" * n_bytes)
            f.flush()
            os.fsync(f.fileno())
    except OSError:
        path.unlink(missing_ok=True)
