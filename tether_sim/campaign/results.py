"""The results table: rows appended in batches to part files that survive a crash.

    <output>/campaign.yaml         the campaign file as run (its text), written first
    <output>/parts/part-*.parquet  one file per batch of completed rows, each written to a
                                   temporary name and renamed, so a part is whole or absent
    <output>/results.parquet       the consolidated table, sorted by case_index (at the end)
    <output>/results.csv           the same as CSV
    <output>/logs/<case_id>.mcap   keep_logs: each run's log

Resume reads the parts and skips the case ids they hold. The driver keeps only the rows (a
few hundred bytes each), never a run's time histories: memory grows with the table.
"""

from __future__ import annotations

import os
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

from tether_base.errors import ScenarioError
from tether_sim.campaign.spec import CampaignSpec

__all__ = ["ResultsStore", "read_parts", "require_pyarrow", "CampaignOutcome", "column_order"]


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


def column_order(spec: CampaignSpec) -> list[str]:
    """The results table's columns, in order: ids, inputs, metrics, then the run's status."""
    return (["case_index", "case_id", "seed"] + list(spec.input_columns) + list(spec.metrics)
            + ["status", "error", "loop", "wall_time_s", "cpu_time_s"])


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


def read_parts(parts_dir: Path):
    """Every row of the part files as one pandas DataFrame (empty if there are none)."""
    import pandas as pd

    require_pyarrow()
    import pyarrow.parquet as pq

    files = sorted(parts_dir.glob("part-*.parquet")) if parts_dir.is_dir() else []
    if not files:
        return pd.DataFrame()
    frames = [pq.read_table(f).to_pandas() for f in files]
    frames = [f for f in frames if len(f)]
    if not frames:
        return pd.DataFrame()
    table = pd.concat(frames, ignore_index=True)
    # a case completed twice (a rescheduled task) counts once
    return table.drop_duplicates(subset="case_id", keep="first")


class ResultsStore:
    """Appends rows in batches (every `batch_rows` rows or `batch_s` seconds)."""

    def __init__(self, output: Path, *, batch_rows: int = 500, batch_s: float = 2.0):
        self.output = Path(output)
        self.parts = self.output / "parts"
        self.batch_rows, self.batch_s = batch_rows, batch_s
        self._pending: list[dict] = []
        self._last = time.monotonic()
        self.n_written = 0

    def prepare(self, campaign_text: str, resume: bool) -> set[str]:
        """Create the output; return the case ids already done (resume) or refuse to mix."""
        require_pyarrow()
        done: set[str] = set()
        if self.parts.is_dir() and any(self.parts.glob("part-*.parquet")):
            if not resume:
                raise ScenarioError(f"{self.output} holds results of an earlier run: pass "
                                    "--resume to finish it, or --out another directory")
            table = read_parts(self.parts)
            if len(table):
                done = set(table["case_id"])
        self.parts.mkdir(parents=True, exist_ok=True)
        (self.output / "campaign.yaml").write_text(campaign_text)
        return done

    def add(self, rows: Iterable[dict]) -> None:
        rows = list(rows)
        self._pending.extend(rows)
        if (len(self._pending) >= self.batch_rows
                or time.monotonic() - self._last >= self.batch_s):
            self.flush()

    def flush(self) -> None:
        self._last = time.monotonic()
        if not self._pending:
            return
        import pyarrow.parquet as pq

        name = f"part-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = self.parts / f".{name}.tmp"
        pq.write_table(_table(self._pending), tmp)
        os.replace(tmp, self.parts / name)  # atomic: a crash leaves the part whole or absent
        self.n_written += len(self._pending)
        self._pending = []

    def consolidate(self, column_order: list[str]):
        """results.parquet and results.csv from every part, sorted by case_index."""
        self.flush()
        table = read_parts(self.parts)
        if len(table):
            table = table.sort_values("case_index", kind="stable").reset_index(drop=True)
            order = [c for c in column_order if c in table.columns]
            table = table[order + [c for c in table.columns if c not in order]]
        import pyarrow as pa
        import pyarrow.parquet as pq

        for name, write in (("results.parquet", lambda p: pq.write_table(
                pa.Table.from_pandas(table, preserve_index=False), p)),
                            ("results.csv", lambda p: table.to_csv(p, index=False))):
            tmp = self.output / f".{name}.tmp"
            write(tmp)
            os.replace(tmp, self.output / name)
        return table

